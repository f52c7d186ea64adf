"""Autosave and recovery after a crash.

While a window has unsaved edits, its layout (with the results and the view) is written
every :data:`DEFAULT_INTERVAL_S` seconds to a session file in the settings folder's
``autosave/`` subfolder, by the same atomic writer as File > Save (a crash during an
autosave leaves the previous autosave whole). A clean close, a save or discarding the
changes deletes the file. A file still there at the next start is what a crashed (or
killed) workbench left: :func:`leftover_autosaves` finds those whose process is gone, and
the window offers to recover them.

The autosave is an ordinary session file, so recovering it is opening it; what it was about
(the file the user had open, when it was written, the process that wrote it) is kept in the
session's free-form ``view`` under ``"autosave"``.
"""

from __future__ import annotations

import errno
import json
import logging
import os
import uuid
from collections.abc import Callable
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path

from PySide6.QtCore import QObject, QSettings, QTimer, Signal

from workbench.io.layout_file import LayoutFileError, Session, load_session, save_session

__all__ = ["DEFAULT_INTERVAL_S", "Autosave", "Autosaver", "autosave_folder",
           "leftover_autosaves", "recover"]

log = logging.getLogger(__name__)

#: Seconds between autosaves of a window with unsaved edits (QSettings ``autosave/interval_s``).
DEFAULT_INTERVAL_S = 60.0
_SUFFIX = ".autosave.session.json"


def autosave_folder(settings: QSettings | None = None) -> Path:
    """``autosave/`` next to the settings file (per user; the tests' temporary folder)."""
    settings = settings if settings is not None else QSettings()
    return Path(settings.fileName()).resolve().parent / "autosave"


def _pid_alive(pid: int) -> bool:
    if pid <= 0:
        return False
    if pid == os.getpid():
        return True
    try:
        os.kill(pid, 0)
    except OSError as exc:
        return exc.errno == errno.EPERM  # exists, owned by someone else
    return True


@dataclass(frozen=True)
class Autosave:
    """An autosave file found at start-up."""

    path: Path
    original_path: str | None
    saved: str
    pid: int

    @property
    def description(self) -> str:
        what = Path(self.original_path).name if self.original_path else "an untitled layout"
        return f"{what}, autosaved {self.saved}"


def _read_meta(path: Path) -> Autosave | None:
    try:
        with open(path, "rb") as fh:
            doc = json.load(fh)
        meta = doc.get("view", {}).get("autosave", {})
        return Autosave(path, meta.get("original_path"), str(meta.get("saved", "?")),
                        int(meta.get("pid", -1)))
    except (OSError, ValueError, TypeError, AttributeError):
        return Autosave(path, None, "?", -1)  # unreadable: still offered, then reported


def leftover_autosaves(folder: Path | None = None) -> list[Autosave]:
    """Autosaves whose writer is no longer running (a crash), newest first."""
    folder = folder if folder is not None else autosave_folder()
    if not folder.is_dir():
        return []
    found = [_read_meta(p) for p in folder.glob(f"*{_SUFFIX}")]
    left = [a for a in found if a is not None and not _pid_alive(a.pid)]
    return sorted(left, key=lambda a: a.path.stat().st_mtime if a.path.exists() else 0,
                  reverse=True)


def recover(autosave: Autosave) -> Session:
    """Read an autosave (``LayoutFileError`` if it is damaged)."""
    return load_session(autosave.path, check_meshes=False)


class Autosaver(QObject):
    """Writes a window's session now and then while it has unsaved edits.

    Parameters
    ----------
    snapshot : callable
        Returns ``(Session, original_path or None, modified: bool)`` for the window now.
    settings : QSettings
        Where the interval is read from and the folder is found.

    Signals
    -------
    failed(str)
        An autosave could not be written: the edits are not protected against a crash
        until one succeeds (the window says so; the message names the file and why).
    recovered()
        An autosave succeeded again after a failure.
    """

    failed = Signal(str)
    recovered = Signal()

    def __init__(self, snapshot: Callable[[], tuple[Session, str | None, bool]],
                 settings: QSettings, parent: QObject | None = None) -> None:
        super().__init__(parent)
        self._snapshot = snapshot
        self.folder = autosave_folder(settings)
        self.path = self.folder / f"{uuid.uuid4().hex[:12]}{_SUFFIX}"
        try:
            interval = float(settings.value("autosave/interval_s", DEFAULT_INTERVAL_S))
        except (TypeError, ValueError):
            interval = DEFAULT_INTERVAL_S
        self.timer = QTimer(self)
        self.timer.setInterval(int(max(interval, 1.0) * 1000))
        self.timer.timeout.connect(self.save_now)
        self.timer.start()
        self.saves = 0
        self.failing = False

    def save_now(self) -> bool:
        """Write the autosave if there are unsaved edits (delete it if there are none)."""
        session, original, modified = self._snapshot()
        if not modified:
            self.discard()
            return False
        view = dict(session.view)
        view["autosave"] = {"original_path": original, "pid": os.getpid(),
                            "saved": datetime.now(UTC).astimezone().strftime(
                                "%Y-%m-%d %H:%M:%S")}
        try:
            self.folder.mkdir(parents=True, exist_ok=True)
            save_session(Session(session.layout, session.results, view), self.path)
        except (LayoutFileError, OSError) as exc:
            log.warning("autosave to %s failed: %s", self.path, exc)
            if not self.failing:  # said once per run of failures, not every minute
                self.failing = True
                self.failed.emit(f"{self.path}: {exc}")
            return False
        self.saves += 1
        if self.failing:
            self.failing = False
            self.recovered.emit()
        return True

    def discard(self) -> None:
        """Delete this window's autosave (saved, discarded or closed cleanly)."""
        try:
            self.path.unlink()
        except FileNotFoundError:
            pass
        except OSError as exc:
            log.warning("could not delete the autosave %s: %s", self.path, exc)

    def stop(self) -> None:
        self.timer.stop()
