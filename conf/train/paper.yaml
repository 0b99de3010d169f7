# @package _global_
# The paper's recipe (Sec. IV): 50 episodes, batch 8, 5000 epochs, AdamW lr 1e-5, end-to-end training
# of the backbone. The paper trained with ACT's loader, whose "epoch" draws ONE timestep per training
# episode (40 of 50 at ACT's 0.8 split): 5000 of those epochs are 5000 * ceil(40 / 8) = 25000 optimizer
# steps. Our epochs cover every timestep, so max_steps (25000) is what ends a paper-profile run and
# matches the paper's number of gradient steps; `epochs` is kept as the nominal upper bound.
model:
  freeze_backbone: false
  optim:
    lr: 1.0e-5
    lr_backbone: 1.0e-5
    weight_decay: 1.0e-4
train:
  profile: paper
  batch_size: 8
  epochs: 5000
  max_steps: 25000
  val_fraction: 0.2
  val_every_steps: 500
  val_max_batches: 50
  ckpt_every_steps: 500
  log_every_steps: 50
  num_workers: 4              # loader threads
  scheduler: constant
  warmup_steps: 0
  grad_clip: null
  device: auto
  amp: true
  compile: false
  channels_last: true
  pin_memory: true
  feature_cache: false
  augment_shift: 0
  keep_every_steps: 0
  # rank by success (0 = off): roll every success_every-th checkpoints/last out in sim for
  # success_episodes episodes (seeds from 200000, disjoint from eval's) and keep the success_top_k best
  # under checkpoints/top/ (`python eval.py run_dir=... checkpoint=top`)
  success_episodes: 0
  success_every: 1
  success_top_k: 3
  success_workers: 2
