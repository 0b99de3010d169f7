"""Figures of the results: success bars with Wilson error bars (the IACE attention figure is
`act_iace.evaluation.attention.attention_figure`)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from act_iace.analysis.table import ResultsTable


def success_bars(table: ResultsTable, column: str = "last", axes: Any = None) -> Any:
    """One panel per task: each model's success (%) on the task's last column (or ``column``), with
    the Wilson 95% interval as error bars; missing cells are left empty and labelled "n/a"."""
    import matplotlib.pyplot as plt

    tasks = table.tasks
    if not tasks:
        raise ValueError("success_bars: the table has no tasks")
    if axes is None:
        _, axes = plt.subplots(1, len(tasks), figsize=(2.6 * len(tasks), 3.0), squeeze=False)
        axes = axes[0]
    x = np.arange(len(table.models))
    for ax, t in zip(axes, tasks):
        col = t.columns[-1] if column == "last" else column
        cells = [table.cell(m, t.task, col) for m in table.models]
        means = np.array([np.nan if c is None else 100 * c.mean for c in cells])
        err = np.array(
            [[0, 0] if c is None else [100 * (c.mean - c.lo), 100 * (c.hi - c.mean)] for c in cells]
        )
        # Mean over seeds can sit outside the pooled interval when seeds have unequal episode counts.
        err = np.clip(err, 0, None).T
        ax.bar(x, np.nan_to_num(means), yerr=err, capsize=3, color=[f"C{i}" for i in range(len(x))])
        for i, c in enumerate(cells):
            if c is None:
                ax.text(i, 2, "n/a", ha="center", va="bottom", fontsize=7, rotation=90)
        ax.set_title(f"{t.task}\n({t.kind}, {col})", fontsize=9)
        ax.set_xticks(x, table.models, rotation=60, ha="right", fontsize=7)
        ax.set_ylim(0, 105)
    axes[0].set_ylabel("success (%)")
    return axes


def save_figure(fig: Any, path: Path, dpi: int = 110) -> None:
    """Write `fig` to `path` (its folder made) through a temporary file, so that a kill leaves the old
    figure or the new one, never half of one; then close it."""
    import matplotlib.pyplot as plt

    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.stem + ".tmp" + path.suffix)
    fig.savefig(tmp, dpi=dpi)
    plt.close(fig)
    tmp.replace(path)
