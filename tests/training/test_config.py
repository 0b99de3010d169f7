"""Config tree: every task x model composes and validates; bad names and combinations fail with lists."""

from __future__ import annotations

from pathlib import Path

import pytest
from hydra import compose, initialize_config_dir
from hydra.errors import ConfigCompositionException, MissingConfigException
from omegaconf import OmegaConf

from act_iace.config import register_resolvers
from act_iace.models import MODELS
from act_iace.training import load_run_config, run_config_from_dict

CONF = Path(__file__).resolve().parents[2] / "conf"
TASKS = sorted(p.stem for p in (CONF / "task").glob("*.yaml"))
PROFILES = ("paper", "cpu", "cpu_b16", "smoke")
DESIGN_TASKS = {
    "fold_towel": "async",
    "handover_bag": "async",
    "hit_hammer": "async",
    "handover_can": "async",
    "open_lid": "sync",
    "open_toolbox": "sync",
    "lift_place_towel": "sync",
    "lift_board": "sync",
    "transfer_cube": "anchor",
    "insertion": "anchor",
}


def _compose(overrides: list[str], hydra: bool = False):
    register_resolvers()
    with initialize_config_dir(config_dir=str(CONF), version_base="1.3"):
        return compose(config_name="config", overrides=overrides, return_hydra_config=hydra)


def _typed(overrides: list[str]):
    cfg = _compose(overrides)
    return run_config_from_dict(OmegaConf.to_container(cfg, resolve=True))


def test_every_design_task_has_a_config_and_a_sim_task_with_its_kind():
    import sim_envs

    assert set(TASKS) == set(DESIGN_TASKS) == set(sim_envs.TASKS)
    for name, kind in DESIGN_TASKS.items():
        cfg = _typed([f"task={name}", "train=paper"]).task
        assert (cfg.name, cfg.state_dim, cfg.stride) == (name, 14, 2) and sim_envs.TASKS[name].kind == kind
        assert set(cfg.cameras) == {"cam_high", "cam_low", "cam_left_wrist", "cam_right_wrist"}
        assert len(sim_envs.TASKS[name].stages) >= 2 and cfg.dataset_dir == f"data/{name}"


def test_yaml_files_hold_only_differences_and_the_job_shows_every_key():
    """conf/model and conf/task extend their dataclass schemas; the composed config has every field."""
    import dataclasses

    from act_iace.config import OptimConfig, TaskConfig
    from act_iace.models import ModelConfig

    for path in (CONF / "model").glob("*.yaml"):
        assert set(OmegaConf.load(path)) == {"name"}, path
    for path in (CONF / "task").glob("*.yaml"):
        assert set(OmegaConf.load(path)) == {"name", "dataset_dir"}, path
    cfg = _compose(["model=iace_split", "task=lift_board"])
    model_keys = {f.name for f in dataclasses.fields(ModelConfig)} - {"state_dim", "camera_names"}
    assert set(cfg.model) == model_keys | {"optim"}
    assert set(cfg.model.optim) == {f.name for f in dataclasses.fields(OptimConfig)}
    assert set(cfg.task) == {f.name for f in dataclasses.fields(TaskConfig)}


@pytest.mark.parametrize("profile", PROFILES)
@pytest.mark.parametrize("model", sorted(MODELS))
def test_models_and_profiles_compose(model: str, profile: str):
    cfg = _typed([f"model={model}", f"train={profile}", "task=fold_towel"])
    assert cfg.model.name == model and cfg.train.profile == profile
    assert cfg.model.camera_names == list(cfg.task.cameras) and cfg.model.state_dim == 14


def test_profiles_hold_their_recipes():
    paper = _typed(["train=paper"])
    assert (paper.train.batch_size, paper.train.epochs, paper.optim.lr) == (8, 5000, 1e-5)
    assert not paper.model.freeze_backbone and not paper.train.feature_cache
    cpu = _typed(["train=cpu"])
    assert cpu.model.hidden_dim == 256 and cpu.model.dim_feedforward == 1024
    assert not cpu.model.freeze_backbone and cpu.model.backbone_trainable == "all"
    assert (cpu.model.backbone_norm, cpu.model.backbone_stages, cpu.model.pretrained_backbone) == (
        "group_norm",
        3,
        False,
    )
    assert cpu.optim.lr == cpu.optim.lr_backbone == 1e-4  # a random-init backbone learns at the full rate
    assert cpu.train.amp and cpu.train.augment_shift == 0 and not cpu.train.feature_cache
    # the parallel IACE reading (the sequential one never learned to read cam_high at this scale)
    assert cpu.model.iace_input == "none" and paper.model.iace_input == "tokens"
    assert _typed(["train=cpu", "model=iace_split"]).model.iace_input == "none"
    assert max(cpu.task.image_size) <= 160 and cpu.train.epochs is None and cpu.train.max_steps > 0
    # a command-line override still beats the profile
    assert _typed(["train=cpu", "model.hidden_dim=128"]).model.hidden_dim == 128


def test_cpu_is_the_cheaper_step_and_cpu_b16_the_grids_recipe():
    cpu, b16 = _typed(["train=cpu"]), _typed(["train=cpu_b16"])
    assert (cpu.train.batch_size, cpu.task.image_size) == (8, (72, 96))
    assert (b16.train.profile, b16.train.batch_size, b16.task.image_size) == ("cpu_b16", 16, (96, 128))
    assert b16.model == cpu.model and b16.optim == cpu.optim and b16.train.max_steps == cpu.train.max_steps


GRID_CELLS = ["act_lift_board_s0", "iace_split_transfer_cube_s0", "noiace_single_handover_can_s2"]


@pytest.mark.parametrize("cell", GRID_CELLS)
def test_cpu_b16_composes_to_what_the_committed_grid_cells_were_trained_with(cell: str):
    """The grid names `cpu_b16` so that its remaining cells train the recipe of the finished ones (which
    recorded it under its old name, `cpu`): every model/task/train value they saved is what it gives now."""
    import yaml

    saved = yaml.safe_load((CONF.parent / "results" / "cpu" / cell / "config.yaml").read_text())
    name, seed = cell.rsplit("_s", 1)
    model = max((m for m in MODELS if name.startswith(m + "_")), key=len)
    overrides = [f"model={model}", f"task={name[len(model) + 1 :]}", "train=cpu_b16", f"seed={seed}"]
    now = OmegaConf.to_container(_compose(overrides), resolve=True)
    assert saved["train"].pop("profile") == "cpu" and now["train"].pop("profile") == "cpu_b16"
    for group in ("model", "task", "train"):
        differ = {
            k: (v, now[group].get(k))
            for k, v in saved[group].items()
            # which snapshots are kept, where the demos are, amp (bf16 where the CPU has it; not a variant)
            if now[group].get(k) != v and k not in ("keep_every_steps", "dataset_dir", "amp")
        }
        assert not differ, f"{cell} {group}: saved vs now {differ}"


def test_augmentation_needs_images_not_cached_features():
    with pytest.raises(ValueError, match="train.augment_shift: needs images"):
        _typed(
            ["train=cpu", "model.freeze_backbone=true", "train.feature_cache=true", "train.augment_shift=4"]
        )


@pytest.mark.parametrize("group,bad", [("model", "transformerx"), ("task", "fold_socks"), ("train", "gpu9")])
def test_unknown_names_fail_with_the_list(group: str, bad: str):
    with pytest.raises(MissingConfigException) as err:
        _compose([f"{group}={bad}"])
    message = str(err.value)
    assert bad in message
    known = sorted(MODELS) if group == "model" else TASKS if group == "task" else list(PROFILES)
    assert all(name in message for name in known)


def test_unknown_model_name_in_a_mapping_fails_with_the_registry():
    values = OmegaConf.to_container(_compose([]), resolve=True)
    values["model"]["name"] = "nope"
    with pytest.raises(
        ValueError, match="known models: act, iace_single, iace_split, noiace_single, noiace_split"
    ):
        run_config_from_dict(values)


@pytest.mark.parametrize("model", ["iace_single", "iace_split", "noiace_single", "noiace_split"])
def test_per_arm_models_need_both_wrist_cameras(model: str):
    with pytest.raises(ValueError, match=r"needs both wrist cameras.*cam_right_wrist.*valid models .*: act"):
        _typed([f"model={model}", "task.cameras=[cam_high,cam_left_wrist]"])
    assert _typed(["model=act", "task.cameras=[cam_high]"]).model.camera_names == ["cam_high"]


def test_bad_values_name_the_key():
    with pytest.raises(ValueError, match=r"^train\.batch_size: must be >= 1"):
        _typed(["train.batch_size=0"])
    with pytest.raises(ValueError, match=r"^train\.feature_cache: needs model\.freeze_backbone"):
        _typed(["train.feature_cache=true", "model.freeze_backbone=false"])
    with pytest.raises(ValueError, match=r"^train\.bogus: unknown key"):
        run_config_from_dict({**OmegaConf.to_container(_compose([]), resolve=True), "train": {"bogus": 1}})
    with pytest.raises(ConfigCompositionException, match="bogus"):  # the schema refuses it first
        _compose(["train.bogus=1"])


def test_run_dir_layout_and_resume_dir():
    cfg = _compose(["model=iace_split", "task=lift_board", "seed=3"], hydra=True)
    run_dir = cfg.hydra.run.dir
    assert run_dir.startswith("outputs/") and run_dir.endswith("_iace_split_lift_board_s3")
    assert cfg.hydra.sweep.subdir == "iace_split_lift_board_s3"
    assert _compose(["resume=/some/run"], hydra=True).hydra.run.dir == "/some/run"


def test_resume_uses_the_saved_config(tmp_path: Path):
    values = OmegaConf.to_container(_compose(["model=noiace_split", "seed=7"]), resolve=True)
    (tmp_path / "config.yaml").write_text(OmegaConf.to_yaml(OmegaConf.create(values)))
    fresh = OmegaConf.to_container(_compose(["model=act", f"resume={tmp_path}"]), resolve=True)
    cfg = load_run_config(fresh)
    assert (cfg.model.name, cfg.seed, cfg.resume) == ("noiace_split", 7, str(tmp_path))
    with pytest.raises(FileNotFoundError, match="config.yaml not found"):
        load_run_config({**fresh, "resume": str(tmp_path / "missing")})


def test_launchers_compose():
    slurm = _compose(["hydra/launcher=slurm", "hydra.launcher.partition=gpu"], hydra=True).hydra.launcher
    assert slurm._target_.endswith("SlurmLauncher")
    assert (slurm.partition, slurm.gpus_per_node, slurm.tasks_per_node) == ("gpu", 1, 1)
    local = _compose(["hydra/launcher=local"], hydra=True).hydra.launcher
    assert local._target_.endswith("JoblibLauncher") and local.n_jobs == 2
    assert _compose(["hydra/launcher=submitit_slurm"], hydra=True).hydra.launcher._target_.endswith(
        "SlurmLauncher"
    )
