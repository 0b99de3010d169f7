# @package _global_
# Seconds, for tests and CI: a tiny transformer on tiny images, a handful of steps.
model:
  hidden_dim: 32
  dim_feedforward: 64
  nheads: 2
  enc_layers: 1
  local_enc_layers: 1
  iace_layers: 1
  dec_layers: 1
  chunk_size: 8
  latent_dim: 8
  pretrained_backbone: false
  freeze_backbone: false
  optim:
    lr: 1.0e-3
    lr_backbone: 1.0e-4
task:
  image_size: [24, 32]
train:
  profile: smoke
  batch_size: 4
  epochs: 1
  max_steps: 6
  val_fraction: 0.34
  val_every_steps: 3
  val_max_batches: 2
  ckpt_every_steps: 3
  log_every_steps: 1
  num_workers: 0
  scheduler: constant
  warmup_steps: 0
  grad_clip: null
  device: cpu
  amp: false
  compile: false
  feature_cache: false
  augment_shift: 0
  keep_every_steps: 0
  progress: false
  # rank by success (0 = off): roll every success_every-th checkpoints/last out in sim for
  # success_episodes episodes (seeds from 200000, disjoint from eval's) and keep the success_top_k best
  # under checkpoints/top/ (`python eval.py run_dir=... checkpoint=top`)
  success_episodes: 0
  success_every: 1
  success_top_k: 3
  success_workers: 2
