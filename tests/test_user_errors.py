"""One-line user errors at the entry points (act_iace.user_errors), in process and through real scripts."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest
from hydra.errors import MissingConfigException

from act_iace.data.errors import EpisodeFormatError
from act_iace.user_errors import UserError, config_values, run_main, user_message

REPO = Path(__file__).resolve().parents[1]


@pytest.fixture
def clean_env(monkeypatch):
    monkeypatch.delenv("HYDRA_FULL_ERROR", raising=False)
    monkeypatch.delenv("ACT_IACE_SET_HYDRA_FULL_ERROR", raising=False)


def _raiser(err: BaseException):
    def main():
        raise err

    return main


def test_user_error_is_one_line_and_exit_2(clean_env, capsys):
    with pytest.raises(SystemExit) as exit_:
        bad = EpisodeFormatError("d/episode_0.hdf5", "/action", "NaN\nat row 3")
        run_main(_raiser(bad), "x.py", ["x.py"])
    assert exit_.value.code == 2
    err = capsys.readouterr().err
    assert err == "x.py: error: d/episode_0.hdf5: /action: NaN at row 3\n"


def test_bug_keeps_its_traceback(clean_env):
    with pytest.raises(ZeroDivisionError):
        run_main(_raiser(ZeroDivisionError("a bug")), "x.py", ["x.py"])


@pytest.mark.parametrize("how", ["flag", "env"])
def test_debug_shows_user_errors_as_exceptions(clean_env, monkeypatch, how):
    argv = ["x.py", "a=1"]
    if how == "flag":
        argv.append("--debug")
    else:
        monkeypatch.setenv("HYDRA_FULL_ERROR", "1")
    with pytest.raises(UserError):
        run_main(_raiser(UserError("missing data")), "x.py", argv)
    assert argv == ["x.py", "a=1"]  # --debug is not passed on to Hydra / argparse


def test_our_own_hydra_full_error_is_not_the_users(clean_env, monkeypatch, capsys):
    monkeypatch.setenv("HYDRA_FULL_ERROR", "1")
    monkeypatch.setenv("ACT_IACE_SET_HYDRA_FULL_ERROR", "1")  # as a grid parent leaves it for its children
    with pytest.raises(SystemExit):
        run_main(_raiser(FileNotFoundError("run/config.yaml: missing")), "eval.py", ["eval.py"])
    assert capsys.readouterr().err == "eval.py: error: run/config.yaml: missing\n"


def test_hydra_unknown_option_lists_the_valid_names():
    err = MissingConfigException(
        "In 'config': Could not find 'model/nope'\n\nAvailable options in 'model':\n\tact\n\tiace_split\n",
        missing_cfg_file="model/nope",
    )
    assert user_message(err) == (
        "In 'config': Could not find 'model/nope'; available options in 'model': act, iace_split"
    )
    assert user_message(RuntimeError("x")) is None and user_message(KeyError("k")) is None


def test_config_values_turns_bad_values_into_user_errors():
    with pytest.raises(UserError, match=r"^config: workers: must be >= 1, got 0$"):
        with config_values():
            raise ValueError("workers: must be >= 1, got 0")
    with pytest.raises(UserError, match=r"^config: unexpected keyword 'x'$"):
        with config_values():
            raise TypeError("unexpected keyword 'x'")


def _script(*args: str) -> subprocess.CompletedProcess:
    ours = ("HYDRA_FULL_ERROR", "ACT_IACE_SET_HYDRA_FULL_ERROR")
    env = {k: v for k, v in os.environ.items() if k not in ours}
    env["PYTHONPATH"] = str(REPO)
    cmd = [sys.executable, *args]
    return subprocess.run(cmd, cwd=REPO, env=env, capture_output=True, text=True, timeout=400)


def test_train_without_data_names_the_record_command(tmp_path):
    data = tmp_path / "nothing_here"
    res = _script("train.py", "train=smoke", f"task.dataset_dir={data}", f"hydra.run.dir={tmp_path / 'run'}")
    assert res.returncode == 2, res.stderr
    assert res.stderr.count("\n") == 1 and "Traceback" not in res.stderr
    assert f"python record.py task=transfer_cube out_dir={data}" in res.stderr


def test_unknown_group_option_and_debug_traceback():
    res = _script("record.py", "task=nope")
    assert res.returncode == 2 and res.stderr.count("\n") == 1, res.stderr
    assert "available options in 'task':" in res.stderr and "fold_towel" in res.stderr
    res = _script("record.py", "task=nope", "--debug")
    assert res.returncode == 1 and "Traceback" in res.stderr and "MissingConfigException" in res.stderr


def test_eval_of_a_missing_run_and_table_of_nothing(tmp_path):
    res = _script("eval.py", f"run_dir={tmp_path / 'nope'}")
    assert res.returncode == 2 and res.stderr.count("\n") == 1, res.stderr
    assert res.stderr.startswith(f"eval.py: error: {tmp_path / 'nope'}") and "missing" in res.stderr
    res = _script("-m", "act_iace.analysis.table", str(tmp_path))
    assert res.returncode == 2 and res.stdout == "", res.stdout
    assert res.stderr.strip().endswith("no evaluated runs (no eval/eval_results.json below it)")
