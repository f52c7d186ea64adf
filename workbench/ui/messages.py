"""Telling the user: the status bar and the message boxes over the window.

Every controller of the window is given a :class:`Messages` rather than the window itself,
so that a test can make one over any widget and read what it said. Errors a user can cause
(a corrupted file, a missing mesh, a folder that cannot be written) are one critical box
naming the file and every problem, never a traceback (``docs/reliability.md``).
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path

from PySide6.QtWidgets import QMessageBox, QStatusBar, QWidget

__all__ = ["MAX_PROBLEMS_SHOWN", "Messages", "dialog_folder", "problem_text"]

#: Problems listed in an error box; the rest are counted.
MAX_PROBLEMS_SHOWN = 15


def problem_text(intro: str, problems: Sequence[str]) -> str:
    """``intro`` and the first :data:`MAX_PROBLEMS_SHOWN` problems, one a line; the rest are
    counted (a file can have thousands, and a box taller than the screen has no buttons)."""
    shown = list(problems[:MAX_PROBLEMS_SHOWN])
    text = intro
    if shown:
        text += "\n\n" + "\n".join(f"- {p}" for p in shown)
    more = len(problems) - len(shown)
    if more > 0:
        text += f"\n... and {more} more (workbench validate FILE lists them all)"
    return text


def dialog_folder(path: str | None) -> str:
    """Where a file dialog starts: the open document's folder, else the working folder."""
    return os.path.dirname(path) if path else str(Path.cwd())


class Messages:
    """The status bar and the message boxes of one window.

    Parameters
    ----------
    parent : QWidget
        What the boxes and the file and progress dialogs are shown over (window-modal).
    status_bar : QStatusBar
        Where short notes go (and what a test reads back).
    """

    def __init__(self, parent: QWidget, status_bar: QStatusBar) -> None:
        self.parent = parent
        self.status_bar = status_bar

    def status(self, text: str, timeout_ms: int = 0) -> None:
        """A note in the status bar (``timeout_ms`` 0: until the next one)."""
        self.status_bar.showMessage(text, timeout_ms)

    def current_status(self) -> str:
        return self.status_bar.currentMessage()

    def critical(self, title: str, text: str) -> None:
        """Something the user asked for failed: the title stays in the status bar after the
        box is closed, so what happened can still be read."""
        self.status(title, 15000)
        QMessageBox.critical(self.parent, title, text)

    def warning(self, title: str, text: str) -> None:
        QMessageBox.warning(self.parent, title, text)

    def information(self, title: str, text: str) -> None:
        QMessageBox.information(self.parent, title, text)

    def question(self, title: str, text: str, buttons: QMessageBox.StandardButton,
                 default: QMessageBox.StandardButton) -> QMessageBox.StandardButton:
        return QMessageBox.question(self.parent, title, text, buttons, default)
