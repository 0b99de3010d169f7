import pytest

from act_iace.analysis.paper_table import build, main
from act_iace.analysis.runs import find_runs

KIND = {"hit_hammer": "async", "handover_can": "async", "lift_board": "sync", "transfer_cube": "anchor"}


def _run(root, make_run, model, task, seed, k, n=10):
    make_run(root, model, task, seed, {"grasp": n, "done": k}, episodes=n, kind=KIND[task])


def test_the_paper_layout_groups_kinds_and_gives_their_means(tmp_path, make_run, capsys):
    for seed, k in enumerate((2, 6)):
        _run(tmp_path, make_run, "act", "handover_can", seed, k)  # 20, 60: mean 40
    _run(tmp_path, make_run, "act", "hit_hammer", 0, 8)
    _run(tmp_path, make_run, "act", "lift_board", 0, 5)
    _run(tmp_path, make_run, "act", "transfer_cube", 0, 10)
    _run(tmp_path, make_run, "iace_split", "handover_can", 0, 9)  # no hit_hammer: no async mean
    t = build(find_runs(tmp_path), None)
    assert t.blocks == [("async", ["hit_hammer", "handover_can"]), ("sync", ["lift_board"]),
                        ("anchor", ["transfer_cube"])]  # fmt: skip
    assert main([str(tmp_path)]) == 0
    out = capsys.readouterr().out.splitlines()
    head = "| model | hit_hammer | handover_can | **async mean** | lift_board | **sync mean** |"
    assert out[0] == head + " transfer_cube |"
    assert out[2] == "| `act` | 80.0 | 40.0 (20-60) | **60.0** | 50.0 | **50.0** | 100.0 |"
    assert out[3] == "| `iace_split` | — | 90.0 | — | — | — | — |"
    assert "mean over training seeds 0, 1" in out[5] and "(evaluation seeds 100000-100009)" in out[5]


def test_the_figure_is_written(tmp_path, make_run, capsys):
    for seed, k in enumerate((2, 6, 9)):
        _run(tmp_path / "r", make_run, "act", "handover_can", seed, k)
        _run(tmp_path / "r", make_run, "iace_split", "handover_can", seed, 10 - k)
    png = tmp_path / "fig" / "seeds.png"
    assert main([str(tmp_path / "r"), "--figure", str(png)]) == 0
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and png.stat().st_size > 5000
    assert not list(png.parent.glob("*.tmp*"))


def test_the_figure_has_a_row_of_panels_per_kind_and_a_dot_per_seed_and_mode(tmp_path, make_run):
    import matplotlib

    matplotlib.use("Agg")
    from act_iace.analysis.paper_table import seed_dots_figure

    for seed, k in enumerate((2, 6, 9)):
        _run(tmp_path, make_run, "act", "handover_can", seed, k)
    _run(tmp_path, make_run, "act", "hit_hammer", 0, 8)
    _run(tmp_path, make_run, "iace_split", "lift_board", 0, 5)
    t = build(find_runs(tmp_path), None)
    fig = seed_dots_figure([t, t])  # two "modes": each panel's bars and dots twice, side by side
    shown = [ax for ax in fig.axes if ax.axison]
    titles = ["hit_hammer (async)", "handover_can (async)", "lift_board (sync)"]
    assert [ax.get_title() for ax in shown] == titles
    assert len(fig.axes) == 4  # 2 rows (async, sync) x 2 columns, the sync row's second panel hidden
    handover = shown[1]
    dots = [len(c.get_offsets()) for c in handover.collections]
    assert dots == [3, 3]  # act's three training seeds, once per mode
    assert [round(b.get_height(), 1) for b in handover.patches] == [56.7, 56.7]  # mean of 20, 60, 90
    assert [tick.get_text() for tick in handover.get_xticklabels()] == ["act", "iace_split"]


def test_no_results_is_one_line_and_exit_2(tmp_path, capsys):
    from act_iace.user_errors import run_main

    argv = [str(tmp_path)]
    with pytest.raises(SystemExit) as exit_:
        run_main(lambda: main(argv), "paper_table", argv=argv)
    err = capsys.readouterr().err
    assert (
        exit_.value.code == 2
        and err == f"paper_table: error: results: no evaluated run in {tmp_path} for mode None\n"
    )


GRID = """hydra:
  sweeper:
    params:
      seed: 0,1
      task: handover_can,lift_board,fold_towel,open_lid
      model: act,iace_split,noiace_split
"""


def test_a_grid_shows_its_every_task_and_model_and_counts_its_cells(tmp_path, make_run, capsys):
    _run(tmp_path / "r", make_run, "act", "handover_can", 0, 2)
    _run(tmp_path / "r", make_run, "act", "handover_can", 1, 6)
    _run(tmp_path / "r", make_run, "iace_split", "handover_can", 0, 9)
    _run(tmp_path / "r", make_run, "act", "lift_board", 0, 5)
    _run(tmp_path / "r", make_run, "act", "hit_hammer", 0, 8)  # not a grid cell: shown, not counted
    (tmp_path / "grid.yaml").write_text(GRID)
    assert main([str(tmp_path / "r"), "--grid", str(tmp_path / "grid.yaml")]) == 0
    out = capsys.readouterr().out.splitlines()
    # fold_towel (async) and open_lid (sync) have no result: columns of "—", their kinds from sim_envs;
    # a kind's mean is over the tasks some model has, and its header says how many of the kind's tasks
    assert out[0] == ("| model | fold_towel | hit_hammer | handover_can | **async mean** (2 of 3) | open_lid"
                      " | lift_board | **sync mean** (1 of 2) |")  # fmt: skip
    assert out[2] == "| `act` | — | 80.0 | 40.0 (20-60) | **60.0** | — | 50.0 | **50.0** |"
    assert out[3] == "| `iace_split` | — | — | 90.0 | — | — | — | — |"
    assert out[4] == "| `noiace_split` | — | — | — | — | — | — | — |"  # a grid model with no cell yet
    assert "4 of the grid's 24 cells are in." in out[6]
    assert main([str(tmp_path / "r"), "--grid", str(tmp_path / "grid.yaml"), "--train-seeds", "0"]) == 0
    caption = capsys.readouterr().out.splitlines()[6]
    assert "3 of the grid's 12 cells are in." in caption
    assert "final-stage success (%), training seed 0, of 10 evaluation episodes" in caption  # no range


def test_a_grid_task_of_no_known_kind_comes_last(tmp_path, make_run, capsys):
    _run(tmp_path / "r", make_run, "act", "handover_can", 0, 2)
    (tmp_path / "grid.yaml").write_text(GRID.replace("fold_towel", "fold_socks"))
    assert main([str(tmp_path / "r"), "--grid", str(tmp_path / "grid.yaml")]) == 0
    head = capsys.readouterr().out.splitlines()[0]
    tail = "| open_lid | lift_board | **sync mean** (0 of 2) | fold_socks |"
    assert head == "| model | handover_can | **async mean** " + tail


def test_the_kinds_a_task_with_no_result_gets_are_the_sim_tasks():
    from act_iace.analysis.table import TASK_KINDS
    from sim_envs import TASKS

    assert TASK_KINDS == {name: task.kind for name, task in TASKS.items()}
