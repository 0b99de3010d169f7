"""Facts of the ALOHA setup that every layer shares, each defined here once and imported elsewhere.

Dependency-free on purpose: `sim_envs` imports it (next to the episode writer) as well as `act_iace`.
"""

CONTROL_HZ = 50  # recording and joint-control rate (DESIGN §3); a policy runs at CONTROL_HZ // stride
CAMERAS = ("cam_high", "cam_low", "cam_left_wrist", "cam_right_wrist")  # the real ALOHA's names
STATE_DIM = 14  # [left 6 joints, left gripper, right 6 joints, right gripper]
ARM_DIM = 7  # one arm's share of the state
EVAL_SEED_START = 100_000  # first evaluation env seed; demonstrations are recorded below it (DESIGN §7)
