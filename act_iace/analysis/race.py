"""The race of our `act` against LeRobot's ACT, as a table: `experiments/race_lerobot.py`'s `race.json`.

    python -m act_iace.analysis.race results/lerobot/race.json [--format md|json]

One row per implementation: final-stage success in each execution mode with its 95% Wilson interval, the
training step's seconds (wall time of the whole training command over its steps, so start-up and data
loading count), FLOPs a step (forward + backward, `torch.utils.flop_counter`) and the GFLOP/s they make,
parameters, the training command's peak RSS, the median milliseconds of a control step with
temporal ensembling (a query at every step) and the FLOPs of one query (a new chunk at batch 1). The
caption names the evaluation seeds, the CPU, the load and the versions; below it, the exact McNemar p of
the two trained networks on the same episodes, per mode (one training run each: it says whether these two
networks differ, not whether the implementations do).
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from act_iace.analysis.stats import mcnemar_exact_p
from act_iace.atomic import atomic_write_text
from act_iace.user_errors import UserError, run_main

SIDES = {"ours": "`act` (this project)", "lerobot": "LeRobot's ACT (`lerobot.policies.act`)"}
MODE_LABELS = {"chunk25": "chunked (25)", "ensemble": "ensembled"}


def load_race(path: Path) -> dict[str, Any]:
    if not path.is_file():
        raise UserError(f"{path}: not found (experiments/race_lerobot.py writes race.json)")
    try:
        race = json.loads(path.read_text())
    except json.JSONDecodeError as e:
        raise UserError(f"{path}: not JSON ({e.msg}, line {e.lineno})") from None
    missing = [k for k in ("ours", "lerobot", "setup") if k not in race]
    if missing:
        raise UserError(f"{path}: missing keys {missing} (not a race.json)")
    return race


def paired_p(a: dict[str, Any], b: dict[str, Any]) -> tuple[int, int, float] | None:
    """(b, c, exact McNemar p) of two evaluations on the same seeds, or None without per-episode results."""
    x, y = a.get("per_episode_success"), b.get("per_episode_success")
    if x is None or y is None or len(x) != len(y) or a.get("seeds") != b.get("seeds"):
        return None
    only_a = sum(1 for u, v in zip(x, y) if u and not v)
    only_b = sum(1 for u, v in zip(x, y) if v and not u)
    return only_a, only_b, mcnemar_exact_p(only_a, only_b)


def _success(e: dict[str, Any]) -> str:
    lo, hi = e["wilson95_pct"]
    return f"{e['success_pct']:.1f} [{lo:.1f}, {hi:.1f}]"


def to_markdown(race: dict[str, Any]) -> str:
    modes = [m for m in race["ours"]["eval"] if m in race["lerobot"]["eval"]]
    head = ["implementation", *(f"success {MODE_LABELS.get(m, m)} (%)" for m in modes)]
    # ensembling queries the model at every step: its median step is a query's time; chunked, the mean
    query_mode = "ensemble" if "ensemble" in modes else modes[0]
    query_stat = f"inference_ms_per_step_{'median' if query_mode == 'ensemble' else 'mean'}"
    head += ["s/step", "GFLOP/step", "GFLOP/s", "params (M)", "peak RSS (GiB)", "inference ms/step"]
    head += ["GFLOP/query"]
    rows = ["| " + " | ".join(head) + " |", "|---|" + "---:|" * (len(head) - 1)]
    for side, label in SIDES.items():
        train, ev = race[side]["train"], race[side]["eval"]
        flops = train.get("train_flops_per_step")
        cells = [label, *(_success(ev[m]) for m in modes), f"{train['s_per_step_wall']:.3f}"]
        cells += [f"{flops / 1e9:.1f}" if flops else "—", f"{train['gflop_per_s']:.1f}" if flops else "—"]
        cells += [f"{train['params'] / 1e6:.2f}" if "params" in train else "—"]
        cells += [
            f"{train['peak_rss_mb'] / 1024:.2f}",
            f"{ev[query_mode][query_stat]:.1f}",
            f"{train['query_flops'] / 1e9:.2f}" if "query_flops" in train else "—",
        ]
        rows.append("| " + " | ".join(cells) + " |")
    s = race["setup"]
    seeds = race["ours"]["eval"][modes[0]]["seeds"]
    n = race["ours"]["eval"][modes[0]]["episodes"]
    h, w = s["image_size"]
    caption = (
        f"{s['task']}, {s['demos']} demos at {s['dataset_fps']} fps, cameras {', '.join(s['cameras'])} at "
        f"{h}x{w}, {s['train_steps']} training steps each, training seed 0; {n} evaluation episodes per mode "
        f"(seeds {seeds[0]}-{seeds[1]}), checkpoint last. s/step: the training command's wall time over its "
        f"steps; inference: the {query_stat.rsplit('_', 1)[1]} ms of a control step "
        f"{MODE_LABELS.get(query_mode, query_mode)}. {s['cpu']}, {s['cores']} cores, torch {s['torch']}, "
        f"lerobot {s['lerobot']}."
    )
    if "speed_ratio_wall" in race:
        caption += (
            f" Our training step is {race['speed_ratio_wall']:.2f}x as fast as LeRobot's (wall s/step)."
        )
    lines = ["\n".join(rows), "", caption]
    check = race["lerobot"].get("adapter_check")
    if check:
        lines += [
            "",
            "Through the race's adapter, LeRobot's trained policy predicts the first action of "
            f"{check['frames']} of its training frames with a mean L1 of {check['first_action_l1']:.4f} "
            f"(raw joint units; holding the current state: {check['hold_state_l1']:.4f}).",
        ]
    pairs = [(m, paired_p(race["ours"]["eval"][m], race["lerobot"]["eval"][m])) for m in modes]
    if all(p is not None for _, p in pairs):
        parts = [f"{MODE_LABELS.get(m, m)}: b = {b}, c = {c}, p = {p:.3g}" for m, (b, c, p) in pairs]
        lines += [
            "",
            "The two trained networks on the same episodes (b: only ours solved, c: only LeRobot's; exact "
            f"McNemar): {'; '.join(parts)}. One training run each: these networks, not the implementations.",
        ]
    return "\n".join(lines) + "\n"


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m act_iace.analysis.race", description=__doc__.splitlines()[0])
    ap.add_argument("race", type=Path, help="race.json of experiments/race_lerobot.py")
    ap.add_argument("--format", choices=["md", "json"], default="md")
    ap.add_argument("--out", type=Path, default=None, help="write here (atomically) instead of stdout")
    args = ap.parse_args(argv)
    race = load_race(args.race)
    text = json.dumps(race, indent=1) + "\n" if args.format == "json" else to_markdown(race)
    if args.out:
        atomic_write_text(args.out, text)
    else:
        sys.stdout.write(text)
    return 0


if __name__ == "__main__":
    sys.exit(run_main(main, "race"))
