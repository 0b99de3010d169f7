# Ablation: local encoders only; left decoder over [left], right decoder over [right].
# Keys are exactly act_iace.models.config.ModelConfig minus state_dim/camera_names (from the task).
name: noiace_split
arm_dim: 7
left_wrist_camera: cam_left_wrist
right_wrist_camera: cam_right_wrist
hidden_dim: 512
dim_feedforward: 3200
nheads: 8
enc_layers: 4                   # ACT encoder depth; also the CVAE encoder depth (all models)
dec_layers: 1                   # every layer feeds the output; 1 == what ACT's 7-layer stack computes
local_enc_layers: 4             # per-arm local encoders (unused by act)
iace_layers: 2                  # IACE depth (iace_* only)
iace_input: tokens              # tokens | cls | none: which local outputs enter the IACE
iace_memory: all                # all | global: which IACE outputs the decoders read
dropout: 0.1
fast_dropout: true             # CPU: 16-bit-lane dropout masks, 3x cheaper (false: torch's dropout)
pre_norm: false
activation: relu
chunk_size: 100
latent_dim: 32
use_vae: true
kl_weight: 10.0
backbone: resnet18
pretrained_backbone: true       # ImageNet weights from the local torch hub cache only; random init + warning otherwise
backbone_weights: null          # explicit path to resnet18 weights (.pth / .safetensors)
freeze_backbone: false
backbone_trainable: layer2+           # when not frozen: layer2+ (ACT/DETR: conv1/bn1/layer1 fixed) | all
backbone_norm: frozen_bn             # frozen_bn (ACT) | group_norm (training from scratch)
backbone_stages: 4                  # residual stages: 4 (stride 32, ACT) | 3 (stride 16)
optim:                          # read by the training worker (AdamW)
  lr: 1.0e-5
  lr_backbone: 1.0e-5
  weight_decay: 1.0e-4
