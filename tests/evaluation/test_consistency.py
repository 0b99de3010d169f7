import json
import subprocess
import sys

import numpy as np
import pytest

from act_iace.evaluation import consistency


def _chunks(drift: float, steps: int = 60, size: int = 50, dims: int = 3) -> np.ndarray:
    """chunks[s, j]: the prediction made at step s for step s + j, a smooth path plus drift * s."""
    t = np.arange(steps)[:, None] + np.arange(size)[None, :]
    path = np.sin(0.1 * t)[..., None] * np.arange(1, dims + 1)
    return path + drift * np.arange(steps)[:, None, None]


def test_predictions_that_agree_have_no_gap_spread_or_staleness():
    m = consistency.chunk_consistency(_chunks(0.0), k=0.01, steps=slice(None))
    assert set(m) == {"ens_gap", "spread", *[f"stale@{a}" for a in consistency.AGES]}
    assert all(abs(v) < 1e-9 for v in m.values()), m


def test_staleness_is_the_drift_between_query_times():
    m = consistency.chunk_consistency(_chunks(0.02), k=0.01, steps=slice(None))
    for a in consistency.AGES:
        assert m[f"stale@{a}"] == pytest.approx(0.02 * a)
    assert m["ens_gap"] > 0 and m["spread"] > 0
    early = consistency.chunk_consistency(_chunks(0.02), k=0.01, steps=slice(0, 10))
    assert "stale@25" not in early and early["stale@5"] == pytest.approx(0.1)


def test_cli_runs_chunked_episodes_in_the_task_env(policy_run, capsys):
    ck = policy_run / "checkpoints" / "last"
    argv = [str(ck), "--episodes", "1", "--early", "10", "--chunk-steps", "4", "--format", "json"]
    assert consistency.main(argv) == 0  # the tiny policy's chunks are 4 long: played whole
    out = json.loads(capsys.readouterr().out)
    row = out["rows"][str(ck)]
    assert out["seeds"] == [100000, 100000] and row["episodes"] == 1
    assert set(row["early"]) == {"ens_gap", "spread", "stale@1"}  # the tiny policy's chunks are 4 long
    assert row["all"]["stale@1"] > 0  # an untrained policy still reacts to what it sees


@pytest.mark.parametrize(
    "args, message",
    [(["{ck}", "--episodes", "0"], "--episodes: must be >= 1"), (["{tmp}"], "not a checkpoint directory"),
     (["{ck}"], "execution: chunk_steps: 25 is longer than the model's chunk_size 4")],
)  # fmt: skip
def test_bad_input_is_one_line_and_exit_2(policy_run, tmp_path, args, message):
    argv = [a.format(ck=policy_run / "checkpoints" / "last", tmp=tmp_path) for a in args]
    p = subprocess.run([sys.executable, "-m", "act_iace.evaluation.consistency", *argv],
                       capture_output=True, text=True)  # fmt: skip
    assert p.returncode == 2
    assert message in p.stderr and len(p.stderr.strip().splitlines()) == 1, p.stderr
