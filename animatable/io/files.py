"""Guarded reads of users' files and atomic writes of results."""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

from .errors import InputError

MAX_INPUT_BYTES = 4 << 30  # 4 GiB: larger inputs are refused rather than exhausting memory


def read_input_bytes(path: str | Path) -> bytes:
    """The bytes of a user's file, with one-line errors for missing, unreadable, empty or oversized files."""
    path = Path(path)
    if not path.exists():
        raise InputError(f"{path}: no such file")
    if path.is_dir():
        raise InputError(f"{path}: is a directory, expected a file")
    size = path.stat().st_size
    if size == 0:
        raise InputError(f"{path}: file is empty")
    if size > MAX_INPUT_BYTES:
        raise InputError(f"{path}: file is {size / 2**30:.1f} GiB, more than the {MAX_INPUT_BYTES >> 30} GiB limit")
    try:
        return path.read_bytes()
    except OSError as err:
        raise InputError(f"{path}: cannot read ({err.strerror})") from None


def write_atomic(path: str | Path, data: bytes) -> Path:
    """Write ``data`` to ``path`` via a temporary file in the same folder and a rename: never a half-written file."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data)
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)  # mkstemp's 0600 would hide the result from other users
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path
