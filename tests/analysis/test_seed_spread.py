import json

import pytest

from act_iace.analysis.runs import find_runs
from act_iace.analysis.seed_spread import compare, main, summary
from act_iace.analysis.stats import mcnemar_exact_p, paired_difference_interval

CHUNK = {"mode": "chunk", "chunk_steps": 25}


def write(
    root, model, seed, outcomes, make_run, precision="fp32", execution=CHUNK, first_seed=100000, kept=True
):
    """A lift_board run of `model` trained on `seed` whose eval keeps `outcomes` (`kept=False`: an older
    file that kept only the totals)."""
    n = len(outcomes)
    counts = {"grasp": n, "lift": sum(outcomes)}
    run = make_run(root, model, "lift_board", seed, counts, episodes=n, kind="sync")
    doc = json.loads((run / "run.json").read_text())
    (run / "run.json").write_text(json.dumps({**doc, "precision": precision}))
    path = run / "eval" / "eval_results.json"
    doc = json.loads(path.read_text())
    doc.update(eval_seeds=list(range(first_seed, first_seed + n)), execution=execution)
    if kept:
        doc["per_episode_success"] = list(outcomes)
    path.write_text(json.dumps(doc))
    return run


def test_every_pair_of_training_seeds_on_the_same_episodes(tmp_path, make_run):
    write(tmp_path, "act", 0, [1, 1, 1, 1, 0, 1], make_run, precision="bf16")
    write(tmp_path, "act", 1, [0, 0, 0, 1, 0, 1], make_run)
    write(tmp_path, "act", 2, [0, 1, 1, 0], make_run, first_seed=100002)  # episodes 100002..100005
    write(tmp_path, "iace_split", 0, [1, 0], make_run)  # one seed only: no row
    report = compare(find_runs(tmp_path))
    rows = {(r.seed_a, r.seed_b): r for r in report.rows}
    assert list(rows) == [(0, 1), (0, 2), (1, 2)] and {r.model for r in report.rows} == {"act"}
    r = rows[(0, 1)]
    # (s0, s1) per episode: (1,0) (1,0) (1,0) (1,1) (0,0) (1,1) -> a=2 b=3 c=0 d=1
    assert (r.pairs, r.b, r.c, r.rate_a, r.rate_b) == (6, 3, 0, 5 / 6, 2 / 6)
    assert r.diff == pytest.approx(0.5) and r.p_value == pytest.approx(mcnemar_exact_p(3, 0)) == 0.25
    assert (r.ci_low, r.ci_high) == pytest.approx(paired_difference_interval(2, 3, 0, 1))
    assert r.precision == "bf16 vs fp32" and rows[(1, 2)].precision == "fp32"
    # s0 vs s2 on episodes 100002..100005: (1,0) (1,1) (0,1) (1,0) -> b=2 c=1
    r02 = rows[(0, 2)]
    assert (r02.pairs, r02.b, r02.c) == (4, 2, 1) and r02.diff == pytest.approx(0.25)
    [s] = summary(report)
    assert (s["seed_pairs"], s["decided"]) == (3, 0)  # no seed pair reaches p < 0.05 with so few episodes
    assert (s["largest"]["seed_a"], s["largest"]["seed_b"]) == (0, 1)
    assert summary(compare(find_runs(tmp_path), alpha=0.3))[0]["decided"] == 1  # the 0.25 one


def test_unpairable_runs_are_named_not_paired(tmp_path, make_run, capsys):
    write(tmp_path, "act", 0, [1, 0, 1], make_run)
    write(tmp_path, "act", 1, [1, 1, 1], make_run, execution={"mode": "ensemble", "k": 0.01})
    write(tmp_path, "noiace_split", 0, [1, 0, 1], make_run)
    write(tmp_path, "noiace_split", 1, [1, 0, 1], make_run, first_seed=200000)
    write(tmp_path, "iace_single", 0, [1, 0, 1], make_run)
    write(tmp_path, "iace_single", 1, [1, 1, 0], make_run, kept=False)
    report = compare(find_runs(tmp_path))
    assert report.rows == []
    text = "\n".join(report.problems)
    assert "act/lift_board: seeds 0 and 1 ran different executions" in text
    assert "noiace_split/lift_board: seeds 0 and 1 share no evaluation seed" in text
    assert "iace_single/lift_board s1: no per-episode outcomes" in text
    with pytest.raises(SystemExit) as e:
        main_cli([str(tmp_path)])
    assert e.value.code == 2
    err = capsys.readouterr().err
    assert err.count("error:") == 1 and "no model has two evaluated training seeds" in err


def test_cli_markdown_json_and_bad_options(tmp_path, make_run, capsys):
    write(tmp_path, "act", 0, [1] * 10 + [0] * 2, make_run)
    write(tmp_path, "act", 1, [0] * 10 + [0] * 2, make_run)
    assert main([str(tmp_path)]) == 0
    out = capsys.readouterr().out
    row = [x for x in out.splitlines() if x.startswith("| lift_board | act |")]
    assert len(row) == 1 and "| 0 - 1 | 12 | 83.3 | 0.0 | +83.3 [" in row[0]
    assert row[0].endswith("| 10 | 0 | 0.00195 | fp32 |")
    assert "1 of 1 seed pairs decided; largest gap +83 points (`act` s0 - s1" in out
    assert main([str(tmp_path), "--format", "json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["summary"][0]["decided"] == 1 and doc["rows"][0]["b"] == 10
    for bad, needle in ((["--alpha", "1.5"], "--alpha 1.5"), (["--train-seeds", "x"], "--train-seeds")):
        with pytest.raises(SystemExit) as e:
            main_cli([str(tmp_path), *bad])
        assert e.value.code == 2 and needle in capsys.readouterr().err


def test_brief_puts_the_modes_side_by_side(tmp_path, make_run, capsys):
    for seed, chunked, ensembled in (
        (0, [1] * 10 + [0] * 2, [1] * 6 + [0] * 6),
        (1, [0] * 12, [1] * 6 + [0] * 6),
    ):
        run = write(tmp_path, "act", seed, chunked, make_run)
        doc = json.loads((run / "eval" / "eval_results.json").read_text())
        (run / "eval" / "eval_results_chunk25.json").write_text(json.dumps(doc))
        doc.update(per_episode_success=ensembled, execution={"mode": "ensemble", "k": 0.01}, successes=6)
        doc["stage_successes"]["lift"] = 6
        (run / "eval" / "eval_results_ensemble.json").write_text(json.dumps(doc))
    assert main([str(tmp_path), "--mode", "chunk25,ensemble", "--format", "brief"]) == 0
    lines = capsys.readouterr().out.splitlines()
    head = "| task | model | seeds | chunked (25): a - b [95%], p | ensembled: a - b [95%], p |"
    assert lines[0] == head + " precision a vs b |"
    chunked = ", ".join(f"{100 * x:+.1f}" for x in paired_difference_interval(0, 10, 0, 2))
    ensembled = ", ".join(f"{100 * x:+.1f}" for x in paired_difference_interval(6, 0, 0, 6))
    assert lines[2] == (
        f"| lift_board | `act` | 0 - 1 | 83 - 0 = +83 [{chunked}], p = 0.002 | 50 - 50 = +0 [{ensembled}], "
        "p = 1 | fp32 |"
    )
    with pytest.raises(SystemExit) as e:
        main_cli([str(tmp_path), "--mode", "chunk25,ensemble"])  # several modes: brief only
    assert e.value.code == 2 and "several modes only with --format brief" in capsys.readouterr().err


def main_cli(argv):
    """The module's command line as `python -m` runs it: user errors become one line and exit 2."""
    from act_iace.user_errors import run_main

    return run_main(lambda: main(argv), "seed_spread", argv)
