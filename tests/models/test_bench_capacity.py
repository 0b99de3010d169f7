import json

import pytest

from act_iace.bench.capacity import compose_run_config, main, measure, parse_variant
from act_iace.user_errors import UserError

TINY = ["task.image_size=[24,32]"]  # the smoke profile's sizes, stated once more here for clarity


def test_config_is_the_profiles_as_train_py_composes_it():
    for profile, batch, hw in (("cpu", 8, (72, 96)), ("cpu_b16", 16, (96, 128))):
        cfg = compose_run_config("iace_split", profile, ["model.local_enc_layers=1"])
        assert (cfg.model.hidden_dim, cfg.model.chunk_size, cfg.train.batch_size) == (256, 50, batch)
        assert tuple(cfg.task.image_size) == hw and len(cfg.task.cameras) == 3
        assert (cfg.model.local_enc_layers, cfg.model.iace_layers, cfg.train.profile) == (1, 2, profile)


def test_flops_are_positive_and_grow_with_the_batch():
    one = measure("iace_split", "smoke", [*TINY, "train.batch_size=1"])
    two = measure("iace_split", "smoke", [*TINY, "train.batch_size=2"])
    assert (
        one["train_flops_per_step"] > one["train_flops_without_backbone"] > 0 and one["inference_flops"] > 0
    )
    for key in ("train_flops_per_step", "train_flops_without_backbone"):
        assert 1.8 < two[key] / one[key] < 2.2  # linear in the batch
    assert two["inference_flops"] == one["inference_flops"]  # always batch 1
    assert two["params"] == one["params"] and one["params"]["total"] == sum(
        v for k, v in one["params"].items() if k != "total"
    )
    fewer = measure("iace_split", "smoke", [*TINY, "train.batch_size=1", "model.iace_layers=0"])
    assert fewer["params"]["encoders"] < one["params"]["encoders"]


def test_cli_prints_a_table_with_the_variant(capsys):
    main(["--profile", "smoke", "--models", "act", "--variant", "one:act:model.enc_layers=2",
          *[f"--override={o}" for o in TINY], "--format", "json"])  # fmt: skip
    rows = json.loads(capsys.readouterr().out)["rows"]
    assert [r["name"] for r in rows] == ["act", "act[one]"]
    assert rows[1]["params"]["encoders"] == 2 * rows[0]["params"]["encoders"]  # the smoke profile's 1 layer
    with pytest.raises(UserError, match="--variant"):
        parse_variant("capmatch:model.local_enc_layers=1")
    with pytest.raises(UserError, match="unknown"):
        main(["--models", "bert"])
