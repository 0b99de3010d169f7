"""`Execution`: how a policy turns its predicted chunks into one action per policy step.

The one type of the execution mode, with its one spelling (`parse`: the grid's `eval_modes`, learn.py's
`--final-modes`) and its one label (`tag`: the results file `eval_results_<tag>.json`):

    Execution("chunk", chunk_steps=25)   chunk:25   chunk25    a new chunk every 25 policy steps
    Execution("chunk")                   chunk      chunk      whole chunks
    Execution("ensemble", k=0.01)        ensemble   ensemble   temporal ensembling

eval.py spells the same fields as keys (`mode=chunk chunk_steps=25`, `k=0.01`). `to_dict` is the JSON
`execution` record of `eval_results.json` and of a checkpoint's `policy.json`; `from_dict` also reads the
`n_steps` that policy.json files written before this type hold. A `chunk_steps` longer than the model's
chunk is refused (`steps_per_query`), never capped: a chunk of 8 cannot be played for 25 steps.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from act_iace.user_errors import UserError

MODES = ("chunk", "ensemble")
LEGACY_KEYS = {"n_steps": "chunk_steps"}  # policy.json "execution" before this type


@dataclass(frozen=True)
class Execution:
    """mode "ensemble": query every step, temporal ensembling with weights exp(-k * i), i = 0 the oldest
    prediction (ACT). mode "chunk": query every `chunk_steps` steps (None: the model's whole chunk) and
    play the chunk open loop; `k` is unused."""

    mode: str
    k: float = 0.01
    chunk_steps: int | None = None

    def __post_init__(self) -> None:
        if self.mode not in MODES:
            raise UserError(f"mode: unknown {self.mode!r}; known: {', '.join(MODES)}")
        k = self.k
        if isinstance(k, bool) or not isinstance(k, (int, float)) or not math.isfinite(k) or k < 0:
            raise UserError(f"k: must be a number >= 0, got {k!r}")
        n = self.chunk_steps
        if n is not None and (isinstance(n, bool) or not isinstance(n, int) or n < 1):
            raise UserError(f"chunk_steps: must be null or a positive integer, got {n!r}")
        if n is not None and self.mode != "chunk":
            raise UserError(f"chunk_steps: {n} is for mode chunk; mode {self.mode} queries every step")

    @classmethod
    def parse(cls, text: str) -> Execution:
        """``chunk:25`` (a new chunk every 25 steps) | ``chunk`` (whole chunks) | ``ensemble`` (k = 0.01)."""
        name, colon, steps = str(text).strip().partition(":")
        if name not in MODES or (colon and name != "chunk"):
            raise UserError(f"{text!r} is not chunk[:steps] or ensemble")
        if colon and not steps.isdigit():
            raise UserError(f"{text!r}: chunk steps must be a positive integer")
        try:
            return cls(name, chunk_steps=int(steps) if colon else None)
        except UserError as e:
            raise UserError(f"{text!r}: {e}") from None

    def __str__(self) -> str:
        """The `parse` spelling (an ensemble's k is not part of it)."""
        return f"chunk:{self.chunk_steps}" if self.mode == "chunk" and self.chunk_steps else self.mode

    @property
    def tag(self) -> str:
        """The name results of this execution are kept under: ``chunk25``, ``chunk``, ``ensemble``."""
        return f"chunk{self.chunk_steps}" if self.mode == "chunk" and self.chunk_steps else self.mode

    @property
    def label(self) -> str:
        """In words, for a table's caption."""
        if self.mode == "ensemble":
            return f"temporal ensembling (k={self.k})"
        if self.chunk_steps:
            return f"chunked, a new chunk every {self.chunk_steps} steps"
        return "chunked, whole chunks"

    def to_dict(self) -> dict[str, Any]:
        """The JSON record: ``{"mode": "ensemble", "k": k}`` or ``{"mode": "chunk", "chunk_steps": n}``."""
        if self.mode == "ensemble":
            return {"mode": "ensemble", "k": self.k}
        return {"mode": "chunk", "chunk_steps": self.chunk_steps}

    @classmethod
    def from_dict(cls, record: Any) -> Execution:
        """`to_dict`'s record, or an older one: policy.json before this type wrote every field, with
        ``n_steps`` for ``chunk_steps`` (``{"mode": "ensemble", "k": 0.01, "n_steps": null}``); an
        ensemble's steps, which it never used, are dropped."""
        if not isinstance(record, dict) or "mode" not in record:
            raise UserError(f"{record!r} is not a record with a mode")
        values = {LEGACY_KEYS.get(key, key): value for key, value in record.items()}
        unknown = sorted(set(values) - {"mode", "k", "chunk_steps"})
        if unknown:
            raise UserError(f"unknown keys {unknown}; known: mode, k, chunk_steps")
        if values["mode"] == "ensemble":
            values.pop("chunk_steps", None)
        return cls(**values)

    def steps_per_query(self, chunk_size: int) -> int:
        """Policy steps between two queries of a model predicting `chunk_size` steps; a `chunk_steps`
        longer than that chunk is refused."""
        if self.mode == "ensemble":
            return 1
        if self.chunk_steps is not None and self.chunk_steps > chunk_size:
            raise UserError(
                f"chunk_steps: {self.chunk_steps} is longer than the model's chunk_size {chunk_size}; "
                f"give chunk_steps <= {chunk_size}, or null to play whole chunks"
            )
        return self.chunk_steps or chunk_size


PAPER_EXECUTION = Execution("ensemble", k=0.01)  # ACT's; a policy's own unless given one: fits any chunk
