# Evaluation profile (group `eval`, the fields of act_iace.evaluation.rollout.EvalSettings, whose defaults
# are the values below: tests/evaluation/test_rollout_unit.py holds them equal): eval.py picks one with
# `eval=<name>`; training composes one too, for rank-by-success during training
# (train.success_*). Default: chunked execution, a new chunk every 25 policy steps (1 s at 25 Hz), which
# measured far above temporal ensembling on CPU-trained policies (docs/results.md, "Execution mode");
# the paper's temporal ensembling (k = 0.01) is `eval=ensemble`.
episodes: 25
mode: chunk         # chunk: play each predicted chunk open loop, a new chunk every `chunk_steps`
                    # ensemble: temporal ensembling, weights exp(-k * i), i = 0 the oldest prediction
k: 0.01
chunk_steps: 25     # chunk mode: policy steps per chunk, at most the model's chunk size (a longer one is
                    # refused, not capped); null = the model's whole chunk
workers: 2          # processes, each loads the policy and builds its own env
threads: 1          # torch threads per worker
videos: 2           # mp4 of the first N episodes (all cameras tiled); 0 = none
checkpoint: best    # best | last | top (checkpoints/<name>/ of run_dir), or a checkpoint directory
seed_start: 100000  # evaluation env seeds start here; demos are recorded from 0 (disjoint)
device: cpu
