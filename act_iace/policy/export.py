"""Export a trained checkpoint as a small, self-describing policy to ship (e.g. `policies/` for `make demo`).

    python -m act_iace.policy.export outputs/learn/iace_split --out policies/iace_split_transfer_cube \
        [--checkpoint last] [--dtype float16] [--shard-mb 0] [--commit <sha>]

Writes `<out>/policy.safetensors` (inference-only: no CVAE encoder; floats at `--dtype`; weights over
`--shard-mb` MB of tensor data go to several files `policy-0000i-of-0000n.safetensors`, so that this
repository, which keeps no file over 5 MB, can hold them: `policies/` is exported with `--shard-mb 4`;
the default 0 writes one file), `policy.json`
(model config, norm stats, observation spec, demo seeds: what evaluation needs) and `provenance.json`:
the source checkpoint and its step, the commit that trained it (run.json "code"; `--commit` states it for
a run older than that field, and the file says it was stated), the commit that exported it, the training
run's config (`train_config.yaml` beside it), the demonstrations' seeds, and the source run's evaluation
results. Nothing is pickled; loading is `Policy.load(<out>)` or `eval.py checkpoint=<out>`.
"""

from __future__ import annotations

import argparse
import json
import shutil
import sys
from pathlib import Path
from typing import Any

from act_iace.atomic import atomic_write_json
from act_iace.policy.policy import CONFIG_FILE, WEIGHT_DTYPES, Policy, weight_files
from act_iace.provenance import source_revision
from act_iace.user_errors import UserError

PROVENANCE_FILE = "provenance.json"
TRAIN_CONFIG_FILE = "train_config.yaml"


def _source(path: Path, checkpoint: str) -> tuple[Path, Path | None]:
    """(checkpoint dir, run dir or None) from a run directory or a checkpoint directory."""
    if (path / "run.json").is_file():
        ckpt = path / "checkpoints" / checkpoint
        if not (ckpt / CONFIG_FILE).is_file():
            raise UserError(f"{ckpt}: no policy checkpoint there (--checkpoint {checkpoint!r})")
        return ckpt.resolve(), path.resolve()
    if (path / CONFIG_FILE).is_file():
        run = path.resolve().parents[1]
        return path.resolve(), run if (run / "run.json").is_file() else None
    raise UserError(f"{path}: neither a run directory (run.json) nor a checkpoint directory ({CONFIG_FILE})")


def _eval_summaries(run: Path) -> dict[str, Any]:
    out = {}
    for f in sorted((run / "eval").glob("eval_results*.json")):
        r = json.loads(f.read_text())
        seeds = r.get("eval_seeds") or []
        out[f.name] = {
            "successes": r.get("successes"), "episodes": r.get("episodes"), "checkpoint": r.get("checkpoint"),
            "execution": r.get("execution"), "eval_seeds": [seeds[0], seeds[-1]] if seeds else None,
        }  # fmt: skip
    return out


def export_policy(
    source: Path,
    out: Path,
    checkpoint: str = "last",
    dtype: str = "float16",
    commit: str | None = None,
    shard_mb: float = 0.0,
) -> dict[str, Any]:
    """Write the shipped policy to `out` (replacing an earlier export); returns its provenance."""
    ckpt, run = _source(Path(source), checkpoint)
    if dtype not in WEIGHT_DTYPES:
        raise UserError(f"--dtype: unknown {dtype!r}; known: {', '.join(WEIGHT_DTYPES)}")
    if not shard_mb >= 0:
        raise UserError(f"--shard-mb: must be >= 0 (0: one file), got {shard_mb}")
    policy = Policy.load(ckpt)
    run_json = json.loads((run / "run.json").read_text()) if run else {}
    code = run_json.get("code")
    if code is None and commit:
        code = {"commit": commit, "stated_at_export": True}
    train_state = ckpt / "train_state.json"  # the training checkpoint's progress (step, wall time)
    progress = json.loads(train_state.read_text()).get("progress", {}) if train_state.is_file() else {}
    out = Path(out)
    tmp = out.with_name(out.name + ".tmp")
    shutil.rmtree(tmp, ignore_errors=True)
    try:
        provenance = _write(tmp, policy, ckpt, run, run_json, code, progress, dtype, shard_mb)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)  # nothing half-written is left behind
        raise
    if out.exists():
        shutil.rmtree(out)
    tmp.rename(out)
    return provenance


def _write(
    tmp: Path, policy: Policy, ckpt: Path, run: Path | None, run_json: dict[str, Any], code: Any,
    progress: dict[str, Any], dtype: str, shard_mb: float,
) -> dict[str, Any]:  # fmt: skip
    policy.save(tmp, inference_only=True, weights_dtype=dtype, shard_bytes=int(shard_mb * 1e6) or None)
    files = weight_files(json.loads((tmp / CONFIG_FILE).read_text()))
    provenance = {
        "source_checkpoint": str(ckpt),
        "step": progress.get("step"),
        "train_wall_s": progress.get("train_wall_s"),
        "trained_by": code,  # None: not recorded and not stated
        "exported_by": source_revision(),
        "weights_dtype": dtype,
        "inference_only": True,
        "weights_bytes": sum((tmp / f).stat().st_size for f in files),
        "weights_files": files,
        "demo_seeds": policy.trained_on.get("demo_seeds"),
        "training_seed": policy.trained_on.get("seed"),
        "run": run_json,
        "source_eval": _eval_summaries(run) if run else {},
    }
    atomic_write_json(tmp / PROVENANCE_FILE, provenance, indent=1)
    if run and (run / "config.yaml").is_file():
        shutil.copyfile(run / "config.yaml", tmp / TRAIN_CONFIG_FILE)
    return provenance


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m act_iace.policy.export", description=__doc__.splitlines()[0])
    ap.add_argument("source", type=Path, help="a run directory (with run.json) or a checkpoint directory")
    ap.add_argument("--out", type=Path, required=True)
    ap.add_argument("--checkpoint", default="last", help="with a run directory: checkpoints/<name>")
    ap.add_argument("--dtype", default="float16", help=f"weights precision ({', '.join(WEIGHT_DTYPES)})")
    ap.add_argument("--commit", default=None, help="the training commit, for a run.json without 'code'")
    ap.add_argument("--shard-mb", type=float, default=0.0,
                    help="most MB of weights a file (0: one file); policies/ uses 4")  # fmt: skip
    args = ap.parse_args(argv)
    prov = export_policy(args.source, args.out, args.checkpoint, args.dtype, args.commit, args.shard_mb)
    print(json.dumps({"out": str(args.out), "step": prov["step"], "weights_bytes": prov["weights_bytes"],
                      "trained_by": prov["trained_by"]}))  # fmt: skip
    return 0


if __name__ == "__main__":
    from act_iace.user_errors import run_main

    sys.exit(run_main(main, "python -m act_iace.policy.export"))
