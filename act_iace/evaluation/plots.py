"""Figures for the results notebook: success bars with Wilson error bars, and IACE attention maps."""

from __future__ import annotations

from typing import Any

import numpy as np

from act_iace.evaluation.attention import SEGMENTS, IACEAttention
from act_iace.evaluation.table import ResultsTable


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


def attention_figure(att: IACEAttention, layer: int = -1) -> Any:
    """Token-by-token IACE attention (segment boundaries drawn) and the 3x3 segment-mass matrix."""
    import matplotlib.pyplot as plt

    fig, (a0, a1) = plt.subplots(1, 2, figsize=(9, 4))
    w = att.weights[layer]
    im = a0.imshow(w, cmap="viridis")
    for _, (_, stop) in list(att.bounds.items())[:-1]:
        a0.axhline(stop - 0.5, color="w", lw=1)
        a0.axvline(stop - 0.5, color="w", lw=1)
    ticks = [(a + b - 1) / 2 for a, b in att.bounds.values()]
    a0.set_xticks(ticks, SEGMENTS)
    a0.set_yticks(ticks, SEGMENTS)
    a0.set_xlabel("key token")
    a0.set_ylabel("query token")
    a0.set_title(f"IACE layer {layer % len(att.weights)} attention")
    fig.colorbar(im, ax=a0, fraction=0.046)
    mass = att.segment_mass(layer)
    a1.imshow(mass, cmap="magma", vmin=0, vmax=1)
    for i in range(len(SEGMENTS)):
        for j in range(len(SEGMENTS)):
            a1.text(
                j, i, f"{mass[i, j]:.2f}", ha="center", va="center", color="w" if mass[i, j] < 0.6 else "k"
            )
    a1.set_xticks(range(len(SEGMENTS)), SEGMENTS)
    a1.set_yticks(range(len(SEGMENTS)), SEGMENTS)
    a1.set_title("attention mass: query segment -> key segment")
    fig.tight_layout()
    return fig
