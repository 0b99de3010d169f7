import json

import numpy as np
import pytest
from scipy import stats

from act_iace.analysis.runs import find_runs
from act_iace.analysis.seed_power import TaskSpread, main, runs_needed, size_of_tests, spread, unit_sd


def _write(root, make_run, model, task, seed, k, n=50):
    run = make_run(root, model, task, seed, {"grasp": n, "place": k}, episodes=n, kind="async")
    path = run / "eval" / "eval_results.json"
    doc = json.loads(path.read_text())
    doc.update(per_episode_success=[1] * k + [0] * (n - k))
    path.write_text(json.dumps(doc))


def test_spread_is_the_overdispersion_of_the_seeds(tmp_path, make_run):
    for seed, k in enumerate((19, 41, 28)):  # 38, 82, 56 %: act on handover_can, chunked, in results/cpu
        _write(tmp_path, make_run, "act", "handover_can", seed, k)
        _write(tmp_path, make_run, "iace_split", "handover_can", seed, 25)
    rows, tasks = spread(find_runs(tmp_path))
    act = next(r for r in rows if r.model == "act")
    rates = np.array([0.38, 0.82, 0.56])
    pooled = rates.mean()
    assert act.ratio == pytest.approx(np.var(rates, ddof=1) / (pooled * (1 - pooled) / 50))
    assert act.ratio == pytest.approx(10.1, abs=0.05)
    table = [[19, 41, 28], [31, 9, 22]]
    assert act.chi2_p == pytest.approx(stats.chi2_contingency(table)[1])
    same = next(r for r in rows if r.model == "iace_split")
    assert same.ratio == 0 and same.chi2_p == pytest.approx(1.0)
    (t,) = tasks  # between-seed variance: act's observed minus binomial, iace_split's 0, averaged
    between = np.var(rates, ddof=1) - pooled * (1 - pooled) / 50
    assert t.sigma_b == pytest.approx(np.sqrt(between / 2))


def test_a_model_against_itself_keeps_the_level_over_runs_but_not_over_episodes():
    spread_ = TaskSpread("handover_can", mean_rate=0.45, sigma_b=0.2, episodes=50)
    row = size_of_tests(spread_, units=12, sims=300, alpha=0.05)
    se = np.sqrt(0.05 * 0.95 / 300)
    assert row.sign_flip <= 0.05 + 3 * se  # exact over runs: at most its level
    assert row.mcnemar > 0.3  # episodes as the unit: a same-model grid called different most of the time
    flat = size_of_tests(TaskSpread("t", 0.45, 0.0, 50), units=12, sims=300, alpha=0.05)
    assert flat.mcnemar <= 0.05 + 3 * se  # with no seed spread, McNemar is right too


def test_runs_needed_is_statsmodels_t_power(tmp_path, make_run):
    from statsmodels.stats.power import TTestPower

    need = runs_needed(0.2, groups=3, df=6, diff=0.1, power=0.8, alpha=0.05)
    n = TTestPower().solve_power(effect_size=0.5, alpha=0.05, power=0.8)
    assert need.units["alpha"] == int(np.ceil(n)) == 34
    assert need.units["alpha/4"] > need.units["alpha"]
    assert need.seeds_per_cell["alpha"] == {"a kind (4 tasks)": 9, "all 8 tasks": 5}
    kind = 0.2 * TTestPower().solve_power(nobs=12, alpha=0.05, power=0.8)
    assert need.detectable_3_seeds["alpha"]["a kind (4 tasks)"] == pytest.approx(kind)
    # the achieved power at that many units is at least the power asked for (and one fewer falls short)
    assert TTestPower().power(0.5, 34, 0.05) >= 0.8 > TTestPower().power(0.5, 33, 0.05)


def test_unit_sd_pools_each_groups_spread_around_its_own_mean(tmp_path, make_run):
    # act - iace_split on 3 seeds: +10, +30, +20 points (mean +20): spread 10 points, 2 d.f.
    for seed, (a, b) in enumerate(((30, 25), (40, 25), (35, 25))):
        _write(tmp_path, make_run, "act", "handover_can", seed, a)
        _write(tmp_path, make_run, "iace_split", "handover_can", seed, b)
    sd, groups, df = unit_sd(find_runs(tmp_path))
    assert (groups, df) == (1, 2) and sd == pytest.approx(0.10)


@pytest.mark.parametrize(
    "argv, message",
    [
        (["--alpha", "2"], "--alpha 2.0 / --power 0.8: both must be in (0, 1)"),
        (["--diff", "0"], "--diff 0.0: must be in (0, 100] points"),
        (["--sims", "3"], "--sims 3: must be >= 10"),
    ],
)
def test_cli_bad_options_are_one_line_and_exit_2(tmp_path, argv, message, capsys):
    from act_iace.user_errors import run_main

    argv = [str(tmp_path), *argv]
    with pytest.raises(SystemExit) as exit_:
        run_main(lambda: main(argv), "seed_power", argv=argv)
    assert exit_.value.code == 2 and capsys.readouterr().err == f"seed_power: error: {message}\n"


def test_cli_prints_the_three_tables(tmp_path, make_run, capsys):
    for seed, (a, b) in enumerate(((30, 25), (40, 20), (35, 28))):
        _write(tmp_path, make_run, "act", "handover_can", seed, a)
        _write(tmp_path, make_run, "iace_split", "handover_can", seed, b)
    assert main([str(tmp_path), "--sims", "20"]) == 0
    out = capsys.readouterr().out
    assert "| handover_can | act | 0,1,2 | 60, 80, 70 |" in out
    assert "**A model against itself**" in out and "**Training runs needed**" in out
