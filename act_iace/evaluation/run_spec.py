"""What evaluation needs to know about a run, read from its ``config.yaml`` and ``run.json``."""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

import yaml

CONTROL_HZ = 50


@dataclass
class RunSpec:
    run_dir: Path
    model: str
    task: str
    kind: str
    seed: int
    cameras: list[str]
    image_size: list[int]  # (H, W)
    stride: int
    stages: list[str] = field(default_factory=list)
    dataset_dir: Path | None = None

    @property
    def policy_hz(self) -> int:
        return CONTROL_HZ // self.stride

    def checkpoint_dir(self, name: str) -> Path:
        """`checkpoints/<name>/`; `top`: the best policy of `checkpoints/top.json` (rank by success)."""
        if name == "top":
            index = self.run_dir / "checkpoints" / "top.json"
            try:
                ranked = json.loads(index.read_text())
                step = int(ranked[0]["step"])
            except (OSError, ValueError, KeyError, IndexError, TypeError) as e:
                raise FileNotFoundError(
                    f"{index}: no ranked checkpoint ({type(e).__name__}: {e}); train with "
                    "train.success_episodes > 0 to rank checkpoints by success"
                ) from None
            name = f"top/step_{step}"
        d = self.run_dir / "checkpoints" / name
        if not (d / "policy.json").is_file():
            have = sorted(p.parent.name for p in (self.run_dir / "checkpoints").glob("*/policy.json"))
            raise FileNotFoundError(f"{d}: no checkpoint '{name}' (policy.json missing); this run has {have}")
        return d

    def train_seeds(self) -> set[int] | None:
        """Env seeds of the demos the run trained on (episode attrs ``seed``); None if unknown.

        Reads every ``episode_*.hdf5`` in ``task.dataset_dir`` (relative paths resolve against the
        working directory, as in training) plus the files that ``split.json`` lists; files without a
        ``seed`` attribute (e.g. real-robot data) add nothing.
        """
        ds = self.dataset_dir
        files = set(ds.glob("episode_*.hdf5")) if ds is not None and ds.is_dir() else set()
        try:
            names = json.loads((self.run_dir / "split.json").read_text()).get("files", [])
        except (OSError, json.JSONDecodeError, AttributeError):
            names = []
        for name in names if isinstance(names, list) else []:
            for p in (Path(str(name)), (ds or Path(".")) / Path(str(name)).name):
                if p.is_file():
                    files.add(p)
                    break
        if not files:
            return None
        import h5py

        seeds = set()
        for f in sorted(files):
            try:
                with h5py.File(f, "r") as h:
                    if "seed" in h.attrs:
                        seeds.add(int(h.attrs["seed"]))
            except OSError:
                continue  # evaluation does not validate datasets; the data layer does
        return seeds


def _get(cfg: dict, dotted: str, source: Path):
    node = cfg
    for part in dotted.split("."):
        if not isinstance(node, dict) or part not in node:
            raise KeyError(f"{source}: {dotted}: missing")
        node = node[part]
    return node


def load_run_spec(run_dir: str | Path) -> RunSpec:
    """Read a run directory's config; a missing key fails with ``<file>: <key>: missing``."""
    run_dir = Path(run_dir)
    cfg_file = run_dir / "config.yaml"
    if not cfg_file.is_file():
        raise FileNotFoundError(f"{cfg_file}: missing (is {run_dir} a run directory?)")
    cfg = yaml.safe_load(cfg_file.read_text())
    if not isinstance(cfg, dict):
        raise ValueError(f"{cfg_file}: top level: expected a mapping")
    task = _get(cfg, "task", cfg_file)
    stride = int(task.get("stride", 1))
    if stride < 1 or CONTROL_HZ % stride:
        raise ValueError(f"{cfg_file}: task.stride: must divide {CONTROL_HZ}, got {stride}")
    size = list(_get(cfg, "task.image_size", cfg_file))
    if len(size) != 2:
        raise ValueError(f"{cfg_file}: task.image_size: expected [H, W], got {size}")
    ds = task.get("dataset_dir")
    return RunSpec(
        run_dir=run_dir,
        model=str(_get(cfg, "model.name", cfg_file)),
        task=str(_get(cfg, "task.name", cfg_file)),
        kind=str(task.get("kind", "unknown")),
        seed=int(_get(cfg, "seed", cfg_file)),
        cameras=list(_get(cfg, "task.cameras", cfg_file)),
        image_size=[int(x) for x in size],
        stride=stride,
        stages=list(task.get("stages", [])),
        dataset_dir=None if ds is None else Path(ds),
    )
