# @package _global_
# The batch-16, 96x128 CPU recipe: `cpu` as it was until issue 12 made its step a third as costly. Every
# cell of the comparison grid (experiments/conf/grid*.yaml, results/cpu*) and the shipped act policy
# (policies/act_transfer_cube) were trained with it, so the grid keeps naming it and its remaining cells
# stay comparable with the finished ones. 163.7 GFLOP a step for act (`python -m act_iace.bench capacity
# --profile cpu_b16`): 3400 steps are 28-32 min in bf16 on a 2-core AMX machine, 65-80 min in fp32 on AVX2
# EPYCs (docs/results.md). Everything not below is `cpu`'s (tests/training/test_config.py checks that this
# composes to the config the committed grid cells recorded).
defaults:
  - cpu
  - _self_
task:
  image_size: [96, 128]
train:
  profile: cpu_b16
  batch_size: 16
