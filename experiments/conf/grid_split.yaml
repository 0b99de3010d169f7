# What seed 1 gives every model on handover_can (issue #15, docs/results.md "The training seed alone"):
# `act` and `iace_single` both place the can far more often on training seed 1 than on seed 0. A training
# seed draws the validation split (which 45 of the 50 demos are trained on) as well as the initialisation,
# batch order and noise; this variant trains seed 1 on seed 0's split (`train.split_seed=0`), so that the
# seed's other effects and the split's can be told apart: near seed 1's rates -> not the split; near
# seed 0's -> the split. Its own outputs and results (a variant never mixes with the default cells).
#   python experiments/grid.py -m --config-name grid_split [dry_run=true] [model=act,iace_single]
#   python -m act_iace.analysis.table results/cpu split0=results/cpu-split0
#   python -m act_iace.analysis.paired results/cpu split0=results/cpu-split0 --baseline act
defaults:
  - grid
  - _self_

outputs: outputs/grid-split0
results: results/cpu-split0
train_overrides: ["train.split_seed=0", "train.amp=false"]

hydra:
  sweeper:
    params:
      seed: 1
      task: handover_can
      model: act
