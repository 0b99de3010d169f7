# @package _global_
# Learns something useful on a 2-core CPU in about an hour: small images, three cameras (both wrist
# cameras, which the IACE models need, plus the top camera), a smaller transformer, and a frozen
# ResNet18 whose features are computed once per frame and cached (a deviation from the paper's
# end-to-end training, see docs/training.md).
model:
  hidden_dim: 256
  dim_feedforward: 1024
  enc_layers: 4
  local_enc_layers: 2
  iace_layers: 2
  dec_layers: 1
  chunk_size: 50
  freeze_backbone: true
  optim:
    lr: 1.0e-4
task:
  cameras: [cam_high, cam_left_wrist, cam_right_wrist]
  image_size: [96, 128]
train:
  profile: cpu
  batch_size: 16
  epochs: 40
  max_steps: 9000
  val_fraction: 0.2
  val_every_steps: 0
  val_max_batches: 20
  ckpt_every_steps: 500
  log_every_steps: 20
  num_workers: 0
  scheduler: cosine
  warmup_steps: 100
  grad_clip: 10.0
  device: cpu
  amp: false
  compile: false
  feature_cache: true
  feature_cache_dtype: float16
  # rank by success (0 = off): roll every success_every-th checkpoints/last out in sim for
  # success_episodes episodes (seeds from 200000, disjoint from eval's) and keep the success_top_k best
  # under checkpoints/top/ (`python eval.py run_dir=... checkpoint=top`)
  success_episodes: 0
  success_every: 1
  success_top_k: 3
  success_workers: 2
