# The paper's whole table (docs/results.md, "The table"): the paper's eight tasks, asynchronous then
# synchronous, x the five models x seeds 0-2, all trained with the `cpu` profile (train.py's default: batch 8,
# 72x96 frames, 3400 steps), the same for every cell, and evaluated in both execution modes on 50 episodes
# (seeds from 100000). Hydra's basic sweeper varies seed slowest, so seed 0 of all 40 cells comes first (a
# first full table), then seed 1, then seed 2; within a seed, the rigid tasks (cheap physics) come before
# the cloth ones. Finished cells (in results/table) are skipped on any machine.
#   what would run:   python experiments/grid.py -m --config-name grid_table dry_run=true
#   the anchor row:   python experiments/grid.py -m --config-name grid_table task=transfer_cube seed=0
#   the table:        python -m act_iace.analysis.table results/table
defaults:
  - grid
  - _self_

train: cpu
outputs: outputs/grid-table
results: results/table

hydra:
  sweeper:
    params:
      seed: 0,1,2
      task: handover_can,lift_board,hit_hammer,open_lid,open_toolbox,handover_bag,lift_place_towel,fold_towel
      model: act,iace_single,iace_split,noiace_single,noiace_split
