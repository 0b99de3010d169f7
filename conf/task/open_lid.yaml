# Task `open_lid` (DESIGN §5).
# Kind, stages and episode length are the sim task's (sim_envs.TASKS); the rest is act_iace.config.TaskConfig.
name: open_lid
dataset_dir: data/open_lid
