"""Evaluation end to end: a real tiny policy checkpoint rolled out in the real MuJoCo env."""

import json
import os
import subprocess
import sys
from pathlib import Path

import imageio.v2 as imageio
import pytest

from act_iace.analysis.runs import load_run
from act_iace.analysis.table import build_table, to_markdown
from act_iace.evaluation.rollout import EvalSettings, evaluate

# the tiny policy predicts chunks of 4: ensembled unless a test says otherwise (the default chunk_steps: 25)
SHORT = dict(mode="ensemble", max_steps=5, workers=1, videos=1, threads=1)


def _lines(run: Path) -> list[dict]:
    return [json.loads(x) for x in (run / "eval" / "episodes.jsonl").read_text().splitlines()]


def test_ensemble_eval_writes_results_video_and_resumes(policy_run):
    res = evaluate(policy_run, EvalSettings(episodes=2, **SHORT), log=lambda *_: None)
    on_disk = json.loads((policy_run / "eval" / "eval_results.json").read_text())
    assert on_disk["eval_seeds"] == [100000, 100001] == res["eval_seeds"]
    assert on_disk["stages"] == ["grasp", "handover", "place"] and on_disk["episodes"] == 2
    assert on_disk["execution"] == {"mode": "ensemble", "k": 0.01} and on_disk["policy_hz"] == 25
    recs = _lines(policy_run)
    assert [r["seed"] for r in recs] == [100000, 100001]
    assert all(r["steps"] == 5 and len(r["latency_ms"]) == 5 for r in recs)
    assert on_disk["latency_ms"]["n"] == 10 and on_disk["latency_ms"]["mean"] > 0
    video = policy_run / "eval" / recs[0]["video"]
    frames = imageio.mimread(video)
    assert len(frames) == 6 and frames[0].shape == (48, 64, 3)  # 3 cameras of 24x32 tiled 2x2
    assert recs[1]["video"] is None
    assert load_run(policy_run).complete  # what the grid skips, and what the table reads
    assert "iace_split" in to_markdown(build_table([load_run(policy_run)]))

    # Resume: an interrupted eval keeps finished episodes and only runs the rest.
    (policy_run / "eval" / "episodes.jsonl").write_text(json.dumps(recs[0]) + "\n")
    res = evaluate(policy_run, EvalSettings(episodes=3, **SHORT), log=lambda *_: None)
    again = _lines(policy_run)
    assert [r["seed"] for r in again] == [100000, 100001, 100002]
    assert again[0] == recs[0]  # not rerun
    assert res["episodes"] == 3


def test_chunk_mode_and_same_seed_same_episode(policy_run):
    s = EvalSettings(episodes=1, fresh=True, **{**SHORT, "mode": "chunk", "chunk_steps": 2, "videos": 0})
    a = evaluate(policy_run, s, log=lambda *_: None)
    first = _lines(policy_run)[0]
    b = evaluate(policy_run, s, log=lambda *_: None)
    assert a["execution"] == {"mode": "chunk", "chunk_steps": 2}
    assert _lines(policy_run)[0]["stages"] == first["stages"] and b["successes"] == a["successes"]


def test_missing_checkpoint_is_one_clear_error(policy_run):
    import shutil

    shutil.rmtree(policy_run / "checkpoints" / "best")
    with pytest.raises(FileNotFoundError, match="no checkpoint 'best'.*'last'"):
        evaluate(policy_run, EvalSettings(episodes=1, **SHORT))


@pytest.mark.slow
def test_eval_py_two_workers_from_a_checkpoint_alone(policy_run):
    root = Path(__file__).resolve().parents[2]
    (policy_run / "config.yaml").unlink()  # the checkpoint describes itself
    best = policy_run / "checkpoints" / "best"
    cmd = [sys.executable, "eval.py", f"checkpoint={best}", "episodes=3", "workers=2", "max_steps=4",
           "videos=0", "mode=chunk", "chunk_steps=null"]  # fmt: skip
    out = subprocess.run(cmd, cwd=root, capture_output=True, text=True, timeout=600)
    assert out.returncode == 0, out.stderr[-2000:]
    res = json.loads((best / "eval" / "eval_results.json").read_text())
    assert res["episodes"] == 3 and res["settings"]["workers"] == 2 and res["task"] == "handover_can"
    assert sorted(r["seed"] for r in _lines(best)) == [100000, 100001, 100002]


def test_eval_py_refuses_chunk_steps_longer_than_the_chunk_in_one_line_exit_2(policy_run):
    """The tiny policy predicts chunks of 4; the default profile's chunk_steps is 25: refused, not capped,
    before anything is written."""
    root = Path(__file__).resolve().parents[2]
    env = {k: v for k, v in os.environ.items() if k != "HYDRA_FULL_ERROR"}
    cmd = [sys.executable, "eval.py", f"run_dir={policy_run}", "mode=chunk", "chunk_steps=25", "episodes=1"]
    out = subprocess.run(cmd, cwd=root, env=env, capture_output=True, text=True, timeout=600)
    assert out.returncode == 2, out.stderr[-2000:]
    assert out.stderr.strip().splitlines() == [
        f"eval.py: error: {policy_run / 'checkpoints/best/policy.json'}: execution: chunk_steps: 25 is "
        "longer than the model's chunk_size 4; give chunk_steps <= 4, or null to play whole chunks"
    ]
    assert not any((policy_run / "eval" / name).exists() for name in ("episodes.jsonl", "eval_results.json"))


def test_eval_from_a_checkpoint_dir_without_its_run(policy_run):
    (policy_run / "config.yaml").unlink()
    (policy_run / "run.json").unlink()
    best = policy_run / "checkpoints" / "best"
    s = EvalSettings(episodes=1, checkpoint=str(best), **{**SHORT, "videos": 0})
    res = evaluate(None, s, log=lambda *_: None)
    assert (best / "eval" / "eval_results.json").is_file() and res["episodes"] == 1
    assert (res["model"], res["task"], res["kind"], res["seed"]) == ("iace_split", "handover_can", "async", 0)
    assert res["stages"] == ["grasp", "handover", "place"] and res["train_seeds_checked"] is True
    assert res["observation"]["source_size"] == [48, 64] and res["observation"]["jpeg_quality"] == 90


def test_legacy_checkpoint_uses_its_run_config_or_says_what_to_do(tmp_path, make_policy_run):
    run = make_policy_run(tmp_path, legacy=True)
    res = evaluate(run, EvalSettings(episodes=1, **{**SHORT, "videos": 0}), log=lambda *_: None)
    assert res["observation"]["source_size"] is None and res["observation"]["jpeg_quality"] is None
    assert res["seed"] == 0 and res["train_seeds_checked"] is False
    (run / "config.yaml").unlink()
    with pytest.raises(ValueError, match=r"policy.json: observation: missing .* use run_dir=<run>$"):
        evaluate(run, EvalSettings(episodes=1, **SHORT))


@pytest.mark.slow
def test_eval_benchmark_prints_one_json(capsys):
    from act_iace.bench.eval import main

    main(["--episodes", "2", "--max-steps", "3", "--image-size", "24,32", "--source-size", "48,64",
          "--latency-configs", "cpu",
          "--latency-steps", "1", "--models", "act"])  # fmt: skip
    out = json.loads(capsys.readouterr().out)
    keys = {"native_workers_1", "parity_workers_2", "parity_vs_native_workers_1", "parity_ratio_2_vs_1"}
    assert set(out["throughput"]) >= keys
    assert out["latency_ms"]["cpu"]["act"]["n"] == 1


def test_success_rate_scores_any_checkpoint_and_writes_nothing(policy_run):
    from act_iace.evaluation.rollout import success_rate

    before = sorted(p.relative_to(policy_run) for p in policy_run.rglob("*"))
    settings = EvalSettings(episodes=2, mode="ensemble", max_steps=3, workers=1, videos=0, seed_start=200000)
    successes, episodes = success_rate(policy_run / "checkpoints" / "last", settings)
    assert episodes == 2 and successes == 0  # an untrained policy, 3 steps: nothing to succeed at
    assert sorted(p.relative_to(policy_run) for p in policy_run.rglob("*")) == before


def test_top_checkpoint_resolves_from_the_ranking(policy_run):
    from act_iace.evaluation.checkpoints import checkpoint_dir

    with pytest.raises(FileNotFoundError, match="top.json: no ranked checkpoint.*success_episodes"):
        checkpoint_dir(policy_run, "top")
    ranked = policy_run / "checkpoints" / "top" / "step_7"
    ranked.mkdir(parents=True)
    for name in ("policy.json", "policy.safetensors"):
        (ranked / name).write_bytes((policy_run / "checkpoints" / "last" / name).read_bytes())
    (policy_run / "checkpoints" / "top.json").write_text(json.dumps([{"step": 7, "score": 0.4}]))
    assert checkpoint_dir(policy_run, "top") == ranked
    settings = EvalSettings(episodes=1, checkpoint="top", **{**SHORT, "videos": 0})
    res = evaluate(policy_run, settings, log=lambda *_: None)
    assert res["checkpoint"] == "top" and res["episodes"] == 1
