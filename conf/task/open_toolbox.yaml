# Task `open_toolbox` (sync). Stages from DESIGN §5.
# episode_len is in 50 Hz control steps; the sim task (sim_envs) may change it: keep them equal.
name: open_toolbox
kind: sync
stages: [grasp, open]
dataset_dir: data/open_toolbox
cameras: [cam_high, cam_low, cam_left_wrist, cam_right_wrist]
image_size: [480, 640]  # (H, W) the policy sees; frames are resized to it (ALOHA native)
episode_len: 600
state_dim: 14
stride: 2  # 50 Hz recording -> 25 Hz training (the paper)
