# The comparison grid (issue #15): `python experiments/grid.py -m` records the demos a task lacks, trains
# every model x task x seed below with one training profile, evaluates each cell's `checkpoint` in every
# execution mode of `eval_modes`, and copies its small outputs to <results>/<model>_<task>_s<seed>/
# (committed, so the table rebuilds from a clean clone). Cells already there are skipped, on any machine.
#   what would run:        python experiments/grid.py -m dry_run=true
#   a subset:              python experiments/grid.py -m model=act,iace_split task=lift_board seed=0
#   locally, 2 at a time:  python experiments/grid.py -m hydra/launcher=joblib hydra.launcher.n_jobs=2
#   on SLURM:              python experiments/grid.py -m hydra/launcher=submitit_slurm hydra.launcher.partition=<p>
#   the tables:            python -m act_iace.analysis.table results/cpu [--mode ensemble]
#                          python -m act_iace.analysis.paired results/cpu [--mode ensemble]
model: act
task: lift_board
seed: 0
train: cpu_b16       # conf/train/<profile> for train.py, the same for every cell: the batch-16 96x128
                     # recipe every committed cell was trained with (`cpu` until issue 12 made its step cheaper)
eval: default        # conf/eval/<profile> for eval.py (workers, videos, k of the ensemble mode)
eval_modes: [chunk:25, ensemble]  # chunk[:steps] | ensemble; the first is eval/eval_results.json
eval_weights: [raw]  # [raw, ema]: also each mode of the checkpoint's EMA weights (a run trained with
                     # train.ema_decay), kept as eval/eval_results_<mode>_ema.json
episodes: 50         # evaluation episodes per mode (seeds from 100000; a result with more is kept)
checkpoint: last     # what each mode evaluates
snapshots: []        # other checkpoints evaluated in every mode too, e.g. [step_003400] (a run trained with
                     # train.keep_every_steps), kept as eval/snapshots/<checkpoint>/eval_results_<mode>.json
outputs: outputs/grid    # run directories (checkpoints stay here, git-ignored)
results: results/cpu     # small outputs per cell; null: keep them in the run directory only
data: data               # demos of a task go to <data>/<task> (the task YAMLs' dataset_dir)
demos: 50                # scripted demonstrations per task, recorded when missing
record_args: ["render_size=[240,320]", "cameras=[cam_high,cam_left_wrist,cam_right_wrist]", "workers=2"]
train_overrides: []  # extra train.py overrides, e.g. ["model.local_enc_layers=1"] (a variant: own results)
eval_overrides: []   # extra eval.py overrides, e.g. ["workers=1"]
commit: false        # git-commit each finished cell's results directory (that path only)
refresh: [README.md, docs/results.md]  # with commit: rebuild these files' generated blocks (the tables made
                     # from results/cpu, act_iace/analysis/refresh.py) into the same commit; [] for none
dry_run: false

hydra:
  sweeper:
    params:  # Hydra's basic sweeper varies the first key slowest: every cell of seed 0 runs first
      seed: 0,1,2
      task: lift_board,handover_can,transfer_cube
      model: act,iace_single,iace_split,noiace_single,noiace_split
  run:
    dir: ${outputs}/.grid/${model}_${task}_s${seed}
  sweep:
    dir: ${outputs}/.grid
    subdir: ${model}_${task}_s${seed}
  job:
    chdir: false
