# Task `insertion` (anchor). ACT's sim task; stages are ACT's reward stages (both grasped, peg touches socket, inserted).
# episode_len is in 50 Hz control steps and equals the sim task's (tests/test_task_configs.py checks it).
name: insertion
kind: anchor
stages: [grasp, contact, insert]
dataset_dir: data/insertion
cameras: [cam_high, cam_low, cam_left_wrist, cam_right_wrist]
image_size: [480, 640]  # (H, W) the policy sees; frames are resized to it (ALOHA native)
episode_len: 400
state_dim: 14
stride: 2  # 50 Hz recording -> 25 Hz training (the paper)
