model:
  name: act
  arm_dim: 7
  left_wrist_camera: cam_left_wrist
  right_wrist_camera: cam_right_wrist
  hidden_dim: 256
  dim_feedforward: 1024
  nheads: 8
  enc_layers: 4
  dec_layers: 1
  local_enc_layers: 2
  iace_layers: 2
  iace_input: tokens
  iace_memory: all
  dropout: 0.1
  fast_dropout: true
  pre_norm: false
  activation: relu
  chunk_size: 50
  latent_dim: 32
  use_vae: true
  kl_weight: 10.0
  backbone: resnet18
  pretrained_backbone: false
  backbone_weights: null
  freeze_backbone: false
  backbone_trainable: all
  backbone_norm: group_norm
  backbone_stages: 3
  optim:
    lr: 0.0001
    lr_backbone: 0.0001
    weight_decay: 0.0001
task:
  name: transfer_cube
  kind: anchor
  stages:
  - touch
  - lift
  - transfer
  dataset_dir: data/transfer_cube
  cameras:
  - cam_high
  - cam_left_wrist
  - cam_right_wrist
  image_size:
  - 96
  - 128
  episode_len: 400
  state_dim: 14
  stride: 2
train:
  profile: cpu
  batch_size: 16
  epochs: null
  max_steps: 3400
  val_fraction: 0.1
  val_every_steps: 500
  val_max_batches: 20
  ckpt_every_steps: 500
  log_every_steps: 20
  num_workers: 0
  scheduler: cosine
  warmup_steps: 100
  grad_clip: 10.0
  device: cpu
  amp: true
  compile: false
  feature_cache: false
  augment_shift: 0
  keep_every_steps: 850
  success_episodes: 0
  success_every: 1
  success_top_k: 3
  success_workers: 2
eval:
  episodes: 25
  mode: chunk
  k: 0.01
  chunk_steps: 25
  workers: 2
  threads: 1
  videos: 2
  checkpoint: best
  seed_start: 100000
  device: cpu
seed: 0
resume: null
