"""Dragging a control's marker in the 3D view, its posture and flags following live.

A drag is the one edit made before it is pushed (``docs/decisions/0004-edits-and-the-drag.md``):
at every mouse move ``core.live.LiveCell`` re-solves the point for the manikin on show and
the layout is changed live, outside the undo stack; the release pushes one undo step from
the items before to the items now, marked as already applied; Esc puts the items before
back, silently.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from PySide6.QtCore import QObject, Signal

from workbench.core import edits
from workbench.core.live import LiveCell
from workbench.core.results_model import ResultsModel
from workbench.core.scene import InteractionPoint, Layout, Part
from workbench.ui.details_panel import DetailsPanel
from workbench.ui.editing import LayoutEditor, item_label
from workbench.ui.messages import Messages
from workbench.ui.viewport import Viewport
from workbench.ui.workers import AnalysisRunner

__all__ = ["DRAG_PANEL_INTERVAL_S", "Drag", "DragController"]

#: Seconds between refreshes of the details panel during a drag (the 3D view and the
#: marker follow every mouse move; the panel's figures are read at human speed).
DRAG_PANEL_INTERVAL_S = 0.1


@dataclass
class Drag:
    """A marker being dragged, from the press to the release or Esc."""

    point_id: str
    manikin_id: str
    #: How the point is named in the status bar, the details and the undo text.
    label: str
    #: Re-solves the cell at every move.
    live: LiveCell
    #: The items the drag moves, as they were: what Esc puts back and the undo step undoes.
    before: list[Part | InteractionPoint]
    #: Seconds each update took (the drag benchmark reads them).
    times: list[float] = field(default_factory=list)
    #: When the details panel was last refreshed (``time.perf_counter``).
    details_at: float = 0.0


class DragController(QObject):
    """Begins, updates, ends and cancels the drag of a point's marker.

    Parameters
    ----------
    results : ResultsModel
        The results on show, for the layout on show; a drag's live cell is set there.
    editor : LayoutEditor
        Where the finished drag becomes one undo step.
    viewport : Viewport
        Draws the posture live, and holds the meshes (which part is the control itself,
        the collision copies).
    details : DetailsPanel
        The dragged cell's figures, at human speed.
    runner : AnalysisRunner
        Whether collisions are checked, and the last analysis' geometry.
    messages : Messages
    manikin : callable
        The manikin on show, whose cell the drag solves (None: no drag).

    Signals
    -------
    started(point id, manikin id), finished(point id, manikin id), cancelled(point id,
    manikin id)
    """

    started = Signal(str, str)
    finished = Signal(str, str)
    cancelled = Signal(str, str)

    def __init__(self, results: ResultsModel, editor: LayoutEditor, viewport: Viewport,
                 details: DetailsPanel, runner: AnalysisRunner, messages: Messages, *,
                 manikin: Callable[[], str | None], parent: QObject | None = None) -> None:
        super().__init__(parent)
        self.results, self.editor, self.viewport = results, editor, viewport
        self.details, self.runner, self.messages = details, runner, messages
        self._manikin = manikin
        #: The drag going on (from the press to the release or Esc), or None.
        self.current: Drag | None = None
        #: Seconds each update of the last finished drag took.
        self.last_times: list[float] = []

    @property
    def layout(self) -> Layout:
        return self.results.layout

    def begin(self, point_id: str) -> None:
        """A marker is being dragged: from now on every mouse move re-solves that point
        for the manikin on show and redraws its posture."""
        manikin = self._manikin()
        if manikin is None:
            return
        point = self.layout.point(point_id)
        on_control = self.moves_with_part(point)
        before = [point] if not on_control else [self.layout.part(point.part)] + [
            p for p in self.layout.points if p.part == point.part]
        # The static posture follows the mouse; the task's motion comes with the analysis
        # the release starts (a motion at every move would cost the drag two thirds of
        # its rate: docs/performance.md).
        live = LiveCell(self.layout, point_id, manikin, self.collision_geometry(),
                        move_part=on_control, follow_tasks=False)
        self.current = Drag(point_id, manikin, item_label(self.layout, "point", point_id),
                            live, before)
        self.started.emit(point_id, manikin)
        self.messages.status(f"moving {self.current.label}...")

    def update(self, point_id: str, translation_m) -> None:
        """One mouse move of a drag: the control moves, its posture and flags follow."""
        drag = self.current
        if drag is None or drag.point_id != point_id:
            return
        t0 = time.perf_counter()
        translation = np.asarray(translation_m, dtype=float)
        cell = drag.live.update(translation)
        part, points = drag.live.moved()
        changes = [edits.Change("point", self.layout.point(p.id), p) for p in points]
        if part is not None:
            changes.insert(0, edits.Change("part", self.layout.part(part.id), part))
        edits.apply_changes(self.layout, changes)  # live, not undoable: end() pushes one
        self.results.set_live_cell(point_id, cell)
        if t0 - drag.details_at > DRAG_PANEL_INTERVAL_S:
            drag.details_at = t0  # the one view of the file's figures: made at most so often
            self._show_details(drag, self.results.cell(point_id, drag.manikin_id))
        try:
            self.viewport.show_posture(point_id, drag.manikin_id, frame=False)
        except KeyError:
            pass
        drag.times.append(time.perf_counter() - t0)
        d = translation * 1000.0
        self.messages.status(
            f"moving {drag.label}: {d[0]:+.0f}, {d[1]:+.0f}, {d[2]:+.0f} mm - "
            f"{cell.status}: {cell.reason}")

    def end(self, point_id: str, translation_m) -> None:
        """The drag ended: the move becomes one undo step."""
        drag = self.current
        if drag is None or drag.point_id != point_id:
            return
        self.update(point_id, translation_m)
        self.current = None
        drag.live.close()
        self.last_times = drag.times
        self._show_details(drag, self.results.cell(point_id, drag.manikin_id))
        self.editor.edit(f"Move {drag.label}", self._changes_since(drag.before), applied=True)
        self.viewport.keep_in_view([self.viewport.scene.marker_position(point_id)])
        self.messages.status(f"moved {drag.label}", 8000)
        self.finished.emit(point_id, drag.manikin_id)

    def cancel(self, point_id: str) -> None:
        """Esc during a drag: everything goes back to where it was."""
        drag = self.current
        if drag is None:
            return
        self.current = None
        drag.live.close()
        edits.apply_changes(self.layout, edits.replace_changes(self.layout, drag.before))
        self.results.set_live_cell(point_id, None)
        self.messages.status("move cancelled", 8000)
        self.cancelled.emit(drag.point_id, drag.manikin_id)

    def _changes_since(self, before: list[Part | InteractionPoint]) -> list[edits.Change]:
        """What the drag changed: each item it moved, from before to now."""
        changes = []
        for old in before:
            kind = "part" if isinstance(old, Part) else "point"
            new = self.layout.part(old.id) if kind == "part" else self.layout.point(old.id)
            if new != old:
                changes.append(edits.Change(kind, old, new))
        return changes

    def _show_details(self, drag: Drag, cell: dict | None) -> None:
        self.details.show_cell(cell, drag.label, self.results.manikin_label(drag.manikin_id))

    def collision_geometry(self) -> dict | None:
        """The product as the collision checks see it, for a drag: the last analysis'
        geometry if it is for these parts, else the 3D view's meshes (already loaded),
        a big part's clustered at once (``io.geometry.quick_collision_copy``)."""
        from workbench.io.geometry import quick_collision_copy

        if not self.runner.collisions:
            return None
        geometry = self.runner.geometry_for(self.layout)
        if geometry is not None:
            return geometry
        out = {}
        for part in self.layout.parts:
            if part.id in self.viewport.errors:
                continue
            try:
                out[part.id] = quick_collision_copy(*self.viewport.meshes.arrays(part))
            except ValueError:
                continue
        return out

    def moves_with_part(self, point: InteractionPoint) -> bool:
        """Dragging a point moves its part too when the part is the control itself (a
        knob, a handle: small, ``core.patches.default_scope``), not a cabinet it sits on."""
        from workbench.core.patches import default_scope

        if point.part is None or point.part not in self.layout.part_ids:
            return False
        try:
            vertices, _ = self.viewport.meshes.arrays(self.layout.part(point.part))
        except ValueError:
            return False
        return default_scope(vertices) == "part"
