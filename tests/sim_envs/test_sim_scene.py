import numpy as np
import pytest

import sim_envs
from aloha_spec import CAMERAS
from sim_envs.scene import build_model, compose_xml, finger_to_gripper, gripper_to_finger
from sim_envs.tasks import TASKS, TaskRegistry

ALL_TASKS = {
    "transfer_cube", "insertion", "handover_can", "lift_board", "hit_hammer", "open_lid", "open_toolbox",
    "fold_towel", "handover_bag", "lift_place_towel",
}  # fmt: skip


def test_registry_names_all_ten_tasks():
    assert set(TASKS) == ALL_TASKS and len(TASKS) == 10
    assert sim_envs.TASKS is TASKS
    assert TASKS["transfer_cube"].__name__ == "TransferCube" and "insertion" in TASKS


def test_unknown_task_lists_known_ones():
    with pytest.raises(KeyError, match="known tasks: transfer_cube, insertion"):
        sim_envs.make_env("no_such_task", render=False)


def test_missing_module_is_a_clear_error():
    registry = TaskRegistry({"ghost": "ghost:Ghost"})
    with pytest.raises(ModuleNotFoundError, match="sim_envs/tasks/ghost.py is missing"):
        registry["ghost"]
    with pytest.raises(KeyError, match="known tasks: ghost"):
        registry["phantom"]


def test_scene_has_robot_cameras_and_actuators():
    m = build_model()
    names = {m.camera(i).name for i in range(m.ncam)}
    assert set(CAMERAS) <= names
    assert m.nu == 16  # 6 arm joints + 2 fingers per arm
    assert m.body("vx300s_left/gripper_link").id > 0 and m.site("right_grasp").id > 0


def test_task_mjcf_is_merged():
    task_xml = """<mujoco><option timestep="0.001"/><worldbody>
      <body name="thing" pos="0 0.5 0.1"><freejoint name="thing_joint"/><geom name="g" size="0.01"/></body>
    </worldbody></mujoco>"""
    m = build_model(task_xml)
    assert m.body("thing").id > 0 and m.opt.timestep == pytest.approx(0.001)
    with pytest.raises(ValueError, match="task MJCF: root element is <robot>"):
        compose_xml("<robot/>")


def test_gripper_normalisation_round_trip():
    g = np.array([0.0, 0.25, 1.0])
    np.testing.assert_allclose(finger_to_gripper(gripper_to_finger(g)), g)
    assert gripper_to_finger(1.0) > gripper_to_finger(0.0)  # 1 = open
