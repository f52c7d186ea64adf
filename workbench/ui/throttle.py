"""Calls that may come in floods (an edit per mouse move), run at human speed.

A panel that follows the layout's events redraws on every edit; during a drag that is every
mouse move, far more often than anyone reads a table or a form, and it costs the drag its
rate. :class:`Throttle` runs the call at once when it has been quiet, and otherwise once
more at the end of the interval, so the last state is always shown.
"""

from __future__ import annotations

from collections.abc import Callable

from PySide6.QtCore import QObject, QTimer

__all__ = ["Throttle"]


class Throttle(QObject):
    """``throttle()`` calls ``fn`` now, or (within ``interval_ms`` of the last call) once
    when the interval is over."""

    def __init__(self, fn: Callable[[], None], interval_ms: int = 100,
                 parent: QObject | None = None) -> None:
        super().__init__(parent)
        self._fn = fn
        self._pending = False
        self._timer = QTimer(self)
        self._timer.setSingleShot(True)
        self._timer.setInterval(int(interval_ms))
        self._timer.timeout.connect(self._on_timeout)

    def __call__(self) -> None:
        if self._timer.isActive():
            self._pending = True
            return
        self._pending = False
        self._fn()
        self._timer.start()

    def cancel(self) -> None:
        """Forget a waiting call (what it would show is gone)."""
        self._pending = False
        self._timer.stop()

    def _on_timeout(self) -> None:
        if self._pending:
            self._pending = False
            self._fn()
            self._timer.start()
