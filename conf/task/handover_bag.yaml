# Task `handover_bag` (DESIGN §5).
# Kind, stages and episode length are the sim task's (sim_envs.TASKS); the rest is act_iace.config.TaskConfig.
name: handover_bag
dataset_dir: data/handover_bag
