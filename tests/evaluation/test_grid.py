import json
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

from act_iace.policy import Execution
from act_iace.user_errors import Stopped, UserError
from experiments import cells
from experiments.cells import (
    RESULT_FILES,
    Cell,
    Demos,
    EvalMode,
    commands,
    export,
    keep_mode,
    override_conflicts,
    parse_list,
    plan,
    run_cell,
)

MODES = [EvalMode(Execution("chunk", chunk_steps=25)), EvalMode(Execution("ensemble"))]
EXECUTION = {"chunk25": {"mode": "chunk", "chunk_steps": 25}, "ensemble": {"mode": "ensemble", "k": 0.01}}
RUN = {"model": "act", "task": "lift_board", "seed": 0, "status": "complete", "started": "t0", "host": "h"}


def test_plan_follows_run_state(tmp_path, make_run):
    cell = Cell("act", "lift_board", 0, tmp_path)
    assert plan(cell).action == "train"
    run = make_run(tmp_path, "act", "lift_board", 0, None, status="running", name="x")
    (cell.run_dir).parent.mkdir(parents=True, exist_ok=True)
    run.rename(cell.run_dir)
    assert (plan(cell).action, plan(cell).restart) == ("train", True)  # killed before its first checkpoint
    (cell.run_dir / "checkpoints" / "last").mkdir(parents=True)
    assert (plan(cell).action, plan(cell).restart) == ("resume", False)
    stopped = {"model": "act", "task": "lift_board", "seed": 0, "status": "interrupted", "step": 7,
               "stopped_by": "SIGTERM"}  # fmt: skip
    (cell.run_dir / "run.json").write_text(json.dumps(stopped))  # train.py after a SIGTERM
    assert (plan(cell).action, plan(cell).restart) == ("resume", False)
    (cell.run_dir / "run.json").write_text(json.dumps({"model": "act", "task": "lift_board", "seed": 0,
                                                       "status": "complete"}))  # fmt: skip
    assert plan(cell).action == "eval"
    (cell.run_dir / "eval").mkdir()
    res = {"model": "act", "task": "lift_board", "seed": 0, "episodes": 2, "stages": ["grasp", "lift"],
           "stage_successes": {"grasp": 1, "lift": 0}, "successes": 0}  # fmt: skip
    (cell.run_dir / "eval" / "eval_results.json").write_text(json.dumps(res))
    assert plan(cell).action == "skip"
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


# ---- grid cells: several execution modes, a results directory ---------------------------------------


def results_doc(
    tag: str, episodes: int = 2, checkpoint: str = "last", seed: int = 0, model: str = "act"
) -> dict:
    return {"model": model, "task": "lift_board", "kind": "sync", "seed": seed, "checkpoint": checkpoint,
            "episodes": episodes, "stages": ["grasp", "lift"], "stage_successes": {"grasp": 1, "lift": 1},
            "successes": 1, "eval_seeds": list(range(100000, 100000 + episodes)),
            "per_episode_success": [1] + [0] * (episodes - 1), "execution": EXECUTION[tag]}  # fmt: skip


def write_cell_dir(directory, tags=(), run=RUN, **doc) -> None:
    (directory / "eval").mkdir(parents=True, exist_ok=True)
    (directory / "run.json").write_text(json.dumps(run))
    (directory / "config.yaml").write_text("model:\n  name: act\n  local_enc_layers: 2\n")
    for tag in tags:
        (directory / "eval" / f"eval_results_{tag}.json").write_text(json.dumps(results_doc(tag, **doc)))


def grid_cell(tmp_path, **kw) -> Cell:
    defaults = dict(train_overrides=["train=cpu"], eval_overrides=["eval=default"], modes=MODES, episodes=2,
                    results=tmp_path / "results")  # fmt: skip
    return Cell("act", "lift_board", 0, tmp_path / "outputs", **{**defaults, **kw})


def test_results_with_every_mode_are_skipped_whatever_the_run_directory(tmp_path):
    cell = grid_cell(tmp_path)
    # as experiments/learn.py leaves it: more episodes than asked for, no run directory on this machine
    write_cell_dir(cell.results_dir, ["chunk25"], episodes=4)
    write_cell_dir(cell.results_dir, ["ensemble"], episodes=2)
    p = plan(cell)
    assert p.action == "skip" and "chunk25, ensemble" in p.note and commands(cell, p) == []


@pytest.mark.parametrize(
    "spoil",
    [
        dict(episodes=1),  # fewer episodes than asked for
        dict(checkpoint="best"),  # another checkpoint
        dict(seed=1),  # another cell's results
    ],
)
def test_results_that_do_not_answer_the_cell_do_not_count(tmp_path, spoil):
    cell = grid_cell(tmp_path)
    write_cell_dir(cell.results_dir, ["chunk25"])
    write_cell_dir(cell.results_dir, ["ensemble"], **spoil)
    assert plan(cell).action == "train"


def test_a_missing_mode_of_a_trained_run_is_the_only_one_evaluated(tmp_path):
    cell = grid_cell(tmp_path)
    write_cell_dir(cell.results_dir, ["chunk25"])
    write_cell_dir(cell.run_dir, ["chunk25"])
    (cell.run_dir / "checkpoints" / "last").mkdir(parents=True)
    p = plan(cell)
    assert p.action == "eval" and [m.tag for m in p.evaluate] == ["ensemble"] and not p.replace
    (ev,) = commands(cell, p, python="py")
    assert ev == ["py", "eval.py", f"run_dir={cell.run_dir}", "checkpoint=last", "episodes=2",
                  "mode=ensemble", "fresh=true", "eval=default"]  # fmt: skip
    # a results directory from another training run (another machine) is not mixed with this one
    write_cell_dir(cell.results_dir, ["chunk25"], run={**RUN, "started": "t1"})
    (cell.run_dir / "eval" / "eval_results_chunk25.json").unlink()
    p = plan(cell)
    assert [m.tag for m in p.evaluate] == ["chunk25", "ensemble"] and p.replace
    # everything evaluated here, not yet exported
    for tag in ("chunk25", "ensemble"):
        (cell.run_dir / "eval" / f"eval_results_{tag}.json").write_text(json.dumps(results_doc(tag)))
    assert plan(cell).action == "export"


def test_trained_run_without_its_checkpoint_is_an_error(tmp_path):
    cell = grid_cell(tmp_path)
    write_cell_dir(cell.run_dir)
    with pytest.raises(UserError, match="no checkpoints/last"):
        plan(cell)


def test_started_run_resumes_and_evaluates_every_mode(tmp_path):
    cell = grid_cell(tmp_path)
    write_cell_dir(cell.run_dir, run={**RUN, "status": "running"})
    (cell.run_dir / "checkpoints" / "last").mkdir(parents=True)
    p = plan(cell)
    assert p.action == "resume" and [m.tag for m in p.evaluate] == ["chunk25", "ensemble"]
    train, chunk, ens = commands(cell, p, python="py")
    assert train[-1] == f"resume={cell.run_dir}" and "train=cpu" in train
    assert chunk[5:8] == ["mode=chunk", "chunk_steps=25", "fresh=true"] and "mode=ensemble" in ens


def test_a_run_killed_before_its_first_checkpoint_is_cleared_and_trained_again(tmp_path):
    from act_iace.training.run_lock import LOCK_FILE, RunLock, RunLockedError

    cell = grid_cell(tmp_path)
    write_cell_dir(cell.run_dir, run={**RUN, "status": "running"})
    (cell.run_dir / "train.log").write_text("started\n")
    (cell.run_dir / "tb").mkdir()
    p = plan(cell)
    assert p.action == "train" and p.restart and "resume=" not in " ".join(commands(cell, p)[0])
    assert "stopped before its first checkpoint" in cells.describe(cell, p)
    with RunLock(cell.run_dir), pytest.raises(RunLockedError, match="in use"):
        cells.clear_run_dir(cell.run_dir)  # a live owner: nothing is removed
    assert (cell.run_dir / "run.json").is_file()
    cells.clear_run_dir(cell.run_dir)
    assert [e.name for e in cell.run_dir.iterdir()] == [LOCK_FILE]
    assert plan(cell).action == "train" and not plan(cell).restart


def test_demos_are_recorded_only_when_some_are_missing(tmp_path):
    data = tmp_path / "data" / "lift_board"
    data.mkdir(parents=True)
    (data / "episode_0.hdf5").write_bytes(b"")
    cell = grid_cell(tmp_path, demos=Demos(data, 2, ("workers=1",)))
    p = plan(cell)
    assert p.action == "train" and p.record
    record, train, *_ = commands(cell, p, python="py")
    assert record == ["py", "record.py", "task=lift_board", "num_episodes=2", f"out_dir={data}", "workers=1"]
    assert f"task.dataset_dir={data}" in train
    (data / "episode_1.hdf5").write_bytes(b"")
    p = plan(cell)
    assert not p.record and commands(cell, p, python="py")[0][1] == "train.py"


def test_a_variant_never_reuses_the_default_cells_results(tmp_path):
    cell = grid_cell(tmp_path, train_overrides=["train=cpu", "model.local_enc_layers=1"])
    write_cell_dir(cell.results_dir, ["chunk25", "ensemble"])  # config.yaml: local_enc_layers 2
    with pytest.raises(UserError, match=r"model.local_enc_layers=2 \(asked: model.local_enc_layers=1\)"):
        plan(cell)
    config = {"model": {"name": "act", "local_enc_layers": 1}, "task": {"image_size": [96, 128]}}
    assert (
        override_conflicts(config, ["model.local_enc_layers=1", "task.image_size=[96,128]", "train=cpu"])
        == []
    )
    assert override_conflicts(config, ["task.image_size=[48,64]", "+model.extra=1"]) == [
        "task.image_size=[96, 128] (asked: task.image_size=[48,64])"
    ]


def test_the_precision_switch_is_not_a_variant():
    # train.amp=false trains what train.amp=true trains on a CPU without bf16 units; run.json records
    # the precision that ran, so a row of cells can be kept in one precision without a variant directory
    config = {"train": {"amp": True, "lr": 1e-4}}
    assert override_conflicts(config, ["train.amp=false"]) == []
    assert override_conflicts(config, ["train.amp=false", "train.lr=1e-3"]) == [
        "train.lr=0.0001 (asked: train.lr=1e-3)"
    ]


def test_export_copies_the_small_outputs_and_never_a_checkpoint(tmp_path):
    cell = grid_cell(tmp_path)
    run = cell.run_dir
    write_cell_dir(run, ["chunk25", "ensemble"])
    small = ["split.json", "norm_stats.json", "metrics.jsonl", "eval/eval_results.json"]
    big = ["checkpoints/last/policy.safetensors", "checkpoints/best/policy.json", "tb/events.out",
           "eval/episodes.jsonl", "eval/videos/episode_000_seed100000.mp4", ".hydra/config.yaml"]  # fmt: skip
    for name in small + big:
        (run / name).parent.mkdir(parents=True, exist_ok=True)
        (run / name).write_text("{}")
    stale = cell.results_dir / "eval" / "eval_results_chunk10.json"  # left by another training run
    stale.parent.mkdir(parents=True)
    stale.write_text("{}")
    copied = export(cell, replace=True)
    got = sorted(str(p.relative_to(cell.results_dir)) for p in cell.results_dir.rglob("*") if p.is_file())
    assert got == sorted(["run.json", "config.yaml", *small, "eval/eval_results_chunk25.json",
                          "eval/eval_results_ensemble.json"])  # fmt: skip
    assert len(copied) == len(got)
    # the primary is the first mode's, whatever the run directory's eval_results.json held
    assert (
        json.loads((cell.results_dir / "eval/eval_results.json").read_text())["execution"]["mode"] == "chunk"
    )
    assert "learn.json" in RESULT_FILES  # experiments/learn.py's cells keep their learning curve too


def fake_steps(calls):
    """subprocess.run (git) and run_step for run_cell: train.py writes a complete run, eval.py the results of
    its mode."""
    real = subprocess.run  # git runs for real

    def run(cmd, cwd=None, check=False, **kw):
        calls.append("git" if cmd[0] == "git" else cmd[1])
        if cmd[1] == "train.py":
            run_dir = next(a.split("=", 1)[1] for a in cmd if a.startswith("hydra.run.dir="))
            write_cell_dir(Path(run_dir))
            (Path(run_dir) / "checkpoints" / "last").mkdir(parents=True)
        elif cmd[1] == "eval.py":
            args = dict(a.split("=", 1) for a in cmd[2:])
            tag = "ensemble" if args["mode"] == "ensemble" else f"chunk{args['chunk_steps']}"
            out = Path(args["run_dir"]) / "eval" / "eval_results.json"
            doc = results_doc(tag, episodes=int(args["episodes"]), checkpoint=args.get("checkpoint", "last"))
            out.write_text(json.dumps(doc))
        else:
            return real(cmd, cwd=cwd, check=check, **kw)
        return subprocess.CompletedProcess(cmd, 0)

    return run


@pytest.fixture
def git_repo(tmp_path, monkeypatch):
    """tmp_path as a git repository with one empty commit, and git's identity in the environment."""
    git = ["git", "-C", str(tmp_path)]
    subprocess.run([*git, "init", "-q"], check=True)
    for var in ("GIT_AUTHOR", "GIT_COMMITTER"):
        monkeypatch.setenv(f"{var}_NAME", "t")
        monkeypatch.setenv(f"{var}_EMAIL", "t@t")
    subprocess.run([*git, "commit", "-q", "--allow-empty", "-m", "root"], check=True)
    return git


def fake_run_cell_steps(monkeypatch) -> list[str]:
    calls: list[str] = []
    fake = fake_steps(calls)
    monkeypatch.setattr(cells.subprocess, "run", fake)  # git
    monkeypatch.setattr(cells, "run_step", lambda cmd, cwd: fake(cmd, cwd=cwd, check=True))  # the steps
    return calls


def test_run_cell_trains_evaluates_each_mode_exports_and_commits_that_path_only(
    tmp_path, monkeypatch, git_repo
):
    repo, git = tmp_path, git_repo
    (repo / "unrelated.txt").write_text("not ours to commit")
    subprocess.run([*git, "add", "unrelated.txt"], check=True)  # staged, and must stay out of our commit
    calls = fake_run_cell_steps(monkeypatch)
    cell = grid_cell(tmp_path, commit=True)
    logged = []
    assert run_cell(cell, repo, log=logged.append) == "train"
    assert [c for c in calls if c.endswith(".py")] == ["train.py", "eval.py", "eval.py"]
    kept = {
        t: json.loads((cell.run_dir / f"eval/eval_results_{t}.json").read_text())
        for t in ("chunk25", "ensemble")
    }
    assert (
        kept["chunk25"]["execution"]["mode"] == "chunk"
        and kept["ensemble"]["execution"]["mode"] == "ensemble"
    )
    primary = json.loads((cell.run_dir / "eval/eval_results.json").read_text())
    assert primary["execution"] == EXECUTION["chunk25"]  # ensemble ran last; the primary is chunk25 again
    assert (cell.results_dir / "eval/eval_results_ensemble.json").is_file()
    show = [*git, "show", "--name-only", "--format=%s", "HEAD"]
    log = subprocess.run(show, check=True, capture_output=True, text=True).stdout
    assert "results: results/act_lift_board_s0 (chunk25, ensemble)" in log and "unrelated.txt" not in log
    assert "results/act_lift_board_s0/eval/eval_results_chunk25.json" in log
    # a rerun skips the cell and commits nothing new
    calls.clear()
    assert run_cell(cell, repo, log=logged.append) == "skip" and calls == ["git"]


def test_the_cells_commit_carries_the_docs_tables_it_changed(tmp_path, monkeypatch, git_repo):
    repo, git = tmp_path, git_repo
    command = "python -m act_iace.analysis.table results --summary chunk25,ensemble --no-caption"
    block = f"<!-- generated: {command} -->"
    (repo / "README.md").write_text(f"# r\n{block}\n| stale |\n<!-- end generated -->\nprose\n")
    (repo / "notes.md").write_text(f"{block}\n<!-- end generated -->\n")
    subprocess.run([*git, "add", "README.md", "notes.md"], check=True)
    subprocess.run([*git, "commit", "-q", "-m", "docs"], check=True)
    (repo / "notes.md").write_text(f"my edit\n{block}\n<!-- end generated -->\n")  # uncommitted: not ours
    fake_run_cell_steps(monkeypatch)
    cell = grid_cell(tmp_path, commit=True, refresh=("README.md", "notes.md"))
    logged = []
    elsewhere = tmp_path.parent / f"{tmp_path.name}-cwd"  # the blocks' paths are the repository root's
    elsewhere.mkdir()
    monkeypatch.chdir(elsewhere)
    assert run_cell(cell, repo, log=logged.append) == "train"
    show = [*git, "show", "--name-only", "--format=%s", "HEAD"]
    show = subprocess.run(show, check=True, capture_output=True, text=True).stdout.splitlines()
    assert show[0] == "results: results/act_lift_board_s0 (chunk25, ensemble); rebuilt README.md"
    assert "README.md" in show and "notes.md" not in show
    readme = (repo / "README.md").read_text()
    assert (
        "| stale |" not in readme
        and "| `act` | " in readme
        and readme.endswith("<!-- end generated -->\nprose\n")
    )
    assert (repo / "notes.md").read_text().startswith("my edit\n")  # left as the user had it
    assert any("notes.md has uncommitted changes" in line for line in logged)
    status = subprocess.run(
        [*git, "status", "--porcelain"], check=True, capture_output=True, text=True
    ).stdout
    assert status.split() == ["M", "notes.md", "??", "outputs/"]


def test_eval_mode_parsing():
    assert [EvalMode.parse(t).tag for t in ("chunk:25", "chunk", "ensemble")] == [
        "chunk25",
        "chunk",
        "ensemble",
    ]
    assert [EvalMode.parse(t) for t in ("chunk:25", "ensemble")] == MODES  # the spelling of the grid config
    assert EvalMode.parse("chunk").overrides() == ["mode=chunk", "chunk_steps=null"]  # not the profile's 25
    for bad in ("chunky", "ensemble:3", "chunk:x", "chunk:0"):
        with pytest.raises(UserError, match=f"^eval_modes: '{bad}'"):
            EvalMode.parse(bad)


def test_a_results_document_matches_the_mode_by_its_execution_tag():
    chunk, ensemble = MODES
    assert chunk.matches({"execution": {"mode": "chunk", "chunk_steps": 25}})
    assert not chunk.matches({"execution": {"mode": "chunk", "chunk_steps": 24}})
    assert not chunk.matches({"execution": {"mode": "chunk", "chunk_steps": None}})
    assert ensemble.matches({"execution": {"mode": "ensemble", "k": 0.5}})  # any k: the tag is "ensemble"
    assert not any(m.matches(doc) for m in MODES for doc in ({}, {"execution": {"mode": "chunked"}}))


def test_a_stop_of_the_grid_is_passed_on_to_its_step_once_and_waited_for(tmp_path):
    ready, got = tmp_path / "ready", tmp_path / "got"
    child = "\n".join([
        "import os, signal, sys, time",
        "def stop(s, f):",
        f"    open({str(got)!r}, 'a').write(signal.Signals(s).name + ' ' + str(os.getsid(0)) + '\\n')",
        "    time.sleep(0.3)  # a checkpoint being written: the grid must wait, not kill",
        "    sys.exit(128 + s)",
        "signal.signal(signal.SIGTERM, stop)",
        f"open({str(ready)!r}, 'w').close()",
        "time.sleep(60)",
    ])  # fmt: skip
    before = signal.getsignal(signal.SIGTERM)

    def stop_the_grid():  # once the step is up and the grid's handler is in place
        deadline = time.time() + 30
        while (not ready.exists() or signal.getsignal(signal.SIGTERM) is before) and time.time() < deadline:
            time.sleep(0.01)
        os.kill(os.getpid(), signal.SIGTERM)

    thread = threading.Thread(target=stop_the_grid)
    thread.start()
    with pytest.raises(Stopped) as stopped:
        cells.run_step([sys.executable, "-c", child], tmp_path)
    thread.join()
    assert stopped.value.exit_code == 143 and "which exited with 143" in str(stopped.value)
    name, sid = got.read_text().split()  # one line: the signal reached the step once
    assert name == "SIGTERM" and int(sid) != os.getsid(0)  # own session: no second copy from a terminal
    assert signal.getsignal(signal.SIGTERM) is before


def test_a_step_that_fails_raises_as_subprocess_run_does(tmp_path):
    cells.run_step([sys.executable, "-c", "pass"], tmp_path)
    with pytest.raises(subprocess.CalledProcessError) as failed:
        cells.run_step([sys.executable, "-c", "raise SystemExit(3)"], tmp_path)
    assert failed.value.returncode == 3


def test_the_first_cell_of_a_task_commits_its_demos_record_summary(tmp_path, monkeypatch, git_repo):
    repo, git = tmp_path, git_repo
    data = repo / "data" / "lift_board"
    data.mkdir(parents=True)
    (data / "record_summary.json").write_text(json.dumps({"task": "lift_board", "recorded": 50}))
    fake_run_cell_steps(monkeypatch)
    demos = Demos(Path("data/lift_board"), episodes=0, root=repo)  # nothing to record
    show = [*git, "show", "--name-only", "--format=%s", "HEAD"]
    assert run_cell(grid_cell(tmp_path, commit=True, demos=demos), repo, log=print) == "train"
    first = subprocess.run(show, check=True, capture_output=True, text=True).stdout.splitlines()
    assert first[0] == "results: results/act_lift_board_s0 (chunk25, ensemble)"
    assert "results/demos/lift_board/record_summary.json" in first
    kept = json.loads((repo / "results/demos/lift_board/record_summary.json").read_text())
    assert kept == {"task": "lift_board", "recorded": 50}
    seed1 = Cell("act", "lift_board", 1, tmp_path / "outputs", train_overrides=["train=cpu"], modes=MODES,
                 episodes=2, results=tmp_path / "results", demos=demos, commit=True)  # fmt: skip
    assert run_cell(seed1, repo, log=print) == "train"
    second = subprocess.run(show, check=True, capture_output=True, text=True).stdout.splitlines()
    assert second[0] == "results: results/act_lift_board_s1 (chunk25, ensemble)"
    assert not any("record_summary" in line for line in second)  # unchanged: committed with the first


# ---- snapshots: checkpoints kept along the way, evaluated in every mode ------------------------------


def test_a_trained_run_evaluates_its_snapshots_in_every_mode_after_the_last_checkpoint(tmp_path, monkeypatch):
    cell = grid_cell(tmp_path, snapshots=("step_000002",))
    p = plan(cell)
    assert p.action == "train" and p.snapshots == [("step_000002", m) for m in MODES]
    calls = fake_run_cell_steps(monkeypatch)
    assert run_cell(cell, tmp_path, log=print) == "train"
    assert calls == ["train.py", "eval.py", "eval.py", "eval.py", "eval.py"]
    for tag in ("chunk25", "ensemble"):
        kept = cell.results_dir / "eval" / "snapshots" / "step_000002" / f"eval_results_{tag}.json"
        doc = json.loads(kept.read_text())
        assert doc["checkpoint"] == "step_000002" and doc["execution"] == EXECUTION[tag]
        assert (
            json.loads((cell.results_dir / f"eval/eval_results_{tag}.json").read_text())["checkpoint"]
            == "last"
        )
    primary = json.loads((cell.results_dir / "eval/eval_results.json").read_text())
    assert primary["checkpoint"] == "last" and primary["execution"] == EXECUTION["chunk25"]
    assert plan(cell).action == "skip"  # everything there


def test_a_snapshot_added_later_is_evaluated_alone_where_the_run_is(tmp_path):
    cell = grid_cell(tmp_path)
    write_cell_dir(cell.results_dir, ["chunk25", "ensemble"])
    write_cell_dir(cell.run_dir, ["chunk25", "ensemble"])
    assert plan(cell).action == "skip"
    later = grid_cell(tmp_path, snapshots=("step_000002",))
    with pytest.raises(
        UserError, match=r"no checkpoints/step_000002 \(train\.keep_every_steps keeps snapshots\)"
    ):
        plan(later)
    (cell.run_dir / "checkpoints" / "step_000002").mkdir(parents=True)
    p = plan(later)
    assert p.action == "eval" and p.evaluate == [] and [s for s, _ in p.snapshots] == ["step_000002"] * 2
    cmds = commands(later, p, python="py")
    assert [c[3] for c in cmds] == ["checkpoint=step_000002"] * 2
    # results from another machine: their training's weights are not here, so the snapshots wait
    write_cell_dir(cell.results_dir, ["chunk25", "ensemble"], run={**RUN, "started": "t1"})
    p = plan(later)
    assert (
        p.action == "skip"
        and "snapshots step_000002 not evaluated: that training's run is not here" in p.note
    )


def test_a_snapshot_result_of_another_checkpoint_is_refused(tmp_path):
    cell = grid_cell(tmp_path, snapshots=("step_000002",))
    write_cell_dir(cell.run_dir)
    (cell.run_dir / "eval" / "eval_results.json").write_text(json.dumps(results_doc("chunk25")))
    with pytest.raises(UserError, match="the results of checkpoint last, not of step_000002"):
        keep_mode(cell.run_dir, MODES[0], "step_000002")
