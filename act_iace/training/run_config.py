"""`RunConfig`: the composed Hydra config as typed, validated objects (built once by `train.py`).

Sections: `model` (-> `ModelConfig` + its `optim:` block), `task` (-> `TaskConfig`), `train`
(-> `TrainConfig`), `eval` (kept as a mapping; it belongs to evaluation), `seed`, `resume`.
The task supplies the model's `state_dim` and `camera_names`.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from omegaconf import OmegaConf

from act_iace.config import OptimConfig, TaskConfig, TrainConfig, task_from_dict, train_from_dict
from act_iace.models import MODELS
from act_iace.models.config import ModelConfig

SECTIONS = ("model", "task", "train", "eval", "seed", "resume")


@dataclass(frozen=True)
class RunConfig:
    model: ModelConfig
    optim: OptimConfig
    task: TaskConfig
    train: TrainConfig
    seed: int = 0
    resume: str | None = None
    eval: dict[str, Any] = field(default_factory=dict)
    resolved: dict[str, Any] = field(default_factory=dict)  # the plain resolved config, saved as config.yaml


def run_config_from_dict(values: dict[str, Any]) -> RunConfig:
    """Validate a resolved config mapping; unknown names and impossible combinations fail in one line."""
    unknown = sorted(set(values) - set(SECTIONS))
    if unknown:
        raise ValueError(f"config: unknown top-level key {unknown[0]!r}; known: {', '.join(SECTIONS)}")
    model_values = dict(values["model"])
    name = model_values.get("name")
    if name not in MODELS:
        raise ValueError(f"model.name: unknown model {name!r}; known models: {', '.join(sorted(MODELS))}")
    task = task_from_dict(dict(values["task"]))
    train = train_from_dict(dict(values["train"]))
    optim = OptimConfig.from_sections(model_values.pop("optim", None), train)
    for key in ("state_dim", "camera_names"):
        if key in model_values:
            raise ValueError(f"model.{key}: comes from the task config (task.state_dim / task.cameras)")
    model = ModelConfig.from_dict(
        {**model_values, "state_dim": task.state_dim, "camera_names": list(task.cameras)}
    )
    if MODELS[name].needs_wrist_cameras:
        missing = [c for c in (model.left_wrist_camera, model.right_wrist_camera) if c not in task.cameras]
        if missing:
            valid = [m for m in sorted(MODELS) if not MODELS[m].needs_wrist_cameras]
            raise ValueError(
                f"task.cameras: model {name!r} needs both wrist cameras but task {task.name!r} lacks "
                f"{', '.join(missing)} (cameras: {', '.join(task.cameras)}); valid models for these cameras: "
                f"{', '.join(valid)}"
            )
    if train.feature_cache and not model.freeze_backbone:
        raise ValueError(
            "train.feature_cache: needs model.freeze_backbone=true (features of a trained backbone change)"
        )
    return RunConfig(
        model=model,
        optim=optim,
        task=task,
        train=train,
        seed=int(values.get("seed", 0)),
        resume=values.get("resume"),
        eval=dict(values.get("eval") or {}),
        resolved=values,
    )


def load_run_config(values: dict[str, Any]) -> RunConfig:
    """Typed config from a resolved mapping; with `resume=<run_dir>` the run's saved config.yaml wins
    (only `resume` is taken from `values`), so `python train.py resume=<run_dir>` needs nothing else."""
    resume = values.get("resume")
    if not resume:
        return run_config_from_dict(values)
    saved_path = Path(resume) / "config.yaml"
    if not saved_path.is_file():
        raise FileNotFoundError(f"resume: {saved_path} not found (not a run directory)")
    saved = OmegaConf.to_container(OmegaConf.load(saved_path), resolve=True)
    saved["resume"] = str(resume)
    return run_config_from_dict(saved)
