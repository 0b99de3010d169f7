"""Nested training state <-> safetensors + JSON, never pickle.

`split_tensors` walks dicts/lists/tuples and replaces every tensor by `{"__tensor__": key}`, collecting
the tensors in a flat dict for safetensors; `join_tensors` reverses it. Tuples come back as lists.
"""

from __future__ import annotations

import json
import os
import random
from pathlib import Path
from typing import Any

import numpy as np
import torch
from safetensors.torch import load_file, save_file

from act_iace import checksum

_TENSOR = "__tensor__"
_SHA256 = "__sha256__"  # top-level key of `<name>.json`: the content hash of `<name>.safetensors`


def split_tensors(obj: Any, prefix: str, out: dict[str, torch.Tensor]) -> Any:
    """Return a JSON-able copy of `obj` with tensors moved into `out` under dotted keys."""
    if isinstance(obj, torch.Tensor):
        out[prefix] = obj.detach().cpu().contiguous().clone()
        return {_TENSOR: prefix}
    if isinstance(obj, dict):
        for key in obj:
            if not isinstance(key, (str, int)):
                raise TypeError(f"train_state: key {key!r} at {prefix!r} is not str/int")
        # int keys (optimizer state) survive as strings; the marker restores them
        return {
            ("__int__" + str(k) if isinstance(k, int) else k): split_tensors(v, f"{prefix}.{k}", out)
            for k, v in obj.items()
        }
    if isinstance(obj, (list, tuple)):
        return [split_tensors(v, f"{prefix}.{i}", out) for i, v in enumerate(obj)]
    if isinstance(obj, (np.integer, np.floating)):
        return obj.item()
    if obj is None or isinstance(obj, (bool, int, float, str)):
        return obj
    raise TypeError(f"train_state: cannot store {type(obj).__name__} at {prefix!r}")


def join_tensors(obj: Any, tensors: dict[str, torch.Tensor]) -> Any:
    if isinstance(obj, dict):
        if set(obj) == {_TENSOR}:
            return tensors[obj[_TENSOR]]
        return {
            (int(k[len("__int__") :]) if k.startswith("__int__") else k): join_tensors(v, tensors)
            for k, v in obj.items()
        }
    if isinstance(obj, list):
        return [join_tensors(v, tensors) for v in obj]
    return obj


def save_state(directory: Path, name: str, state: dict[str, Any]) -> None:
    """Write `<name>.safetensors` (tensors) and `<name>.json` (everything else) into `directory`."""
    tensors: dict[str, torch.Tensor] = {}
    meta = split_tensors(state, "s", tensors)
    save_file(tensors, str(Path(directory) / f"{name}.safetensors"))
    meta = {_SHA256: checksum.record(directory, f"{name}.safetensors"), **meta}
    with open(Path(directory) / f"{name}.json", "w") as f:
        json.dump(meta, f, indent=1)
        f.flush()
        os.fsync(f.fileno())


def load_state(directory: Path, name: str) -> dict[str, Any]:
    directory = Path(directory)
    for suffix in (".json", ".safetensors"):
        if not (directory / f"{name}{suffix}").exists():
            raise FileNotFoundError(f"{directory / (name + suffix)}: checkpoint file missing")
    meta = json.loads((directory / f"{name}.json").read_text())
    checksum.verify(directory, meta.pop(_SHA256, None), directory / f"{name}.json")
    tensors = load_file(str(directory / f"{name}.safetensors"))
    return join_tensors(meta, tensors)


def rng_state() -> dict[str, Any]:
    """Every global RNG the training step can touch (python, numpy, torch CPU and CUDA)."""
    np_state = np.random.get_state()
    state: dict[str, Any] = {
        "python": [random.getstate()[0], list(random.getstate()[1]), random.getstate()[2]],
        "numpy": {
            "kind": np_state[0],
            "keys": torch.from_numpy(np_state[1].astype(np.int64)),
            "pos": int(np_state[2]),
            "has_gauss": int(np_state[3]),
            "cached_gaussian": float(np_state[4]),
        },
        "torch": torch.get_rng_state(),
    }
    if torch.cuda.is_available() and torch.cuda.is_initialized():
        state["cuda"] = torch.cuda.get_rng_state_all()
    return state


def set_rng_state(state: dict[str, Any]) -> None:
    version, internal, gauss = state["python"]
    random.setstate((version, tuple(internal), gauss))
    n = state["numpy"]
    keys = n["keys"].numpy().astype(np.uint32)
    np.random.set_state((n["kind"], keys, n["pos"], n["has_gauss"], n["cached_gaussian"]))
    torch.set_rng_state(state["torch"])
    if "cuda" in state and torch.cuda.is_available():
        torch.cuda.set_rng_state_all(state["cuda"])
