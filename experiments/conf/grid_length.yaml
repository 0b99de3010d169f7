# The training-length experiment (issue 49): does 4x the `cpu` profile's 3400 steps, or an exponential
# moving average (EMA) of the weights, move a model more than its training seed does? handover_can, act and
# iace_split, seeds 0-2, the `cpu` profile stretched 4x in time: 13600 steps with a 400-step warmup (the
# cosine runs over train.max_steps, so it stretches with it; the warmup is a step count, stretched here), the
# policy kept every 3400 steps (checkpoints/step_003400, _006800, _010200, _013600), and an EMA of decay
# 0.999 beside the raw weights (the default warmup, ema_power 0.75). The EMA does not change how the raw
# weights train (docs/training.md, "EMA"): every policy checkpoint also holds ema/. Each cell evaluates its
# last checkpoint (4x) in both execution modes, raw and EMA: eval/eval_results_{chunk25,ensemble}[_ema].json,
# and the same four of the 1x and 2x snapshots: eval/snapshots/step_00{3400,6800}/eval_results_*.json.
#   what would run:   python experiments/grid.py -m --config-name grid_length dry_run=true
#   the tables:       python -m act_iace.analysis.table results/length --mode chunk25      (and chunk25_ema)
#   the lengths:      python -m act_iace.analysis.length results/length results/length-1x
#   the 1x arm:       python experiments/grid.py -m --config-name grid_length outputs=outputs/grid-length-1x \
#                       results=results/length-1x 'train_overrides=["train.ema_decay=0.999"]' 'snapshots=[]'
#                     (the `cpu` profile as it is, with the EMA: on the same CPU and code its raw weights
#                     are those results/table's handover_can cells were trained to)
defaults:
  - grid
  - _self_

train: cpu
train_overrides: [train.max_steps=13600, train.warmup_steps=400, train.keep_every_steps=3400,
                  train.ema_decay=0.999]
eval_weights: [raw, ema]
snapshots: [step_003400, step_006800]
outputs: outputs/grid-length
results: results/length
refresh: []

hydra:
  sweeper:
    params:
      seed: 0,1,2
      task: handover_can
      model: act,iace_split
