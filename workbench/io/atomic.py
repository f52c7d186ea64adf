"""Atomic file writes: readers see the old file or the new one, never a part of either.

Every file the workbench writes (layouts, sessions, results, reports) goes through
:func:`write_atomic`: the data is written to a temporary file next to the target (``os.replace``
is atomic only within one file system), flushed and fsynced, then renamed over the target,
and the folder fsynced. On any failure the temporary file is removed and the previous file,
if there was one, is untouched.

The temporary file is created with the target's permissions (a private file never exists as
a world-readable copy, even for a moment). A temporary that a killed writer left behind is
removed by the next write of the same file, once it is older than
:data:`STALE_TEMPORARY_S`.
"""

from __future__ import annotations

import contextlib
import os
import re
import secrets
import stat
import time
from pathlib import Path

__all__ = ["STALE_TEMPORARY_S", "write_atomic"]

#: A temporary of ours this old (s) is what a killed writer left: a write takes seconds, and
#: an hour leaves a concurrent writer of the same file well alone.
STALE_TEMPORARY_S = 3600.0
_TOKEN_HEX = 12  # secrets.token_hex(6)


def _temporary_name(target: Path) -> str:
    return f".{target.name}.{secrets.token_hex(_TOKEN_HEX // 2)}.tmp"


def _remove_stale_temporaries(target: Path) -> None:
    """Delete the temporaries of ``target`` that killed writers left (ours only: the name's
    exact pattern, and older than :data:`STALE_TEMPORARY_S`)."""
    ours = re.compile(rf"\.{re.escape(target.name)}\.[0-9a-f]{{{_TOKEN_HEX}}}\.tmp")
    now = time.time()
    with contextlib.suppress(OSError):
        for entry in os.scandir(target.parent):
            if not ours.fullmatch(entry.name):
                continue
            with contextlib.suppress(OSError):
                info = entry.stat(follow_symlinks=False)
                if stat.S_ISREG(info.st_mode) and now - info.st_mtime > STALE_TEMPORARY_S:
                    os.unlink(entry.path)


def _fsync_folder(folder: Path) -> None:
    try:
        fd = os.open(folder, os.O_RDONLY)
    except OSError:  # pragma: no cover - e.g. Windows cannot open folders
        return
    try:
        os.fsync(fd)
    except OSError:  # pragma: no cover - some file systems refuse
        pass
    finally:
        os.close(fd)


def write_atomic(path: os.PathLike | str, data: bytes) -> None:
    """Write ``data`` to ``path`` atomically; raises ``OSError`` (the old file unchanged).

    The new file gets the existing file's permissions, or a new file's (the umask applies);
    a symlink is written through, not replaced.
    """
    path = Path(path)
    target = Path(os.path.realpath(path)) if path.is_symlink() else path
    if target.is_dir():
        raise IsADirectoryError(21, "is a folder; give a file name", str(path))
    folder = target.parent
    try:
        mode = stat.S_IMODE(os.stat(target).st_mode)
    except OSError:
        mode = None
    tmp: Path | None = None
    try:
        for _ in range(100):
            candidate = folder / _temporary_name(target)
            try:
                fd = os.open(candidate, os.O_WRONLY | os.O_CREAT | os.O_EXCL
                             | getattr(os, "O_BINARY", 0), 0o666 if mode is None else mode)
            except FileExistsError:
                continue
            tmp = candidate
            break
        else:  # pragma: no cover - 100 collisions of 48 random bits
            raise FileExistsError(f"no free temporary name in {folder}")
        with os.fdopen(fd, "wb") as f:
            if mode is not None and hasattr(os, "fchmod"):
                os.fchmod(f.fileno(), mode)  # exactly the target's, whatever the umask
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, target)
        tmp = None
        _fsync_folder(folder)
        _remove_stale_temporaries(target)
    finally:
        if tmp is not None:
            with contextlib.suppress(OSError):
                os.unlink(tmp)
