import json

from experiments.cells import Cell, commands, parse_list, plan, run_cell


def test_plan_follows_run_state(tmp_path, make_run):
    cell = Cell("act", "lift_board", 0, tmp_path)
    assert plan(cell) == "train"
    run = make_run(tmp_path, "act", "lift_board", 0, None, status="running", name="x")
    (cell.run_dir).parent.mkdir(parents=True, exist_ok=True)
    run.rename(cell.run_dir)
    assert plan(cell) == "resume"
    (cell.run_dir / "run.json").write_text(json.dumps({"model": "act", "task": "lift_board", "seed": 0,
                                                       "status": "complete"}))  # fmt: skip
    assert plan(cell) == "eval"
    (cell.run_dir / "eval").mkdir()
    res = {"model": "act", "task": "lift_board", "seed": 0, "episodes": 2, "stages": ["grasp", "lift"],
           "stage_successes": {"grasp": 1, "lift": 0}, "successes": 0}  # fmt: skip
    (cell.run_dir / "eval" / "eval_results.json").write_text(json.dumps(res))
    assert plan(cell) == "skip"
    logged = []
    assert run_cell(cell, tmp_path, log=logged.append) == "skip" and len(logged) == 1


def test_commands(tmp_path):
    cell = Cell("iace_split", "fold_towel", 2, tmp_path, ["train=cpu"], ["eval=quick", "episodes=3"])
    rd = str(tmp_path / "iace_split_fold_towel_s2")
    train, ev = commands(cell, "train", python="py")
    assert train == ["py", "train.py", "model=iace_split", "task=fold_towel", "seed=2", "train=cpu",
                     f"hydra.run.dir={rd}"]  # fmt: skip
    assert ev == ["py", "eval.py", f"run_dir={rd}", "eval=quick", "episodes=3"]
    assert commands(cell, "resume", python="py")[0][-1] == f"resume={rd}"
    assert commands(cell, "eval", python="py") == [ev] and commands(cell, "skip") == []
    assert parse_list("a, b,") == ["a", "b"] and parse_list(["x"]) == ["x"]
