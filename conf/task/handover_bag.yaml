# Task `handover_bag` (async). Stages from DESIGN §5.
# episode_len is in 50 Hz control steps; the sim task (sim_envs) may change it: keep them equal.
name: handover_bag
kind: async
stages: [grasp, handover]
dataset_dir: data/handover_bag
cameras: [cam_high, cam_low, cam_left_wrist, cam_right_wrist]
image_size: [480, 640]  # (H, W) the policy sees; frames are resized to it (ALOHA native)
episode_len: 600
state_dim: 14
stride: 2  # 50 Hz recording -> 25 Hz training (the paper)
