import json
import math

import pytest

from act_iace.analysis.power import main
from act_iace.analysis.stats import detectable_difference, mcnemar_exact_p, mcnemar_power


def brute_force_power(n, pd, diff, alpha=0.05):
    """Enumerate every (b, c, concordant) outcome of n pairs: the definition, without the critical value."""
    pb, pc = (pd + diff) / 2, (pd - diff) / 2
    total = 0.0
    for b in range(n + 1):
        for c in range(n - b + 1):
            if b > c and mcnemar_exact_p(b, c) <= alpha:
                ways = math.comb(n, b) * math.comb(n - b, c)
                total += ways * pb**b * pc**c * (1 - pd) ** (n - b - c)
    return total


def test_power_hand_computed():
    # every discordant pair is the model's (q = 1): reject when m >= 6 of Bin(10, 1/2), since
    # 2 / 2^6 = 0.031 <= 0.05 < 2 / 2^5; P(m >= 6) = (210 + 120 + 45 + 10 + 1) / 1024
    assert mcnemar_power(10, 0.5, 0.5) == pytest.approx(386 / 1024)


@pytest.mark.parametrize("n, pd, diff", [(12, 0.3, 0.1), (20, 0.4, 0.25), (15, 0.2, 0.0), (9, 0.6, -0.2)])
def test_power_matches_enumeration(n, pd, diff):
    assert mcnemar_power(n, pd, diff) == pytest.approx(brute_force_power(n, pd, diff), abs=1e-9)


def test_power_grows_with_pairs_and_difference_and_respects_the_level():
    assert mcnemar_power(150, 0.3, 0.0) <= 0.025 + 1e-9  # one direction of a two-sided 5% test
    assert mcnemar_power(50, 0.3, 0.1) < mcnemar_power(150, 0.3, 0.1) < mcnemar_power(300, 0.3, 0.1)
    assert mcnemar_power(150, 0.3, 0.05) < mcnemar_power(150, 0.3, 0.1) < mcnemar_power(150, 0.3, 0.2)


def test_detectable_difference_is_the_threshold():
    d = detectable_difference(150, 0.3, power=0.8)
    assert mcnemar_power(150, 0.3, d) >= 0.8 > mcnemar_power(150, 0.3, d - 2e-3)
    assert detectable_difference(150, 0.3) > detectable_difference(450, 0.3)
    # 10 pairs at 10% discordance rarely give the 6 discordant pairs the test needs
    assert detectable_difference(10, 0.1) is None


def test_power_rejects_impossible_alternatives():
    with pytest.raises(ValueError, match="exceeds the discordant rate"):
        mcnemar_power(50, 0.1, 0.2)
    with pytest.raises(ValueError, match="discordant"):
        mcnemar_power(50, 0.0, 0.0)


def _write(root, make_run, model, seed, outcomes):
    n = len(outcomes)
    run = make_run(
        root, model, "lift_board", seed, {"grasp": n, "lift": sum(outcomes)}, episodes=n, kind="sync"
    )
    path = run / "eval" / "eval_results.json"
    doc = json.loads(path.read_text())
    doc.update(eval_seeds=list(range(100000, 100000 + n)), per_episode_success=list(outcomes),
               execution={"mode": "chunk", "chunk_steps": 25})  # fmt: skip
    path.write_text(json.dumps(doc))


def test_cli_reads_the_discordant_rate_from_results(tmp_path, make_run, capsys):
    root = tmp_path / "cpu"
    _write(root, make_run, "act", 0, [1, 1, 0, 0, 1, 1, 0, 1, 0, 1])
    # discordant: 3 of 10 (b = 2, c = 1)
    _write(root, make_run, "iace_split", 0, [1, 0, 1, 0, 1, 1, 1, 1, 0, 1])
    assert main([str(root), "--seeds", "1,3", "--format", "json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    (row,) = doc["rows"]
    assert (row["task"], row["pairs_per_seed"], row["discordant"]) == ("lift_board", 10, pytest.approx(0.3))
    assert row["detectable"]["3"] == pytest.approx(detectable_difference(30, 0.3), abs=1e-9)
    assert main([str(root)]) == 0
    assert "| lift_board | 10 | 30.0% |" in capsys.readouterr().out


@pytest.mark.parametrize(
    "argv, message",
    [
        (["--discordant", "1.5"], "--discordant '1.5': each rate must be in (0, 1]"),
        (["--discordant", "x"], "--discordant 'x': expected comma-separated numbers"),
        ([], "results: give one or more results directories, or --discordant"),
        (["--discordant", "0.2", "--seeds", "0"], "--seeds '0': expected positive whole numbers"),
    ],
)
def test_cli_bad_options_are_one_line_and_exit_2(argv, message, capsys):
    from act_iace.user_errors import run_main

    with pytest.raises(SystemExit) as exit_:
        run_main(lambda: main(argv), "power", argv=argv)
    err = capsys.readouterr().err
    assert exit_.value.code == 2 and err == f"power: error: {message}\n"
