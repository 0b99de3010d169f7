"""`python -m act_iace.data inspect|validate` as a user runs it (subprocess)."""

from __future__ import annotations

import json
import subprocess
import sys

import h5py
import numpy as np


def _run(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "act_iace.data", *args], capture_output=True, text=True, timeout=60
    )


def test_inspect_and_validate_directory(episode_dir, tmp_path, files):
    with h5py.File(episode_dir / "episode_0.hdf5", "r+") as f:
        f.attrs["fps"] = 50
        f.attrs["success"] = True
    res = _run("inspect", str(episode_dir), "--json")
    assert res.returncode == 0, res.stderr
    s = json.loads(res.stdout)
    assert s["episodes"] == 5 and s["steps"] == 63 and (s["length_min"], s["length_max"]) == (12, 14)
    assert s["cameras"] == sorted(files.REAL_CAMS)
    assert "cam_high:24x32" in s["resolutions"] and s["compress"] == [False]
    assert (s["successes"], s["success_known"]) == (1, 1)
    assert s["action_max"][0] == 13.0  # action[t, 0] == t; longest episode has 14 steps
    text = _run("inspect", str(episode_dir / "episode_0.hdf5"))
    assert text.returncode == 0 and "1 episode(s), 12 steps" in text.stdout and "fps: 50" in text.stdout
    ok = _run("validate", str(episode_dir))
    assert ok.returncode == 0 and ok.stdout.startswith("ok: ") and "5 episode(s)" in ok.stdout


def test_validate_bad_directory_exits_2(tmp_path, files):
    for i in range(3):
        files.compressed(tmp_path / f"episode_{i}.hdf5", seed=i)
    with h5py.File(tmp_path / "episode_2.hdf5", "r+") as f:
        ds = f["/observations/images/cam_low"]
        ds[9] = np.full(ds.shape[1], 7, np.uint8)
    res = _run("validate", str(tmp_path))
    assert res.returncode == 2 and res.stdout == ""
    line = res.stderr.strip()
    assert (
        line
        == f"{tmp_path / 'episode_2.hdf5'}: /observations/images/cam_low: frame 9 does not decode as JPEG"
    )
    assert _run("inspect", str(tmp_path)).returncode == 0  # inspect reads metadata only


def test_validate_missing_camera_and_empty_dir(tmp_path, files):
    files.act_sim(tmp_path / "episode_0.hdf5")
    res = _run("validate", str(tmp_path), "--cameras", "cam_high")
    assert res.returncode == 2
    assert (
        "episode_0.hdf5: /observations/images/cam_high: camera not in file (cameras present: top)"
        in res.stderr
    )
    empty = tmp_path / "empty"
    empty.mkdir()
    res = _run("validate", str(empty))
    assert res.returncode == 2 and res.stderr.strip().startswith(f"{empty}: /: no episode_<N>.hdf5 files")
