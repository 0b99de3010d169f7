"""act_iace.analysis.race: the race.json of experiments/race_lerobot.py as a table."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest
from scipy.stats import binomtest

from act_iace.analysis.race import load_race, paired_p, to_markdown
from act_iace.analysis.stats import wilson_interval
from act_iace.user_errors import UserError


def _eval(outcomes: list[bool]) -> dict:
    wins, n = sum(outcomes), len(outcomes)
    lo, hi = wilson_interval(wins, n)
    return {
        "success": wins,
        "episodes": n,
        "success_pct": round(100 * wins / n, 1),
        "wilson95_pct": [round(100 * lo, 1), round(100 * hi, 1)],
        "seeds": [100000, 100000 + n - 1],
        "inference_ms_per_step_median": 3.25,
        "per_episode_success": outcomes,
    }


def race() -> dict:
    ours = [True] * 8 + [False] * 2
    theirs = [True, False] * 5
    train = {"s_per_step_wall": 0.5, "train_flops_per_step": 51.7e9, "params": 10.27e6, "peak_rss_mb": 3072.0}
    train_ours = {**train, "query_flops": 1.92e9}  # LeRobot's side without it: a race.json from before it
    return {
        "ours": {
            "train": {**train_ours, "gflop_per_s": 103.4},
            "eval": {"chunk25": _eval(ours), "ensemble": _eval(ours)},
        },
        "lerobot": {
            "train": {**train, "s_per_step_wall": 1.0, "gflop_per_s": 51.7},
            "eval": {"chunk25": _eval(theirs), "ensemble": _eval(theirs)},
        },
        "speed_ratio_wall": 2.0,
        "setup": {
            "task": "transfer_cube",
            "demos": 50,
            "dataset_fps": 25,
            "cameras": ["cam_high"],
            "image_size": [72, 96],
            "train_steps": 3400,
            "cpu": "AMD EPYC (family 25, model 1)",
            "cores": 2,
            "torch": "2.10.0",
            "lerobot": "0.4.4",
        },
    }


def test_the_table_holds_each_side_and_the_pairing():
    text = to_markdown(race())
    rows = [ln for ln in text.splitlines() if ln.startswith("| `act`") or ln.startswith("| LeRobot")]
    assert len(rows) == 2
    assert "80.0 [49.0, 94.3]" in rows[0] and "50.0 [23.7, 76.3]" in rows[1]  # Wilson of 8/10, 5/10
    assert rows[0].endswith("| 0.500 | 51.7 | 103.4 | 10.27 | 3.00 | 3.2 | 1.92 |")
    assert rows[1].endswith("| 3.2 | — |")  # no query FLOPs counted
    assert "seeds 100000-100009" in text and "2.00x as fast" in text and "the median ms" in text
    # ours solved 4 episodes LeRobot's did not (1, 3, 5, 7) and LeRobot's 1 ours did not (8)
    b, c, p = paired_p(race()["ours"]["eval"]["chunk25"], race()["lerobot"]["eval"]["chunk25"])
    assert (b, c) == (4, 1) and p == pytest.approx(binomtest(1, 5, 0.5).pvalue)
    assert f"b = 4, c = 1, p = {p:.3g}" in text


def test_without_per_episode_outcomes_there_is_no_pairing():
    r = race()
    del r["lerobot"]["eval"]["chunk25"]["per_episode_success"]
    assert paired_p(r["ours"]["eval"]["chunk25"], r["lerobot"]["eval"]["chunk25"]) is None
    assert "McNemar" not in to_markdown(r)


def test_bad_input_is_one_line(tmp_path: Path):
    with pytest.raises(UserError, match="not found"):
        load_race(tmp_path / "race.json")
    (tmp_path / "race.json").write_text(json.dumps({"ours": {}}))
    with pytest.raises(UserError, match=r"missing keys \['lerobot', 'setup'\]"):
        load_race(tmp_path / "race.json")
    res = subprocess.run(
        [sys.executable, "-m", "act_iace.analysis.race", str(tmp_path / "race.json")],
        capture_output=True,
        text=True,
    )
    assert res.returncode == 2 and res.stderr.count("\n") == 1 and "missing keys" in res.stderr
