import json

import pytest

from act_iace.analysis.runs import find_runs, load_run
from act_iace.analysis.stats import wilson_interval
from act_iace.analysis.table import MISSING, SUCCESS, build_table, main, to_csv, to_latex, to_markdown
from act_iace.user_errors import UserError

FT = ("fold", "pick", "place")


@pytest.fixture
def outputs(tmp_path, make_run):
    write_run = make_run
    # iace_split on fold_towel, seeds 0 and 1 with different episode counts
    write_run(tmp_path, "iace_split", "fold_towel", 0, {"fold": 24, "pick": 23, "place": 22})
    write_run(tmp_path, "iace_split", "fold_towel", 1, {"fold": 10, "pick": 8, "place": 5}, episodes=10)
    write_run(tmp_path, "act", "fold_towel", 0, {"fold": 25, "pick": 23, "place": 22})
    write_run(tmp_path, "act", "lift_board", 0, {"grasp": 20, "lift": 0}, kind="sync")
    write_run(
        tmp_path, "act", "transfer_cube", 0, {"lifted": 9, "transferred": 4}, episodes=10, kind="anchor"
    )
    write_run(tmp_path, "noiace_split", "fold_towel", 0, None, status="failed")  # no results
    write_run(tmp_path, "iace_single", "handover_can", 2, {"grasp": 3, "handover": 2, "place": 1}, episodes=4)
    return tmp_path


def test_cells_mean_interval_and_missing(outputs):
    t = build_table(find_runs(outputs))
    assert t.models == ["act", "iace_single", "iace_split", "noiace_single", "noiace_split"]
    assert [x.task for x in t.tasks] == ["fold_towel", "handover_can", "lift_board", "transfer_cube"]
    assert [x.kind for x in t.tasks] == ["async", "async", "sync", "anchor"]
    c = t.cell("iace_split", "fold_towel", "place")
    # mean of 22/25 = 0.88 and 5/10 = 0.5 is 0.69; interval from pooled 27/35
    assert c.mean == pytest.approx(0.69)
    assert (c.successes, c.episodes, c.seeds) == (27, 35, 2)
    assert (c.lo, c.hi) == pytest.approx(wilson_interval(27, 35))
    assert t.cell("act", "lift_board", "lift").mean == 0.0  # a real zero stays a zero ...
    assert t.cell("noiace_split", "fold_towel", "place") is None  # ... and a failed run is missing
    assert t.cell("iace_split", "lift_board", "grasp") is None
    assert any("status 'failed'" in p for p in t.problems)
    assert t.episodes == [4, 10, 25] and t.seeds == [0, 1, 2]


def test_markdown_shows_missing_not_zero(outputs):
    md = to_markdown(build_table(find_runs(outputs)))
    lines = md.splitlines()
    row = next(x for x in lines if x.startswith("| noiace_split |") and "fold_towel" not in x)
    assert MISSING in row and "0.0" not in row
    act_sync = [x for x in lines if x.startswith("| act |")][1]  # second block = sync
    assert "0.0 [0.0, 13.3]" in act_sync  # 0/25 -> Wilson upper 3.84/(25+3.84) = 13.3%
    assert "69.0 [" in md
    assert md.index("Asynchronous") < md.index("Synchronous") < md.index("Anchor")
    assert "2 training seed" not in md and "3 training seed(s)" in md and "4-25 evaluation episodes" in md


def test_latex_and_csv(outputs):
    t = build_table(find_runs(outputs))
    tex = to_latex(t)
    assert r"fold\_towel" in tex and "69.0" in tex and "--" in tex and tex.count(r"\begin{tabular}") == 3
    rows = to_csv(t).splitlines()
    assert rows[0].startswith("kind,task,stage,model,mean_pct")
    assert "async,fold_towel,place,iace_split,69.00," in "\n".join(rows)
    assert "async,fold_towel,place,noiace_split,,,,,," in rows


def test_success_column_only_when_it_differs_from_last_stage(tmp_path, make_run):
    write_run = make_run
    write_run(tmp_path, "act", "fold_towel", 0, {"fold": 5, "pick": 4, "place": 3}, episodes=5)
    assert [c.columns for c in build_table(find_runs(tmp_path)).tasks] == [list(FT)]
    write_run(tmp_path, "act", "fold_towel", 1, {"fold": 5, "pick": 4, "place": 3}, episodes=5, successes=2)
    t = build_table(find_runs(tmp_path))
    assert t.tasks[0].columns == [*FT, SUCCESS]
    assert t.cell("act", "fold_towel", SUCCESS).mean == pytest.approx((3 / 5 + 2 / 5) / 2)


def test_duplicates_and_stage_mismatch_are_excluded_and_reported(tmp_path, make_run):
    write_run = make_run
    write_run(tmp_path, "act", "fold_towel", 0, {"fold": 5, "pick": 4, "place": 3}, name="a")
    write_run(tmp_path, "act", "fold_towel", 0, {"fold": 5, "pick": 4, "place": 3}, name="b")
    write_run(tmp_path, "act", "fold_towel", 1, {"fold": 5, "pick": 4, "place": 3})
    write_run(tmp_path, "iace_split", "fold_towel", 0, {"fold": 5, "place": 3})
    t = build_table(find_runs(tmp_path))
    assert t.cell("act", "fold_towel", "fold").seeds == 1
    assert t.cell("iace_split", "fold_towel", "fold") is None
    assert any("2 evaluated runs" in p for p in t.problems)
    assert any("differ from" in p for p in t.problems)


def test_loader_reports_broken_files(tmp_path, make_run):
    write_run = make_run
    d = write_run(tmp_path, "act", "fold_towel", 0, {"fold": 5, "pick": 4, "place": 3}, episodes=5)
    (d / "eval" / "eval_results.json").write_text("{not json")
    rec = load_run(d)
    assert rec.result is None and "unreadable JSON" in rec.problems[0]
    bad = {"model": "act", "task": "fold_towel", "seed": 0, "episodes": 5, "stages": ["fold"],
           "stage_successes": {"fold": 7}, "successes": 0}  # fmt: skip
    (d / "eval" / "eval_results.json").write_text(json.dumps(bad))
    rec = load_run(d)
    assert rec.result is None and "fold: expected an integer count in [0, 5]" in rec.problems[0]
    bad.update(stage_successes={"fold": 1}, model="iace_split")
    (d / "eval" / "eval_results.json").write_text(json.dumps(bad))
    rec = load_run(d)
    assert rec.result is None and "disagrees with run.json" in rec.problems[0]
    (d / "run.json").unlink()
    assert "run.json: missing" in load_run(d).problems[0]
    (d / "policy.json").write_text("{}")  # a checkpoint directory evaluated on its own: no run.json is fine
    assert not load_run(d).problems


def test_cli_writes_each_format(outputs, tmp_path, capsys):
    for fmt in ("md", "latex", "csv"):
        out = tmp_path / f"table.{fmt}"
        assert main([str(outputs), "--format", fmt, "--out", str(out)]) == 0
        assert "fold" in out.read_text()
    assert main([str(outputs)]) == 0
    captured = capsys.readouterr()
    assert "| iace_split |" in captured.out and "status 'failed'" in captured.err
    with pytest.raises(UserError, match="nope: not a directory"):
        main([str(tmp_path / "nope")])
    with pytest.raises(UserError, match="no evaluated runs"):
        main([str(outputs), "--mode", "chunk7"])
    with pytest.raises(UserError, match="--mode: 'a/b' is not a mode tag"):
        main([str(outputs), "--mode", "a/b"])
    with pytest.raises(UserError, match="--train-seeds '': no seed named"):
        main([str(outputs), "--train-seeds", ""])


def test_train_seeds_keep_only_those_runs(outputs, tmp_path, capsys):
    assert main([str(outputs), "--format", "csv", "--train-seeds", "1"]) == 0
    rows = [r.split(",") for r in capsys.readouterr().out.strip().splitlines()[1:]]
    filled = {(r[1], r[2], r[3]): (r[7], r[8], r[9]) for r in rows if r[4]}
    # only iace_split has a seed-1 run (5/10 placed); every other cell is missing, no other task is left
    assert filled == {("fold_towel", s, "iace_split"): (k, "10", "1") for s, k in
                      (("fold", "10"), ("pick", "8"), ("place", "5"))}  # fmt: skip
    assert {r[1] for r in rows} == {"fold_towel"}


def test_evaluated_unfinished_run_is_used_and_flagged(tmp_path, make_run):
    make_run(
        tmp_path, "act", "lift_board", 0, {"grasp": 2, "lift": 1}, episodes=4, kind="sync", status="failed"
    )
    make_run(tmp_path, "act", "lift_board", 1, None, status="complete")
    t = build_table(find_runs(tmp_path))
    assert t.cell("act", "lift_board", "lift").mean == 0.25
    assert any("evaluated although run.json status is 'failed'" in p for p in t.problems)
    assert any("status 'complete', not evaluated" in p for p in t.problems)


def _add_mode(run, tag: str, successes: int, execution: dict) -> None:
    """A second execution mode's results beside a run's primary eval_results.json."""
    doc = json.loads((run / "eval" / "eval_results.json").read_text())
    doc.update(successes=successes, execution=execution)
    doc["stage_successes"][doc["stages"][-1]] = successes
    (run / "eval" / f"eval_results_{tag}.json").write_text(json.dumps(doc))


def test_mode_reads_that_modes_results_and_says_so(tmp_path, make_run, capsys):
    a = make_run(tmp_path, "act", "lift_board", 0, {"grasp": 20, "lift": 10}, kind="sync")
    _add_mode(a, "chunk25", 20, {"mode": "chunk", "chunk_steps": 25})
    make_run(tmp_path, "iace_split", "lift_board", 0, {"grasp": 20, "lift": 5}, kind="sync")  # no chunk25
    primary = build_table(find_runs(tmp_path))
    assert primary.cell("act", "lift_board", "lift").mean == 0.4
    assert "temporal ensembling (k=0.01), from eval_results.json" in primary.caption()
    chunked = build_table(find_runs(tmp_path, mode="chunk25"), mode="chunk25")
    assert chunked.cell("act", "lift_board", "lift").mean == 0.8
    assert chunked.cell("iace_split", "lift_board", "lift") is None  # missing, not its other mode's number
    assert "chunked, a new chunk every 25 steps, from eval_results_chunk25.json" in chunked.caption()
    assert main([str(tmp_path), "--mode", "chunk25"]) == 0
    out = capsys.readouterr()
    row = next(x for x in out.out.splitlines() if x.startswith("| iace_split |"))
    assert MISSING in row and "20.0" not in row and "no eval/eval_results_chunk25.json" in out.err


def test_labelled_directory_is_a_variant_row(tmp_path, make_run, capsys):
    make_run(tmp_path / "cpu", "iace_split", "lift_board", 0, {"grasp": 20, "lift": 10}, kind="sync")
    make_run(tmp_path / "cpu", "act", "lift_board", 0, {"grasp": 20, "lift": 5}, kind="sync")
    make_run(tmp_path / "cap", "iace_split", "lift_board", 0, {"grasp": 20, "lift": 15}, kind="sync")
    assert main([str(tmp_path / "cpu"), f"capmatch={tmp_path / 'cap'}"]) == 0
    rows = [x.split(" |")[0] for x in capsys.readouterr().out.splitlines() if x.startswith("| ")][1:]
    assert rows[:3] == ["| act", "| iace_single", "| iace_split"] and rows[3] == "| iace_split[capmatch]"
    assert main([str(tmp_path / "cpu"), str(tmp_path / "cap")]) == 0  # unlabelled: the same cell twice
    assert "2 evaluated runs" in capsys.readouterr().err


def test_caption_names_the_training_precision_and_which_runs_differ(tmp_path, make_run):
    runs = [("act", 0, "bf16"), ("iace_single", 0, "bf16"), ("iace_split", 0, "bf16"), ("act", 1, "fp32")]
    for model, seed, precision in runs:
        d = make_run(tmp_path, model, "lift_board", seed, {"grasp": 5, "lift": 3}, kind="sync")
        run = json.loads((d / "run.json").read_text())
        (d / "run.json").write_text(json.dumps({**run, "precision": precision}))
    caption = build_table(find_runs(tmp_path)).caption()
    assert "; trained in bf16 (3 runs), fp32 (act/lift_board s1)." in caption
    same = build_table([r for r in find_runs(tmp_path) if r.run["precision"] == "bf16"]).caption()
    assert "; trained in bf16." in same and "fp32" not in same


def test_caption_is_silent_about_precision_when_no_run_records_it(outputs):
    assert "trained in" not in build_table(find_runs(outputs)).caption()


def _two_modes(tmp_path, make_run):
    """act on lift_board with seeds 0 and 1, iace_split with seed 0 only; both modes for each run."""
    for model, seed, chunked, ensembled in (("act", 0, 20, 10), ("act", 1, 10, 5), ("iace_split", 0, 15, 25)):
        d = make_run(tmp_path, model, "lift_board", seed, {"grasp": 25, "lift": 0}, kind="sync")
        _add_mode(d, "chunk25", chunked, {"mode": "chunk", "chunk_steps": 25})
        _add_mode(d, "ensemble", ensembled, {"mode": "ensemble", "k": 0.01})
    make_run(tmp_path, "act", "transfer_cube", 0, {"lifted": 9, "transferred": 4}, episodes=10, kind="anchor")


def test_summary_puts_the_modes_side_by_side_with_each_tasks_overall_success(tmp_path, make_run, capsys):
    _two_modes(tmp_path, make_run)
    assert main([str(tmp_path), "--summary", "chunk25,ensemble"]) == 0
    out = capsys.readouterr()
    lines = out.out.splitlines()
    assert lines[0] == "| model | lift_board (sync), chunked (25) | lift_board (sync), ensembled |"
    act = next(x for x in lines if x.startswith("| `act` |")).split(" | ")
    # seeds 0 and 1 chunked: 20/25 and 10/25 -> mean 60%, Wilson on 30/50; ensembled 10/25, 5/25 -> 30%
    lo, hi = wilson_interval(30, 50)
    assert act[1] == f"60.0 [{100 * lo:.1f}, {100 * hi:.1f}]" and act[2].startswith("30.0 [")
    split = next(x for x in lines if x.startswith("| `iace_split` |"))
    assert "60.0 [" in split and "100.0 [" in split and split.count("(1 seed)") == 2  # fewer seeds: said
    assert next(x for x in lines if x.startswith("| `noiace_split` |")).count(MISSING) == 2
    assert "grasp" not in out.out and "transfer_cube" not in lines[0]  # only the last stage; no mode -> none
    assert "eval_results_chunk25.json" in out.out and "temporal ensembling (k=0.01)" in out.out
    assert "no eval/eval_results_chunk25.json" in out.err  # transfer_cube's run has only the primary file


def test_summary_adds_capacity_and_refuses_bad_options(tmp_path, make_run, capsys):
    _two_modes(tmp_path, make_run)
    cap = tmp_path / "capacity.json"
    rows = [{"name": "act", "params": {"total": 10_270_000}, "train_flops_per_step": 163.7e9}]
    cap.write_text(json.dumps({"benchmark": "capacity", "profile": "cpu", "rows": rows}))
    assert main([str(tmp_path), "--summary", "chunk25", "--capacity", str(cap)]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[0].endswith("| params (M) | train GFLOP/step |")
    assert next(x for x in lines if x.startswith("| `act` |")).endswith("| 10.27 | 163.7 |")
    assert next(x for x in lines if x.startswith("| `iace_split` |")).endswith(f"| {MISSING} | {MISSING} |")
    cap.write_text(json.dumps({"rows": [{"name": "act"}]}))
    with pytest.raises(UserError, match=r"--capacity .*capacity.json: not the JSON of"):
        main([str(tmp_path), "--summary", "chunk25", "--capacity", str(cap)])
    with pytest.raises(UserError, match="--capacity: only with --summary"):
        main([str(tmp_path), "--capacity", str(cap)])
    with pytest.raises(UserError, match="--summary: takes its modes itself"):
        main([str(tmp_path), "--summary", "chunk25", "--mode", "ensemble"])
    with pytest.raises(UserError, match="give distinct modes"):
        main([str(tmp_path), "--summary", "chunk25,chunk25"])
