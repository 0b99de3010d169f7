# Evaluation profile (group `eval`): the fields of act_iace.evaluation.rollout.EvalSettings, whose
# defaults are this profile (`schema/eval`, stored by act_iace.config.register_configs; `python eval.py
# --cfg job` shows every key): 25 episodes in 2 worker processes of 1 torch thread each, chunked
# execution with a new chunk every 25 policy steps (1 s at 25 Hz; a chunk_steps over the model's chunk
# size is refused, not capped; null = the whole chunk), mp4s of the first 2 episodes, checkpoint `best`,
# its raw weights (`weights=ema`: their moving average), env seeds from 100000 (demos are recorded from
# 0), cpu. Chunked execution measured far above temporal ensembling on CPU-trained policies
# (docs/results.md, "Execution mode"); the paper's temporal ensembling (k = 0.01) is `eval=ensemble`.
# eval.py picks a profile with `eval=<name>`; training composes one too, for rank-by-success during
# training (train.success_*).
