"""IACE self-attention between the two arms' tokens, read from a checkpoint with forward hooks.

The IACE encoder (``model.iace``, present in ``iace_*`` models) runs self-attention over
``[left-arm tokens, right-arm tokens, global tokens (CLS_G, qpos, scene cameras)]``. Hooks on its layers'
``self_attn`` collect the head-averaged attention weights; hooks on the two local encoders give the
segment lengths, so each key/query can be labelled with its segment.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import torch

from act_iace.data.aloha import EVAL_SEED_START

SEGMENTS = ("left", "right", "global")


@dataclass
class IACEAttention:
    weights: list[np.ndarray]  # per IACE layer, (L, L) head-averaged; rows = queries, sum to 1
    bounds: dict[str, tuple[int, int]]  # segment -> [start, stop) token indices

    def segment_mass(self, layer: int = -1) -> np.ndarray:
        """(3, 3): mean over the queries of segment i of the attention mass put on segment j's keys."""
        w = self.weights[layer]
        out = np.zeros((len(SEGMENTS), len(SEGMENTS)))
        for i, qs in enumerate(SEGMENTS):
            a, b = self.bounds[qs]
            for j, ks in enumerate(SEGMENTS):
                c, d = self.bounds[ks]
                out[i, j] = w[a:b, c:d].sum(axis=1).mean()
        return out


def iace_attention(model: torch.nn.Module, qpos: torch.Tensor, images: torch.Tensor) -> IACEAttention:
    """Run ``model`` (normalised qpos (1, D), float images (1, N, 3, H, W)) once and collect attention."""
    iace = getattr(model, "iace", None)
    if iace is None or not len(iace.layers):
        name = getattr(getattr(model, "cfg", None), "name", type(model).__name__)
        raise ValueError(f"iace_attention: model {name!r} has no IACE encoder layers (only iace_* models do)")
    lengths: list[int] = []
    weights: list[torch.Tensor] = []
    handles = [
        enc.register_forward_hook(lambda m, i, o: lengths.append(o.shape[1])) for enc in model.local_encoders
    ]

    def keep_weights(module: torch.nn.Module, inputs: Any, output: Any) -> None:
        # EncoderLayer calls self_attn with need_weights left at True: output = (values, (B, L, L) weights)
        if output[1] is None:
            raise RuntimeError("iace_attention: IACE self_attn returned no weights (need_weights=False?)")
        weights.append(output[1].detach())

    handles += [layer.self_attn.register_forward_hook(keep_weights) for layer in iace.layers]
    try:
        was_training = model.training
        model.eval()
        with torch.no_grad():
            model(qpos, images=images)
        model.train(was_training)
    finally:
        for h in handles:
            h.remove()
    if model.cfg.iace_input == "cls":
        lengths = [1, 1]
    n_left, n_right = lengths[:2]
    total = weights[0].shape[-1]
    bounds = {"left": (0, n_left), "right": (n_left, n_left + n_right), "global": (n_left + n_right, total)}
    return IACEAttention(weights=[w[0].cpu().numpy() for w in weights], bounds=bounds)


def attention_from_checkpoint(checkpoint_dir: str | Path, obs: dict[str, Any]) -> IACEAttention:
    """Load a policy checkpoint and collect IACE attention for one raw observation (as ``select_action``)."""
    from act_iace.policy import Policy

    policy = Policy.load(checkpoint_dir)
    qpos = torch.as_tensor(np.asarray(obs["qpos"], dtype=np.float32)).reshape(1, -1)
    images = torch.as_tensor(np.asarray(obs["images"]))
    images = images.reshape(1, *images.shape[-4:]).float() / 255.0
    return iace_attention(policy.model, policy.normalize_qpos(qpos), images)


def attention_for_run(checkpoint_dir: str | Path, seed: int = EVAL_SEED_START) -> IACEAttention:
    """IACE attention of a checkpoint on its task's first observation at env `seed`."""
    return attention_from_checkpoint(checkpoint_dir, env_observation(checkpoint_dir, seed))


def pick_attention_run(records: Any, checkpoint: str = "best") -> Path | None:
    """The first run (by path) of a model with an IACE that has ``checkpoints/<checkpoint>``; None if none."""
    from act_iace.models import MODELS

    for rec in records:
        model = (rec.run or {}).get("model") or (rec.result.model if rec.result else None)
        found = (rec.path / "checkpoints" / checkpoint / "policy.json").is_file()
        if model in MODELS and MODELS[model].use_iace and found:
            return rec.path / "checkpoints" / checkpoint
    return None


def env_observation(checkpoint_dir: str | Path, seed: int = EVAL_SEED_START) -> dict[str, Any]:
    """The first observation of the checkpoint's task env at ``seed``, made as evaluation makes it and
    as ``select_action`` takes it: ``{"qpos": (D,), "images": (N, 3, H, W) uint8}``."""
    return env_observations(checkpoint_dir, [seed])[0]


def env_observations(checkpoint_dir: str | Path, seeds: list[int]) -> list[dict[str, Any]]:
    """`env_observation` at each of ``seeds``, from one env (reset once per seed)."""
    # Import the policy stack (torchvision pulls in triton's LLVM) before any EGL/llvmpipe context
    # exists: the other order segfaults on Mesa machines (seen here with torch 2.14 + mujoco 3.8).
    import act_iace.policy.policy  # noqa: F401 (the package alone loads only the torch-free Execution)
    from act_iace.evaluation.checkpoints import load_target
    from act_iace.evaluation.rollout import make_env, policy_frames

    spec = load_target(checkpoint_dir).observation
    env = make_env(spec)
    out = []
    try:
        for seed in seeds:
            obs = env.reset(seed)
            images = policy_frames(obs, spec).transpose(0, 3, 1, 2)
            out.append(
                {"qpos": np.asarray(obs["qpos"], dtype=np.float32), "images": np.ascontiguousarray(images)}
            )
    finally:
        env.close()
    return out


def attention_figure(att: IACEAttention, layer: int = -1) -> Any:
    """Token-by-token IACE attention (segment boundaries drawn) and the 3x3 segment-mass matrix."""
    import matplotlib.pyplot as plt

    fig, (a0, a1) = plt.subplots(1, 2, figsize=(9, 4))
    w = att.weights[layer]
    im = a0.imshow(w, cmap="viridis")
    for _, (_, stop) in list(att.bounds.items())[:-1]:
        a0.axhline(stop - 0.5, color="w", lw=1)
        a0.axvline(stop - 0.5, color="w", lw=1)
    ticks = [(a + b - 1) / 2 for a, b in att.bounds.values()]
    a0.set_xticks(ticks, SEGMENTS)
    a0.set_yticks(ticks, SEGMENTS)
    a0.set_xlabel("key token")
    a0.set_ylabel("query token")
    a0.set_title(f"IACE layer {layer % len(att.weights)} attention")
    fig.colorbar(im, ax=a0, fraction=0.046)
    mass = att.segment_mass(layer)
    a1.imshow(mass, cmap="magma", vmin=0, vmax=1)
    for i in range(len(SEGMENTS)):
        for j in range(len(SEGMENTS)):
            a1.text(
                j, i, f"{mass[i, j]:.2f}", ha="center", va="center", color="w" if mass[i, j] < 0.6 else "k"
            )
    a1.set_xticks(range(len(SEGMENTS)), SEGMENTS)
    a1.set_yticks(range(len(SEGMENTS)), SEGMENTS)
    a1.set_title("attention mass: query segment -> key segment")
    fig.tight_layout()
    return fig
