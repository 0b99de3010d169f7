# Task `lift_place_towel` (DESIGN §5).
# Kind, stages and episode length are the sim task's (sim_envs.TASKS); the rest is act_iace.config.TaskConfig.
name: lift_place_towel
dataset_dir: data/lift_place_towel
