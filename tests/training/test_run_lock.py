"""One process per run directory: a live owner refuses a second one; a killed owner's lock does not."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from act_iace.training.run_lock import LOCK_FILE, RunLock, RunLockedError

REPO = Path(__file__).resolve().parents[2]
HOLDER = "act_iace.training.run_lock.RunLock"


def test_second_owner_refused_until_the_first_releases(tmp_path):
    with RunLock(tmp_path):
        with pytest.raises(
            RunLockedError, match=rf"{tmp_path}: run directory in use by pid {os.getpid()} on "
        ):
            RunLock(tmp_path).acquire()
    with RunLock(tmp_path):  # released: free again
        pass


def test_a_killed_owner_leaves_a_stale_file_that_does_not_block(tmp_path, lock_holder):
    proc = lock_holder(HOLDER, tmp_path)
    with pytest.raises(RunLockedError, match=f"pid {proc.pid} on"):
        RunLock(tmp_path).acquire()
    proc.kill()
    proc.wait(timeout=30)
    assert f"pid {proc.pid}" in (tmp_path / LOCK_FILE).read_text()  # the file is still there ...
    with RunLock(tmp_path):  # ... and blocks nothing
        pass


def test_train_resume_refused_while_the_run_is_owned(tmp_path, lock_holder):
    from hydra import compose, initialize_config_dir
    from omegaconf import OmegaConf

    from act_iace.config import register_configs

    register_configs()  # the schemas conf/config.yaml extends (train.py registers them itself)
    run = tmp_path / "run"
    run.mkdir()
    with initialize_config_dir(str(REPO / "conf"), version_base="1.3"):
        cfg = compose("config", ["train=smoke", f"task.dataset_dir={tmp_path / 'data'}"])
    saved = OmegaConf.to_yaml(cfg, resolve=True)
    (run / "config.yaml").write_text(saved)  # as a run saves it
    proc = lock_holder(HOLDER, run)
    env = {k: v for k, v in os.environ.items() if k != "HYDRA_FULL_ERROR"}
    env["PYTHONPATH"] = str(REPO)
    res = subprocess.run(
        [sys.executable, "train.py", f"resume={run}"], cwd=REPO, env=env, capture_output=True, text=True,
        timeout=400,
    )  # fmt: skip
    assert res.returncode == 2, res.stderr[-2000:]
    assert res.stderr.count("\n") == 1 and f"run directory in use by pid {proc.pid}" in res.stderr
    # the refused process wrote none of the run's own files (Hydra's .hydra/ and train.log it does write)
    assert not (run / "run.json").exists() and not (run / "checkpoints").exists()
    assert (run / "config.yaml").read_text() == saved
