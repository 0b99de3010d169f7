import json

import pytest

from act_iace.analysis.costs import estimate_train_s, main, run_cost, step_intervals
from act_iace.analysis.runs import find_runs, load_run
from act_iace.user_errors import UserError


def write_metrics(run_dir, times):
    """A training row every 20 steps at the given wall-clock times, and a validation row between."""
    rows = [{"step": 20 * (i + 1), "time": t, "train/loss": 1.0} for i, t in enumerate(times)]
    rows.insert(2, {"step": 40, "time": times[1] + 0.5, "val/l1": 0.1})
    (run_dir / "metrics.jsonl").write_text("".join(json.dumps(r) + "\n" for r in rows))


def write_eval(run_dir, tag, episodes, per_min):
    doc = json.loads((run_dir / "eval" / "eval_results.json").read_text())
    doc.update(episodes=episodes, episodes_per_min=per_min)
    (run_dir / "eval" / f"eval_results_{tag}.json").write_text(json.dumps(doc))


@pytest.fixture
def run(tmp_path, make_run):
    d = make_run(tmp_path, "act", "lift_board", 0, {"grasp": 5, "lift": 3}, kind="sync")
    # 10 s per 20 steps, then a 1000 s pause (a kill and a resume), then 12 s per 20 steps
    write_metrics(d, [0, 10, 20, 30, 40, 1040, 1052, 1064])
    write_eval(d, "chunk25", 50, 25.0)
    write_eval(d, "ensemble", 50, 10.0)
    info = json.loads((d / "run.json").read_text())
    (d / "run.json").write_text(json.dumps({**info, "precision": "fp32", "host": "vm", "step": 140}))
    return d


def test_median_step_time_and_the_pause_is_capped(run):
    intervals = step_intervals(run / "metrics.jsonl")
    assert intervals == [(20, 10), (20, 10), (20, 10), (20, 10), (20, 1000), (20, 12), (20, 12)]
    median, seconds = estimate_train_s(intervals)
    assert median == pytest.approx(0.5)  # 10 s / 20 steps
    assert seconds == pytest.approx(10 * 4 + 30 + 12 * 2)  # the 1000 s gap counts as 3 x 0.5 x 20


def test_recorded_training_time_wins_over_the_estimate(run):
    cost = run_cost(load_run(run))
    assert cost.train_estimated and cost.train_min == pytest.approx(94 / 60)
    assert cost.eval_min == {"chunk25": pytest.approx(2.0), "ensemble": pytest.approx(5.0)}
    info = json.loads((run / "run.json").read_text())
    (run / "run.json").write_text(json.dumps({**info, "train_wall_s": 120.0}))
    cost = run_cost(load_run(run))
    assert not cost.train_estimated and cost.train_min == pytest.approx(2.0)


def test_a_paused_run_from_before_train_paused_s_gets_the_estimate(run):
    info = json.loads((run / "run.json").read_text())
    (run / "run.json").write_text(json.dumps({**info, "train_wall_s": 1094.0}))  # the pause counted
    cost = run_cost(load_run(run))
    assert cost.train_estimated and cost.train_min == pytest.approx(94 / 60)
    (run / "run.json").write_text(json.dumps({**info, "train_wall_s": 1094.0, "train_paused_s": 0.0}))
    cost = run_cost(load_run(run))  # recorded by a trainer that leaves pauses out: what it says holds
    assert not cost.train_estimated and cost.train_min == pytest.approx(1094 / 60)


def test_markdown_has_a_row_per_run_and_the_total(run, tmp_path, capsys):
    assert main([str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "| act/lift_board s0 | — | fp32 | vm | 140 | 0.500 | ~1.6 | 2.0 | 5.0 |" in out
    assert "1 runs: 0.1 h of training and evaluation" in out
    assert main([str(tmp_path), "--format", "json"]) == 0
    assert json.loads(capsys.readouterr().out)[0]["s_per_step"] == pytest.approx(0.5)


def test_no_runs_is_one_line(tmp_path):
    (tmp_path / "empty").mkdir()
    with pytest.raises(UserError, match="no run directories"):
        main([str(tmp_path / "empty")])


def test_a_malformed_metrics_line_names_the_file(run):
    with (run / "metrics.jsonl").open("a") as f:
        f.write("{oops\n")
    with pytest.raises(UserError, match=r"metrics\.jsonl: line 10: not JSON"):
        run_cost(find_runs(run.parent)[0])


@pytest.mark.parametrize(
    "code, resume, label",
    [
        ({"commit": "74cc236" + "0" * 33, "dirty": False}, None, "74cc236"),
        ({"commit": "2b8c3b1" + "0" * 33, "dirty": True}, None, "2b8c3b1+dirty"),
        ({"commit": "74cc236" + "0" * 33, "dirty": False}, {"commit": "3dcf54d" + "0" * 33, "dirty": False},
         "74cc236 / 3dcf54d"),
        ({"commit": "74cc236" + "0" * 33, "dirty": False}, {"commit": "74cc236" + "0" * 33, "dirty": False},
         "74cc236"),
    ],
)  # fmt: skip
def test_the_code_a_run_trained_from_is_its_start_and_resume_commits(
    run, tmp_path, capsys, code, resume, label
):
    info = json.loads((run / "run.json").read_text())
    (run / "run.json").write_text(json.dumps({**info, "code": code, "code_at_resume": resume}))
    assert run_cost(load_run(run)).code == label
    assert main([str(tmp_path)]) == 0
    assert f"| act/lift_board s0 | `{label}` | fp32 |" in capsys.readouterr().out


GRID = """\
hydra:
  sweeper:
    params:
      seed: 0,1
      task: lift_board,open_lid
      model: act,iace_split
"""


def test_by_task_sums_a_task_and_says_what_is_left_of_a_grid(run, tmp_path, make_run, capsys):
    other = make_run(tmp_path, "iace_split", "lift_board", 1, {"grasp": 5, "lift": 4}, kind="sync")
    write_metrics(other, [0, 30, 60, 90, 120, 150, 180, 210])  # 30 s a logged interval: 210 s in all
    write_eval(other, "chunk25", 50, 10.0)
    write_eval(other, "ensemble", 50, 5.0)
    make_run(tmp_path, "act", "lift_board", 7, {"grasp": 1, "lift": 0}, kind="sync")  # not a grid cell
    (tmp_path / "grid.yaml").write_text(GRID)
    assert main([str(tmp_path), "--by-task", "--grid", str(tmp_path / "grid.yaml")]) == 0
    out = capsys.readouterr().out
    # lift_board: 2 timed runs (94 s + 210 s of training) and a third with no metrics; evaluation per run:
    # chunk25 2.0 and 5.0 min, ensemble 5.0 and 10.0 min; 3 runs, 2 of its 4 cells here (act s0, split s1),
    # 2 left at the means: (94 + 210) / 2 s of training, 3.5 + 7.5 min of evaluation
    lift = 94 / 60 + 210 / 60 + 2.0 + 5.0 + 5.0 + 10.0
    left = 2 * ((94 + 210) / 120 + 3.5 + 7.5) / 60
    row = f"| lift_board | 3 | {(94 + 210) / 120:.1f} | 3.5 | 7.5 | {lift / 60:.1f} | 2 | {left:.1f} |"
    assert row in out
    assert "| open_lid | 0 | — | — | — | — | 4 | — |" in out
    assert f"| **total** | 3 |  |  |  | **{lift / 60:.1f}** | 6 | **{left:.1f}** + — |" in out
    assert "open_lid: no cell yet, no estimate." in out


def test_a_grid_without_a_sweep_is_one_line(run, tmp_path):
    (tmp_path / "grid.yaml").write_text("hydra: {}\n")
    with pytest.raises(UserError, match=r"grid\.yaml: not a grid config with hydra\.sweeper\.params"):
        main([str(tmp_path), "--by-task", "--grid", str(tmp_path / "grid.yaml")])
    with pytest.raises(UserError, match="--grid .*: only with --by-task"):
        main([str(tmp_path), "--grid", str(tmp_path / "grid.yaml")])


def _timed_eval(run_dir, tag, mean_ms, steps, wall_s, workers=2):
    path = run_dir / "eval" / f"eval_results_{tag}.json"
    doc = json.loads(path.read_text())
    doc.update(latency_ms={"mean": mean_ms, "n": steps, "p50": mean_ms}, wall_s=wall_s,
               settings={"workers": workers})  # fmt: skip
    path.write_text(json.dumps(doc))


def test_eval_split_says_the_policys_share_of_the_workers_time(tmp_path, make_run, capsys):
    for seed, (chunk_wall, ens_wall) in enumerate([(100.0, 400.0), (140.0, 600.0)]):
        d = make_run(tmp_path, "act", "lift_board", seed, {"grasp": 5, "lift": 3}, kind="sync")
        write_eval(d, "chunk25", 50, 25.0)
        write_eval(d, "ensemble", 50, 10.0)
        _timed_eval(d, "chunk25", 2.0, 5000, chunk_wall)  # 10 s of policy in 2 x 100 s (2 x 140 s)
        _timed_eval(d, "ensemble", 40.0, 5000, ens_wall)  # 200 s of policy in 2 x 400 s (2 x 600 s)
    assert main([str(tmp_path), "--eval-split"]) == 0
    out = capsys.readouterr().out.splitlines()
    assert out[0].endswith("| min a run | control steps a run | policy ms a step | policy share |")
    assert out[2] == "| lift_board | chunk25 | 2 | 2.0 | 5000 | 2.0 | 4% |"  # 20 s of 480 worker-s
    assert out[3] == "| lift_board | ensemble | 2 | 8.3 | 5000 | 40.0 | 20% |"  # 400 of 2000


def test_eval_split_with_nothing_timed_is_one_line(run):
    with pytest.raises(UserError, match="no evaluation recorded latency_ms, wall_s and settings.workers"):
        main([str(run.parents[1]), "--eval-split"])
