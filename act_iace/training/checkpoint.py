"""Checkpoints `checkpoints/last` and `checkpoints/best`, written atomically.

A checkpoint directory holds `policy.safetensors` + `policy.json` (written by `Policy.save`, loadable by
`Policy.load` alone, which is all evaluation needs) and, for `last`, `train_state.safetensors` +
`train_state.json` (optimizer, scheduler, RNG and data-order state; see `state_io`).

Atomicity: the new checkpoint is written into a temporary sibling directory, then swapped in with two
renames (`last` -> `.last.old`, temp -> `last`). A kill between the renames leaves `.last.old`, which
`resolve_checkpoint` falls back to, so a reader always finds one complete checkpoint.
"""

from __future__ import annotations

import os
import shutil
from collections.abc import Callable
from pathlib import Path
from typing import Any

from act_iace.kill_points import kill_point
from act_iace.training.state_io import load_state, save_state

TRAIN_STATE = "train_state"


def _fsync_dir(path: Path) -> None:
    try:
        fd = os.open(path, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def write_checkpoint(
    target: Path, save_policy: Callable[[Path], None], train_state: dict[str, Any] | None = None
) -> Path:
    """Write a checkpoint to `target` atomically: `save_policy(dir)` writes the policy files."""
    target = Path(target)
    target.parent.mkdir(parents=True, exist_ok=True)
    tmp = target.with_name(f".{target.name}.tmp{os.getpid()}")
    old = target.with_name(f".{target.name}.old")
    for stale in target.parent.glob(f".{target.name}.tmp*"):  # a killed writer's (one owner: run_lock)
        shutil.rmtree(stale, ignore_errors=True)
    tmp.mkdir()
    save_policy(tmp)
    kill_point("checkpoint_write")
    if train_state is not None:
        save_state(tmp, TRAIN_STATE, train_state)
    _fsync_dir(tmp)
    if target.exists():
        shutil.rmtree(old, ignore_errors=True)
        os.replace(target, old)
        kill_point("checkpoint_swap")
    os.replace(tmp, target)
    _fsync_dir(target.parent)
    shutil.rmtree(old, ignore_errors=True)
    return target


def recover_interrupted_swaps(directory: Path) -> None:
    """Undo what a kill left in `directory`: `.X.old` without `X` (killed between the two renames) is
    renamed back to `X`; `.X.old` beside a complete `X` (killed before its removal) is removed; so is an
    unfinished `.X.tmp<pid>`. Call with the run directory owned (run_lock), before any checkpoint is read."""
    directory = Path(directory)
    if not directory.is_dir():
        return
    for old in directory.glob(".*.old"):
        target = directory / old.name[1 : -len(".old")]
        if target.is_dir():
            shutil.rmtree(old, ignore_errors=True)
        else:
            os.replace(old, target)
    for stale in directory.glob(".*.tmp*"):
        shutil.rmtree(stale, ignore_errors=True)


def resolve_checkpoint(target: Path) -> Path:
    """`target` if complete, else the `.old` copy left by a kill mid-swap; FileNotFoundError if neither."""
    target = Path(target)
    if target.is_dir():
        return target
    old = target.with_name(f".{target.name}.old")
    if old.is_dir():
        return old
    raise FileNotFoundError(f"{target}: no checkpoint (nothing to resume from)")


def read_train_state(checkpoint_dir: Path) -> dict[str, Any]:
    return load_state(checkpoint_dir, TRAIN_STATE)
