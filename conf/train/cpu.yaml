# @package _global_
# The CPU recipe (docs/training.md, "what matters at CPU scale"): learns transfer_cube on 2 cores without
# pretrained weights. Small images (72x96), batch 8, three cameras (both wrist cameras, which the IACE
# models need, plus the top camera), a smaller transformer, the parallel IACE reading, and a ResNet18
# trained end to end from random init with GroupNorm, cut after layer3 (a 72x96 frame is 5x6 tokens),
# bf16 autocast on CPUs with bf16 units (fp32 elsewhere), and a step budget rather than epochs. 51.7 GFLOP
# a step for act, a third of the batch-16 96x128 recipe (`cpu_b16`, which the comparison grid uses). Its
# 3400 steps took all five models to 95-99% on transfer_cube, in 25-27 min of fp32 training on a 2-core
# Zen 3 EPYC (0.44-0.48 s/step) and 71 min on a Zen 1 EPYC (1.25 s/step; docs/results.md, "A third of the
# FLOPs").
model:
  hidden_dim: 256
  dim_feedforward: 1024
  enc_layers: 4
  local_enc_layers: 2
  iace_layers: 2
  # The IACE models' "parallel" reading (docs/architecture.md): the IACE encodes [CLS_G, qpos, scene]
  # beside the local encoders. With the sequential reading (local outputs in, the model default) the
  # IACE models never learned to read cam_high here (docs/results.md). No-op for act and noiace_*.
  iace_input: none
  dec_layers: 1
  chunk_size: 50
  pretrained_backbone: false      # nothing to load offline; say so rather than warn
  freeze_backbone: false
  backbone_trainable: all
  backbone_norm: group_norm
  backbone_stages: 3
  optim:
    lr: 1.0e-4
    lr_backbone: 1.0e-4
task:
  cameras: [cam_high, cam_left_wrist, cam_right_wrist]
  image_size: [72, 96]
train:
  profile: cpu
  batch_size: 8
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
  amp: true                       # bf16 where the CPU has bf16 units (run.json "precision" says which ran)
  compile: false
  feature_cache: false
  augment_shift: 0                # random shift hurt here: 8% with 4 px against 29% without (docs/results.md)
  # rank by success (0 = off): roll every success_every-th checkpoints/last out in sim for
  # success_episodes episodes (seeds from 200000, disjoint from eval's) and keep the success_top_k best
  # under checkpoints/top/ (`python eval.py run_dir=... checkpoint=top`)
  success_episodes: 0
  success_every: 1
  success_top_k: 3
  success_workers: 2
