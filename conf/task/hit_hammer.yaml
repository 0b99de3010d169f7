# Task `hit_hammer` (DESIGN §5).
# Kind, stages and episode length are the sim task's (sim_envs.TASKS); the rest is act_iace.config.TaskConfig.
name: hit_hammer
dataset_dir: data/hit_hammer
