"""act_iace.analysis.length: success against training length from a grid's last checkpoints and snapshots."""

from __future__ import annotations

import json

import pytest

from act_iace.analysis.length import main
from act_iace.user_errors import UserError

EPISODES = 10
EXECUTION = {"chunk25": {"mode": "chunk", "chunk_steps": 25}, "ensemble": {"mode": "ensemble", "k": 0.01}}


def write_eval(path, model, seed, checkpoint, wins, mode="chunk25", weights="raw"):
    """An eval_results file whose first `wins` evaluation seeds succeeded."""
    success = [1] * wins + [0] * (EPISODES - wins)
    doc = {"model": model, "task": "handover_can", "kind": "async", "seed": seed,
           "checkpoint": checkpoint, "episodes": EPISODES, "stages": ["grasp", "place"],
           "stage_successes": {"grasp": wins, "place": wins},
           "successes": wins, "eval_seeds": list(range(100000, 100000 + EPISODES)),
           "per_episode_success": success, "execution": EXECUTION[mode], "weights": weights}  # fmt: skip
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(doc))


def write_run(root, model, seed, schedule, last, snapshots=(), ema=None, task="handover_can"):
    """A run trained to `schedule` steps: `last` wins at its end, (checkpoint, wins) snapshots, an EMA."""
    d = root / f"{model}_{task}_s{seed}"
    d.mkdir(parents=True)
    run = {"model": model, "task": task, "seed": seed, "status": "complete", "step": schedule,
           "total_steps": schedule}  # fmt: skip
    (d / "run.json").write_text(json.dumps(run))
    write_eval(d / "eval" / "eval_results_chunk25.json", model, seed, "last", last)
    for checkpoint, wins in snapshots:
        write_eval(
            d / "eval" / "snapshots" / checkpoint / "eval_results_chunk25.json", model, seed, checkpoint, wins
        )
    if ema is not None:
        write_eval(d / "eval" / "eval_results_chunk25_ema.json", model, seed, "last", ema, weights="ema")
    return d


@pytest.fixture
def grids(tmp_path):
    long, short = tmp_path / "length", tmp_path / "table"
    for seed, (act, split) in enumerate([(2, 6), (8, 7), (5, 8)]):  # wins at 4x: act 2, 8, 5; split 6, 7, 8
        write_run(long, "act", seed, 13600, act, [("step_003400", 1), ("step_006800", act - 1)], ema=act)
        write_run(long, "iace_split", seed, 13600, split, [("step_003400", 3), ("step_006800", split)])
        write_run(short, "act", seed, 3400, [1, 9, 4][seed])  # the 1x cells
        write_run(short, "iace_split", seed, 3400, 5)
    write_run(short, "noiace_split", 0, 3400, 5)  # another model: not in --models
    return long, short


def test_the_lengths_are_step_over_schedule_and_seeds_sit_beside_the_mean(grids, capsys):
    long, short = grids
    assert main([str(long), str(short)]) == 0
    out = capsys.readouterr().out
    assert "| model | weights | 3400 / 3400 | 3400 / 13600 | 6800 / 13600 | 13600 / 13600 |" in out
    assert (
        "| `act` | raw | 46.7 (10, 90, 40) | 10.0 (10, 10, 10) | 40.0 (10, 70, 40) | 50.0 (20, 80, 50) |"
        in out
    )
    assert "| `act` | ema | — | — | — | 50.0 (20, 80, 50) |" in out
    assert "noiace_split" not in out


def test_the_spread_is_the_seed_variance_over_the_binomial_one(grids, capsys):
    long, short = grids
    assert main([str(long), str(short), "--format", "json"]) == 0
    rep = json.loads(capsys.readouterr().out)
    cell = next(
        c for c in rep["cells"] if (c["model"], c["weights"], c["length"]) == ("act", "raw", "13600 / 13600")
    )
    rates = [0.2, 0.8, 0.5]
    mean = sum(rates) / 3
    var = sum((r - mean) ** 2 for r in rates) / 2
    assert cell["ratio"] == pytest.approx(var / (mean * (1 - mean) / EPISODES))
    same = next(c for c in rep["cells"] if (c["model"], c["length"]) == ("act", "3400 / 13600"))
    assert same["ratio"] == pytest.approx(0.0, abs=1e-12) and same["chi2_p"] == pytest.approx(
        1.0
    )  # every seed the same: no spread at all


def test_the_comparison_has_a_unit_per_training_seed(grids, capsys):
    long, short = grids
    assert main([str(long), str(short), "--format", "json"]) == 0
    rep = json.loads(capsys.readouterr().out)
    c = next(c for c in rep["comparisons"] if (c["weights"], c["length"]) == ("raw", "13600 / 13600"))
    assert c["seeds"] == [0, 1, 2] and c["diffs"] == pytest.approx([0.4, -0.1, 0.3])
    assert c["mean"] == pytest.approx(0.2) and c["p"] == pytest.approx(0.5)  # 2 of 8 sign patterns as far
    assert c["lo"] < 0.2 < c["hi"]
    assert not any(c["weights"] == "ema" for c in rep["comparisons"])  # iace_split has no EMA results


def test_a_point_in_two_sources_keeps_the_first_and_says_if_they_differ(grids, tmp_path, capsys):
    long, short = grids
    other = tmp_path / "again"
    write_run(other, "act", 0, 3400, 7)  # act s0 at 1x again, with another outcome
    assert main([str(short), str(other), "--format", "json"]) == 0
    captured = capsys.readouterr()
    assert (
        "act s0 chunk25 raw at 3400 / 3400: in two sources, 1 vs 7 successes; the first kept" in captured.err
    )
    cell = next(c for c in json.loads(captured.out)["cells"] if c["model"] == "act")
    assert cell["rates"][0] == pytest.approx(0.1)


def test_the_figure_is_written(grids, tmp_path):
    long, short = grids
    assert main([str(long), str(short), "--figure", str(tmp_path / "fig" / "length.png")]) == 0
    assert (tmp_path / "fig" / "length.png").stat().st_size > 1000


def test_a_snapshot_kept_under_another_name_is_refused(grids, capsys):
    long, _ = grids
    path = long / "act_handover_can_s0" / "eval" / "snapshots" / "step_003400" / "eval_results_chunk25.json"
    write_eval(path, "act", 0, "step_006800", 1)
    assert main([str(long)]) == 0
    assert "checkpoint 'step_006800', but it is kept as step_003400" in capsys.readouterr().err


def test_nothing_to_show_is_one_line(tmp_path):
    (tmp_path / "empty").mkdir()
    with pytest.raises(UserError, match="no evaluated handover_can runs of act, iace_split"):
        main([str(tmp_path / "empty")])
    with pytest.raises(UserError, match="not a directory"):
        main([str(tmp_path / "nope")])
