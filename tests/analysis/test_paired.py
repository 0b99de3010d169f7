import json

import pytest

from act_iace.analysis.paired import compare, main
from act_iace.analysis.runs import find_runs
from act_iace.analysis.stats import mcnemar_exact_p, paired_difference_interval
from act_iace.user_errors import UserError

CHUNK = {"mode": "chunk", "chunk_steps": 25}


def write(root, model, seed, outcomes, make_run, execution=CHUNK, first_seed=100000, **kw):
    """A lift_board run whose eval_results.json keeps `outcomes` (None: an older file without them)."""
    n = len(outcomes)
    counts = {"grasp": n, "lift": sum(outcomes)}
    run = make_run(root, model, "lift_board", seed, counts, episodes=n, kind="sync", **kw)
    path = run / "eval" / "eval_results.json"
    doc = json.loads(path.read_text())
    doc.update(eval_seeds=list(range(first_seed, first_seed + n)), execution=execution)
    if outcomes is not None:
        doc["per_episode_success"] = list(outcomes)
    path.write_text(json.dumps(doc))
    return run


@pytest.fixture
def results(tmp_path, make_run):
    root = tmp_path / "cpu"
    write(root, "act", 0, [1, 1, 0, 0, 1], make_run)
    old = write(root, "act", 1, [1, 0], make_run)  # written before per-episode outcomes were kept
    doc = json.loads((old / "eval" / "eval_results.json").read_text())
    del doc["per_episode_success"]
    (old / "eval" / "eval_results.json").write_text(json.dumps(doc))
    write(root, "iace_split", 0, [1, 0, 1, 1], make_run)  # pairs with act's first 4 episodes
    write(root, "iace_split", 1, [1, 1], make_run)  # act seed 1 has no outcomes: not paired
    write(root, "iace_split", 2, [1, 1], make_run)  # act has no seed 2
    write(root, "noiace_split", 0, [0, 0, 0, 0, 0], make_run)
    return root


def test_pairs_by_training_and_evaluation_seed(results):
    report = compare(find_runs(results))
    rows = {r.model: r for r in report.rows}
    assert list(rows) == ["iace_split", "noiace_split"]
    r = rows["iace_split"]
    # pairs (iace, act) on seeds 100000..100003: (1,1) (0,1) (1,0) (1,0) -> a=1 b=2 c=1 d=0
    assert (r.pairs, r.seeds, r.b, r.c) == (4, [0], 2, 1)
    assert (r.model_rate, r.baseline_rate, r.diff) == (0.75, 0.5, 0.25)
    assert r.p_value == 1.0  # 2 * P(X <= 1), X ~ Bin(3, 1/2) = 2 * 4/8
    assert (r.ci_low, r.ci_high) == pytest.approx(paired_difference_interval(1, 2, 1, 0))
    n = rows["noiace_split"]
    assert (n.pairs, n.b, n.c, n.model_rate, n.baseline_rate) == (5, 0, 3, 0.0, 0.6)
    assert n.p_value == pytest.approx(mcnemar_exact_p(0, 3)) == pytest.approx(0.25)
    assert report.unpaired == ["act/lift_board s1"]  # said once, never guessed from the totals


def test_cli_warns_once_about_results_without_outcomes(results, tmp_path, make_run, capsys):
    variant = tmp_path / "cap"
    write(variant, "iace_split", 0, [0, 0, 1, 1, 1], make_run)
    assert main([str(results), f"capmatch={variant}"]) == 0
    out = capsys.readouterr()
    warnings = [x for x in out.err.splitlines() if "per-episode outcomes" in x]
    assert len(warnings) == 1 and "act/lift_board s1" in warnings[0] and "left out" in warnings[0]
    table = [x for x in out.out.splitlines() if x.startswith("| lift_board")]
    assert [x.split(" | ")[1] for x in table] == ["iace_split", "iace_split[capmatch]", "noiace_split"]
    assert "| lift_board | iace_split | 4 | 0 | 75.0 | 50.0 | +25.0 [" in table[0]
    # capmatch vs act: (0,1) (0,1) (1,0) (1,0) (1,1) -> b=2, c=2, same rate; no run.json precision: ?
    assert "| 5 | 0 | 60.0 | 60.0 | +0.0 [" in table[1] and table[1].endswith("| 2 | 2 | 1 | ? |")
    assert "Newcombe" in out.out and "McNemar" in out.out
    assert main([str(results), "--format", "json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["baseline"] == "act" and [r["model"] for r in doc["rows"]] == ["iace_split", "noiace_split"]


def test_mismatched_results_are_reported_not_paired(tmp_path, make_run):
    write(tmp_path, "act", 0, [1, 0, 1], make_run)
    write(tmp_path, "iace_split", 0, [1, 1, 1], make_run, execution={"mode": "ensemble", "k": 0.01})
    bad = write(tmp_path, "noiace_split", 0, [1, 0, 1], make_run)
    doc = json.loads((bad / "eval" / "eval_results.json").read_text())
    doc["per_episode_success"] = [1, 0]  # not aligned with eval_seeds
    (bad / "eval" / "eval_results.json").write_text(json.dumps(doc))
    write(tmp_path, "noiace_single", 0, [1, 1, 1], make_run, first_seed=200000)  # no common evaluation seed
    report = compare(find_runs(tmp_path))
    assert report.rows == []
    assert any("execution" in p and "not paired" in p for p in report.problems)
    assert any("does not align" in p for p in report.problems)
    with pytest.raises(UserError, match="--baseline act: no other model"):
        main([str(tmp_path)])
    with pytest.raises(UserError, match="--baseline nobody"):
        main([str(tmp_path), "--baseline", "nobody"])


def _precision(run, precision):
    doc = json.loads((run / "run.json").read_text())
    (run / "run.json").write_text(json.dumps({**doc, "precision": precision}))


def test_pairs_say_when_the_two_runs_trained_in_different_precisions(tmp_path, make_run, capsys):
    for seed, act_p, split_p in ((0, "bf16", "fp32"), (1, "fp32", "fp32")):
        _precision(write(tmp_path, "act", seed, [1, 0, 1], make_run), act_p)
        _precision(write(tmp_path, "iace_split", seed, [1, 1, 0], make_run), split_p)
    _precision(write(tmp_path, "noiace_split", 0, [0, 0, 1], make_run), "bf16")
    rows = {r.model: r for r in compare(find_runs(tmp_path)).rows}
    assert rows["iace_split"].precision == "s0 fp32 vs bf16, s1 fp32"  # model's precision first
    assert rows["noiace_split"].precision == "bf16"
    assert main([str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "| precision |" in out and out.splitlines()[-1].endswith("| bf16 |") and "a confound" in out


def test_each_training_seeds_difference_is_shown_beside_the_pooled_one(tmp_path, make_run, capsys):
    write(tmp_path, "act", 0, [1, 0, 0, 0], make_run)
    write(tmp_path, "iace_split", 0, [1, 1, 1, 0], make_run)  # seed 0: +2 of 4 = +50
    write(tmp_path, "act", 1, [1, 1, 0, 0], make_run)
    write(tmp_path, "iace_split", 1, [0, 1, 0, 0], make_run)  # seed 1: -1 of 4 = -25
    (row,) = compare(find_runs(tmp_path)).rows
    assert (row.seeds, row.seed_diffs, row.diff) == ([0, 1], [0.5, -0.25], 0.125)
    assert main([str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "| per seed |" in out and "| +12.5 [" in out and "] | s0 +50, s1 -25 | 2 | 1 |" in out
    write(tmp_path / "one", "act", 0, [1, 0], make_run)
    write(tmp_path / "one", "iace_split", 0, [1, 1], make_run)
    assert main([str(tmp_path / "one")]) == 0
    assert "per seed" not in capsys.readouterr().out  # one seed: nothing to add
