import json

import pytest

from act_iace.evaluation.rollout import EvalSettings, _read_episodes, eval_seeds, summarize
from act_iace.evaluation.run_spec import load_run_spec


def test_eval_seeds_skip_training_seeds():
    s = EvalSettings(episodes=4, seed_start=10)
    assert eval_seeds(s, set()) == [10, 11, 12, 13]
    assert eval_seeds(s, {11, 13, 0}) == [10, 12, 14, 15]


@pytest.mark.parametrize(
    "kw, msg",
    [({"episodes": 0}, "eval.episodes"), ({"mode": "chunked"}, "eval.mode: unknown 'chunked'"),
     ({"checkpoint": "final"}, "eval.checkpoint"), ({"chunk_steps": 0}, "eval.chunk_steps")],
)  # fmt: skip
def test_settings_validation(kw, msg):
    with pytest.raises(ValueError, match=msg):
        EvalSettings(**kw)


def _spec_dir(tmp_path, stride=2):
    (tmp_path / "config.yaml").write_text(
        "model: {name: act}\nseed: 3\n"
        f"task: {{name: lift_board, kind: sync, stages: [grasp, lift], cameras: [cam_high], "
        f"image_size: [24, 32], stride: {stride}, dataset_dir: {tmp_path / 'data'}}}\n"
    )
    return tmp_path


def test_run_spec(tmp_path):
    spec = load_run_spec(_spec_dir(tmp_path))
    assert (spec.model, spec.task, spec.seed, spec.policy_hz, spec.image_size) == (
        "act",
        "lift_board",
        3,
        25,
        [24, 32],
    )
    assert spec.train_seeds() is None  # no dataset: unknown, not "none"
    with pytest.raises(FileNotFoundError, match="no checkpoint 'best'"):
        spec.checkpoint_dir("best")
    with pytest.raises(ValueError, match="task.stride"):
        load_run_spec(_spec_dir(tmp_path, stride=3))


def test_train_seeds_from_dataset(tmp_path):
    import h5py

    spec = load_run_spec(_spec_dir(tmp_path))
    (tmp_path / "data").mkdir()
    for i, seed in enumerate([0, 100001]):
        with h5py.File(tmp_path / "data" / f"episode_{i}.hdf5", "w") as f:
            f.attrs["seed"] = seed
    assert spec.train_seeds() == {0, 100001}


def test_resume_refuses_other_settings_and_summarizes(tmp_path):
    s = EvalSettings(episodes=2)
    path = tmp_path / "episodes.jsonl"
    fp = s.fingerprint()
    recs = [{"seed": 100000 + i, "stages": {"grasp": True, "lift": i == 1}, "success": i == 1, "steps": 5,
             "latency_ms": [1.0, 3.0], "video": None, "settings": fp} for i in range(2)]  # fmt: skip
    path.write_text("\n".join(json.dumps(r) for r in recs) + '\n{"seed": 1000')  # last line torn by a kill
    done = _read_episodes(path, s)
    assert sorted(done) == [100000, 100001]
    with pytest.raises(ValueError, match="fresh=true"):
        _read_episodes(path, EvalSettings(episodes=2, mode="chunk"))
    res = summarize(load_run_spec(_spec_dir(tmp_path)), s, [100000, 100001], done, None)
    assert res["stage_successes"] == {"grasp": 2, "lift": 1} and res["successes"] == 1
    assert res["latency_ms"]["mean"] == 2.0 and res["latency_ms"]["n"] == 4
    assert res["train_seeds_checked"] is False and res["execution"] == {"mode": "ensemble", "k": 0.01}
