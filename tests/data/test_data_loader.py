"""`ChunkDataset.gather` and the threaded `BatchLoader`: DataLoader's batches, values and order."""

from __future__ import annotations

import numpy as np
import pytest
import torch
from torch.utils.data import DataLoader

from act_iace.data.cache import EpisodeCache
from act_iace.data.dataset import ChunkDataset
from act_iace.data.episode import list_episodes
from act_iace.data.loader import BatchLoader
from act_iace.training.sampler import ResumableSampler

CAMS = ["cam_high", "cam_right_wrist"]


@pytest.fixture
def dataset(episode_dir) -> ChunkDataset:
    cache = EpisodeCache.build(list_episodes(episode_dir), CAMS, (12, 16), stride=2)
    return ChunkDataset(cache, [0, 2, 3, 4], chunk_size=4)  # 25 samples, chunks running past episode ends


def _assert_batches_equal(a: dict, b: dict) -> None:
    assert a.keys() == b.keys()
    for key in a:
        assert a[key].dtype == b[key].dtype and a[key].shape == b[key].shape, key
        torch.testing.assert_close(a[key], b[key], rtol=0, atol=0, msg=key)


@pytest.mark.parametrize("with_images", [True, False])
def test_gather_equals_stacked_samples(dataset: ChunkDataset, with_images: bool) -> None:
    dataset.with_images = with_images
    indices = [5, 0, 24, 11, 12, 5]  # episode ends (padded chunks), repeats, any order
    reference = next(iter(DataLoader(dataset, batch_size=len(indices), sampler=indices)))
    batch = dataset.gather(indices)
    _assert_batches_equal(batch, reference)
    assert batch["is_pad"][2].tolist() == [False, True, True, True]  # the last frame of episode 4
    assert torch.all(batch["action"][batch["is_pad"]] == 0)


def test_gather_images_are_channels_last_copies(dataset: ChunkDataset) -> None:
    batch = dataset.gather([3, 4])
    images = batch["images"]
    assert images.shape == (2, 2, 3, 12, 16)
    assert images.stride()[2] == 1  # channel innermost: the model's channels-last layout for free
    assert images.flatten(0, 1).is_contiguous(memory_format=torch.channels_last)
    before = dataset.cache.images.copy()
    images.fill_(7)  # a batch never aliases the cache
    np.testing.assert_array_equal(dataset.cache.images, before)


@pytest.mark.parametrize("workers, prefetch", [(0, None), (1, 1), (3, None), (2, 5)])
@pytest.mark.parametrize("drop_last", [False, True])
def test_batch_loader_matches_dataloader(dataset, workers, prefetch, drop_last) -> None:
    sampler = ResumableSampler(dataset, shuffle=True, seed=3)
    sampler.set_position(2, 3)  # mid-epoch, as a resumed run starts
    ours = BatchLoader(dataset, 4, sampler, workers=workers, prefetch=prefetch, drop_last=drop_last)
    ref = DataLoader(dataset, batch_size=4, sampler=sampler, drop_last=drop_last)
    got, want = list(ours), list(ref)
    assert len(got) == len(want) == len(ours) == len(ref) == (5 if drop_last else 6)  # 22 samples
    for a, b in zip(got, want):
        _assert_batches_equal(a, b)
    again = BatchLoader(dataset, 4, sampler, workers=workers, drop_last=drop_last)
    assert [b["frame"].tolist() for b in again] == [b["frame"].tolist() for b in got]  # a second pass


def test_batch_loader_without_sampler_and_early_stop(dataset) -> None:
    loader = BatchLoader(dataset, 10, workers=2)
    assert [len(b["frame"]) for b in loader] == [10, 10, 5]
    assert torch.cat([b["frame"] for b in loader]).tolist() == dataset.frames.tolist()
    it = iter(loader)
    next(it)
    it.close()  # stopping early shuts the threads down without waiting on the rest
    assert next(iter(loader))["frame"].tolist() == dataset.frames[:10].tolist()


class _Broken(ChunkDataset):
    def gather(self, indices):
        if 7 in indices:
            raise RuntimeError("frame 7 is bad")
        return super().gather(indices)


def test_batch_loader_reraises_in_order(dataset) -> None:
    broken = _Broken(dataset.cache, [0, 2, 3, 4], chunk_size=4)
    seen = []
    with pytest.raises(RuntimeError, match="frame 7 is bad"):
        for batch in BatchLoader(broken, 4, workers=2):
            seen.append(batch["frame"].tolist())
    assert len(seen) == 1  # batch 0 arrived; batch 1 (indices 4-7) raised when its turn came


@pytest.mark.parametrize("kw, message", [({"batch_size": 0}, "batch_size"), ({"workers": -1}, "workers")])
def test_batch_loader_rejects_bad_options(dataset, kw, message) -> None:
    args = {"batch_size": 4, **kw}
    with pytest.raises(ValueError, match=message):
        BatchLoader(dataset, args.pop("batch_size"), **args)
