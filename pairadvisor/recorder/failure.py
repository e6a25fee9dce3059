"""How a recording fails: ``RecordingError``, its reason in words, the free space left."""

from __future__ import annotations

import contextlib
import os
from pathlib import Path

FREE_MIN_BYTES = 1 << 20  # below this much free space the recording is dropped (1 MiB)


def cannot_write(path: Path | None, error: Exception) -> str:
    """Why the recording at ``path`` failed, in words: rerun's ``error`` says only that its
    writer stopped, so a full file system is named from its free space."""
    why = error.strerror if isinstance(error, OSError) and error.strerror else str(error)
    with contextlib.suppress(OSError, TypeError):
        fs = os.statvfs(path.parent)
        if fs.f_bavail * fs.f_frsize < 256 * 1024:
            why = "no space left on device"
    return f"cannot write {path} ({why})"


def free_bytes(path: Path | None) -> int | None:
    """The free space (bytes) of the file system holding ``path``, or None if unknown."""
    try:
        fs = os.statvfs(path.parent)
    except (OSError, AttributeError):
        return None
    return fs.f_bavail * fs.f_frsize


class RecordingError(RuntimeError):
    """The recording could not be written (the disk full, the file gone): the loop drops the
    recorder and goes on advising."""
