# Task `open_toolbox` (sync). Stages from DESIGN §5.
# episode_len is in 50 Hz control steps and equals the sim task's (tests/test_task_configs.py checks it).
name: open_toolbox
kind: sync
stages: [grasp, open]
dataset_dir: data/open_toolbox
cameras: [cam_high, cam_low, cam_left_wrist, cam_right_wrist]
image_size: [480, 640]  # (H, W) the policy sees; frames are resized to it (ALOHA native)
episode_len: 250
state_dim: 14
stride: 2  # 50 Hz recording -> 25 Hz training (the paper)
