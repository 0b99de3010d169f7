"""The README's picture: the paper's eight tasks seen from `cam_high`, one montage.

    python docs/task_suite.py                  # -> docs/images/task_suite.png

Reads the `docs/images/<task>_cam_high.png` frames that `python -m sim_envs.gallery` renders; asynchronous
tasks on the top row, synchronous ones below, each labelled with its name and kind (the sim task's own).
"""

from __future__ import annotations

import argparse
from pathlib import Path

from PIL import Image, ImageDraw

import sim_envs
from act_iace.user_errors import run_main

IMAGES = Path(__file__).resolve().parent / "images"
LABEL_H = 18  # pixels of caption strip above each frame
GAP = 6  # white pixels between frames


def paper_tasks() -> list[str]:
    """The suite's asynchronous tasks, then its synchronous ones (the anchors are ACT's, not the paper's)."""
    tasks = [name for name in sim_envs.TASKS if sim_envs.TASKS[name].kind in ("async", "sync")]
    return sorted(tasks, key=lambda name: (sim_envs.TASKS[name].kind != "async", name))


def montage(tasks: list[str], images: Path, columns: int = 4) -> Image.Image:
    """Frames of `tasks` (all the same size) on a grid, `columns` wide, each under its caption."""
    frames = [Image.open(images / f"{task}_cam_high.png").convert("RGB") for task in tasks]
    w, h = frames[0].size
    rows = -(-len(frames) // columns)
    sheet = Image.new("RGB", (columns * (w + GAP) - GAP, rows * (h + LABEL_H + GAP) - GAP), "white")
    draw = ImageDraw.Draw(sheet)
    for i, (task, frame) in enumerate(zip(tasks, frames)):
        if frame.size != (w, h):
            raise ValueError(f"{images / f'{task}_cam_high.png'}: size {frame.size}, expected {(w, h)}")
        x, y = (i % columns) * (w + GAP), (i // columns) * (h + LABEL_H + GAP)
        draw.text((x + 4, y + 3), f"{task} ({sim_envs.TASKS[task].kind})", fill="black")
        sheet.paste(frame, (x, y + LABEL_H))
    return sheet


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--images", type=Path, default=IMAGES, help="folder of the <task>_cam_high.png frames")
    ap.add_argument("--out", type=Path, default=IMAGES / "task_suite.png")
    args = ap.parse_args(argv)
    montage(paper_tasks(), args.images).save(args.out, optimize=True)
    print(args.out)
    return 0


if __name__ == "__main__":
    raise SystemExit(run_main(main, "docs/task_suite.py"))
