"""experiments/grid.py composes and plans the grid (dry run: nothing is recorded, trained or evaluated)."""

import json
import re
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
PLAN = re.compile(r"^grid (\w+)/(\w+)/s(\d+): (\w+)", re.M)


def _grid(*args: str, cwd: Path) -> subprocess.CompletedProcess:
    cmd = [sys.executable, str(ROOT / "experiments" / "grid.py"), *args]
    return subprocess.run(cmd, cwd=cwd, capture_output=True, text=True, timeout=900)


def _done(results: Path, model: str, task: str, seed: int) -> None:
    """A finished cell in the results layout: both execution modes, 50 episodes each."""
    d = results / f"{model}_{task}_s{seed}"
    (d / "eval").mkdir(parents=True)
    (d / "run.json").write_text(
        json.dumps({"model": model, "task": task, "seed": seed, "status": "complete"})
    )
    for tag, ex in (("chunk25", {"mode": "chunk", "chunk_steps": 25}), ("ensemble", {"mode": "ensemble"})):
        doc = {"model": model, "task": task, "seed": seed, "checkpoint": "last", "episodes": 50,
               "stages": ["lift"], "stage_successes": {"lift": 1}, "successes": 1,
               "execution": ex}  # fmt: skip
        (d / "eval" / f"eval_results_{tag}.json").write_text(json.dumps(doc))


def test_dry_run_plans_seed_major_with_both_execution_modes(tmp_path):
    results, data = tmp_path / "results", tmp_path / "data"
    _done(results, "act", "lift_board", 0)
    # on the command line model comes first: the order is grid.yaml's (seed, task, model), seed slowest
    r = _grid("-m", "dry_run=true", f"outputs={tmp_path / 'out'}", f"results={results}", f"data={data}",
              "model=act,iace_split", "task=lift_board,transfer_cube", "seed=0,1", cwd=tmp_path)  # fmt: skip
    assert r.returncode == 0, r.stderr[-2000:]
    plans = PLAN.findall(r.stdout)
    assert len(plans) == 2 * 2 * 2
    assert [int(s) for _, _, s, _ in plans] == [0, 0, 0, 0, 1, 1, 1, 1]
    cells = [(m, t) for m, t, _, _ in plans[:4]]
    assert cells == [("act", "lift_board"), ("iace_split", "lift_board"), ("act", "transfer_cube"),
                     ("iace_split", "transfer_cube")]  # fmt: skip
    assert plans[0] == ("act", "lift_board", "0", "skip")
    assert all(a == "train" for *_, a in plans[1:])
    cell = r.stdout[
        r.stdout.index("grid iace_split/lift_board/s0") : r.stdout.index("grid act/transfer_cube/s0")
    ]
    assert f"record.py task=lift_board num_episodes=50 out_dir={data / 'lift_board'}" in cell
    assert "train=cpu_b16" in cell and f"task.dataset_dir={data / 'lift_board'}" in cell
    assert "checkpoint=last episodes=50 mode=chunk chunk_steps=25 fresh=true" in cell
    assert "checkpoint=last episodes=50 mode=ensemble fresh=true" in cell
    assert f"export to {results / 'iace_split_lift_board_s0'}" in cell
    assert not (tmp_path / "out" / "iace_split_lift_board_s0").exists() and not data.exists()


def test_capacity_matched_variant_has_its_own_directories(tmp_path):
    r = _grid("-m", "--config-name", "grid_capmatch", "dry_run=true", f"data={tmp_path / 'data'}", "seed=0",
              "task=lift_board", cwd=tmp_path)  # fmt: skip
    assert r.returncode == 0, r.stderr[-2000:]
    assert [m for m, *_ in PLAN.findall(r.stdout)] == ["iace_single", "iace_split"]
    assert "train=cpu_b16 model.local_enc_layers=1" in r.stdout
    # relative directories are the launch directory's
    assert f"export to {tmp_path / 'results' / 'cpu-capmatch' / 'iace_split_lift_board_s0'})" in r.stdout
    assert f"hydra.run.dir={tmp_path / 'outputs' / 'grid-capmatch' / 'iace_split_lift_board_s0'}" in r.stdout


def test_capacity_matched_variant_is_one_task_with_three_seeds(tmp_path):
    # the "at least one task with three seeds": 2 models x lift_board x seeds 0-2, seed-major
    data = f"data={tmp_path / 'data'}"
    r = _grid("-m", "--config-name", "grid_capmatch", "dry_run=true", data, cwd=tmp_path)
    assert r.returncode == 0, r.stderr[-2000:]
    plans = [(m, t, int(s)) for m, t, s, _ in PLAN.findall(r.stdout)]
    assert plans == [(m, "lift_board", s) for s in (0, 1, 2) for m in ("iace_single", "iace_split")]


def test_split_variant_trains_seed_1_on_seed_0s_split_in_its_own_directories(tmp_path):
    r = _grid("-m", "--config-name", "grid_split", "dry_run=true", f"data={tmp_path / 'data'}", cwd=tmp_path)
    assert r.returncode == 0, r.stderr[-2000:]
    assert PLAN.findall(r.stdout) == [("act", "handover_can", "1", "train")]
    assert "seed=1 train=cpu_b16 train.split_seed=0 train.amp=false " in r.stdout
    assert f"export to {tmp_path / 'results' / 'cpu-split0' / 'act_handover_can_s1'})" in r.stdout


def test_bad_grid_values_are_one_line_errors(tmp_path):
    r = _grid("eval_modes=[chunk:25,chunky]", "dry_run=true", cwd=tmp_path)
    assert r.returncode == 2 and r.stderr.strip().splitlines()[-1].startswith(
        "experiments/grid.py: error: eval_modes"
    )


def test_bad_final_modes_of_learn_py_are_one_line_errors_before_training(tmp_path):
    """`--final-modes` is Execution.parse's spelling too (chunk:25 passes; the next item is refused)."""
    cmd = [sys.executable, str(ROOT / "experiments" / "learn.py"), "--steps", "1", "--keep-every", "1",
           "--out", str(tmp_path / "run"), "--final-modes", "chunk:25,ensemble@5,chunk25"]  # fmt: skip
    r = subprocess.run(cmd, cwd=tmp_path, capture_output=True, text=True, timeout=600)
    assert r.returncode == 2 and r.stderr.strip().splitlines() == [
        "experiments/learn.py: error: --final-modes: 'chunk25' is not chunk[:steps] or ensemble "
        "(mode[:chunk_steps][@episodes])"
    ]
    assert not (tmp_path / "run").exists()


def test_a_missing_refresh_file_is_one_line_error_when_committing(tmp_path):
    r = _grid("commit=true", "refresh=[README.md,docs/nope.md]", "dry_run=true", cwd=tmp_path)
    assert r.returncode == 2, r.stderr[-2000:]
    assert r.stderr.strip().splitlines()[-1] == (
        f"experiments/grid.py: error: refresh: docs/nope.md: no such file in {ROOT}"
    )


def test_launchers_compose(tmp_path):
    for launcher, key in (("joblib", "n_jobs"), ("submitit_slurm", "partition")):
        r = _grid(f"hydra/launcher={launcher}", "--cfg", "hydra", "-p", "hydra.launcher", cwd=tmp_path)
        assert r.returncode == 0 and key in r.stdout, r.stderr[-2000:]


def _step_cost_module():
    """experiments/step_cost.py as a module, to run its `main` in this process (no second torch import)."""
    import importlib.util

    spec = importlib.util.spec_from_file_location("step_cost", ROOT / "experiments" / "step_cost.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_step_cost_times_the_profile_it_is_given_and_counts_the_same_flops_on_the_meta_device(capsys):
    """experiments/step_cost.py composes `train=<profile>` plus overrides and prints one line: FLOPs of a step
    (the count `bench capacity` makes), its median time and the profile's length (smoke: 6 steps); the batch
    override must show in the FLOPs, and `train.max_steps` in the length. `--flops-only` (run as the command,
    in its own process) counts the step without computing it; the count is the timed path's."""
    step_cost = _step_cost_module()
    out = {}
    for batch, steps in ((1, []), (2, ["train.max_steps=9"])):
        step_cost.main("act", [f"train.batch_size={batch}", *steps], profile="smoke")
        printed = capsys.readouterr().out
        m = re.fullmatch(
            rf"act train=smoke train.batch_size={batch}{''.join(' ' + s for s in steps)}: ([\d.]+) GFLOP, "
            rf"median ([\d.]+) s/step .*GFLOP/s, (\d+) steps ([\d.]+) min\n",
            printed,
        )
        assert m, printed
        assert int(m.group(3)) == (9 if steps else 6)
        out[batch] = float(m.group(1))
    assert 1.8 < out[2] / out[1] < 2.2  # FLOPs are linear in the batch

    script = str(ROOT / "experiments" / "step_cost.py")
    cmd = [sys.executable, script, "--profile", "smoke", "--flops-only", "act", "train.batch_size=1"]
    r = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr[-2000:]
    m = re.match(r"act train=smoke train.batch_size=1: ([\d.]+) GFLOP, ", r.stdout)
    assert m, r.stdout
    assert float(m.group(1)) == out[1] > 0
    assert "PFLOP (meta device, not timed)" in r.stdout
