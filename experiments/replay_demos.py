"""Replay a task's recorded demonstrations open loop, at 50 Hz and through the 25 Hz policy protocol.

    python experiments/replay_demos.py data/<task> [--episodes 10] [--json out.json]

The first check when every model fails a task: can the demonstrations themselves succeed when executed
the way a policy's actions are? For each recorded episode (an ALOHA HDF5 file written by record.py, with
its `task` and `seed` attributes), the sim is reset to the episode's seed and its actions are replayed:
- at 50 Hz, every recorded action in turn (should reproduce the demo: the recorder stores the actions
  that ran);
- at 25 Hz, the actions training pairs with each kept observation (`act_iace.data.downsample`'s rule:
  the action at t + stride - 1 for the observation at t), each executed by the env at the policy rate, as
  `eval.py` runs a policy.
A task whose 25 Hz replay fails where the 50 Hz one succeeds loses something in the protocol (too coarse
a rate for the task); one whose 50 Hz replay fails has demos that do not reproduce. Prints one JSON
object: per rate, successes, the stages reached and the episodes that failed.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from act_iace.data.downsample import downsample_indices
from act_iace.data.episode import list_episodes, read_episode
from act_iace.user_errors import UserError, run_main
from aloha_spec import CONTROL_HZ

STRIDE = 2  # 50 Hz recordings, 25 Hz policies (DESIGN: trained at 25 Hz)


def replay(env, actions, seed: int, policy_hz: int) -> dict:
    env.reset(seed)
    info = {"stages": {}, "success": False}
    for a in actions:
        _, info = env.step(a)
        if info["success"]:
            break
    return {"success": bool(info["success"]), "stages": {k: bool(v) for k, v in info["stages"].items()}}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="experiments/replay_demos.py", description=__doc__.splitlines()[0])
    ap.add_argument("data", type=Path, help="a directory of recorded episodes (record.py's out_dir)")
    ap.add_argument("--episodes", type=int, default=10, help="how many of its episodes (default 10)")
    ap.add_argument("--json", type=Path, default=None, help="also write the JSON here")
    args = ap.parse_args(argv)
    if args.episodes < 1:
        raise UserError(f"--episodes {args.episodes}: must be >= 1")
    paths = list_episodes(args.data)[: args.episodes]
    import sim_envs

    out: dict = {"data": str(args.data), "episodes": len(paths), "rates": {}}
    envs: dict[int, object] = {}
    for hz in (CONTROL_HZ, CONTROL_HZ // STRIDE):
        out["rates"][str(hz)] = {"successes": 0, "stage_counts": {}, "failed": []}
    for path in paths:
        ep = read_episode(path, cameras=[])
        task, seed = ep.attrs.get("task"), ep.attrs.get("seed")
        if task is None or seed is None:
            raise UserError(f"{path}: attrs: no task/seed (not written by record.py); cannot replay")
        _, act_idx = downsample_indices(ep.length, STRIDE)
        for hz, actions in ((CONTROL_HZ, ep.action), (CONTROL_HZ // STRIDE, ep.action[act_idx])):
            if hz not in envs:
                envs[hz] = sim_envs.make_env(str(task), policy_hz=hz, render=False)
            r = replay(envs[hz], actions, int(seed), hz)
            row = out["rates"][str(hz)]
            row["successes"] += r["success"]
            for s, ok in r["stages"].items():
                row["stage_counts"][s] = row["stage_counts"].get(s, 0) + int(ok)
            if not r["success"]:
                row["failed"].append(path.name)
        print(f"{path.name}: replayed", file=sys.stderr, flush=True)
    text = json.dumps(out, indent=1)
    print(text)
    if args.json is not None:
        tmp = args.json.with_name(args.json.name + ".tmp")
        tmp.write_text(text + "\n")
        tmp.replace(args.json)
    return 0


if __name__ == "__main__":
    sys.exit(run_main(main, "experiments/replay_demos.py"))
