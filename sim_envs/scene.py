"""The bimanual ViperX 300s scene: robot from gym-aloha's MJCF, our table, lights, cameras and actuators.

`build_model(task_mjcf)` composes one MuJoCo model from
  * the two ViperX 300s arms and their meshes shipped by the `gym_aloha` package (read in place through
    `importlib.resources`, never copied here),
  * this module's table, lights, four ALOHA-named cameras and joint-position actuators,
  * a task's own MJCF document (a `<mujoco>` root whose sections are merged into ours: `<asset>` and
    `<worldbody>` children are appended, `<option>`/`<visual>` attributes override, any other section such
    as `<contact>`, `<equality>`, `<tendon>`, `<deformable>`, `<sensor>`, `<default>` is merged or appended).

World frame: the table top is the plane z = 0; the left arm's base is at x = -0.469, the right arm's at
x = +0.469, both at y = 0.5 and facing each other; "front" (where `cam_low` stands) is -y.

Gripper normalisation (ours, same calibration as ALOHA's puppet grippers): normalised g in [0, 1],
1 = open, maps linearly to the left-finger slide position FINGER_CLOSED..FINGER_OPEN (metres); the right
finger mirrors it. A closed command pushes the fingers beyond their joint limit, so a grasp keeps squeezing.
"""

from __future__ import annotations

import importlib.resources
import xml.etree.ElementTree as ET

import mujoco
import numpy as np

from aloha_spec import ARM_JOINTS, SIDES

START_ARM_QPOS = (0.0, -0.96, 1.16, 0.0, -0.3, 0.0)  # ACT's sim start pose, per arm
START_GRIPPER = 0.1  # normalised, nearly closed as in ACT
FINGER_CLOSED = 0.01844
FINGER_OPEN = 0.05800
TABLE_GEOM = "table"
PHYSICS_TIMESTEP = 0.002

# Servo tuning: (kp, kv, forcerange) per arm joint. Stiffer than ACT's MJCF on the wrist, with gravity
# compensation and low joint friction, so the arm tracks joint targets closely (the real ALOHA's servos
# do); ACT's frictionloss of 30-60 left centimetre-level tracking errors that broke grasps.
_ARM_SERVO = {
    "waist": (800.0, 40.0, 150.0),
    "shoulder": (1600.0, 80.0, 300.0),
    "elbow": (800.0, 40.0, 150.0),
    "forearm_roll": (200.0, 8.0, 50.0),
    "wrist_angle": (300.0, 10.0, 50.0),
    "wrist_rotate": (200.0, 6.0, 50.0),
}
_FINGER_KP = 1500.0
_FINGER_KV = 20.0
_FINGER_FORCE = 40.0  # N per finger at most
GRASP_SITE_X = 0.125  # grasp point between the finger pads, in the gripper_link frame (m)


def robot_assets_dir() -> str:
    """The gym-aloha asset folder that holds the ViperX MJCF and meshes."""
    return str(importlib.resources.files("gym_aloha") / "assets")


def gripper_to_finger(g: np.ndarray | float) -> np.ndarray:
    """Normalised gripper command(s) in [0, 1] (1 = open) -> left-finger slide position(s) in metres."""
    return np.asarray(g, dtype=np.float64) * (FINGER_OPEN - FINGER_CLOSED) + FINGER_CLOSED


def finger_to_gripper(q: np.ndarray | float) -> np.ndarray:
    """Left-finger slide position(s) in metres -> normalised gripper value(s) (1 = open)."""
    return (np.asarray(q, dtype=np.float64) - FINGER_CLOSED) / (FINGER_OPEN - FINGER_CLOSED)


def finger_vel_to_gripper(v: np.ndarray | float) -> np.ndarray:
    """Left-finger slide velocity (m/s) -> normalised gripper velocity (positive = opening)."""
    return np.asarray(v, dtype=np.float64) / (FINGER_OPEN - FINGER_CLOSED)


def arm_prefix(side: str) -> str:
    return f"vx300s_{side}"


def finger_geoms(side: str) -> tuple[str, str]:
    """Names of the two finger collision geoms of one arm."""
    p = arm_prefix(side)
    return (f"{p}/10_left_gripper_finger", f"{p}/10_right_gripper_finger")


def grasp_site(side: str) -> str:
    """The site between the finger pads that demonstrator waypoints position."""
    return f"{side}_grasp"


def lookat_xyaxes(pos, target, up=(0.0, 0.0, 1.0)) -> list[float]:
    """MuJoCo camera `xyaxes` for a camera at `pos` looking at `target` (the camera looks along -z)."""
    f = np.asarray(target, float) - np.asarray(pos, float)
    f /= np.linalg.norm(f)
    x = np.cross(f, np.asarray(up, float))
    x /= np.linalg.norm(x)
    y = np.cross(x, f)
    return [*x.round(6), *y.round(6)]


def _fmt(v) -> str:
    return " ".join(f"{float(a):.6g}" for a in v)


def _base_xml() -> str:
    a = robot_assets_dir()
    high_pos, high_tgt = (0.0, 0.12, 0.8), (0.0, 0.5, 0.12)
    low_pos, low_tgt = (0.0, 0.02, 0.16), (0.0, 0.6, 0.12)
    actuators = []
    for side in SIDES:
        p = arm_prefix(side)
        for j in ARM_JOINTS:
            kp, kv, f = _ARM_SERVO[j]
            actuators.append(
                f'<position name="{side}_{j}" joint="{p}/{j}" kp="{kp}" kv="{kv}" '
                f'forcerange="{-f} {f}" inheritrange="1"/>'
            )
        for finger, sign in (("left_finger", 1.0), ("right_finger", -1.0)):
            lo, hi = sorted((sign * FINGER_CLOSED, sign * FINGER_OPEN))
            actuators.append(
                f'<position name="{side}_{finger}" joint="{p}/{finger}" kp="{_FINGER_KP}" kv="{_FINGER_KV}" '
                f'ctrlrange="{lo} {hi}" forcerange="{-_FINGER_FORCE} {_FINGER_FORCE}"/>'
            )
    return f"""<mujoco model="act_iace_bimanual_viperx">
  <compiler meshdir="{a}" angle="radian"/>
  <option timestep="{PHYSICS_TIMESTEP}" integrator="implicitfast" cone="elliptic" noslip_iterations="0"/>
  <include file="{a}/vx300s_dependencies.xml"/>
  <visual>
    <global offwidth="640" offheight="480"/>
    <quality shadowsize="2048" offsamples="0"/>
    <headlight ambient="0.35 0.35 0.35" diffuse="0.4 0.4 0.4" specular="0.1 0.1 0.1"/>
    <map znear="0.01" zfar="10"/>
  </visual>
  <asset>
    <texture name="sky" type="skybox" builtin="gradient" rgb1="0.75 0.77 0.8" rgb2="0.5 0.52 0.55"
             width="32" height="32"/>
    <texture name="floor_tex" type="2d" builtin="checker" rgb1="0.45 0.45 0.47" rgb2="0.4 0.4 0.42"
             width="256" height="256"/>
    <material name="floor_mat" texture="floor_tex" texrepeat="6 6"/>
    <material name="table_mat" rgba="0.22 0.22 0.24 1"/>
  </asset>
  <worldbody>
    <light name="key" directional="true" castshadow="true" pos="0.3 -0.6 1.5" dir="-0.2 0.6 -1"
           diffuse="0.45 0.45 0.45" specular="0.2 0.2 0.2"/>
    <light name="fill" directional="true" castshadow="false" pos="-0.5 1.2 1.5" dir="0.3 -0.5 -1"
           diffuse="0.25 0.25 0.25" specular="0.05 0.05 0.05"/>
    <geom name="floor" type="plane" pos="0 0.5 -0.75" size="3 3 0.1" material="floor_mat"
          contype="0" conaffinity="0"/>
    <geom name="backdrop" type="box" pos="0 1.6 0.3" size="3 0.01 1.2" rgba="0.62 0.64 0.68 1"
          contype="0" conaffinity="0"/>
    <geom name="{TABLE_GEOM}" type="box" pos="0 0.5 -0.02" size="0.65 0.42 0.02" material="table_mat"
          friction="1 0.005 0.0001"/>
    <camera name="cam_high" pos="{_fmt(high_pos)}" xyaxes="{_fmt(lookat_xyaxes(high_pos, high_tgt))}"
            fovy="62"/>
    <camera name="cam_low" pos="{_fmt(low_pos)}" xyaxes="{_fmt(lookat_xyaxes(low_pos, low_tgt))}"
            fovy="62"/>
    <include file="{a}/vx300s_left.xml"/>
    <include file="{a}/vx300s_right.xml"/>
  </worldbody>
  <actuator>
    {chr(10).join("    " + x for x in actuators)}
  </actuator>
</mujoco>"""


def _merge(base: ET.Element, task: ET.Element) -> None:
    """Merge a task MJCF root into the scene root (see the module docstring)."""
    for section in task:
        if not isinstance(section.tag, str):
            continue  # comments
        existing = base.find(section.tag)
        if existing is None or section.tag == "include":
            base.append(section)
            continue
        existing.attrib.update(section.attrib)
        existing.extend(list(section))


def compose_xml(task_mjcf: str | None) -> str:
    """The scene MJCF with a task's MJCF document merged in."""
    root = ET.fromstring(_base_xml())
    if task_mjcf:
        try:
            task_root = ET.fromstring(task_mjcf)
        except ET.ParseError as e:
            raise ValueError(f"task MJCF: not valid XML: {e}") from e
        if task_root.tag != "mujoco":
            raise ValueError(f"task MJCF: root element is <{task_root.tag}>, expected <mujoco>")
        _merge(root, task_root)
    return ET.tostring(root, encoding="unicode")


def _tune_robot(spec: mujoco.MjSpec) -> None:
    """Servo-like arms: gravity compensation, low joint friction, damping; wrist cameras and grasp sites."""
    # gym-aloha's compiler block limits inferred inertia to geom groups 4-5; every robot link has an
    # explicit <inertial>, so inferring from all groups only helps task objects that give none.
    spec.compiler.inertiagrouprange = [0, 5]
    for side in SIDES:
        p = arm_prefix(side)
        for j in ARM_JOINTS:
            joint = spec.joint(f"{p}/{j}")
            joint.frictionloss = 0.1
            joint.armature = 0.01
        for finger in ("left_finger", "right_finger"):
            joint = spec.joint(f"{p}/{finger}")
            joint.frictionloss = 0.1
            joint.armature = 0.002
        for body in spec.bodies:
            if body.name.startswith(p + "/"):
                body.gravcomp = 1.0
        gripper = spec.body(f"{p}/gripper_link")
        gripper.add_site(
            name=grasp_site(side), pos=[GRASP_SITE_X, 0, 0], size=[0.005, 0, 0], rgba=[0, 1, 0, 0], group=4
        )
        # ALOHA's wrist cameras sit above the gripper, tilted down towards the finger tips.
        cam_pos, cam_tgt = (0.02, 0.0, 0.075), (0.2, 0.0, -0.01)
        gripper.add_camera(
            name=f"cam_{side}_wrist",
            pos=list(cam_pos),
            fovy=72.0,
        )
        cam = gripper.cameras[-1]
        cam.alt.type = mujoco.mjtOrientation.mjORIENTATION_XYAXES
        cam.alt.xyaxes = lookat_xyaxes(cam_pos, cam_tgt)
        for finger_geom in finger_geoms(side):
            g = spec.geom(finger_geom)
            g.friction = [2.0, 0.02, 0.0005]
            g.condim = 4
            g.solref = [0.005, 1.0]
            g.solimp = [0.95, 0.99, 0.001, 0.5, 2.0]


def build_spec(task_mjcf: str | None = None) -> mujoco.MjSpec:
    """The composed, tuned MjSpec (compile with `.compile()`); tasks may edit it further."""
    spec = mujoco.MjSpec.from_string(compose_xml(task_mjcf))
    _tune_robot(spec)
    return spec


def build_model(task_mjcf: str | None = None) -> mujoco.MjModel:
    return build_spec(task_mjcf).compile()
