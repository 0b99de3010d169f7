# Task `transfer_cube`: ACT's sim task (its reward stages are the stages).
# Kind, stages and episode length are the sim task's (sim_envs.TASKS); the rest is act_iace.config.TaskConfig.
name: transfer_cube
dataset_dir: data/transfer_cube
