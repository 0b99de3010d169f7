"""Seeded train/val split by episode, saved with the run as ``split.json``."""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from act_iace.atomic import atomic_write_text


def split_episodes(n: int, val_fraction: float, seed: int) -> tuple[list[int], list[int]]:
    """Split episode ids ``0..n-1`` into sorted ``(train_ids, val_ids)``.

    ``round(n * val_fraction)`` episodes go to validation, at least one when ``val_fraction > 0`` and
    ``n >= 2``, and at least one episode always stays in training. The same ``(n, val_fraction, seed)``
    always gives the same split.
    """
    if n < 1:
        raise ValueError(f"split_episodes: need at least one episode, got n={n}")
    if not 0.0 <= val_fraction < 1.0:
        raise ValueError(f"val_fraction: must be in [0, 1), got {val_fraction}")
    n_val = int(round(n * val_fraction))
    if val_fraction > 0 and n >= 2:
        n_val = max(n_val, 1)
    n_val = min(n_val, n - 1)
    perm = np.random.default_rng(seed).permutation(n)
    return sorted(int(i) for i in perm[n_val:]), sorted(int(i) for i in perm[:n_val])


@dataclass
class Split:
    """Which episode files train and which validate; ids index `files` (the sorted episode list)."""

    train: list[int]
    val: list[int]
    seed: int
    val_fraction: float
    files: list[str] = field(default_factory=list)  # episode file names, in id order

    @classmethod
    def make(cls, files: list[str], val_fraction: float, seed: int) -> Split:
        train, val = split_episodes(len(files), val_fraction, seed)
        return cls(train, val, seed, float(val_fraction), list(files))

    def to_json(self) -> str:
        return json.dumps(asdict(self), indent=2)

    @classmethod
    def from_json(cls, text: str) -> Split:
        d = json.loads(text)
        return cls(
            train=[int(i) for i in d["train"]],
            val=[int(i) for i in d["val"]],
            seed=int(d["seed"]),
            val_fraction=float(d["val_fraction"]),
            files=list(d.get("files", [])),
        )

    def save(self, path: str | Path) -> Path:
        """Write ``split.json`` atomically (``<path>.tmp`` then ``os.replace``)."""
        return atomic_write_text(path, self.to_json() + "\n")

    @classmethod
    def load(cls, path: str | Path) -> Split:
        path = Path(path)
        try:
            return cls.from_json(path.read_text())
        except (OSError, ValueError, KeyError, TypeError) as err:
            raise ValueError(f"{path}: not a readable split file ({err!r})") from None

    def check_files(self, files: list[str]) -> None:
        """Refuse to reuse a split for a different episode list (one line naming the difference)."""
        if self.files and self.files != list(files):
            raise ValueError(
                f"split.json: episode files differ from the data directory ({len(self.files)} saved, "
                f"{len(files)} found; first saved {self.files[:3]}, found {list(files)[:3]})"
            )
