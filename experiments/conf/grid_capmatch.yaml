# The capacity-matched IACE variant: one local encoder layer per arm + 2 IACE layers = 4 encoder layers,
# ACT's 4 (the cpu profile has 2 per arm + 2). Its own outputs and results, so it never mixes with the
# default cells of the same (model, task, seed). One task, three seeds (6 cells): lift_board, the synchronous
# task, where the paper puts iace_single first and which is off the ceiling that transfer_cube's chunked
# execution is at; other tasks on the command line (task=handover_can).
#   python experiments/grid.py -m --config-name grid_capmatch [dry_run=true]
#   python -m act_iace.analysis.table results/cpu capmatch=results/cpu-capmatch
defaults:
  - grid
  - _self_

outputs: outputs/grid-capmatch
results: results/cpu-capmatch
train_overrides: ["model.local_enc_layers=1"]

hydra:
  sweeper:
    params:
      seed: 0,1,2
      task: lift_board
      model: iace_single,iace_split
