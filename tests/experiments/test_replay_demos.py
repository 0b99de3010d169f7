"""experiments/replay_demos.py on a real recorded demonstration (record.py, MuJoCo physics)."""

import json
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


def _run(*args, cwd):
    return subprocess.run([sys.executable, *args], cwd=cwd, capture_output=True, text=True, timeout=600)


@pytest.mark.slow  # records a demo, then replays it twice in MuJoCo
def test_a_recorded_demo_replays_at_both_rates(tmp_path):
    data = tmp_path / "data"
    r = _run(str(ROOT / "record.py"), "task=transfer_cube", "num_episodes=1", f"out_dir={data}",
             "render_size=[24,32]", "cameras=[cam_high]", "workers=1", cwd=ROOT)  # fmt: skip
    assert r.returncode == 0, r.stderr[-2000:]
    out = tmp_path / "replay.json"
    r = _run(str(ROOT / "experiments" / "replay_demos.py"), str(data), "--json", str(out), cwd=tmp_path)
    assert r.returncode == 0, r.stderr[-2000:]
    doc = json.loads(out.read_text())
    assert doc["episodes"] == 1 and set(doc["rates"]) == {"50", "25"}
    assert doc["rates"]["50"]["successes"] == 1 and doc["rates"]["50"]["failed"] == []
    assert doc["rates"]["25"]["stage_counts"]["touch"] == 1
    # an episode written by something other than record.py (no seed attribute) cannot be replayed
    import shutil

    import h5py

    other = tmp_path / "other"
    other.mkdir()
    shutil.copy(data / "episode_0.hdf5", other / "episode_0.hdf5")
    with h5py.File(other / "episode_0.hdf5", "r+") as f:
        del f.attrs["seed"]
    r = _run(str(ROOT / "experiments" / "replay_demos.py"), str(other), cwd=tmp_path)
    assert r.returncode == 2
    assert r.stderr.strip().endswith(
        "episode_0.hdf5: attrs: no task/seed (not written by record.py); cannot replay"
    )
