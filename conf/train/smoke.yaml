# @package _global_
# Seconds, for tests and CI: a tiny transformer (`model_size=smoke`) on tiny images, a handful of steps.
defaults:
  - override /model_size: smoke
  - _self_
model:
  pretrained_backbone: false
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
  device: cpu
  amp: false
  progress: false
