"""The grid's EMA evaluations (`eval_weights: [raw, ema]`): each execution mode once more with
`weights=ema`, kept apart as `eval_results_<tag>_ema.json`; `[raw]`, the default, leaves a grid as it was."""

import json
import subprocess
import sys
from pathlib import Path

import pytest

from act_iace.policy import Execution
from experiments import cells
from experiments.cells import EvalMode, commands, plan, run_cell
from tests.evaluation.test_grid import MODES, grid_cell, results_doc, write_cell_dir

ROOT = Path(__file__).resolve().parents[2]
EMA_MODES = [*MODES, *(EvalMode(m.execution, "ema") for m in MODES)]


def ema_doc(tag: str, **kw) -> dict:
    """eval.py's results of `tag` (`chunk25_ema`: chunk25 of the EMA weights)."""
    mode, _, weights = tag.partition("_")
    return {**results_doc(mode, **kw), "weights": weights or "raw"}


def test_an_ema_mode_has_its_own_tag_command_and_results():
    chunk, ens = EvalMode(Execution.parse("chunk:25"), "ema"), EvalMode(Execution.parse("ensemble"), "ema")
    assert [chunk.tag, ens.tag] == ["chunk25_ema", "ensemble_ema"]
    assert chunk.overrides() == ["mode=chunk", "chunk_steps=25", "weights=ema"]
    assert MODES[0].overrides() == ["mode=chunk", "chunk_steps=25"]  # raw: the command line as before
    assert chunk.matches(ema_doc("chunk25_ema")) and not chunk.matches(ema_doc("chunk25"))
    assert MODES[0].matches(results_doc("chunk25")) and not MODES[0].matches(ema_doc("chunk25_ema"))


def test_a_trained_run_with_raw_results_evaluates_only_the_ema_modes(tmp_path):
    cell = grid_cell(tmp_path, modes=EMA_MODES)
    write_cell_dir(cell.run_dir, ["chunk25", "ensemble"])
    (cell.run_dir / "checkpoints" / "last").mkdir(parents=True)
    # an EMA results file that holds the raw weights' numbers does not count
    (cell.run_dir / "eval" / "eval_results_ensemble_ema.json").write_text(json.dumps(results_doc("ensemble")))
    p = plan(cell)
    assert p.action == "eval" and [m.tag for m in p.evaluate] == ["chunk25_ema", "ensemble_ema"]
    assert [c[-4:] for c in commands(cell, p, python="py")] == [
        ["chunk_steps=25", "weights=ema", "fresh=true", "eval=default"],
        ["mode=ensemble", "weights=ema", "fresh=true", "eval=default"],
    ]


def test_run_cell_keeps_each_weights_results_apart_and_the_raw_primary(tmp_path, monkeypatch):
    def step(cmd, cwd):
        if cmd[1] == "train.py":
            run_dir = Path(next(a.split("=", 1)[1] for a in cmd if a.startswith("hydra.run.dir=")))
            write_cell_dir(run_dir)
            (run_dir / "checkpoints" / "last").mkdir(parents=True)
        else:  # eval.py: the results of its mode and weights
            args = dict(a.split("=", 1) for a in cmd[2:])
            mode = "ensemble" if args["mode"] == "ensemble" else f"chunk{args['chunk_steps']}"
            tag = mode if "weights" not in args else f"{mode}_{args['weights']}"
            doc = ema_doc(tag, episodes=int(args["episodes"]))
            (Path(args["run_dir"]) / "eval" / "eval_results.json").write_text(json.dumps(doc))

    monkeypatch.setattr(cells, "run_step", step)
    cell = grid_cell(tmp_path, modes=EMA_MODES)
    assert run_cell(cell, tmp_path, log=lambda _: None) == "train"
    for tag in ("chunk25", "ensemble", "chunk25_ema", "ensemble_ema"):
        doc = json.loads((cell.results_dir / f"eval/eval_results_{tag}.json").read_text())
        assert doc["weights"] == ("ema" if tag.endswith("_ema") else "raw"), tag
    primary = json.loads((cell.results_dir / "eval/eval_results.json").read_text())
    assert primary["weights"] == "raw" and primary["execution"]["mode"] == "chunk"
    assert plan(cell).action == "skip"


def grid(*args: str, cwd: Path) -> subprocess.CompletedProcess:
    cmd = [sys.executable, str(ROOT / "experiments" / "grid.py"), *args]
    return subprocess.run(cmd, cwd=cwd, capture_output=True, text=True, timeout=900)


def test_the_length_grid_trains_4x_with_an_ema_and_evaluates_both_weights(tmp_path):
    r = grid("-m", "--config-name", "grid_length", "dry_run=true", f"data={tmp_path / 'data'}",
             f"outputs={tmp_path / 'out'}", f"results={tmp_path / 'results'}", cwd=tmp_path)  # fmt: skip
    assert r.returncode == 0, r.stderr[-2000:]
    plans = [line for line in r.stdout.splitlines() if line.startswith("grid ")]
    assert [line.split(":")[0] for line in plans] == [
        f"grid {m}/handover_can/s{s}" for s in (0, 1, 2) for m in ("act", "iace_split")
    ]
    assert all("evaluate chunk25, ensemble, chunk25_ema, ensemble_ema on 50 episodes" in p for p in plans)
    train = [line for line in r.stdout.splitlines() if " train.py " in line]
    assert len(train) == 6 and all(
        "train=cpu train.max_steps=13600 train.warmup_steps=400 train.keep_every_steps=3400 "
        "train.ema_decay=0.999" in line
        for line in train
    )
    assert all("evaluate snapshots step_003400, step_006800 (8 evaluations)" in p for p in plans)
    evals = [line for line in r.stdout.splitlines() if " eval.py " in line]
    # per cell: the last checkpoint and the 1x and 2x snapshots, each in 2 modes x 2 weights
    assert sum("weights=ema" in line for line in evals) == 36 and len(evals) == 72
    for snapshot in ("step_003400", "step_006800"):
        assert sum(f"checkpoint={snapshot} " in line for line in evals) == 24


@pytest.mark.parametrize(
    "weights, shown", [("[ema]", "['ema']"), ("[raw,mean]", "['raw', 'mean']"), ("[]", "[]")]
)
def test_eval_weights_other_than_raw_then_ema_are_one_line_errors(tmp_path, weights, shown):
    r = grid(f"eval_weights={weights}", "dry_run=true", f"data={tmp_path / 'data'}", cwd=tmp_path)
    assert r.returncode == 2 and r.stderr.strip().splitlines() == [
        f"experiments/grid.py: error: eval_weights: {shown} is neither [raw] nor [raw, ema]"
    ]
