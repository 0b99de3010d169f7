"""The ablation grid as one command: `python experiments/grid.py -m` (see experiments/conf/grid.yaml).

Each Hydra job is one (model, task, seed) cell: `train.py` then `eval.py`, skipping completed cells
and resuming interrupted ones. Afterwards: `python -m act_iace.evaluation.table outputs/grid`.
"""

from __future__ import annotations

from pathlib import Path

import hydra
from cells import Cell, parse_list, run_cell  # experiments/cells.py (this script's folder)
from omegaconf import DictConfig

REPO_ROOT = Path(__file__).resolve().parents[1]


@hydra.main(config_path="conf", config_name="grid", version_base="1.3")
def main(cfg: DictConfig) -> None:
    outputs = Path(cfg.outputs)
    cell = Cell(
        model=str(cfg.model),
        task=str(cfg.task),
        seed=int(cfg.seed),
        outputs=outputs.resolve(),  # relative to where the grid was launched
        train_overrides=[f"train={cfg.train}", *parse_list(cfg.train_overrides)],
        eval_overrides=[f"eval={cfg.eval}", *parse_list(cfg.eval_overrides)],
    )
    run_cell(cell, REPO_ROOT, dry_run=bool(cfg.dry_run))


if __name__ == "__main__":
    from act_iace.user_errors import run_main

    run_main(main, "experiments/grid.py")
