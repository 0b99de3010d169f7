"""Task registry: name -> lazily imported task class ("module:Class" under sim_envs.tasks).

Adding a task = adding its module here under the name below; this file never needs editing for the ten
tasks of the suite. `get_task_class(name)` imports on first use and fails with one clear line when the
name is unknown or the module is not written yet.
"""

from __future__ import annotations

import importlib

TASKS: dict[str, str] = {
    "transfer_cube": "transfer_cube:TransferCube",
    "insertion": "insertion:Insertion",
    "handover_can": "handover_can:HandoverCan",
    "lift_board": "lift_board:LiftBoard",
    "hit_hammer": "hit_hammer:HitHammer",
    "open_lid": "open_lid:OpenLid",
    "open_toolbox": "open_toolbox:OpenToolbox",
    "fold_towel": "fold_towel:FoldTowel",
    "handover_bag": "handover_bag:HandoverBag",
    "lift_place_towel": "lift_place_towel:LiftPlaceTowel",
}


def get_task_class(name: str) -> type:
    if name not in TASKS:
        raise KeyError(f"task {name!r} is unknown; known tasks: {', '.join(TASKS)}")
    module_name, cls_name = TASKS[name].split(":")
    try:
        module = importlib.import_module(f"sim_envs.tasks.{module_name}")
    except ModuleNotFoundError as e:
        if e.name != f"sim_envs.tasks.{module_name}":
            raise
        raise NotImplementedError(
            f"task {name!r}: module sim_envs/tasks/{module_name}.py is not written yet"
        ) from e
    return getattr(module, cls_name)


def available_tasks() -> list[str]:
    """Registered tasks whose module exists (importable now)."""
    out = []
    for name in TASKS:
        try:
            get_task_class(name)
        except NotImplementedError:
            continue
        out.append(name)
    return out
