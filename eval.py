"""Evaluate a trained run in simulation: `python eval.py run_dir=outputs/... [episodes=25 ...]`.

Writes `<run_dir>/eval/eval_results.json`, `eval/episodes.jsonl` and `eval/videos/*.mp4`.
"""

from __future__ import annotations

import json

import hydra
from omegaconf import DictConfig, OmegaConf

from act_iace.evaluation.rollout import EvalSettings, evaluate


@hydra.main(config_path="conf", config_name="evaluate", version_base="1.3")
def main(cfg: DictConfig) -> None:
    values = OmegaConf.to_container(cfg, resolve=True)
    profile = values.pop("eval")
    unknown = sorted(set(profile) - set(EvalSettings.__dataclass_fields__))
    if unknown:
        raise SystemExit(f"eval.py: conf/eval profile: unknown keys {unknown}")
    run_dir = values.pop("run_dir")
    results = evaluate(run_dir, EvalSettings(**values))
    keys = ("model", "task", "episodes", "stage_successes", "successes", "latency_ms")
    print(json.dumps({k: results[k] for k in keys}))


if __name__ == "__main__":
    main()
