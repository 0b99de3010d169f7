# Task `fold_towel` (DESIGN §5).
# Kind, stages and episode length are the sim task's (sim_envs.TASKS); the rest is act_iace.config.TaskConfig.
name: fold_towel
dataset_dir: data/fold_towel
