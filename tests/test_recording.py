"""act_iace.recording: files validate and load (act_iace.data), reruns resume, workers, failed demos."""

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from act_iace.data.episode import list_episodes, read_episode
from act_iace.recording import RecordConfig, episode_path, record_episodes


def _cfg(tmp_path, **kw):
    base = dict(task="transfer_cube", num_episodes=2, out_dir=str(tmp_path / "ep"), render_size=(24, 32),
                cameras=["cam_high", "cam_left_wrist"], workers=1, episode_len=20, max_retries=0)  # fmt: skip
    return RecordConfig(**(base | kw))


def test_record_validate_load_and_resume(tmp_path):
    cfg = _cfg(tmp_path)
    summary = record_episodes(cfg, progress=False)
    assert summary["recorded"] == 2 and summary["saved_failed"] == 2  # 20 steps: too short to succeed
    ep = read_episode(episode_path(cfg.out_dir, 1))
    assert ep.qpos.shape == (20, 14) and ep.action.shape == (20, 14) and ep.compressed
    assert ep.images["cam_high"].shape == (20, 24, 32, 3)
    assert ep.attrs["task"] == "transfer_cube" and ep.attrs["seed"] == 1 and ep.attrs["fps"] == 50
    assert ep.success is False and set(ep.stages) == {"touch", "lift", "transfer"}
    np.testing.assert_allclose(ep.qpos[0], [0, -0.96, 1.16, 0, -0.3, 0, 0.1] * 2, atol=1e-5)
    out = subprocess.run([sys.executable, "-m", "act_iace.data", "validate", cfg.out_dir],
                         capture_output=True, text=True)  # fmt: skip
    assert out.returncode == 0, out.stderr
    from act_iace.data.dataset import build_datasets

    bundle = build_datasets(cfg.out_dir, cfg.cameras, (24, 32), chunk_size=4, val_fraction=0.5, workers=1,
                            cache_dir=tmp_path / "cache")  # fmt: skip
    batch = bundle.train[0]
    assert batch["images"].shape == (2, 3, 24, 32) and batch["action"].shape == (4, 14)

    first = episode_path(cfg.out_dir, 0).stat().st_mtime_ns
    episode_path(cfg.out_dir, 1).unlink()
    (tmp_path / "ep" / "episode_1.hdf5.tmp").write_bytes(b"partial")  # a crashed write
    again = record_episodes(cfg, progress=False)
    assert again["kept_existing"] == 1 and again["recorded"] == 1
    assert episode_path(cfg.out_dir, 0).stat().st_mtime_ns == first
    assert [p.name for p in list_episodes(cfg.out_dir)] == ["episode_0.hdf5", "episode_1.hdf5"]
    assert not (tmp_path / "ep" / "episode_1.hdf5.tmp").exists()
    assert json.loads((tmp_path / "ep" / "record_summary.json").read_text())["kept_existing"] == 1


def test_record_py_entry_point(tmp_path):
    repo = Path(__file__).resolve().parents[1]
    out = tmp_path / "rec"
    args = ["task=insertion", "num_episodes=1", f"out_dir={out}", "render_size=[12,16]", "workers=1",
            "episode_len=5", "max_retries=0", "cameras=[cam_high]"]  # fmt: skip
    proc = subprocess.run([sys.executable, "record.py", *args], cwd=repo, capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    summary = json.loads(proc.stdout.strip().splitlines()[-1])
    assert summary["recorded"] == 1 and summary["task"] == "insertion"
    assert read_episode(out / "episode_0.hdf5").images["cam_high"].shape == (5, 12, 16, 3)
    assert not (repo / "record.log").exists()


def test_a_second_recorder_on_one_directory_is_refused_before_it_touches_it(tmp_path, lock_holder):
    """record.py's own lock (<out_dir>/.lock): while a live recorder owns the directory, a second one exits 2
    with one line and leaves the first one's unfinished `.tmp` alone; once the owner is gone (killed), its
    lock file blocks nothing and the rerun records what is missing."""
    repo = Path(__file__).resolve().parents[1]
    out = tmp_path / "rec"
    out.mkdir()
    (out / "episode_0.hdf5.tmp").write_bytes(b"being written")
    holder = lock_holder("act_iace.recording.DemoDirLock", out)
    args = ["task=insertion", "num_episodes=1", f"out_dir={out}", "render_size=[12,16]", "workers=1",
            "episode_len=5", "max_retries=0", "cameras=[cam_high]"]  # fmt: skip
    proc = subprocess.run([sys.executable, "record.py", *args], cwd=repo, capture_output=True, text=True)
    holder.kill()
    holder.wait(timeout=30)
    assert proc.returncode == 2, proc.stderr
    (line,) = proc.stderr.strip().splitlines()
    assert line.startswith(f"record.py: error: {out}: demo directory in use by pid {holder.pid} on "), line
    assert (out / "episode_0.hdf5.tmp").read_bytes() == b"being written"
    assert not (out / "episode_0.hdf5").exists() and not (out / "record_summary.json").exists()
    cfg = RecordConfig(task="insertion", num_episodes=1, out_dir=str(out), render_size=(12, 16),
                       cameras=["cam_high"], workers=1, episode_len=5, max_retries=0)  # fmt: skip
    assert record_episodes(cfg, progress=False)["recorded"] == 1
    assert not (out / "episode_0.hdf5.tmp").exists() and (out / "episode_0.hdf5").exists()


@pytest.mark.parametrize("old", ["image_size=[12,16]", "+image_size=[12,16]"])
def test_record_py_names_the_renamed_render_size(tmp_path, old):
    repo = Path(__file__).resolve().parents[1]
    args = ["task=insertion", "num_episodes=1", f"out_dir={tmp_path / 'rec'}", old]
    proc = subprocess.run([sys.executable, "record.py", *args], cwd=repo, capture_output=True, text=True)
    assert proc.returncode == 2, proc.stderr
    (line,) = proc.stderr.strip().splitlines()
    assert line.startswith("record.py: error: image_size: renamed to render_size")
    assert "task.image_size" in line  # and says which size the other name is
    assert not (tmp_path / "rec").exists()


def test_failed_demos_retry_with_fresh_seeds(tmp_path):
    summary = record_episodes(_cfg(tmp_path, num_episodes=1, max_retries=2), progress=False)
    (ep,) = summary["episodes"]
    assert ep["attempts"] == 3 and ep["seed"] == 2  # seeds 0, 1, 2 = seed_start + i + k * num_episodes


def test_bad_config_is_refused(tmp_path):
    with pytest.raises(ValueError, match="workers"):
        _cfg(tmp_path, workers=0)
    with pytest.raises(ValueError, match="evaluation seeds"):
        _cfg(tmp_path, seed_start=99_999)


@pytest.mark.slow
def test_two_workers_record_successful_full_episodes(tmp_path):
    cfg = _cfg(tmp_path, task="insertion", num_episodes=2, workers=2, episode_len=None, max_retries=1,
               cameras=None)  # fmt: skip
    summary = record_episodes(cfg, progress=False)
    assert summary["saved_successful"] == 2
    from act_iace.data.dataset import build_datasets

    bundle = build_datasets(cfg.out_dir, ["cam_high", "cam_low"], (24, 32), chunk_size=10, val_fraction=0.5,
                            workers=1, cache_dir=tmp_path / "cache")  # fmt: skip
    sample = bundle.train[0]
    assert sample["images"].shape == (2, 3, 24, 32) and sample["action"].shape == (10, 14)
