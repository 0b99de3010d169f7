"""FLOPs and time of one training step of a profile, on a random batch (no data, no simulator).

    OMP_NUM_THREADS=2 python experiments/step_cost.py [--profile cpu_b16] [--flops-only] act [key=value ...]

The configuration is composed as `train.py model=<model> train=<profile> <overrides>` composes it
(`act_iace.bench.capacity`); FLOPs are that module's count (forward + backward). The step is
`Policy.compute_loss`, backward, gradient clipping at 10 and an AdamW step, in fp32 with the backbone in
channels-last as the trainer runs it; 3 warm-up steps, then the median and minimum of 10. Prints one line.
`--flops-only` counts the step on the meta device and times nothing: seconds, whatever the profile's size
(`--profile paper`: 3 TFLOP a step, minutes to compute on a CPU).
"""

from __future__ import annotations

import argparse
import time

import torch

from act_iace.bench.capacity import compose_run_config, step_flops
from act_iace.bench.model import _batch, _stats
from act_iace.policy import Policy


def main(model: str, overrides: list[str], profile: str = "cpu", flops_only: bool = False) -> None:
    cfg = compose_run_config(model, profile, overrides)
    what = " ".join([f"train={profile}", *overrides])
    if flops_only:
        with torch.device("meta"):  # shapes only: FlopCounterMode counts without computing
            policy = Policy(cfg.model, _stats(cfg.model.state_dim), load_pretrained=False)
            batch = _batch(cfg.model, tuple(cfg.task.image_size), cfg.train.batch_size, torch.device("meta"))
            flops = step_flops(policy, batch)
        print(f"{model} {what}: {flops / 1e9:.1f} GFLOP, {cfg.train.max_steps} steps "
              f"{flops * cfg.train.max_steps / 1e15:.1f} PFLOP (meta device, not timed)")  # fmt: skip
        return
    torch.manual_seed(0)
    policy = Policy(cfg.model, _stats(cfg.model.state_dim), load_pretrained=False)
    batch = _batch(cfg.model, tuple(cfg.task.image_size), cfg.train.batch_size, torch.device("cpu"))
    flops = step_flops(policy, batch)
    policy.model.backbone.to(memory_format=torch.channels_last)
    batch["images"] = batch["images"].permute(0, 1, 3, 4, 2).contiguous().permute(0, 1, 4, 2, 3)
    opt = torch.optim.AdamW(policy.parameters(), lr=1e-4, weight_decay=1e-4)
    policy.train()

    def step() -> float:
        t0 = time.perf_counter()
        loss, _ = policy.compute_loss(batch)
        opt.zero_grad(set_to_none=True)
        loss.backward()
        torch.nn.utils.clip_grad_norm_(policy.parameters(), 10.0)
        opt.step()
        return time.perf_counter() - t0

    for _ in range(3):
        step()
    times = sorted(step() for _ in range(10))
    median = times[5]
    steps = cfg.train.max_steps  # None: the profile stops on epochs, whose steps depend on the dataset
    total = "" if steps is None else f", {steps} steps {steps * median / 60:.1f} min"
    print(
        f"{model} {what}: {flops / 1e9:.1f} GFLOP, median {median:.3f} s/step "
        f"(min {times[0]:.3f}), {flops / 1e9 / median:.0f} GFLOP/s{total}"
    )


if __name__ == "__main__":
    ap = argparse.ArgumentParser(prog="experiments/step_cost.py", description=__doc__.splitlines()[0])
    ap.add_argument("--profile", default="cpu", help="conf/train/<profile> (default: cpu)")
    ap.add_argument("--flops-only", action="store_true", help="count on the meta device; time nothing")
    ap.add_argument("model")
    ap.add_argument("overrides", nargs="*", help="train.py key=value overrides")
    args = ap.parse_args()
    main(args.model, args.overrides, args.profile, args.flops_only)
