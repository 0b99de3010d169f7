# Task `transfer_cube` (anchor). ACT's sim task; stages are ACT's reward stages (touched, lifted, transferred).
# episode_len is in 50 Hz control steps and equals the sim task's (tests/test_task_configs.py checks it).
name: transfer_cube
kind: anchor
stages: [touch, lift, transfer]
dataset_dir: data/transfer_cube
cameras: [cam_high, cam_low, cam_left_wrist, cam_right_wrist]
image_size: [480, 640]  # (H, W) the policy sees; frames are resized to it (ALOHA native)
episode_len: 400
state_dim: 14
stride: 2  # 50 Hz recording -> 25 Hz training (the paper)
