"""experiments/grid.py composes and plans the whole grid (dry run: nothing is trained)."""

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def _grid(*args: str, cwd: Path) -> subprocess.CompletedProcess:
    cmd = [sys.executable, str(ROOT / "experiments" / "grid.py"), *args]
    return subprocess.run(cmd, cwd=cwd, capture_output=True, text=True, timeout=300)


def test_full_grid_dry_run_plans_every_cell(tmp_path, make_run):
    out = tmp_path / "grid"
    done = make_run(out, "act", "lift_board", 0, {"grasp": 1, "lift": 1}, name="x")
    done.rename(out / "act_lift_board_s0")
    r = _grid("-m", "dry_run=true", f"outputs={out}", "task=lift_board,open_lid", "seed=0", cwd=tmp_path)
    assert r.returncode == 0, r.stderr[-2000:]
    plans = [line for line in r.stdout.splitlines() if line.startswith("grid ")]
    assert len(plans) == 5 * 2  # every model x task (the default models come from hydra.sweeper.params)
    assert "grid act/lift_board/s0: skip" in r.stdout
    assert "grid iace_split/open_lid/s0: train" in r.stdout
    assert not (out / "iace_split_open_lid_s0").exists()


def test_launchers_compose(tmp_path):
    for launcher, key in (("joblib", "n_jobs"), ("submitit_slurm", "partition")):
        r = _grid(f"hydra/launcher={launcher}", "--cfg", "hydra", "-p", "hydra.launcher", cwd=tmp_path)
        assert r.returncode == 0 and key in r.stdout, r.stderr[-2000:]
