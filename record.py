"""Record scripted demonstrations: `python record.py task=<name> num_episodes=50 out_dir=... workers=2`.

Thin Hydra entry point over `act_iace.recording.record_episodes` (see conf/record.yaml for every key).
"""

from __future__ import annotations

import json
import sys

import hydra
from omegaconf import DictConfig, OmegaConf

from act_iace.config import register_configs
from act_iace.recording import register_record_schema
from act_iace.user_errors import config_values, refuse_renamed_keys, run_main

register_configs()  # conf/record.yaml extends the task schema
register_record_schema()  # and RecordConfig's defaults
RENAMED = {"image_size": "render_size"}  # old record.py keys, refused with a line that names the new one
SIZES = "render_size=[H,W]: the size frames are rendered and recorded at; task.image_size: what a policy sees"


@hydra.main(config_path="conf", config_name="record", version_base="1.3")
def main(cfg: DictConfig) -> None:
    from act_iace.recording import RecordConfig, record_episodes

    fields = OmegaConf.to_container(cfg, resolve=True)
    fields.pop("hydra", None)
    fields["task"] = fields["task"]["name"]
    with config_values():
        record_cfg = RecordConfig(**fields)
    summary = record_episodes(record_cfg)
    print(json.dumps({k: v for k, v in summary.items() if k not in ("episodes", "config")}))


def checked_main() -> None:
    refuse_renamed_keys(sys.argv[1:], RENAMED, note=SIZES)
    main()


if __name__ == "__main__":
    run_main(checked_main, "record.py")
