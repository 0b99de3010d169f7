"""Task registry: `TASKS[name]` -> task class, imported on first use from `sim_envs.tasks.<module>`.

Each name maps to `sim_envs/tasks/<module>.py` and the class named below. Iterating or `name in TASKS`
imports nothing; `TASKS[name]` imports the module and fails with one clear line when the name is
unknown (KeyError listing the known ones) or its module file is missing (ModuleNotFoundError).
"""

from __future__ import annotations

import importlib
from collections.abc import Iterator, Mapping

_SPECS: dict[str, str] = {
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


class TaskRegistry(Mapping):
    """Read-only name -> class mapping over "module:Class" specs under sim_envs.tasks."""

    def __init__(self, specs: Mapping[str, str]):
        self._specs = dict(specs)

    def __getitem__(self, name: str) -> type:
        if name not in self._specs:
            raise KeyError(f"task {name!r} is unknown; known tasks: {', '.join(self._specs)}")
        module_name, cls_name = self._specs[name].split(":")
        try:
            module = importlib.import_module(f"sim_envs.tasks.{module_name}")
        except ModuleNotFoundError as e:
            if e.name != f"sim_envs.tasks.{module_name}":
                raise
            missing = f"task {name!r}: module sim_envs/tasks/{module_name}.py is missing"
            raise ModuleNotFoundError(missing) from e
        return getattr(module, cls_name)

    def __contains__(self, name: object) -> bool:
        return name in self._specs

    def __iter__(self) -> Iterator[str]:
        return iter(self._specs)

    def __len__(self) -> int:
        return len(self._specs)


TASKS = TaskRegistry(_SPECS)


def get_task_class(name: str) -> type:
    return TASKS[name]


def available_tasks() -> list[str]:
    """Registered tasks whose module exists (importable now)."""
    out = []
    for name in TASKS:
        try:
            TASKS[name]
        except NotImplementedError:
            continue
        out.append(name)
    return out
