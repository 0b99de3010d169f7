import json

import pytest

from act_iace.analysis.curves import load_curves, main, read_curve, smooth, to_markdown
from act_iace.analysis.runs import find_runs
from act_iace.user_errors import UserError


def write_metrics(run_dir, rows):
    (run_dir / "metrics.jsonl").write_text("".join(json.dumps(r) + "\n" for r in rows))


def val_rows(first, last):
    """Training rows every 20 steps and validation rows at 500 and 1000 (the trainer's layout)."""
    rows = [{"step": s, "train/loss": 10.0 / s} for s in range(20, 1001, 20)]
    rows.insert(25, {"step": 500, "val/l1": first})
    rows.append({"step": 1000, "val/l1": last})
    return rows


@pytest.fixture
def runs(tmp_path, make_run):
    cells = [("act", 0, (0.3, 0.1)), ("act", 1, (0.4, 0.2)), ("iace_split", 0, (0.2, 0.05))]
    for model, seed, (first, last) in cells:
        d = make_run(tmp_path, model, "lift_board", seed, {"grasp": 5, "lift": 3}, kind="sync")
        write_metrics(d, val_rows(first, last))
    make_run(tmp_path, "noiace_single", "lift_board", 0, None, status="running")  # no metrics.jsonl yet
    return tmp_path


def test_read_curve_keeps_only_the_rows_with_the_metric(runs):
    d = next(r.path for r in find_runs(runs) if r.run["model"] == "iace_split")
    assert read_curve(d / "metrics.jsonl", "val/l1") == ([500, 1000], [0.2, 0.05])
    steps, values = read_curve(d / "metrics.jsonl", "train/loss")
    assert steps[:2] == [20, 40] and values[0] == pytest.approx(0.5) and len(steps) == 50


def test_last_values_table_averages_seeds_and_names_each(runs):
    curves, skipped = load_curves(find_runs(runs), "val/l1")
    assert len(curves) == 3 and len(skipped) == 1 and "metrics.jsonl: missing" in skipped[0]
    md = to_markdown(curves, "val/l1")
    assert "| `act` | 0.15 (s0 0.1, s1 0.2) |" in md
    assert "| `iace_split` | 0.05 (s0 0.05) |" in md


def test_smooth_is_a_trailing_mean():
    assert smooth([1, 2, 3, 4], 2) == [1, 1.5, 2.5, 3.5]
    assert smooth([1, 2, 3], 1) == [1, 2, 3]


def test_cli_writes_a_png_and_the_table(runs, tmp_path, capsys):
    out = tmp_path / "fig" / "curves.png"
    assert main([str(runs), "--out", str(out), "--format", "md", "--metric", "val/l1"]) == 0
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and not list(out.parent.glob("*.tmp*"))
    assert "| `act` | 0.15" in capsys.readouterr().out


def test_a_labelled_directory_is_its_own_curve(runs, tmp_path, make_run):
    other = tmp_path / "capmatch"
    d = make_run(other, "iace_split", "lift_board", 0, {"grasp": 5, "lift": 4}, kind="sync")
    write_metrics(d, val_rows(0.25, 0.07))
    from act_iace.analysis.runs import load_sources

    curves, _ = load_curves(load_sources([(None, runs / "2026-01-01"), ("cm", other)]), "val/l1")
    assert sorted(c.model for c in curves) == ["act", "act", "iace_split", "iace_split[cm]"]


@pytest.mark.parametrize(
    "args, message",
    [
        (["--metric", "val/nope", "--format", "md"], "no run with 'val/nope'"),
        (["--out", "x.jpg"], "--out: x.jpg: expected a .png, .pdf or .svg file"),
        ([], "nothing to do"),
        (["--format", "md", "--smooth", "0"], "--smooth: expected a positive integer"),
    ],
)
def test_bad_input_is_one_line(runs, args, message):
    with pytest.raises(UserError, match=message.replace("(", r"\(").replace(".", r"\.")):
        main([str(runs), *args])


def test_a_malformed_metrics_line_names_the_file_and_line(runs):
    d = next(r.path for r in find_runs(runs) if r.run["model"] == "iace_split")
    with (d / "metrics.jsonl").open("a") as f:
        f.write("{not json\n")
    with pytest.raises(UserError, match=r"metrics\.jsonl: line 53: not JSON"):
        main([str(runs), "--format", "md"])


def test_cli_exit_code_2_on_a_missing_directory(tmp_path):
    import subprocess
    import sys

    r = subprocess.run(
        [sys.executable, "-m", "act_iace.analysis.curves", str(tmp_path / "nope"), "--format", "md"],
        capture_output=True,
        text=True,
    )
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1 and "nope" in r.stderr
