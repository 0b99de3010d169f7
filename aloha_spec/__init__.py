"""Facts of the ALOHA bimanual setup, each defined here once: the control rate, the cameras, the 14-d state.

Both `sim_envs` (the MuJoCo scene) and `act_iace` (the data, models and policies) import them from here.
This package imports nothing of either, nor anything outside the standard library, so that neither side
has to import the other for them. Conventions of this project (the first evaluation seed, the size a task
trains at) live in `act_iace`, not here.
"""

CONTROL_HZ = 50  # recording and joint-control rate (DESIGN §3); a policy runs at CONTROL_HZ // stride
CAMERAS = ("cam_high", "cam_low", "cam_left_wrist", "cam_right_wrist")  # the real ALOHA's names
NATIVE_IMAGE_SIZE = (480, 640)  # (H, W) of the real ALOHA's camera frames

SIDES = ("left", "right")  # the state holds the left arm first
ARM_JOINTS = ("waist", "shoulder", "elbow", "forearm_roll", "wrist_angle", "wrist_rotate")  # ViperX 300s
ARM_DIM = len(ARM_JOINTS) + 1  # one arm's share of the state: its 6 joints, then its gripper (1 = open)
STATE_DIM = len(SIDES) * ARM_DIM  # 14: qpos, qvel and action share this layout
STATE_NAMES = tuple(f"{side}_{joint}" for side in SIDES for joint in (*ARM_JOINTS, "gripper"))
