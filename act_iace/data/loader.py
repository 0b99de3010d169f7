"""`BatchLoader`: batches of a `ChunkDataset` gathered by threads of this process.

Everything a batch needs is already decoded in the `EpisodeCache`, so making one is a gather: one
`np.take` of the batch's frames (numpy releases the GIL while it copies) plus a few small index
operations. Worker *processes*, as `torch.utils.data.DataLoader` uses them, would then spend most of
their time handing each batch back: a fresh shared-memory segment per tensor, its pages zero-filled and
faulted in, and a file descriptor per tensor passed over a socket. On the 2-core benchmark machine that
hand-over cost more than the gather itself (`python -m act_iace.bench data` reports both loaders; see
docs/performance.md), so the workers here are threads and a batch never leaves the process.

Batches come out in the sampler's order, `batch_size` consecutive indices each (the last one shorter
unless `drop_last`), exactly as DataLoader batches them, so the data order of a run does not depend on
the loader, the number of workers or the prefetch depth. Images are ``(B, N_cam, 3, H, W)`` uint8 in
channels-last memory (a permuted view of the cache's HWC layout: no transposition copy; the trainer's
channels-last conversion is then free).
"""

from __future__ import annotations

import itertools
from collections import deque
from collections.abc import Iterable, Iterator, Sized
from concurrent.futures import Future, ThreadPoolExecutor
from typing import Any

from act_iace.data.dataset import ChunkDataset


class BatchLoader:
    """Iterate `dataset.gather` over `sampler` (or 0..len-1) in batches; `workers` threads, 0 = inline."""

    def __init__(
        self,
        dataset: ChunkDataset,
        batch_size: int,
        sampler: Iterable[int] | None = None,
        *,
        workers: int = 2,
        prefetch: int | None = None,
        pin_memory: bool = False,
        drop_last: bool = False,
    ) -> None:
        if batch_size < 1:
            raise ValueError(f"BatchLoader: batch_size must be >= 1, got {batch_size}")
        if workers < 0:
            raise ValueError(f"BatchLoader: workers must be >= 0, got {workers}")
        self.dataset, self.batch_size, self.sampler = dataset, int(batch_size), sampler
        self.workers = int(workers)
        self.prefetch = 2 * self.workers if prefetch is None else int(prefetch)  # batches in flight
        if self.workers and self.prefetch < 1:
            raise ValueError(f"BatchLoader: prefetch must be >= 1 with workers, got {prefetch}")
        self.pin_memory, self.drop_last = bool(pin_memory), bool(drop_last)

    def __len__(self) -> int:
        n = len(self.sampler) if isinstance(self.sampler, Sized) else len(self.dataset)
        return n // self.batch_size if self.drop_last else -(-n // self.batch_size)

    def _index_batches(self) -> Iterator[list[int]]:
        indices = iter(self.sampler) if self.sampler is not None else iter(range(len(self.dataset)))
        while batch := list(itertools.islice(indices, self.batch_size)):
            if self.drop_last and len(batch) < self.batch_size:
                return
            yield batch

    def _make(self, indices: list[int]) -> dict[str, Any]:
        batch = self.dataset.gather(indices)
        if self.pin_memory:
            batch = {k: v.pin_memory() for k, v in batch.items()}
        return batch

    def __iter__(self) -> Iterator[dict[str, Any]]:
        index_batches = self._index_batches()
        if not self.workers:
            for indices in index_batches:
                yield self._make(indices)
            return
        pool = ThreadPoolExecutor(self.workers, thread_name_prefix="act_iace-loader")
        pending: deque[Future] = deque()
        try:
            for indices in itertools.islice(index_batches, self.prefetch):
                pending.append(pool.submit(self._make, indices))
            while pending:
                batch = pending.popleft().result()  # re-raises a gather error here, in order
                for indices in itertools.islice(index_batches, 1):
                    pending.append(pool.submit(self._make, indices))
                yield batch
        finally:  # also when the consumer stops early: drop what was prefetched
            pool.shutdown(wait=True, cancel_futures=True)
