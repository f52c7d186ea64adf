"""A timeline for a task's motion: play, pause, scrub and loop the steps of a turn, a push
or a pull (issue 13). The widget only keeps the step; whoever listens to ``step_changed``
draws the arm at it (:class:`workbench.ui.selection.SelectionController`).
"""

from __future__ import annotations

from PySide6.QtCore import Qt, QTimer, Signal
from PySide6.QtWidgets import QCheckBox, QHBoxLayout, QLabel, QSlider, QToolButton, QWidget

__all__ = ["MotionPlayer"]

#: Frames a second while playing: a 5 deg step a frame, a 90 deg turn in 2 s (as the video).
PLAY_FPS = 10


class MotionPlayer(QWidget):
    """Play / pause, a slider over the steps, loop, and the step's caption.

    ``step_changed(i)`` is emitted for every step shown, ``i`` from 0; ``-1`` when the
    motion is taken away (the analysed posture is to be shown again).
    """

    step_changed = Signal(int)

    def __init__(self, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.play_button = QToolButton()
        self.play_button.setObjectName("motion_play")
        self.play_button.setText("Play")
        self.play_button.setToolTip("Play the task's motion (Space)")
        self.play_button.setCheckable(True)
        self.play_button.toggled.connect(self._on_play_toggled)
        self.slider = QSlider(Qt.Orientation.Horizontal)
        self.slider.setObjectName("motion_slider")
        self.slider.setToolTip("Scrub through the task's steps")
        self.slider.valueChanged.connect(self._on_slider)
        self.loop = QCheckBox("Loop")
        self.loop.setObjectName("motion_loop")
        self.loop.setToolTip("Start again at the end")
        self.caption = QLabel()
        self.caption.setObjectName("motion_caption")
        self.caption.setWordWrap(True)
        row = QHBoxLayout(self)
        row.setContentsMargins(0, 0, 0, 0)
        row.addWidget(self.play_button)
        row.addWidget(self.slider, 1)
        row.addWidget(self.loop)
        self._captions: list[str] = []
        self._timer = QTimer(self)
        self._timer.setInterval(int(1000 / PLAY_FPS))
        self._timer.timeout.connect(self._advance)
        self.set_steps(None)

    # -- what is shown ------------------------------------------------------------------
    @property
    def step(self) -> int:
        """The step shown (0 first), or -1 when there is no motion."""
        return self.slider.value() if self._captions else -1

    @property
    def playing(self) -> bool:
        return self._timer.isActive()

    def set_steps(self, captions: list[str] | None) -> None:
        """Offer a motion of ``len(captions)`` steps (its first shown, not playing), or
        none (``None``: the widget is disabled and says why)."""
        self.pause()
        had = bool(self._captions)
        self._captions = list(captions or [])
        self.slider.blockSignals(True)
        self.slider.setRange(0, max(0, len(self._captions) - 1))
        self.slider.setValue(0)
        self.slider.blockSignals(False)
        self.setEnabled(bool(self._captions))
        self.caption.setText(self._captions[0] if self._captions
                             else "No task to play: the point is held still.")
        if had and not self._captions:
            self.step_changed.emit(-1)

    def set_step(self, i: int) -> None:
        """Show step ``i`` (clamped to the motion)."""
        if self._captions:
            self.slider.setValue(max(0, min(int(i), len(self._captions) - 1)))

    def play(self) -> None:
        if self._captions:
            self.play_button.setChecked(True)

    def pause(self) -> None:
        self.play_button.setChecked(False)

    # -- internals ------------------------------------------------------------------------
    def _on_play_toggled(self, on: bool) -> None:
        self.play_button.setText("Pause" if on else "Play")
        if on and self._captions:
            if self.slider.value() >= len(self._captions) - 1:
                self.slider.setValue(0)  # played to the end before: from the start again
            self._timer.start()
        else:
            self._timer.stop()

    def _advance(self) -> None:
        last = len(self._captions) - 1
        if self.slider.value() < last:
            self.slider.setValue(self.slider.value() + 1)
        elif self.loop.isChecked():
            self.slider.setValue(0)
        else:
            self.pause()

    def _on_slider(self, i: int) -> None:
        if self._captions:
            self.caption.setText(self._captions[i])
            self.step_changed.emit(i)
