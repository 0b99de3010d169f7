# Task `lift_board` (DESIGN §5).
# Kind, stages and episode length are the sim task's (sim_envs.TASKS); the rest is act_iace.config.TaskConfig.
name: lift_board
dataset_dir: data/lift_board
