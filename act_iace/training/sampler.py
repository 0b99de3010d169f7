"""Data order that survives a kill: torch's `DistributedSampler` plus a start offset.

The order of epoch `e` is a function of (seed, e) alone (DistributedSampler seeds a private generator
with `seed + epoch`), so a resumed run only needs the epoch and the number of samples of it already
consumed. Works unchanged for one process (num_replicas=1, no process group needed) and under DDP.
"""

from __future__ import annotations

import itertools
from collections.abc import Iterator, Sized

from torch.utils.data import DistributedSampler


class ResumableSampler(DistributedSampler):
    """`DistributedSampler` that can skip the first `start` indices of this rank's share of an epoch."""

    def __init__(
        self, dataset: Sized, *, num_replicas: int = 1, rank: int = 0, shuffle: bool = True, seed: int = 0
    ) -> None:
        super().__init__(dataset, num_replicas=num_replicas, rank=rank, shuffle=shuffle, seed=seed)  # type: ignore[arg-type]
        self.start = 0

    def set_position(self, epoch: int, start: int) -> None:
        """Iterate `epoch` from sample `start` of this rank's share (0 at the start of every epoch)."""
        self.set_epoch(epoch)
        self.start = start

    def __iter__(self) -> Iterator[int]:
        return itertools.islice(super().__iter__(), self.start, None)

    def __len__(self) -> int:
        return self.num_samples - self.start
