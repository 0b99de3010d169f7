"""The decoded-once cache (in memory and memmap) and the chunk dataset built on it."""

from __future__ import annotations

import gc
import pickle

import cv2
import h5py
import numpy as np
import pytest
import torch
from torch.utils.data import DataLoader

from act_iace.data.cache import EpisodeCache
from act_iace.data.dataset import ChunkDataset, build_datasets
from act_iace.data.episode import list_episodes
from act_iace.data.errors import EpisodeFormatError

CAMS = ["cam_high", "cam_right_wrist"]
LENGTHS = (12, 13, 12, 14, 12)  # episode_dir; stride 2 keeps 6, 6, 6, 7, 6 frames


def _build(episode_dir, **kw):
    return EpisodeCache.build(list_episodes(episode_dir), CAMS, (12, 16), stride=2, **kw)


def test_cache_layout_and_alignment(episode_dir, files):
    cache = _build(episode_dir)
    assert cache.offsets.tolist() == [0, 6, 12, 18, 25, 31]
    assert cache.images.shape == (31, 2, 12, 16, 3) and cache.images.dtype == np.uint8
    assert cache.nbytes >= cache.images.nbytes == 31 * 2 * 12 * 16 * 3
    assert cache.memmap_path is None
    e = 3  # episode 3, seed 3, real-ALOHA layout: cam index in REAL_CAMS gives the frame seed offset
    frame = cache.offsets[e] + 2  # kept frame 2 = raw step 4
    raw = files.frames(3 + files.REAL_CAMS.index("cam_right_wrist"), LENGTHS[e])[4]
    np.testing.assert_array_equal(
        cache.images[frame, 1], cv2.resize(raw, (16, 12), interpolation=cv2.INTER_AREA)
    )
    low = files.lowdim(3, LENGTHS[e])
    np.testing.assert_array_equal(cache.qpos[frame], low["qpos"][4])
    np.testing.assert_array_equal(cache.action[frame], low["action"][5])  # action[t + s - 1]
    np.testing.assert_allclose(cache.action[cache.episode_frames(e), 0], [1, 3, 5, 7, 9, 11, 13])


def test_memmap_when_over_budget(episode_dir, tmp_path):
    in_memory = _build(episode_dir)
    mapped = _build(episode_dir, memory_budget_bytes=1000, cache_dir=tmp_path / "cache")
    assert isinstance(mapped.images, np.memmap) and mapped.memmap_path.parent == tmp_path / "cache"
    np.testing.assert_array_equal(np.asarray(mapped.images), in_memory.images)
    clone = pickle.loads(pickle.dumps(mapped))  # what a spawned worker gets: the file, reopened
    np.testing.assert_array_equal(clone.images, in_memory.images)
    sample = ChunkDataset(clone, None, 3)[7]
    np.testing.assert_array_equal(sample["images"].numpy(), in_memory.images[7].transpose(0, 3, 1, 2))
    path = mapped.memmap_path
    del mapped, clone
    gc.collect()
    assert not path.exists()  # deleted with the building process's cache
    temp = _build(episode_dir, memory_budget_bytes=1000)  # no cache_dir: a temporary directory
    temp_dir = temp.memmap_path.parent
    assert temp_dir.is_dir() and temp_dir != tmp_path / "cache"
    del temp
    gc.collect()
    assert not temp_dir.exists()


def test_pickled_in_memory_cache_shares_frames(episode_dir):
    cache = _build(episode_dir)
    clone = pickle.loads(pickle.dumps(cache))
    np.testing.assert_array_equal(clone.images, cache.images)
    np.testing.assert_array_equal(clone.action, cache.action)


def test_bad_file_in_directory_fails_loudly(episode_dir):
    with h5py.File(episode_dir / "episode_2.hdf5", "r+") as f:
        f["/observations/qvel"][3, 0] = np.nan
    with pytest.raises(EpisodeFormatError, match=r"episode_2.hdf5: /observations/qvel: 1 non-finite"):
        _build(episode_dir)


def test_undecodable_frame_fails_cache(tmp_path, files):
    for i in range(3):
        files.compressed(tmp_path / f"episode_{i}.hdf5", seed=i)
    with h5py.File(tmp_path / "episode_1.hdf5", "r+") as f:
        f["/observations/images/cam_high"][6] = np.zeros(
            f["/observations/images/cam_high"].shape[1], np.uint8
        )
    with pytest.raises(
        EpisodeFormatError, match=r"episode_1.hdf5: /observations/images/cam_high: frame 6 does"
    ):
        EpisodeCache.build(list_episodes(tmp_path), ["cam_high"], (12, 16), stride=2)


def test_camera_absent_fails_cache(episode_dir):
    with pytest.raises(
        EpisodeFormatError, match=r"episode_0.hdf5: /observations/images/top: camera not in file"
    ):
        EpisodeCache.build(list_episodes(episode_dir), ["top"], (12, 16))


def test_chunk_dataset_samples(episode_dir):
    cache = _build(episode_dir)
    ds = ChunkDataset(cache, [1, 3], chunk_size=4)
    assert len(ds) == 6 + 7  # every kept timestep of episodes 1 and 3
    last = ds[12]  # final frame of episode 3
    assert last["frame"].item() == 24 and last["frame"].dtype == torch.int64
    assert last["is_pad"].tolist() == [False, True, True, True]
    assert last["action"].shape == (4, 14) and torch.all(last["action"][1:] == 0)
    np.testing.assert_array_equal(last["action"][0].numpy(), cache.action[24])
    first = ds[0]
    assert first["frame"].item() == 6 and not first["is_pad"].any()
    np.testing.assert_array_equal(first["action"].numpy(), cache.action[6:10])
    np.testing.assert_array_equal(first["qpos"].numpy(), cache.qpos[6])
    assert first["images"].shape == (2, 3, 12, 16) and first["images"].dtype == torch.uint8
    np.testing.assert_array_equal(first["images"].numpy(), cache.images[6].transpose(0, 3, 1, 2))
    ds[0]["images"][:] = 0  # samples are copies: the cache is never written through them
    assert cache.images[6].any()


@pytest.mark.parametrize("budget", [1 << 30, 1000])  # in memory / memory-mapped
def test_build_datasets_and_loader(episode_dir, tmp_path, budget):
    bundle = build_datasets(
        episode_dir, CAMS, (12, 16), chunk_size=5, val_fraction=0.4, seed=0, workers=1,
        memory_budget_bytes=budget, cache_dir=tmp_path / "cache",
    )  # fmt: skip
    assert (bundle.cache.memmap_path is not None) == (budget == 1000)
    assert len(bundle.split.val) == 2 and sorted(bundle.split.train + bundle.split.val) == list(range(5))
    assert len(bundle.train) + len(bundle.val) == 31
    train_q = np.concatenate(bundle.cache.qpos_of(bundle.split.train))
    np.testing.assert_allclose(bundle.norm_stats.qpos_mean, train_q.mean(0), rtol=1e-5, atol=1e-6)
    assert not np.allclose(bundle.norm_stats.qpos_mean, bundle.cache.qpos.mean(0))  # train episodes only
    loader = DataLoader(bundle.train, batch_size=4, shuffle=True, num_workers=2)
    seen = []
    for batch in loader:
        assert batch["images"].shape[1:] == (2, 3, 12, 16) and batch["action"].shape[1:] == (5, 14)
        seen.extend(batch["frame"].tolist())
    assert sorted(seen) == sorted(bundle.train.frames.tolist())  # every timestep once per epoch


def test_build_datasets_reuses_split(episode_dir):
    first = build_datasets(episode_dir, CAMS, (12, 16), chunk_size=2, val_fraction=0.2, seed=5, workers=1)
    again = build_datasets(episode_dir, CAMS, (12, 16), chunk_size=2, seed=99, split=first.split, workers=1)
    assert again.split == first.split and again.norm_stats == first.norm_stats
    with pytest.raises(ValueError, match="split.json: episode files differ"):
        build_datasets(episode_dir, CAMS, (12, 16), chunk_size=2, split=first.split, max_episodes=3)


def test_empty_directory(tmp_path):
    with pytest.raises(EpisodeFormatError, match=r": /: no episode_<N>.hdf5 files \(the rule"):
        build_datasets(tmp_path, CAMS, (12, 16), chunk_size=2)


def test_misnamed_episodes_are_named(tmp_path):
    for name in ("episode_0_sim.hdf5", "episode_1_sim.hdf5"):
        (tmp_path / name).write_bytes(b"")
    with pytest.raises(EpisodeFormatError) as err:
        build_datasets(tmp_path, CAMS, (12, 16), chunk_size=2)
    assert "episode_<N>.hdf5" in str(err.value)
    assert "found 2 other .hdf5 file(s): episode_0_sim.hdf5, episode_1_sim.hdf5" in str(err.value)


def test_dataset_without_images_skips_only_the_frames(episode_dir):
    cache = _build(episode_dir)
    full, lean = ChunkDataset(cache, [1, 3], 4), ChunkDataset(cache, [1, 3], 4, with_images=False)
    assert len(lean) == len(full) == 13
    for i in (0, 7, 12):
        a, b = full[i], lean[i]
        assert "images" in a and "images" not in b
        assert a.keys() - {"images"} == b.keys()
        for key in b:
            assert torch.equal(a[key], b[key]), key
    batch = next(iter(DataLoader(lean, batch_size=5)))
    assert "images" not in batch and batch["frame"].shape == (5,)
    bundle = build_datasets(episode_dir, CAMS, (12, 16), 4, val_fraction=0.4, with_images=False)
    assert "images" not in bundle.train[0] and "images" not in bundle.val[0]
    assert bundle.cache.images.shape[1:] == (2, 12, 16, 3)  # the frames stay in the cache


def test_cache_records_how_frames_were_made(episode_dir, tmp_path, files):
    raw = _build(episode_dir)
    assert (raw.source_size, raw.jpeg_quality) == ((files.H, files.W), None)
    jpeg_dir = tmp_path / "jpeg"
    jpeg_dir.mkdir()
    for i in range(2):
        files.compressed(jpeg_dir / f"episode_{i}.hdf5", seed=i)
    cache = _build(jpeg_dir)
    assert (cache.source_size, cache.jpeg_quality) == ((files.H, files.W), 50)  # the writer's quality
    files.real_aloha(
        jpeg_dir / "episode_2.hdf5", seed=2
    )  # raw frames among JPEG ones: one policy, one source
    with pytest.raises(
        EpisodeFormatError, match=r"episode_2.hdf5: /observations/images/cam_high: frames are"
    ):
        _build(jpeg_dir)
