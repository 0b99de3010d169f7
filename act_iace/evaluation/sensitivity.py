"""Which inputs does a policy's chunk depend on? Swap one input across episodes and measure the change.

For a batch of first observations (one per evaluation seed), the chunk a policy predicts is compared with
the chunk it predicts when one camera's frame (or the joint positions) is replaced by the next episode's.
The mean absolute change, in normalised action units, says how much that input moves the prediction: a
policy that reads the cube's place from `cam_high` changes its reach when `cam_high` is swapped; one
that ignores the camera predicts the same average reach for every episode.

    python -m act_iace.evaluation.sensitivity outputs/learn/act/checkpoints/last \
        outputs/learn/iace_split/checkpoints/last [--episodes 16] [--seed-start 100000] [--format md|json]

`spread` is the mean absolute difference between the chunks predicted for neighbouring episodes (the
same pairing): how much the predictions differ at all. A swap changing the prediction by about `spread`
means the prediction follows that input almost entirely.
"""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Any

import numpy as np
import torch

from act_iace.evaluation import diagnostic_cli
from act_iace.user_errors import UserError, run_main


def swap_sensitivity(policy: Any, qpos: np.ndarray, images: np.ndarray) -> dict[str, float]:
    """qpos (B, D) raw, images (B, N, 3, H, W) uint8, B >= 2 -> {"spread", "qpos", <camera>: change}.

    Episode i's input is replaced by episode i-1's (a cyclic shift), one input at a time.
    """
    if len(qpos) < 2:
        raise ValueError("swap_sensitivity: needs at least 2 observations to swap between")
    qpos_t = torch.as_tensor(np.asarray(qpos, dtype=np.float32))
    images_t = torch.as_tensor(np.asarray(images))

    def chunk(q: torch.Tensor, im: torch.Tensor) -> torch.Tensor:
        return policy.normalize_action(policy.predict_chunk({"qpos": q, "images": im}))

    base = chunk(qpos_t, images_t)
    out = {"spread": float((base - base.roll(1, dims=0)).abs().mean())}
    out["qpos"] = float((chunk(qpos_t.roll(1, dims=0), images_t) - base).abs().mean())
    for i, cam in enumerate(policy.model_cfg.camera_names):
        swapped = images_t.clone()
        swapped[:, i] = images_t[:, i].roll(1, dims=0)
        out[cam] = float((chunk(qpos_t, swapped) - base).abs().mean())
    return out


def checkpoint_sensitivity(checkpoint_dir: str | Path, seeds: list[int]) -> dict[str, float]:
    """`swap_sensitivity` of a checkpoint on its task env's first observations at `seeds`."""
    from act_iace.evaluation.attention import env_observations
    from act_iace.policy import Policy

    policy = Policy.load(checkpoint_dir)
    obs = env_observations(checkpoint_dir, seeds)
    return swap_sensitivity(policy, np.stack([o["qpos"] for o in obs]), np.stack([o["images"] for o in obs]))


def format_markdown(rows: dict[str, dict[str, float]]) -> str:
    keys = list(dict.fromkeys(k for r in rows.values() for k in r))
    lines = ["| checkpoint | " + " | ".join(keys) + " |", "|---|" + "---:|" * len(keys)]
    for name, r in rows.items():
        lines.append(f"| {name} | " + " | ".join(f"{r[k]:.4f}" if k in r else "" for k in keys) + " |")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    ap = diagnostic_cli.parser(__doc__.split("\n")[0], 16, "first observations, one per seed (>= 2)")
    args = ap.parse_args(argv)
    if args.episodes < 2:
        raise UserError(f"--episodes: needs at least 2 (swaps are between episodes), got {args.episodes}")
    seeds = diagnostic_cli.seeds_of(args)
    rows = {str(ck): checkpoint_sensitivity(ck, seeds) for ck in args.checkpoints}
    caption = "Mean |change| of the normalised first chunk when one input is swapped with the next episode's"
    diagnostic_cli.emit(args, rows, seeds, caption, format_markdown)
    return 0


if __name__ == "__main__":
    sys.exit(run_main(main, "sensitivity"))
