# Task `insertion`: ACT's sim task (its reward stages are the stages).
# Kind, stages and episode length are the sim task's (sim_envs.TASKS); the rest is act_iace.config.TaskConfig.
name: insertion
dataset_dir: data/insertion
