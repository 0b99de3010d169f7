"""The shipped-policy export: inference-only, half-precision weights that predict what the source does."""

from __future__ import annotations

import json
import os

import pytest
import torch
from safetensors import safe_open

from act_iace.models import MODELS
from act_iace.policy import CONFIG_FILE, WEIGHTS_FILE, Policy
from act_iace.policy.export import PROVENANCE_FILE, TRAIN_CONFIG_FILE, export_policy, main
from act_iace.user_errors import UserError, run_main
from tests.policy.test_policy import batch, make_policy, obs


def fake_run(tmp_path, policy: Policy, code: dict | None = None):
    """A run directory as train.py leaves it, with only what the export reads."""
    run = tmp_path / "run"
    policy.trained_on = {"seed": 3, "demo_seeds": [0, 1, 2]}
    policy.save(run / "checkpoints" / "last")
    progress = {"progress": {"step": 120, "train_wall_s": 9.5}}
    (run / "checkpoints" / "last" / "train_state.json").write_text(json.dumps(progress))
    (run / "run.json").write_text(
        json.dumps({"status": "complete", "model": policy.model_cfg.name, "code": code})
    )
    (run / "config.yaml").write_text("seed: 3\n")
    (run / "eval").mkdir()
    (run / "eval" / "eval_results_chunk25.json").write_text(
        json.dumps({"successes": 4, "episodes": 5, "checkpoint": "last", "eval_seeds": [100000, 100004]})
    )
    return run


@pytest.mark.parametrize("name", list(MODELS))
def test_export_drops_the_cvae_halves_the_weights_and_predicts_like_the_source(name, tmp_path) -> None:
    policy = make_policy(name, mode="chunk", chunk_steps=3)
    policy.eval()
    run = fake_run(tmp_path, policy, code={"commit": "abc", "dirty": False})
    prov = export_policy(run, tmp_path / "shipped", dtype="float16")

    out = tmp_path / "shipped"
    assert sorted(p.name for p in out.iterdir()) == sorted(
        [CONFIG_FILE, WEIGHTS_FILE, PROVENANCE_FILE, TRAIN_CONFIG_FILE]
    )
    with safe_open(str(out / WEIGHTS_FILE), "pt") as f:
        keys = list(f.keys())
        dtypes = {f.get_tensor(k).dtype for k in keys}
    assert not any(k.startswith("cvae.") for k in keys)
    assert any(k.startswith("cvae.") for k in policy.model.state_dict())
    assert dtypes <= {torch.float16, torch.int64, torch.bool}
    full = (run / "checkpoints" / "last" / WEIGHTS_FILE).stat().st_size
    assert prov["weights_bytes"] < 0.5 * full  # half precision and no CVAE encoder
    assert prov["trained_by"] == {"commit": "abc", "dirty": False}
    assert prov["step"] == 120 and prov["train_wall_s"] == 9.5
    assert prov["demo_seeds"] == [0, 1, 2] and prov["training_seed"] == 3
    assert prov["source_eval"]["eval_results_chunk25.json"]["successes"] == 4

    shipped = Policy.load(out)
    shipped.eval()
    assert shipped.inference_only and shipped.model.cvae is None
    assert shipped.model_cfg == policy.model_cfg and shipped.observation == policy.observation
    for seed in range(3):
        x = obs(seed)
        ref, got = policy.predict_chunk(x), shipped.predict_chunk(x)
        scale = ref.abs().max().item()
        assert torch.allclose(got, ref, atol=2e-3 * scale + 1e-4), (got - ref).abs().max()
    with pytest.raises(UserError, match="inference-only export"):
        shipped.compute_loss(batch())


def test_export_of_an_export_keeps_it_inference_only(tmp_path) -> None:
    policy = make_policy("act")
    export_policy(fake_run(tmp_path, policy), tmp_path / "a")
    export_policy(tmp_path / "a", tmp_path / "b", dtype="float32")
    again = Policy.load(tmp_path / "b")
    assert again.inference_only and json.loads((tmp_path / "b" / CONFIG_FILE).read_text())["inference_only"]


def test_a_stated_commit_is_marked_as_stated(tmp_path) -> None:
    run = fake_run(tmp_path, make_policy("act"), code=None)
    assert export_policy(run, tmp_path / "s")["trained_by"] is None
    prov = export_policy(run, tmp_path / "s", commit="deadbeef")
    assert prov["trained_by"] == {"commit": "deadbeef", "stated_at_export": True}


def test_bad_input_is_one_line_and_exit_2(tmp_path, capsys, monkeypatch) -> None:
    monkeypatch.setattr(os, "environ", dict(os.environ))  # run_main marks the environment for children
    run = fake_run(tmp_path, make_policy("act"))
    cases = [
        ([str(tmp_path / "nowhere"), "--out", str(tmp_path / "o")], "neither a run directory"),
        ([str(run), "--out", str(tmp_path / "o"), "--checkpoint", "best"], "no policy checkpoint there"),
        ([str(run), "--out", str(tmp_path / "o"), "--dtype", "int8"], "--dtype: unknown 'int8'"),
        ([str(run), "--out", str(tmp_path / "o"), "--shard-mb", "-1"], "--shard-mb: must be >= 0"),
    ]
    for argv, message in cases:
        with pytest.raises(SystemExit) as exit_info:
            run_main(lambda a=argv: main(a), "export", argv=[])
        assert exit_info.value.code == 2
        err = capsys.readouterr().err.strip()
        assert message in err and len(err.splitlines()) == 1, err
    assert not (tmp_path / "o").exists() and not (tmp_path / "o.tmp").exists()


def test_sharded_export_keeps_every_file_under_the_limit_and_loads_the_same(tmp_path) -> None:
    policy = make_policy("iace_split", mode="chunk", chunk_steps=3)
    policy.eval()
    run = fake_run(tmp_path, policy)
    whole = export_policy(run, tmp_path / "whole", shard_mb=0)
    with safe_open(str(tmp_path / "whole" / WEIGHTS_FILE), "pt") as f:
        sizes = [f.get_tensor(k).numel() * 2 for k in f.keys()]
    limit = max(sizes) / 1e6  # MB of tensor data a file: the largest tensor fits, the whole takes several
    prov = export_policy(run, tmp_path / "shards", shard_mb=limit)
    files = prov["weights_files"]
    assert whole["weights_files"] == [WEIGHTS_FILE] and len(files) >= 3
    assert files[0] == f"policy-00001-of-{len(files):05d}.safetensors"
    header = 16 * 1024  # the safetensors JSON header of a shard: names, shapes, offsets
    assert all((tmp_path / "shards" / f).stat().st_size <= limit * 1e6 + header for f in files)
    keys = [set(safe_open(str(tmp_path / "shards" / f), "pt").keys()) for f in files]
    assert sum(len(k) for k in keys) == len(set().union(*keys))  # every tensor in exactly one shard
    assert set().union(*keys) == set(safe_open(str(tmp_path / "whole" / WEIGHTS_FILE), "pt").keys())

    a, b = Policy.load(tmp_path / "whole"), Policy.load(tmp_path / "shards")
    a.eval(), b.eval()
    assert torch.equal(a.predict_chunk(obs(0)), b.predict_chunk(obs(0)))

    # one shard changed or gone: refused, naming that file
    victim = tmp_path / "shards" / files[1]
    data = bytearray(victim.read_bytes())
    data[-1] ^= 0x01
    victim.write_bytes(bytes(data))
    with pytest.raises(UserError, match=files[1] + ": content hash mismatch"):
        Policy.load(tmp_path / "shards")
    victim.unlink()
    with pytest.raises(FileNotFoundError, match=files[1] + ": missing"):
        Policy.load(tmp_path / "shards")

    # exporting again unsharded into the same place leaves no shard behind
    Policy.load(tmp_path / "whole").save(tmp_path / "shards", weights_dtype="float16")
    assert sorted(p.name for p in (tmp_path / "shards").glob("*.safetensors")) == [WEIGHTS_FILE]


def test_a_tensor_larger_than_a_shard_is_refused(tmp_path) -> None:
    run = fake_run(tmp_path, make_policy("act"))
    with pytest.raises(UserError, match="shard size: .* is smaller than the tensor"):
        export_policy(run, tmp_path / "o", shard_mb=0.001)
    assert not (tmp_path / "o").exists() and not (tmp_path / "o.tmp").exists()
