"""The results notebook executes on fixture runs (real tiny checkpoint + synthetic eval results)."""

import json
from pathlib import Path

import nbformat
from nbclient import NotebookClient

from act_iace.evaluation.rollout import EvalSettings, evaluate

ROOT = Path(__file__).resolve().parents[2]


def test_results_notebook_runs(tmp_path, monkeypatch, make_run, make_policy_run):
    outputs = tmp_path / "outputs"
    run = make_policy_run(outputs)
    evaluate(
        run, EvalSettings(episodes=1, mode="ensemble", max_steps=3, workers=1, videos=0), log=lambda *_: None
    )
    make_run(outputs, "act", "handover_can", 0, {"grasp": 20, "handover": 15, "place": 10})
    lifted = make_run(outputs, "act", "lift_board", 1, {"grasp": 3, "lift": 1}, kind="sync", episodes=5)
    rows = [{"step": 500, "val/l1": 0.2}, {"step": 1000, "val/l1": 0.1}]
    (lifted / "metrics.jsonl").write_text("".join(json.dumps(r) + "\n" for r in rows))
    chunked = json.loads((lifted / "eval" / "eval_results.json").read_text())
    chunk = {"mode": "chunk", "chunk_steps": 25}
    chunked.update(successes=4, stage_successes={"grasp": 5, "lift": 4}, execution=chunk,
                   per_episode_success=[1, 1, 1, 1, 0])  # fmt: skip
    (lifted / "eval" / "eval_results_chunk25.json").write_text(json.dumps(chunked))
    # the same model on training seed 2, the same five episodes: a seed pair (b = 3, c = 0)
    other = make_run(outputs, "act", "lift_board", 2, {"grasp": 5, "lift": 1}, kind="sync", episodes=5)
    chunked.update(
        seed=2, successes=1, stage_successes={"grasp": 5, "lift": 1}, per_episode_success=[0, 0, 0, 1, 0]
    )
    (other / "eval" / "eval_results_chunk25.json").write_text(json.dumps(chunked))
    monkeypatch.setenv("ACT_IACE_OUTPUTS", str(outputs))
    nb = nbformat.read(ROOT / "notebooks" / "results.ipynb", as_version=4)
    NotebookClient(
        nb, timeout=300, kernel_name="python3", resources={"metadata": {"path": str(ROOT)}}
    ).execute()
    text = "\n".join(
        o.get("text", "") + str(o.get("data", {}).get("text/markdown", ""))
        for c in nb.cells if c.cell_type == "code" for o in c.outputs
    )  # fmt: skip
    assert "4 run directories" in text
    assert "| act | 80.0 [" in text  # handover_can grasp 20/25
    images = [
        o for c in nb.cells if c.cell_type == "code" for o in c.outputs if "image/png" in o.get("data", {})
    ]
    assert "| `act` | 0.1 (s1 0.1) |" in text  # the curves' last values
    assert "| model | lift_board (sync), chunked (25) |" in text  # the modes' summary: chunk25 only here
    assert "| `act` | 50.0 [" in text  # lift_board chunked, mean of 4/5 (seed 1) and 1/5 (seed 2)
    assert "**One model, two training seeds** (from eval_results_chunk25.json)" in text
    assert (
        "| lift_board | act | chunked, a new chunk every 25 steps | 1 - 2 | 5 | 80.0 | 20.0 | +60.0 [" in text
    )
    # the claims, chunked only: lift_board has act alone, so its claim waits for the other four
    assert "| claim | chunked (25) |" in text
    assert (
        "| synchronous tasks (lift_board): `iace_single` ahead of each of the other four | **waits** (for"
        in text
    )
    # the paper's layout, chunked: lift_board's mean over seeds 1 and 2, lowest and highest seed in brackets
    assert "| model | lift_board | **sync mean** |" in text
    assert "| `act` | 50.0 (20-80) | **50.0** |" in text
    assert len(images) == 4  # the seed dots, the bar chart, the learning curves and the attention picture
