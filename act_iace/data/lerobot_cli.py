"""The ``export-lerobot`` subcommand of ``python -m act_iace.data`` (arguments and the one-line report)."""

from __future__ import annotations

import argparse
import json
import sys

from act_iace.data.errors import EpisodeFormatError
from act_iace.data.video_io import ENCODERS


def add_export_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("export-lerobot", help="write episodes as a LeRobot v3.0 dataset")
    p.add_argument("src", help="a directory of episode_*.hdf5 files, e.g. data/transfer_cube")
    p.add_argument("out", help="the dataset root to create (refused if it exists, unless --force)")
    p.add_argument("--cameras", nargs="+", default=None, help="cameras to export (default: all of episode 0)")
    p.add_argument(
        "--image-size",
        nargs=2,
        type=int,
        default=None,
        metavar=("H", "W"),
        help="area-resize frames to H x W (default: as recorded)",
    )
    p.add_argument(
        "--stride", type=int, default=1, help="keep every stride-th step (fps / stride; default 1)"
    )
    p.add_argument(
        "--vcodec", choices=sorted(ENCODERS), default="libsvtav1", help="video codec (lerobot's default)"
    )
    p.add_argument(
        "--crf", type=int, default=30, help="video quality, lower is better (default 30, lerobot's)"
    )
    p.add_argument("--task", default=None, help="task string (default: the files' task attribute)")
    p.add_argument("--state-dim", type=int, default=14, help="expected state dimension (0: any)")
    p.add_argument(
        "--force", action="store_true", help="replace an existing OUT once the new one is complete"
    )
    p.add_argument("--json", action="store_true", help="print the summary as JSON")


def run_export(args: argparse.Namespace) -> int:
    from act_iace.data.lerobot_export import export_lerobot

    try:
        summary = export_lerobot(
            args.src,
            args.out,
            cameras=args.cameras,
            image_size=args.image_size,
            stride=args.stride,
            vcodec=args.vcodec,
            crf=args.crf,
            task=args.task,
            state_dim=args.state_dim or None,
            force=args.force,
        )
    except EpisodeFormatError as err:
        print(err, file=sys.stderr)
        return 2
    if args.json:
        print(json.dumps(summary, indent=2))
    else:
        s, (h, w) = summary, summary["frame_size"]
        cams = ", ".join(s["cameras"])
        print(
            f"ok: {s['path']}: LeRobot v3.0, {s['episodes']} episode(s), {s['frames']} frames at {s['fps']} "
            f"fps, cameras {cams} at {h}x{w} ({s['vcodec']})"
        )
    return 0
