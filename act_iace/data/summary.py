"""What `python -m act_iace.data inspect|validate` reports about an episode file or directory."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from act_iace.data.episode import EpisodeReader, list_episodes, no_episodes_error
from aloha_spec import STATE_DIM

_DECODE_BLOCK = 64  # frames decoded at a time when validating (bounded memory)


def episode_summary(
    path: str | Path,
    cameras: Sequence[str] | None = None,
    state_dim: int | None = STATE_DIM,
    decode: bool = False,
) -> dict[str, Any]:
    """Metadata of one episode; ``decode=True`` also decodes every frame (full validation)."""
    with EpisodeReader(path, cameras, state_dim) as ep:
        if decode:
            for cam in ep.cameras:
                for start in range(0, ep.length, _DECODE_BLOCK):
                    ep.frames(cam, np.arange(start, min(start + _DECODE_BLOCK, ep.length)))
        return {
            "file": str(path),
            "length": ep.length,
            "cameras": ep.cameras,
            "resolution": {cam: list(ep.image_shape(cam)[:2]) for cam in ep.cameras},
            "state_dim": int(ep.qpos.shape[1]),
            "fps": ep.attrs.get("fps"),
            "compress": ep.compressed,
            "sim": ep.attrs.get("sim"),
            "task": ep.attrs.get("task"),
            "success": ep.attrs.get("success"),
            "effort": ep.effort is not None,
            "action_min": ep.action.min(0).round(4).tolist(),
            "action_max": ep.action.max(0).round(4).tolist(),
        }


def summarize(
    path: str | Path,
    cameras: Sequence[str] | None = None,
    state_dim: int | None = STATE_DIM,
    decode: bool = False,
) -> dict[str, Any]:
    """Summary of a file or of every ``episode_*.hdf5`` in a directory; the first bad file raises.

    In a directory, the cameras of the first episode (or ``cameras``) are required in every episode.
    """
    path = Path(path)
    if path.is_dir():
        paths = list_episodes(path)
        if not paths:
            raise no_episodes_error(path)
    else:
        paths = [path]
    episodes = []
    for p in paths:
        episodes.append(episode_summary(p, cameras, state_dim, decode))
        cameras = episodes[0]["cameras"]
    lengths = [e["length"] for e in episodes]
    successes = [e["success"] for e in episodes if e["success"] is not None]
    return {
        "path": str(path),
        "episodes": len(episodes),
        "steps": int(sum(lengths)),
        "length_min": min(lengths),
        "length_max": max(lengths),
        "length_mean": round(float(np.mean(lengths)), 2),
        "cameras": episodes[0]["cameras"],
        "resolutions": sorted(
            {f"{cam}:{h}x{w}" for e in episodes for cam, (h, w) in e["resolution"].items()}
        ),
        "fps": sorted({e["fps"] for e in episodes}, key=str),
        "compress": sorted({e["compress"] for e in episodes}),
        "successes": sum(bool(s) for s in successes),
        "success_known": len(successes),
        "action_min": np.min([e["action_min"] for e in episodes], axis=0).round(4).tolist(),
        "action_max": np.max([e["action_max"] for e in episodes], axis=0).round(4).tolist(),
        "per_episode": episodes,
    }


def format_summary(s: dict[str, Any]) -> str:
    """Human-readable multi-line text of a `summarize` result."""
    lines = [
        f"{s['path']}: {s['episodes']} episode(s), {s['steps']} steps "
        f"(length {s['length_min']}..{s['length_max']}, mean {s['length_mean']})",
        f"cameras: {', '.join(s['cameras'])}; resolution: {', '.join(s['resolutions'])}",
        f"fps: {', '.join(map(str, s['fps']))}; compressed: {', '.join(map(str, s['compress']))}",
        f"success: {s['successes']}/{s['success_known']} (of episodes that record it)",
        "action min: " + " ".join(f"{v:.3f}" for v in s["action_min"]),
        "action max: " + " ".join(f"{v:.3f}" for v in s["action_max"]),
        "episodes:",
    ]
    for e in s["per_episode"]:
        lines.append(
            f"  {Path(e['file']).name}: T={e['length']} fps={e['fps']} compress={e['compress']} "
            f"sim={e['sim']} task={e['task']} success={e['success']}"
        )
    return "\n".join(lines)
