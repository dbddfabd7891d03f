"""Writing result files atomically: a temporary file in the same folder, then a rename, so a
reader never sees half a file and a failed write leaves nothing behind. A write that fails (a
full disk, a read-only folder) is an :class:`~pico_replay.errors.OutputError` naming the file."""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

from pico_replay.errors import OutputError

__all__ = ["atomic_write"]


def atomic_write(path: Path, data: bytes | str) -> None:
    """Write ``data`` (text as UTF-8) to ``path`` atomically, with the usual permissions."""
    payload = data.encode("utf-8") if isinstance(data, str) else data
    try:
        _write(path, payload)
    except OSError as err:
        raise OutputError(f"{path}: cannot write: {err.strerror or err}") from err


def _write(path: Path, payload: bytes) -> None:
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(payload)
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
