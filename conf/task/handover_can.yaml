# Task `handover_can` (DESIGN §5).
# Kind, stages and episode length are the sim task's (sim_envs.TASKS); the rest is act_iace.config.TaskConfig.
name: handover_can
dataset_dir: data/handover_can
