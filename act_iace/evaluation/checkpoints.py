"""What evaluation knows about a policy: read from its checkpoint directory alone (docs/interfaces.md).

A checkpoint written before checkpoints carried an `ObservationSpec` is still evaluated, through its
run's `config.yaml` (frames rendered natively at the policy's size, as evaluation then did), or refused
with one line saying what to do.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import yaml

from act_iace.data.observation import ObservationSpec
from act_iace.policy import CONFIG_FILE, EMA_DIR, describe
from act_iace.user_errors import UserError

NAMES = ("best", "last", "top")  # checkpoints/<name>/ of a run; top: the best of checkpoints/top.json
WEIGHTS = ("raw", "ema")  # a checkpoint's own weights, or their average beside them (<checkpoint>/ema/)


@dataclass(frozen=True)
class EvalTarget:
    checkpoint_dir: Path
    model: str
    observation: ObservationSpec
    train_seed: int | None  # the training run's seed (None: unknown)
    demo_seeds: frozenset[int] | None  # env seeds of the training demos (None: unknown)


def checkpoint_dir(run_dir: str | Path | None, checkpoint: str, weights: str = "raw") -> Path:
    """`checkpoint` is a directory, or with `run_dir` one of NAMES (`top`: the best of `top.json`);
    `weights="ema"`: the averaged policy beside it, `<checkpoint>/ema/` (train.ema_decay)."""
    directory = _named_dir(run_dir, checkpoint)
    if weights == "raw":
        return directory
    averaged = directory / EMA_DIR
    if not (averaged / CONFIG_FILE).is_file():
        raise UserError(
            f"weights={weights}: {directory} holds no averaged weights ({EMA_DIR}/{CONFIG_FILE} missing): "
            "its run was trained without train.ema_decay, or the checkpoint keeps the raw policy only (as "
            "checkpoints/top does); evaluate weights=raw"
        )
    return averaged


def _named_dir(run_dir: str | Path | None, checkpoint: str) -> Path:
    if checkpoint not in NAMES:
        path = Path(checkpoint)
        if not (path / CONFIG_FILE).is_file():
            raise FileNotFoundError(f"{path}: not a policy checkpoint directory ({CONFIG_FILE} missing)")
        return path
    if run_dir is None:
        raise ValueError(
            f"checkpoint={checkpoint}: a checkpoint name needs run_dir=<run>; or pass a directory"
        )
    run_dir = Path(run_dir)
    name = checkpoint
    if name == "top":
        index = run_dir / "checkpoints" / "top.json"
        try:
            name = f"top/step_{int(json.loads(index.read_text())[0]['step'])}"
        except (OSError, ValueError, KeyError, IndexError, TypeError) as e:
            raise FileNotFoundError(
                f"{index}: no ranked checkpoint ({type(e).__name__}: {e}); train with "
                "train.success_episodes > 0 to rank checkpoints by success"
            ) from None
    d = run_dir / "checkpoints" / name
    if not (d / CONFIG_FILE).is_file():
        have = sorted(p.parent.name for p in (run_dir / "checkpoints").glob(f"*/{CONFIG_FILE}"))
        raise FileNotFoundError(f"{d}: no checkpoint '{name}' ({CONFIG_FILE} missing); this run has {have}")
    return d


def load_target(checkpoint: str | Path) -> EvalTarget:
    checkpoint = Path(checkpoint)
    model, observation, trained_on = describe(checkpoint)
    seed = trained_on.get("seed")
    if observation is None:
        observation, seed = _legacy_observation(checkpoint)
    demo_seeds = trained_on.get("demo_seeds")
    return EvalTarget(
        checkpoint_dir=checkpoint,
        model=model,
        observation=observation,
        train_seed=None if seed is None else int(seed),
        demo_seeds=None if demo_seeds is None else frozenset(int(s) for s in demo_seeds),
    )


def _legacy_observation(checkpoint: Path) -> tuple[ObservationSpec, int | None]:
    """The spec of a checkpoint older than specs, from `<run>/config.yaml` (`<run>/checkpoints/<name>`
    or `<run>/checkpoints/top/step_<n>`)."""
    for run_dir in checkpoint.resolve().parents[:3]:
        cfg_file = run_dir / "config.yaml"
        if cfg_file.is_file():
            break
    else:
        raise ValueError(
            f"{checkpoint / CONFIG_FILE}: observation: missing (a checkpoint older than observation specs) "
            "and no run config.yaml above it; put it back in <run>/checkpoints/ and use run_dir=<run>"
        )
    cfg = yaml.safe_load(cfg_file.read_text()) or {}
    try:
        task = cfg["task"]
        spec = ObservationSpec(
            task=str(task["name"]),
            cameras=task["cameras"],
            image_size=task["image_size"],
            stride=int(task.get("stride", 1)),
        )
    except (KeyError, TypeError, ValueError) as e:
        raise ValueError(f"{cfg_file}: task: {type(e).__name__}: {e}") from None
    seed = cfg.get("seed")
    return spec, None if seed is None else int(seed)
