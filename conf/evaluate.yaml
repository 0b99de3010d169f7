# eval.py's top config: `python eval.py checkpoint=<dir> | run_dir=<run> [episodes=25 mode=chunk ...]`.
# `eval=<profile>` picks conf/eval/<profile>.yaml; the top-level keys below default to the profile's
# values and can be overridden one by one (`episodes=5`): each is `${eval.<key>}`, one per EvalSettings field.
defaults:
  - schema/eval   # EvalSettings' fields and defaults (act_iace.config.register_configs)
  - eval: default
  - _self_

run_dir: null     # a run directory: checkpoint may then be a name (best | last | top)
episodes: ${eval.episodes}
mode: ${eval.mode}
k: ${eval.k}
chunk_steps: ${eval.chunk_steps}
workers: ${eval.workers}
threads: ${eval.threads}
videos: ${eval.videos}
checkpoint: ${eval.checkpoint}  # best | last | top of run_dir, or a checkpoint directory
weights: ${eval.weights}  # raw | ema: the checkpoint's own weights, or their average (<checkpoint>/ema/)
seed_start: ${eval.seed_start}
device: ${eval.device}
max_steps: ${eval.max_steps}  # cap on policy steps per episode (smoke tests); null = the task's length
fresh: ${eval.fresh}  # true: discard eval/episodes.jsonl of an earlier evaluation instead of resuming it

hydra:
  run:
    dir: ${first_set:${run_dir},${checkpoint}}/eval
  output_subdir: null
  job:
    chdir: false
