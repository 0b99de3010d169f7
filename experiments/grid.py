"""The comparison grid as one command: `python experiments/grid.py -m` (see experiments/conf/grid.yaml).

Each Hydra job is one (model, task, seed) cell (experiments/cells.py): record the task's demos if some are
missing, `train.py`, `eval.py` in every execution mode, and a copy of the small outputs to
`<results>/<cell>/`; cells already there are skipped and interrupted ones resumed. Afterwards:
`python -m act_iace.analysis.table results/cpu` and `python -m act_iace.analysis.paired results/cpu`.
"""

from __future__ import annotations

import dataclasses
import os
from pathlib import Path

import hydra
from cells import Cell, Demos, EvalMode, parse_list, run_cell  # experiments/cells.py (this folder)
from omegaconf import DictConfig

from act_iace.user_errors import UserError

REPO_ROOT = Path(__file__).resolve().parents[1]


def _path(value: str) -> Path:
    """A directory given relative to where the grid was launched; inside the repository it is passed on
    relative to the repository root (where the steps run), so saved configs do not name this machine."""
    path = Path(value).resolve()
    try:
        return path.relative_to(REPO_ROOT)
    except ValueError:
        return path


def _positive(cfg: DictConfig, key: str) -> int:
    value = cfg[key]
    if not isinstance(value, int) or isinstance(value, bool) or value < 1:
        raise UserError(f"{key}: must be a positive integer, got {value!r}")
    return value


def cell_from_config(cfg: DictConfig) -> Cell:
    """The grid config of one job as a Cell; a bad value fails naming its key."""
    modes = [EvalMode.parse(m) for m in parse_list(cfg.eval_modes)]
    if not modes:
        raise UserError("eval_modes: give at least one mode (chunk[:steps] or ensemble)")
    weights = parse_list(cfg.eval_weights)
    if weights not in (["raw"], ["raw", "ema"]):  # eval.py's weights=; raw first: the primary results
        raise UserError(f"eval_weights: {weights} is neither [raw] nor [raw, ema]")
    modes = [dataclasses.replace(m, weights=w) for w in weights for m in modes]
    tags = [m.tag for m in modes]
    if len(set(tags)) < len(tags):
        raise UserError(f"eval_modes: {tags} names a mode twice")
    if not isinstance(cfg.commit, bool):
        raise UserError(f"commit: must be true or false, got {cfg.commit!r}")
    refresh = parse_list(cfg.refresh or [])
    for name in refresh if cfg.commit else []:
        if not (REPO_ROOT / name).is_file():
            raise UserError(f"refresh: {name}: no such file in {REPO_ROOT}")
    snapshots = [str(s) for s in parse_list(cfg.snapshots or [])]
    if str(cfg.checkpoint) in snapshots or len(set(snapshots)) < len(snapshots):
        raise UserError(f"snapshots: {snapshots} names a checkpoint twice (checkpoint: {cfg.checkpoint})")
    repo = lambda p: REPO_ROOT / p  # noqa: E731 (steps run from the repository root)
    data = _path(str(cfg.data)) / str(cfg.task)
    return Cell(
        model=str(cfg.model),
        task=str(cfg.task),
        seed=int(cfg.seed),
        outputs=repo(_path(str(cfg.outputs))),
        train_overrides=[f"train={cfg.train}", *parse_list(cfg.train_overrides)],
        eval_overrides=[f"eval={cfg.eval}", *parse_list(cfg.eval_overrides)],
        modes=modes,
        episodes=_positive(cfg, "episodes"),
        checkpoint=str(cfg.checkpoint),
        results=None if cfg.results is None else repo(_path(str(cfg.results))),
        demos=Demos(data, _positive(cfg, "demos"), tuple(parse_list(cfg.record_args)), root=REPO_ROOT),
        commit=cfg.commit,
        refresh=tuple(refresh),
        snapshots=tuple(snapshots),
    )


@hydra.main(config_path="conf", config_name="grid", version_base="1.3")
def main(cfg: DictConfig) -> None:
    cell = cell_from_config(cfg)
    if cell.commit and cfg.results is None:
        raise UserError("commit: needs results= (the directory that is committed)")
    run_cell(cell, REPO_ROOT, dry_run=bool(cfg.dry_run), log=lambda line: print(line, flush=True))


if __name__ == "__main__":
    from act_iace.user_errors import run_main

    os.environ.setdefault("PYTHONUNBUFFERED", "1")  # the children's progress interleaves with ours
    run_main(main, "experiments/grid.py")
