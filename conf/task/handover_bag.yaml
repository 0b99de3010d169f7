# Task `handover_bag` (async). Stages from DESIGN §5.
# episode_len is in 50 Hz control steps and equals the sim task's (tests/test_task_configs.py checks it).
name: handover_bag
kind: async
stages: [grasp, handover]
dataset_dir: data/handover_bag
cameras: [cam_high, cam_low, cam_left_wrist, cam_right_wrist]
image_size: [480, 640]  # (H, W) the policy sees; frames are resized to it (ALOHA native)
episode_len: 300
state_dim: 14
stride: 2  # 50 Hz recording -> 25 Hz training (the paper)
