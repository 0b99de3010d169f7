# The ablation grid: `python experiments/grid.py -m` trains and evaluates every model x task x seed
# below (Hydra's basic sweeper expands hydra.sweeper.params), skipping cells that are complete.
#   locally, 2 at a time:  python experiments/grid.py -m hydra/launcher=joblib hydra.launcher.n_jobs=2
#   on SLURM:              python experiments/grid.py -m hydra/launcher=submitit_slurm hydra.launcher.partition=<p>
#   a subset:              python experiments/grid.py -m model=act,iace_split task=lift_board seed=0
#   what would run:        python experiments/grid.py -m dry_run=true
model: act
task: fold_towel
seed: 0
train: cpu          # conf/train/<profile> for train.py
eval: default       # conf/eval/<profile> for eval.py
outputs: outputs/grid
train_overrides: []  # extra train.py overrides, e.g. ["train.max_steps=2000"]
eval_overrides: []   # extra eval.py overrides, e.g. ["episodes=10"]
dry_run: false

hydra:
  sweeper:
    params:
      model: act,iace_single,iace_split,noiace_single,noiace_split
      task: fold_towel,handover_bag,hit_hammer,handover_can,open_lid,open_toolbox,lift_place_towel,lift_board
      seed: 0,1,2
  run:
    dir: ${outputs}/.grid/${model}_${task}_s${seed}
  sweep:
    dir: ${outputs}/.grid
    subdir: ${model}_${task}_s${seed}
  job:
    chdir: false
