import json

import pytest

from act_iace.evaluation.claims import check, main, orderings
from act_iace.evaluation.runs import find_runs
from act_iace.evaluation.stats import mcnemar_exact_p, paired_difference_interval

MODELS = ("act", "iace_single", "iace_split", "noiace_single", "noiace_split")
STAGES = {"handover_can": ("grasp", "place"), "lift_board": ("grasp", "lift")}
KIND = {"handover_can": "async", "lift_board": "sync"}


def _write(root, make_run, model, task, seed, outcomes, precision=None):
    n = len(outcomes)
    first, last = STAGES[task]
    run = make_run(root, model, task, seed, {first: n, last: sum(outcomes)}, episodes=n, kind=KIND[task])
    path = run / "eval" / "eval_results.json"
    doc = json.loads(path.read_text())
    doc.update(eval_seeds=list(range(100000, 100000 + n)), per_episode_success=list(outcomes))
    path.write_text(json.dumps(doc))
    if precision is not None:
        meta = json.loads((run / "run.json").read_text())
        (run / "run.json").write_text(json.dumps({**meta, "precision": precision}))


def _claim(claims, start):
    (c,) = [c for c in claims if c.text.startswith(start)]
    return c


def test_a_claim_holds_only_when_every_comparison_does(tmp_path, make_run):
    root = tmp_path / "cpu"
    # handover_can: iace_split solves 20 of 20, every other model 5 of 20 (b = 15, c = 0: p = 6e-5)
    for m in MODELS:
        _write(root, make_run, m, "handover_can", 0, [1] * 20 if m == "iace_split" else [1] * 5 + [0] * 15)
    claims = check(find_runs(root))
    best = _claim(claims, "handover_can (async)")
    assert best.verdict == "holds" and len(best.comparisons) == 4
    assert all(c.verdict == "holds" and c.diff == pytest.approx(0.75) for c in best.comparisons)
    assert best.comparisons[0].p_value == pytest.approx(mcnemar_exact_p(15, 0))
    # one rival as good as iace_split: that comparison is undecided, so the claim is too
    _write(root, make_run, "noiace_split", "handover_can", 1, [1] * 20)
    _write(root, make_run, "iace_split", "handover_can", 1, [1] * 20)
    for m in ("act", "iace_single", "noiace_single"):
        _write(root, make_run, m, "handover_can", 1, [1] * 5 + [0] * 15)
    best = _claim(check(find_runs(root)), "handover_can (async)")
    rival = {c.rival: c for c in best.comparisons}["noiace_split"]
    assert rival.seeds == [0, 1] and rival.seed_diffs == pytest.approx([0.75, 0.0])
    assert rival.pairs == 40 and rival.b == 15 and rival.c == 0  # still decided pooled over both seeds
    assert best.verdict == "holds"


def test_contradiction_needs_the_bonferroni_level(tmp_path, make_run):
    root = tmp_path / "cpu"
    # lift_board, 4 comparisons: noiace_single beats iace_single with b = 0, c = 6 (p = 0.031, above
    # 0.05 / 4) and then with c = 8 (p = 0.0078, below it)
    base = [1] * 10 + [0] * 10
    for c, verdict in ((6, "undecided"), (8, "contradicted")):
        root = tmp_path / f"cpu{c}"
        for m in MODELS[:3] + MODELS[4:]:
            _write(root, make_run, m, "lift_board", 0, base)
        _write(root, make_run, "noiace_single", "lift_board", 0, [1] * (10 + c) + [0] * (10 - c))
        claim = _claim(check(find_runs(root)), "lift_board (sync)")
        comp = {x.rival: x for x in claim.comparisons}["noiace_single"]
        assert comp.verdict == "contradicted" and comp.p_value == pytest.approx(mcnemar_exact_p(0, c))
        assert claim.verdict == verdict


def test_missing_cells_make_a_claim_wait_and_pooled_claims_add_the_tasks(tmp_path, make_run):
    root = tmp_path / "cpu"
    lift = {"act": [1] * 4 + [0] * 6, "iace_single": [1] * 8 + [0] * 2, "noiace_single": [0] * 10}
    hand = {"act": [0, 1] * 5, "iace_single": [1] * 10, "noiace_single": [1] * 10}
    for m, out in lift.items():
        _write(root, make_run, m, "lift_board", 0, out, precision="bf16")
    for m, out in hand.items():
        _write(root, make_run, m, "handover_can", 0, out, precision="fp32")
    claims = check(find_runs(root))
    assert _claim(claims, "handover_can (async)").verdict == "waits"
    assert _claim(claims, "handover_can (async)").missing == [
        "iace_split/handover_can s0",
        "noiace_split/handover_can s0",
    ]
    pooled = _claim(claims, "handover_can + lift_board, pooled: `iace_single` ahead of `act`")
    (c,) = pooled.comparisons
    # lift_board: a = 4, b = 4, c = 0, d = 2; handover_can: a = 5, b = 5, c = 0, d = 0
    assert (c.pairs, c.b, c.c) == (20, 9, 0) and c.diff == pytest.approx(0.45)
    assert (c.ci_low, c.ci_high) == pytest.approx(paired_difference_interval(9, 9, 0, 2))
    assert c.precision == "bf16; fp32" and not pooled.confounded
    assert pooled.verdict == "holds" and pooled.missing == []
    split = _claim(claims, "handover_can + lift_board, pooled: `iace_split` ahead of `act`")
    assert split.verdict == "waits" and split.comparisons == []


def test_a_precision_confound_is_flagged(tmp_path, make_run):
    root = tmp_path / "cpu"
    _write(root, make_run, "act", "lift_board", 0, [0] * 10, precision="bf16")
    _write(root, make_run, "iace_single", "lift_board", 0, [1] * 10, precision="fp32")
    claim = _claim(check(find_runs(root)), "lift_board, pooled: `iace_single` ahead of `act`")
    assert claim.confounded and claim.comparisons[0].precision == "fp32 vs bf16"


def test_orderings_mark_ties(tmp_path, make_run, capsys):
    root = tmp_path / "cpu"
    for m, k in (("act", 3), ("iace_single", 7), ("noiace_single", 3)):
        _write(root, make_run, m, "lift_board", 0, [1] * k + [0] * (10 - k))
    make_run(root, "noiace_split", "lift_board", 0, {"grasp": 10, "lift": 9}, episodes=10, kind="sync")
    make_run(root, "noiace_split", "lift_board", 0, {"grasp": 10, "lift": 1}, episodes=10, kind="sync",
             name="again")  # fmt: skip
    (o,) = orderings(find_runs(root), None)
    assert [m for m, _, _ in o.models] == ["iace_single", "act", "noiace_single"]  # the duplicate left out
    assert main([str(root)]) == 0
    assert "| lift_board | primary | iace_single 70 > act 30 = noiace_single 30 |" in capsys.readouterr().out


@pytest.mark.parametrize(
    "argv, message",
    [
        (["--alpha", "1.5"], "--alpha 1.5: must be in (0, 1)"),
        (["--mode", ","], "--mode ',': no mode named"),
        (["--train-seeds", "0,x"], "--train-seeds '0,x': give training seeds as integers, e.g. 0 or 0,1"),
    ],
)
def test_cli_bad_options_are_one_line_and_exit_2(tmp_path, argv, message, capsys):
    from act_iace.user_errors import run_main

    argv = [str(tmp_path), *argv]
    with pytest.raises(SystemExit) as exit_:
        run_main(lambda: main(argv), "claims", argv=argv)
    assert exit_.value.code == 2 and capsys.readouterr().err == f"claims: error: {message}\n"


def test_cli_without_sync_or_async_results_says_so(tmp_path, capsys):
    from act_iace.user_errors import run_main

    argv = [str(tmp_path)]
    with pytest.raises(SystemExit) as exit_:
        run_main(lambda: main(argv), "claims", argv=argv)
    err = capsys.readouterr().err
    assert exit_.value.code == 2 and err.startswith("claims: error: results: no synchronous or asynchronous")


def test_a_claim_waits_for_the_seeds_other_models_have(tmp_path, make_run):
    root = tmp_path / "cpu"
    for m in MODELS:
        _write(root, make_run, m, "lift_board", 0, [1, 0] * 5)
    _write(root, make_run, "iace_single", "lift_board", 1, [1, 0] * 5)
    _write(root, make_run, "act", "lift_board", 1, [1, 0] * 5)
    claim = _claim(check(find_runs(root)), "lift_board (sync)")
    assert claim.verdict == "waits" and len(claim.comparisons) == 4
    assert claim.missing == [
        "iace_split/lift_board s1",
        "noiace_single/lift_board s1",
        "noiace_split/lift_board s1",
    ]
    assert {c.rival: c.seeds for c in claim.comparisons}["act"] == [0, 1]


def test_a_pooled_claim_waits_for_a_seed_one_of_its_tasks_already_has(tmp_path, make_run):
    root = tmp_path / "cpu"
    for seed in (0, 1):  # lift_board has seeds 0-1 of both models, handover_can only seed 0
        _write(root, make_run, "act", "lift_board", seed, [0] * 10)
        _write(root, make_run, "iace_single", "lift_board", seed, [1] * 10)
    _write(root, make_run, "act", "handover_can", 0, [0] * 10)
    _write(root, make_run, "iace_single", "handover_can", 0, [1] * 10)
    claims = check(find_runs(root))
    pooled = _claim(claims, "handover_can + lift_board, pooled: `iace_single` ahead of `act`")
    assert pooled.verdict == "waits"
    assert pooled.missing == ["act/handover_can s1", "iace_single/handover_can s1"]
    (c,) = pooled.comparisons  # what the cells so far say is still shown: 30 pairs, all for iace_single
    assert (c.pairs, c.b, c.c) == (30, 30, 0)
    # a task's own claim wants only the seeds of that task
    assert "handover_can s1" not in " ".join(_claim(claims, "handover_can (async)").missing)


def test_train_seeds_decide_on_the_seeds_every_cell_has(tmp_path, make_run, capsys):
    root = tmp_path / "cpu"
    for m in MODELS:  # seed 0 complete, iace_single clearly first
        _write(root, make_run, m, "lift_board", 0, [1] * 10 if m == "iace_single" else [0] * 10)
    _write(root, make_run, "act", "lift_board", 1, [1] * 10)  # seed 1 under way

    def lift_board_claim(argv):
        assert main([str(root), "--format", "json", *argv]) == 0
        claims = json.loads(capsys.readouterr().out)["claims"]
        (claim,) = [c for c in claims if c["text"].startswith("lift_board (")]
        return claim

    assert lift_board_claim([])["verdict"] == "waits"
    first = lift_board_claim(["--train-seeds", "0"])
    assert first["verdict"] == "holds" and {tuple(c["seeds"]) for c in first["comparisons"]} == {(0,)}


def test_cells_without_per_episode_outcomes_are_named(tmp_path, make_run):
    root = tmp_path / "cpu"
    for m in MODELS[1:]:
        _write(root, make_run, m, "lift_board", 0, [1, 0] * 5)
    # results from before per-episode outcomes were kept: nothing to pair with
    make_run(root, "act", "lift_board", 0, {"grasp": 10, "lift": 5}, episodes=10, kind="sync")
    claim = _claim(check(find_runs(root)), "lift_board (sync)")
    assert claim.verdict == "waits" and len(claim.comparisons) == 3
    assert claim.missing == ["iace_single/lift_board paired with act"]


def test_brief_format_is_a_row_per_claim_and_a_column_per_mode(tmp_path, make_run, capsys):
    root = tmp_path / "cpu"
    _write(root, make_run, "act", "lift_board", 0, [0] * 10, precision="bf16")
    _write(root, make_run, "iace_single", "lift_board", 0, [1] * 10, precision="fp32")
    assert main([str(root), "--format", "brief"]) == 0
    out = capsys.readouterr().out.splitlines()
    assert out[0] == "| claim | primary |"
    (row,) = [line for line in out if line.startswith("| lift_board, pooled: `iace_single` ahead of `act` |")]
    p = f"{mcnemar_exact_p(10, 0):.2g}"
    lo, hi = (f"{100 * x:+.1f}" for x in paired_difference_interval(0, 10, 0, 0))
    assert row.endswith(f"| **holds**, confounded by precision: +100.0 [{lo}, {hi}] (p = {p}) |")
    (sync,) = [line for line in out if line.startswith("| lift_board (sync)")]
    assert (
        "**waits** (for iace_split/lift_board s0, noiace_single/lift_board s0, noiace_split/lift_board s0)"
        in sync
    )
    assert "+100 vs `act` (p = " in sync


def test_brief_warns_when_the_training_seeds_disagree(tmp_path, make_run, capsys):
    root = tmp_path / "cpu"
    _write(root, make_run, "act", "lift_board", 0, [1] * 6 + [0] * 4)
    _write(root, make_run, "iace_single", "lift_board", 0, [0] * 10)  # s0: -60
    _write(root, make_run, "act", "lift_board", 1, [0] * 10)
    _write(root, make_run, "iace_single", "lift_board", 1, [1] * 8 + [0] * 2)  # s1: +80
    _write(root, make_run, "act", "handover_can", 0, [0] * 10)
    _write(root, make_run, "iace_split", "handover_can", 0, [1] * 4 + [0] * 6)

    def row(start):
        assert main([str(root), "--format", "brief"]) == 0
        (line,) = [x for x in capsys.readouterr().out.splitlines() if x.startswith(start)]
        return line

    # pooled over the seeds: b = 8 (s1), c = 6 (s0), none both, 6 neither -> +10 points, p = 0.79
    p = f"{mcnemar_exact_p(8, 6):.2g}"
    lo, hi = (f"{100 * x:+.1f}" for x in paired_difference_interval(0, 8, 6, 6))
    split = f"(p = {p}; seeds split: s0 -60, s1 +80)"
    pooled = row("| handover_can + lift_board, pooled: `iace_single` ahead of `act` |")
    assert pooled.endswith(f": +10.0 [{lo}, {hi}] (lift_board alone) {split} |")
    assert f"+10 vs `act` {split}" in row("| lift_board (sync): `iace_single` ahead of each")
    assert "seeds split" not in row("| handover_can (async): `iace_split` ahead of each")  # one seed


def test_a_contradiction_before_every_cell_is_in_says_which_are_still_out(tmp_path, make_run, capsys):
    root = tmp_path / "cpu"
    _write(root, make_run, "act", "lift_board", 0, [1] * 10)
    _write(root, make_run, "iace_single", "lift_board", 0, [0] * 10)
    assert main([str(root), "--format", "brief"]) == 0
    (sync,) = [
        line for line in capsys.readouterr().out.splitlines() if line.startswith("| lift_board (sync)")
    ]
    assert (
        "**contradicted** (so far; waits for iace_split/lift_board s0, noiace_single/lift_board s0, " in sync
    )
