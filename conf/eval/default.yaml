# Evaluation profile (group `eval`, the fields of act_iace.evaluation.rollout.EvalSettings): eval.py
# picks one with `eval=<name>`; training composes one too, for rank-by-success during training
# (train.success_*). The paper: 25 episodes, temporal ensembling.
episodes: 25
mode: ensemble      # ensemble: temporal ensembling, weights exp(-k * i), i = 0 the oldest prediction
                    # chunk: play each predicted chunk open loop, a new chunk every `chunk_steps`
k: 0.01
chunk_steps: null   # chunk mode: policy steps per chunk; null = the model's chunk size
workers: 2          # processes, each loads the policy and builds its own env
threads: 1          # torch threads per worker
videos: 2           # mp4 of the first N episodes (all cameras tiled); 0 = none
checkpoint: best    # best | last | top (checkpoints/<name>/ of run_dir), or a checkpoint directory
seed_start: 100000  # evaluation env seeds start here; demos are recorded from 0 (disjoint)
device: cpu
