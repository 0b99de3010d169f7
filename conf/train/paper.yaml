# @package _global_
# The paper's recipe (Sec. IV), ACT's: its network (`model_size=paper`, ModelConfig's defaults), batch 8,
# AdamW lr 1e-5 (backbone 1e-5, weight decay 1e-4), a constant lr, the ImageNet backbone trained from
# layer2 up, bf16 autocast on CUDA; those are the schemas' defaults (act_iace/config.py,
# act_iace/models/config.py), so only the rest is below. The paper trained with ACT's loader, whose "epoch"
# draws ONE timestep per training episode (40 of 50 at ACT's 0.8 split): 5000 of those epochs are
# 5000 * ceil(40 / 8) = 25000 optimizer steps. Our epochs cover every timestep, so max_steps (25000) is what
# ends a paper-profile run and matches the paper's number of gradient steps; `epochs` is kept as the nominal
# upper bound.
defaults:
  - override /model_size: paper
  - _self_
train:
  profile: paper
  epochs: 5000
  max_steps: 25000
  val_every_steps: 500
  val_max_batches: 50
  ckpt_every_steps: 500
  log_every_steps: 50
  num_workers: 4              # loader threads
