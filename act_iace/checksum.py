"""Content hashes of tensor files, recorded in the JSON beside them and checked on load.

safetensors checks its header, not its data: one flipped byte in a weight loads without a word. So every
writer of a `.safetensors` file records its SHA-256 (`{"policy.safetensors": "<hex>"}`) in its JSON, and
every reader calls `verify` before it trusts the tensors. Files written before hashes existed carry none
and load as before.
"""

from __future__ import annotations

import hashlib
from pathlib import Path

from act_iace.user_errors import UserError

_BLOCK = 1 << 20


class ChecksumError(UserError):
    """A tensor file whose content does not match the hash recorded beside it."""


def file_sha256(path: str | Path) -> str:
    digest = hashlib.sha256()
    with open(path, "rb") as f:
        while block := f.read(_BLOCK):
            digest.update(block)
    return digest.hexdigest()


def record(directory: str | Path, *names: str) -> dict[str, str]:
    """`{name: sha256}` of the files `names` in `directory` (to store in the JSON beside them)."""
    return {name: file_sha256(Path(directory) / name) for name in names}


def verify(directory: str | Path, recorded: dict[str, str] | None, source: str | Path) -> None:
    """Refuse (ChecksumError naming the file) any file whose hash differs from `recorded` (read from
    `source`); `recorded=None` (an older checkpoint) checks nothing."""
    for name, expected in (recorded or {}).items():
        path = Path(directory) / name
        actual = file_sha256(path)
        if actual != expected:
            raise ChecksumError(
                f"{path}: content hash mismatch (sha256 {actual[:16]}..., {Path(source).name} records "
                f"{expected[:16]}...): the file is corrupt or was changed after it was saved"
            )
