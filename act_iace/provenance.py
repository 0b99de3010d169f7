"""Which code produced an artifact: the git commit of the checkout and whether it had local changes.

Recorded in run.json (training) and in exported policies, so a published number names the code behind it.
"""

from __future__ import annotations

import subprocess
from pathlib import Path

REPO_ROOT = Path(__file__).resolve().parents[1]


def source_revision(root: Path = REPO_ROOT) -> dict[str, object] | None:
    """`{"commit": <sha>, "dirty": <bool>}` of the git checkout at `root`; None outside one (an installed
    package, no git): the caller records that the commit is unknown rather than guessing."""
    try:
        sha = subprocess.run(
            ["git", "-C", str(root), "rev-parse", "HEAD"],
            capture_output=True,
            text=True,
            timeout=10,
            check=True,
        ).stdout.strip()
        status = subprocess.run(
            ["git", "-C", str(root), "status", "--porcelain", "--untracked-files=no"],
            capture_output=True, text=True, timeout=10, check=True,
        ).stdout  # fmt: skip
    except (OSError, subprocess.SubprocessError):
        return None
    return {"commit": sha, "dirty": bool(status.strip())}
