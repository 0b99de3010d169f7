import json
from dataclasses import asdict
from pathlib import Path

import pytest

from act_iace.data.observation import ObservationSpec
from act_iace.evaluation.checkpoints import EvalTarget, checkpoint_dir
from act_iace.evaluation.rollout import EvalSettings, _read_episodes, eval_seeds, summarize
from act_iace.policy import Execution


def test_eval_seeds_skip_training_seeds():
    s = EvalSettings(episodes=4, seed_start=10)
    assert eval_seeds(s, set()) == [10, 11, 12, 13]
    assert eval_seeds(s, {11, 13, 0}) == [10, 12, 14, 15]


@pytest.mark.parametrize(
    "kw, msg",
    [({"episodes": 0}, "eval.episodes"), ({"mode": "chunked"}, "eval.mode: unknown 'chunked'"),
     ({"chunk_steps": 0}, "eval.chunk_steps: must be null or a positive integer, got 0"),
     ({"mode": "ensemble", "chunk_steps": 0}, "eval.chunk_steps"), ({"k": -1}, "eval.k: must be a number"),
     ({"max_steps": 0}, "eval.max_steps")],
)  # fmt: skip
def test_settings_validation(kw, msg):
    with pytest.raises(ValueError, match=msg):
        EvalSettings(**kw)


def test_settings_default_is_the_default_profile_and_an_ensemble_ignores_chunk_steps():
    """eval.py's default profile composes to EvalSettings' defaults (chunked, a new chunk every 25 steps):
    conf/eval/default.yaml adds nothing to `schema/eval`, and every top-level key of conf/evaluate.yaml is
    the profile's value."""
    from hydra import compose, initialize_config_dir
    from omegaconf import OmegaConf

    from act_iace.config import register_resolvers

    register_resolvers()
    conf = Path(__file__).resolve().parents[2] / "conf"
    with initialize_config_dir(config_dir=str(conf), version_base="1.3"):
        cfg = OmegaConf.to_container(compose("evaluate", ["checkpoint=x"]), resolve=True)
    profile = cfg.pop("eval")
    defaults = EvalSettings()
    assert profile == asdict(defaults)
    assert {k: v for k, v in cfg.items() if k != "run_dir"} == {**profile, "checkpoint": "x"}
    assert defaults.execution == Execution("chunk", chunk_steps=25) and defaults.execution.tag == "chunk25"
    inherited = EvalSettings(mode="ensemble")  # conf/eval/ensemble.yaml keeps the default's chunk_steps
    assert inherited.chunk_steps == 25 and inherited.execution == Execution("ensemble", k=0.01)
    assert inherited.fingerprint()["chunk_steps"] == 25  # as episode records have always had it


def test_checkpoint_names_need_a_run_and_directories_a_policy(tmp_path):
    with pytest.raises(ValueError, match="needs run_dir"):
        checkpoint_dir(None, "best")
    with pytest.raises(FileNotFoundError, match="not a policy checkpoint directory"):
        checkpoint_dir(None, str(tmp_path))
    with pytest.raises(FileNotFoundError, match="no checkpoint 'best'"):
        checkpoint_dir(tmp_path, "best")


def test_observation_spec_validates_and_round_trips():
    spec = ObservationSpec(
        "lift_board", ["cam_high"], [24, 32], stride=2, source_size=[48, 64], jpeg_quality=90
    )
    assert spec.policy_hz == 25 and spec.render_size == (48, 64)
    assert ObservationSpec.from_dict(json.loads(json.dumps(spec.to_dict()))) == spec
    assert ObservationSpec("t", ["c"], (8, 8)).render_size == (8, 8)  # no source: render at the policy size
    with pytest.raises(ValueError, match="observation.stride"):
        ObservationSpec("t", ["c"], (8, 8), stride=3)
    with pytest.raises(ValueError, match="observation: unknown keys"):
        ObservationSpec.from_dict({**spec.to_dict(), "fps": 50})


def test_resume_refuses_other_settings_and_summarizes(tmp_path):
    s = EvalSettings(episodes=2, mode="ensemble")
    path = tmp_path / "episodes.jsonl"
    fp = s.fingerprint()
    recs = [{"seed": 100000 + i, "stages": {"grasp": True, "lift": i == 1}, "success": i == 1, "steps": 5,
             "latency_ms": [1.0, 3.0], "video": None, "settings": fp} for i in range(2)]  # fmt: skip
    path.write_text("\n".join(json.dumps(r) for r in recs) + '\n{"seed": 1000')  # last line torn by a kill
    done = _read_episodes(path, s)
    assert sorted(done) == [100000, 100001]
    with pytest.raises(ValueError, match="fresh=true"):
        _read_episodes(path, EvalSettings(episodes=2, mode="chunk"))
    spec = ObservationSpec("lift_board", ["cam_high"], (24, 32))
    res = summarize(EvalTarget(Path("ckpt"), "act", spec, 3, None), s, [100000, 100001], done)
    assert (res["model"], res["task"], res["kind"], res["seed"]) == ("act", "lift_board", "sync", 3)
    assert res["stage_successes"] == {"grasp": 2, "lift": 1} and res["successes"] == 1
    assert res["latency_ms"]["mean"] == 2.0 and res["latency_ms"]["n"] == 4
    assert res["train_seeds_checked"] is False and res["execution"] == {"mode": "ensemble", "k": 0.01}
