# Task `open_lid` (sync). Stages from DESIGN §5.
# episode_len is in 50 Hz control steps; the sim task (sim_envs) may change it: keep them equal.
name: open_lid
kind: sync
stages: [grasp, lift]
dataset_dir: data/open_lid
cameras: [cam_high, cam_low, cam_left_wrist, cam_right_wrist]
image_size: [480, 640]  # (H, W) the policy sees; frames are resized to it (ALOHA native)
episode_len: 500
state_dim: 14
stride: 2  # 50 Hz recording -> 25 Hz training (the paper)
