import itertools
import json

import numpy as np
import pytest
from scipy import stats

from act_iace.analysis.claims import check, main, orderings
from act_iace.analysis.runs import find_runs
from act_iace.analysis.stats import holm, mcnemar_exact_p

MODELS = ("act", "iace_single", "iace_split", "noiace_single", "noiace_split")
STAGES = {"handover_can": ("grasp", "place"), "hit_hammer": ("grasp", "hit"), "lift_board": ("grasp", "lift"),
          "open_lid": ("grasp", "open")}  # fmt: skip
KIND = {"handover_can": "async", "hit_hammer": "async", "lift_board": "sync", "open_lid": "sync"}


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


def _k(k, n=10):
    return [1] * k + [0] * (n - k)


def _claim(claims, start):
    (c,) = [c for c in claims if c.text.startswith(start)]
    return c


def _brute_sign_flip(d):
    d = np.asarray(d, float)
    means = [np.mean(np.array(s) * d) for s in itertools.product((1, -1), repeat=len(d))]
    return float(np.mean(np.abs(means) >= abs(d.mean()) - 1e-12))


def test_a_comparison_is_over_training_runs_with_the_library_statistics(tmp_path, make_run):
    root = tmp_path / "cpu"
    # lift_board, 5 seeds: iace_single - act = +30, +10, -10, +40, +20 points over 10 episodes each
    for seed, (ours, theirs) in enumerate([(8, 5), (6, 5), (4, 5), (9, 5), (7, 5)]):
        _write(root, make_run, "iace_single", "lift_board", seed, _k(ours))
        _write(root, make_run, "act", "lift_board", seed, _k(theirs))
    claim = _claim(check(find_runs(root)), "lift_board: `iace_single` ahead of `act`")
    (c,) = claim.comparisons
    d = [0.3, 0.1, -0.1, 0.4, 0.2]
    assert c.units == [f"lift_board s{s}" for s in range(5)] and c.unit_diffs == pytest.approx(d)
    assert c.diff == pytest.approx(0.18)
    assert c.p_value == pytest.approx(_brute_sign_flip(d))  # 4 of 32 sign patterns: 0.125
    ci = stats.ttest_1samp(d, 0).confidence_interval()
    assert (c.ci_low, c.ci_high) == pytest.approx((ci.low, ci.high))
    assert c.min_p == pytest.approx(2 / 32)
    # the episode-level test is kept, labelled: b = 3 + 1 + 4 + 2 (only iace_single), c = 1 (only act)
    assert (c.pairs, c.b, c.c) == (50, 10, 1) and c.networks_p == pytest.approx(mcnemar_exact_p(10, 1))
    # Holm within the claim set ("ahead of act": iace_single and iace_split; only iace_single is here)
    assert c.p_holm == pytest.approx(c.p_value) and claim.verdict == "undecided"


def test_holm_and_mcnemar_agree_with_the_libraries():
    from statsmodels.stats.multitest import multipletests

    p = [0.01, 0.04, 0.03, 0.2]
    assert holm(p) == pytest.approx(multipletests(p, method="holm")[1])
    for b, c in ((0, 0), (3, 7), (5, 5), (12, 1), (0, 9)):
        n = b + c
        expected = (
            1.0 if n == 0 else min(1.0, 2 * sum(stats.binom.pmf(k, n, 0.5) for k in range(min(b, c) + 1)))
        )
        assert mcnemar_exact_p(b, c) == pytest.approx(expected)


def test_large_seed_spread_leaves_undecided_what_episodes_would_call_decided(tmp_path, make_run):
    root = tmp_path / "cpu"
    # handover_can, 3 seeds of 50 episodes: iace_split - act = +60, -10, +50 (the seed moves both far more
    # than 50 episodes vary); pooled over episodes that is b = 60, c = 0-ish and McNemar p ~ 1e-15
    for seed, (ours, theirs) in enumerate([(40, 10), (10, 15), (45, 20)]):
        _write(root, make_run, "iace_split", "handover_can", seed, _k(ours, 50))
        _write(root, make_run, "act", "handover_can", seed, _k(theirs, 50))
    claim = _claim(check(find_runs(root)), "handover_can: `iace_split` ahead of `act`")
    (c,) = claim.comparisons
    assert c.networks_p < 1e-10  # "these trained networks differ": yes
    assert c.p_value == pytest.approx(0.5) and c.verdict == "undecided"  # "is iace_split better?": can't say
    assert c.min_p == pytest.approx(0.25)


def _kind_grid(root, make_run, ahead):
    """Two async tasks x 4 seeds (8 runs): iace_split solves 9 of 10, the others 9 - ahead[rival]."""
    for task in ("handover_can", "hit_hammer"):
        for seed in range(4):
            _write(root, make_run, "iace_split", task, seed, _k(9))
            for rival in MODELS:
                if rival != "iace_split":
                    _write(root, make_run, rival, task, seed, _k(9 - ahead[rival] - seed % 2))


def test_a_kind_claim_holds_only_when_every_comparison_holds_after_holm(tmp_path, make_run):
    _kind_grid(tmp_path / "a", make_run, {"act": 4, "iace_single": 4, "noiace_single": 4, "noiace_split": 4})
    claim = _claim(check(find_runs(tmp_path / "a")), "asynchronous tasks (hit_hammer, handover_can)")
    assert len(claim.comparisons) == 4 and all(len(c.units) == 8 for c in claim.comparisons)
    # every unit positive: p = 2/256 each, Holm over the four: 4 x 0.0078 = 0.031 < 0.05
    assert all(c.p_value == pytest.approx(2 / 256) for c in claim.comparisons)
    assert all(c.p_holm == pytest.approx(4 * 2 / 256) for c in claim.comparisons)
    assert claim.verdict == "holds" and claim.family == "async"
    # per task there are 4 runs: the task's own claim cannot decide
    task = _claim(check(find_runs(tmp_path / "a")), "handover_can (async)")
    assert task.verdict == "undecided" and all(c.min_p == pytest.approx(0.125) for c in task.comparisons)
    # one rival level with iace_split on half the runs: that comparison is undecided, so is the claim
    _kind_grid(tmp_path / "b", make_run, {"act": 4, "iace_single": 4, "noiace_single": 4, "noiace_split": 0})
    claim = _claim(check(find_runs(tmp_path / "b")), "asynchronous tasks")
    assert {c.rival: c.verdict for c in claim.comparisons}["noiace_split"] == "undecided"
    assert claim.verdict == "undecided"


def test_a_contradiction_needs_holm(tmp_path, make_run):
    # 8 lift_board + open_lid runs; noiace_single ahead of iace_single on 7 of 8 units, behind on one:
    # raw p = 4/256 = 0.0156, below 0.05 but not below 0.05 / 4 -> undecided, not contradicted
    for task in ("lift_board", "open_lid"):
        for seed in range(4):
            for m in MODELS:
                k = 5
                if m == "noiace_single":
                    k = 4 if (task, seed) == ("lift_board", 0) else 8
                _write(tmp_path, make_run, m, task, seed, _k(k))
    claim = _claim(check(find_runs(tmp_path)), "synchronous tasks")
    comp = {c.rival: c for c in claim.comparisons}["noiace_single"]
    assert comp.p_value == pytest.approx(_brute_sign_flip([-0.3] * 7 + [0.1]))
    assert comp.p_value < 0.05 < comp.p_holm and comp.verdict == "undecided"
    assert claim.verdict == "undecided"


def test_missing_cells_make_a_claim_wait(tmp_path, make_run):
    root = tmp_path / "cpu"
    for m in MODELS:
        _write(root, make_run, m, "lift_board", 0, [1, 0] * 5)
    _write(root, make_run, "iace_single", "lift_board", 1, [1, 0] * 5)
    _write(root, make_run, "act", "lift_board", 1, [1, 0] * 5)
    claim = _claim(check(find_runs(root)), "synchronous tasks (lift_board)")
    assert claim.verdict == "waits" and len(claim.comparisons) == 4
    assert claim.missing == [
        "iace_split/lift_board s1",
        "noiace_single/lift_board s1",
        "noiace_split/lift_board s1",
    ]
    assert {c.rival: c.units for c in claim.comparisons}["act"] == ["lift_board s0", "lift_board s1"]


def test_a_pooled_claim_waits_for_a_seed_one_of_its_tasks_already_has(tmp_path, make_run):
    root = tmp_path / "cpu"
    for seed in (0, 1):  # lift_board has seeds 0-1 of both models, handover_can only seed 0
        _write(root, make_run, "act", "lift_board", seed, [0] * 10)
        _write(root, make_run, "iace_single", "lift_board", seed, [1] * 10)
    _write(root, make_run, "act", "handover_can", 0, [0] * 10)
    _write(root, make_run, "iace_single", "handover_can", 0, [1] * 10)
    claims = check(find_runs(root))
    pooled = _claim(claims, "2 tasks: `iace_single` ahead of `act`")
    assert pooled.verdict == "waits"
    assert pooled.missing == ["act/handover_can s1", "iace_single/handover_can s1"]
    (c,) = pooled.comparisons  # what the cells so far say is still shown: 3 runs, 30 pairs
    assert c.units == ["handover_can s0", "lift_board s0", "lift_board s1"] and (c.pairs, c.b) == (30, 30)
    assert "handover_can s1" not in " ".join(_claim(claims, "asynchronous tasks").missing)


def test_a_precision_confound_is_flagged(tmp_path, make_run):
    _write(tmp_path, make_run, "act", "lift_board", 0, [0] * 10, precision="bf16")
    _write(tmp_path, make_run, "iace_single", "lift_board", 0, [1] * 10, precision="fp32")
    claim = _claim(check(find_runs(tmp_path)), "lift_board: `iace_single` ahead of `act`")
    assert claim.confounded and claim.comparisons[0].precision == "fp32 vs bf16"


def test_orderings_mark_ties(tmp_path, make_run, capsys):
    root = tmp_path / "cpu"
    for m, k in (("act", 3), ("iace_single", 7), ("noiace_single", 3)):
        _write(root, make_run, m, "lift_board", 0, _k(k))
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


def test_train_seeds_decide_on_the_seeds_every_cell_has(tmp_path, make_run, capsys):
    for m in MODELS:  # seed 0 complete; seed 1 under way
        _write(tmp_path, make_run, m, "lift_board", 0, [1] * 10 if m == "iace_single" else [0] * 10)
    _write(tmp_path, make_run, "act", "lift_board", 1, [1] * 10)

    def sync_claim(argv):
        assert main([str(tmp_path), "--format", "json", *argv]) == 0
        claims = json.loads(capsys.readouterr().out)["claims"]
        (claim,) = [c for c in claims if c["text"].startswith("synchronous tasks")]
        return claim

    assert sync_claim([])["verdict"] == "waits"
    first = sync_claim(["--train-seeds", "0"])  # one run per comparison: nothing can be decided
    assert first["verdict"] == "undecided" and {tuple(c["units"]) for c in first["comparisons"]} == {
        ("lift_board s0",)
    }


def test_cells_without_per_episode_outcomes_are_named(tmp_path, make_run):
    for m in MODELS[1:]:
        _write(tmp_path, make_run, m, "lift_board", 0, [1, 0] * 5)
    make_run(tmp_path, "act", "lift_board", 0, {"grasp": 10, "lift": 5}, episodes=10, kind="sync")
    claim = _claim(check(find_runs(tmp_path)), "synchronous tasks")
    assert claim.verdict == "waits" and len(claim.comparisons) == 3
    assert claim.missing == ["iace_single/lift_board paired with act"]


def test_brief_format_is_a_row_per_claim_and_a_column_per_mode(tmp_path, make_run, capsys):
    for seed, (ours, theirs) in enumerate([(9, 2), (8, 5), (10, 1)]):
        _write(tmp_path, make_run, "act", "lift_board", seed, _k(theirs))
        _write(tmp_path, make_run, "iace_single", "lift_board", seed, _k(ours))
    assert main([str(tmp_path), "--format", "brief"]) == 0
    out = capsys.readouterr().out.splitlines()
    assert out[0] == "| claim | primary |"
    (row,) = [line for line in out if line.startswith("| lift_board: `iace_single` ahead of `act` |")]
    ci = stats.ttest_1samp([0.7, 0.3, 0.9], 0).confidence_interval()
    interval = f"+63.3 [{100 * ci.low:+.1f}, {100 * ci.high:+.1f}]"
    assert row.endswith(f"| **undecided** (cannot decide: 3 training runs reach p >= 0.25): {interval} over "
                        "3 runs (p = 0.25, Holm 0.25) |")  # fmt: skip
    (sync,) = [line for line in out if line.startswith("| synchronous tasks (lift_board)")]
    assert "**waits** (for iace_split/lift_board s0,1,2, noiace_single/lift_board s0,1,2," in sync
    assert "+63 vs `act` (Holm p = " in sync


def test_a_contradiction_before_every_cell_is_in_says_which_are_still_out(tmp_path, make_run, capsys):
    for task in ("lift_board", "open_lid"):
        for seed in range(4):
            _write(tmp_path, make_run, "act", task, seed, [1] * 10)
            _write(tmp_path, make_run, "iace_single", task, seed, [0] * 10)
    assert main([str(tmp_path), "--format", "brief"]) == 0
    (sync,) = [x for x in capsys.readouterr().out.splitlines() if x.startswith("| synchronous tasks")]
    assert "**contradicted** (so far; waits for iace_split/lift_board s0,1,2,3, " in sync


def test_brief_format_says_one_run_in_the_singular(tmp_path, make_run, capsys):
    _write(tmp_path, make_run, "act", "lift_board", 0, _k(2))
    _write(tmp_path, make_run, "iace_single", "lift_board", 0, _k(9))
    assert main([str(tmp_path), "--format", "brief"]) == 0
    (row,) = [line for line in capsys.readouterr().out.splitlines()
              if line.startswith("| lift_board: `iace_single` ahead of `act` |")]  # fmt: skip
    assert row.endswith("| **undecided** (cannot decide: 1 training run reaches p >= 1): +70.0 [—, —] over "
                        "1 run (p = 1, Holm 1) |")  # fmt: skip


def test_ties_on_a_ceiling_task_lower_no_floor(tmp_path, make_run, capsys):
    """A tie (both runs 10 of 10 on open_lid) flips to itself under the sign-flip test: 6 units of which 3
    are ties can reach no lower p than the 3 others alone, 2 / 2^3, and the row says so."""
    for seed, (ours, theirs) in enumerate([(9, 2), (8, 5), (10, 1)]):
        _write(tmp_path, make_run, "act", "lift_board", seed, _k(theirs))
        _write(tmp_path, make_run, "iace_single", "lift_board", seed, _k(ours))
        _write(tmp_path, make_run, "act", "open_lid", seed, _k(10))
        _write(tmp_path, make_run, "iace_single", "open_lid", seed, _k(10))
    claim = _claim(check(find_runs(tmp_path)), "2 tasks: `iace_single` ahead of `act`")
    (c,) = claim.comparisons
    assert len(c.units) == 6 and c.unit_diffs.count(0.0) == 3
    assert c.p_value == pytest.approx(_brute_sign_flip(c.unit_diffs)) == pytest.approx(0.25)
    assert c.min_p == pytest.approx(0.25)  # not 2 / 2^6
    assert main([str(tmp_path), "--format", "brief"]) == 0
    (row,) = [
        x
        for x in capsys.readouterr().out.splitlines()
        if x.startswith("| 2 tasks: `iace_single` ahead of `act`")
    ]
    assert "(cannot decide: 6 training runs, 3 of them ties, reach p >= 0.25)" in row
