# Task `lift_place_towel` (sync). Stages from DESIGN §5.
# episode_len is in 50 Hz control steps and equals the sim task's (tests/test_task_configs.py checks it).
name: lift_place_towel
kind: sync
stages: [lift, place]
dataset_dir: data/lift_place_towel
cameras: [cam_high, cam_low, cam_left_wrist, cam_right_wrist]
image_size: [480, 640]  # (H, W) the policy sees; frames are resized to it (ALOHA native)
episode_len: 380
state_dim: 14
stride: 2  # 50 Hz recording -> 25 Hz training (the paper)
