"""How far apart are a policy's overlapping predictions for one step? What temporal ensembling averages.

Runs episodes in the checkpoint's task env with chunked execution (a new chunk every `--chunk-steps`
policy steps, the evaluation default, under which every model here succeeds) and, at every step, also
records the chunk the policy would predict there: the predictions ensembling would add. On those states,
for every step t the predictions made for t at steps s in (t - K, t] are compared, in normalised action
units (mean over joints and steps):

- `stale@a`: |prediction made a steps before t - the newest prediction (made at t)|: how fast a
  prediction goes out of date while the arm moves;
- `ens_gap`: |temporally ensembled action (weights exp(-k i), i = 0 the oldest) - newest prediction|:
  how far the action ensembling would execute is from what the policy now predicts;
- `spread`: the weighted standard deviation of the predictions for t (the ensemble's own disagreement).

`early` rows take the first `--early` steps (the reach), `all` the whole episode.

    python -m act_iace.evaluation.consistency results/.../checkpoints/last ... [--episodes 8]
        [--seed-start 100000] [--chunk-steps 25] [--k 0.01] [--early 50] [--format md|json]
"""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Any

import numpy as np
import torch

from act_iace.evaluation import diagnostic_cli
from act_iace.user_errors import UserError, run_main

AGES = (1, 5, 10, 25, 49)


def chunk_consistency(chunks: np.ndarray, k: float, steps: slice) -> dict[str, float]:
    """chunks (T, K, D): the normalised chunk predicted at every step -> the measures over `steps`."""
    from act_iace.policy import offline_temporal_ensemble

    n, size, _ = chunks.shape
    newest = chunks[:, 0]
    ensembled = offline_temporal_ensemble(chunks, k)
    stale: dict[int, list[float]] = {a: [] for a in AGES if a < size}
    spread = []
    for t in range(n)[steps]:
        preds = np.stack([chunks[s, t - s] for s in range(max(0, t - size + 1), t + 1)])  # oldest first
        w = np.exp(-k * np.arange(len(preds)))[:, None]
        mean = (w * preds).sum(0) / w.sum()
        spread.append(float(np.sqrt((w * (preds - mean) ** 2).sum(0) / w.sum()).mean()))
        for a in stale:
            if t - a >= 0:
                stale[a].append(float(np.abs(chunks[t - a, a] - newest[t]).mean()))
    out = {
        "ens_gap": float(np.abs(ensembled[steps] - newest[steps]).mean()),
        "spread": float(np.mean(spread)),
    }
    out.update({f"stale@{a}": float(np.mean(v)) for a, v in stale.items() if v})
    return out


def record_chunks(policy: Any, env: Any, spec: Any, seed: int) -> tuple[np.ndarray, bool]:
    """One episode at `seed` in the policy's (chunked) execution, querying the model every step; returns
    (the normalised chunk predicted at every step, success)."""
    from act_iace.evaluation.rollout import _obs_batch, policy_frames

    chunks, success = [], False
    chunk_steps = policy.execution.steps_per_query(policy.model_cfg.chunk_size)
    obs = env.reset(seed)
    for t in range(env.spec.episode_len // spec.stride):
        with torch.inference_mode():
            chunk = policy.predict_chunk(_obs_batch(policy_frames(obs, spec), obs["qpos"]))[0]
        chunks.append(policy.normalize_action(chunk).numpy())
        if t % chunk_steps == 0:
            executing, start = chunk, t
        obs, info = env.step(np.asarray(executing[t - start], dtype=np.float64))
        success = bool(info["success"])
        if success:
            break
    return np.stack(chunks), success


def checkpoint_consistency(
    checkpoint_dir: str | Path, seeds: list[int], chunk_steps: int, k: float, early: int
) -> dict[str, Any]:
    """The measures of `chunk_consistency`, averaged over episodes, for the early steps and for all."""
    import act_iace.policy.policy  # noqa: F401 (before any EGL context: see attention.env_observations)
    from act_iace.evaluation.checkpoints import load_target
    from act_iace.evaluation.rollout import make_env
    from act_iace.policy import Execution, Policy

    spec = load_target(checkpoint_dir).observation
    execution = Execution("chunk", chunk_steps=chunk_steps)  # longer than the model's chunk: refused here
    policy = Policy.load(checkpoint_dir, execution=execution).eval()
    env = make_env(spec)
    rows: dict[str, list[dict[str, float]]] = {"early": [], "all": []}
    successes = 0
    try:
        for seed in seeds:
            chunks, success = record_chunks(policy, env, spec, seed)
            successes += success
            rows["early"].append(chunk_consistency(chunks, k, slice(0, early)))
            rows["all"].append(chunk_consistency(chunks, k, slice(None)))
    finally:
        env.close()
    out: dict[str, Any] = {"episodes": len(seeds), "successes": successes}
    for phase, per_episode in rows.items():
        keys = [key for key in per_episode[0] if all(key in r for r in per_episode)]
        out[phase] = {key: float(np.mean([r[key] for r in per_episode])) for key in keys}
    return out


def format_markdown(rows: dict[str, dict[str, Any]]) -> str:
    keys = ["ens_gap", "spread", *[f"stale@{a}" for a in AGES]]
    lines = [
        "| checkpoint | chunked success | steps | " + " | ".join(keys) + " |",
        "|---|---:|---|" + "---:|" * len(keys),
    ]
    for name, r in rows.items():
        for phase in ("early", "all"):
            cells = [f"{r[phase][key]:.3f}" if key in r[phase] else "" for key in keys]
            lines.append(
                f"| {name} | {r['successes']}/{r['episodes']} | {phase} | " + " | ".join(cells) + " |"
            )
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    ap = diagnostic_cli.parser(__doc__.split("\n")[0], 8, "chunked episodes, one per seed")
    ap.add_argument("--chunk-steps", type=int, default=25, help="the executed chunk's length (chunked mode)")
    ap.add_argument("--k", type=float, default=0.01, help="ensembling weights exp(-k i), i = 0 the oldest")
    ap.add_argument("--early", type=int, default=50, help="policy steps counted as the early phase")
    args = ap.parse_args(argv)
    for name in ("episodes", "chunk_steps", "early"):
        if getattr(args, name) < 1:
            raise UserError(f"--{name.replace('_', '-')}: must be >= 1, got {getattr(args, name)}")
    seeds = diagnostic_cli.seeds_of(args)
    rows = {
        str(ck): checkpoint_consistency(ck, seeds, args.chunk_steps, args.k, args.early)
        for ck in args.checkpoints
    }
    caption = (f"Overlapping predictions on chunked rollouts, a new chunk every {args.chunk_steps} steps, "
               f"k = {args.k}, normalised action units")  # fmt: skip
    diagnostic_cli.emit(args, rows, seeds, caption, format_markdown, chunk_steps=args.chunk_steps, k=args.k,
                        early=args.early)  # fmt: skip
    return 0


if __name__ == "__main__":
    sys.exit(run_main(main, "consistency"))
