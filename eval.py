"""Evaluate a policy in simulation: `python eval.py checkpoint=<dir>` or `python eval.py run_dir=<run>`.

A checkpoint directory is enough (its `policy.json` says what the policy observes); with `run_dir`,
`checkpoint` may also name one of the run's (`best`, `last`, `top`); `weights=ema` evaluates the
exponential moving average of that checkpoint's weights instead (a run trained with `train.ema_decay`).
Writes `eval/eval_results.json` (`"weights"`: raw | ema), `eval/episodes.jsonl` and `eval/videos/*.mp4`
under the run directory (or, without one, the checkpoint).
"""

from __future__ import annotations

import json

import hydra
from omegaconf import DictConfig, OmegaConf

from act_iace.config import register_resolvers
from act_iace.evaluation.rollout import EvalSettings, evaluate
from act_iace.user_errors import UserError, config_values, run_main

register_resolvers()


@hydra.main(config_path="conf", config_name="evaluate", version_base="1.3")
def main(cfg: DictConfig) -> None:
    values = OmegaConf.to_container(cfg, resolve=True)
    profile = values.pop("eval")
    unknown = sorted(set(profile) - set(EvalSettings.__dataclass_fields__))
    if unknown:
        raise UserError(f"conf/eval profile: unknown keys {unknown}")
    run_dir = values.pop("run_dir")
    with config_values():
        settings = EvalSettings(**values)
    results = evaluate(run_dir, settings)
    keys = ("model", "task", "weights", "episodes", "stage_successes", "successes", "latency_ms")
    print(json.dumps({k: results[k] for k in keys}))


if __name__ == "__main__":
    run_main(main, "eval.py")
