# @package _global_
# The CPU recipe (docs/training.md, "what matters at CPU scale"): learns transfer_cube on 2 cores without
# pretrained weights. Its network is `model_size=cpu` (conf/model_size/cpu.yaml, conf/config.yaml's
# default): a smaller transformer on a GroupNorm ResNet18 cut after layer3. This profile trains it: from
# random init, every layer (the backbone at the full lr), on small images (72x96) of three cameras (both
# wrist cameras, which the IACE models need, plus the top camera), batch 8 (TrainConfig's), warmup + cosine
# over a step budget rather than epochs, bf16 autocast on CPUs with bf16 units (fp32 elsewhere; run.json
# "precision" says which ran), no augmentation (a 4 px random shift measured 8% against 29% without,
# docs/results.md). 51.7 GFLOP a step for act, a third of the batch-16 96x128 recipe (`cpu_b16`, which the
# comparison grid uses). Its 3400 steps took all five models to 95-99% on transfer_cube, in 25-27 min of fp32
# training on a 2-core Zen 3 EPYC (0.44-0.48 s/step) and 71 min on a Zen 1 EPYC (1.25 s/step;
# docs/results.md, "A third of the FLOPs"). Everything not below is the schemas' (act_iace/config.py).
model:
  pretrained_backbone: false      # nothing to load offline; say so rather than warn
  backbone_trainable: all         # conv1 and layer1 too: a fixed random stem learns too little
  optim:
    lr: 1.0e-4
    lr_backbone: 1.0e-4
task:
  cameras: [cam_high, cam_left_wrist, cam_right_wrist]
  image_size: [72, 96]
train:
  profile: cpu
  epochs: null
  max_steps: 3400
  val_fraction: 0.1
  val_every_steps: 500
  val_max_batches: 20
  ckpt_every_steps: 500
  log_every_steps: 20
  scheduler: cosine
  warmup_steps: 100
  grad_clip: 10.0
  device: cpu
