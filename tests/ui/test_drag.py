"""The drag controller on its own, over a 3D view, a details panel and an undo stack: a
cancelled drag puts everything back and leaves no undo step; a finished one is one undo step
that undo reverts, the knob's part moved with its point."""

from __future__ import annotations

import numpy as np
import pytest
from gui_helpers import OPERATION_PANEL
from PySide6.QtGui import QUndoStack

from workbench.core.results_model import ResultsModel
from workbench.io.layout_file import load_layout
from workbench.ui.details_panel import DetailsPanel
from workbench.ui.drag import DragController
from workbench.ui.editing import LayoutEditor
from workbench.ui.workers import AnalysisRunner

#: The drag: the spindle speed knob raised by 12 cm, in three mouse moves.
MOVES_M = ([0.0, 0.0, 0.04], [0.0, 0.0, 0.08], [0.0, 0.0, 0.12])


@pytest.fixture
def drag(messages, make_viewport, qtbot):
    """A DragController over the operation panel, solving the 50M's cell (no collisions:
    the drag's own work, not the product's geometry, is under test)."""
    layout = load_layout(OPERATION_PANEL)
    results = ResultsModel(layout)
    stack = QUndoStack(messages.parent)
    editor = LayoutEditor(stack, lambda: layout, messages)
    details = DetailsPanel()
    qtbot.addWidget(details)
    controller = DragController(results, editor, make_viewport(layout, results), details,
                                AnalysisRunner(collisions=False), messages,
                                manikin=lambda: "50M")
    return controller


def _centre_z(layout) -> float:
    return float(layout.point("knob_speed").primitive.centre[2])


def _part_z(layout) -> float:
    return float(np.asarray(layout.part("knob_speed").mesh.placement)[2, 3])


def test_a_cancelled_drag_puts_the_point_back_and_leaves_no_undo_step(drag, qtbot):
    layout = drag.layout
    before = layout.copy()
    with qtbot.waitSignal(drag.started) as started:
        drag.begin("knob_speed")
    assert started.args == ["knob_speed", "50M"]
    for move in MOVES_M:
        drag.update("knob_speed", move)
    assert _centre_z(layout) == pytest.approx(_centre_z(before) + 0.12)
    assert drag.results.is_live("knob_speed", "50M")
    with qtbot.waitSignal(drag.cancelled) as cancelled:
        drag.cancel("knob_speed")
    assert cancelled.args == ["knob_speed", "50M"]
    assert layout == before
    assert drag.editor.undo_stack.count() == 0
    assert not drag.results.is_live("knob_speed", "50M")
    assert drag.current is None and drag.messages.current_status() == "move cancelled"


def test_a_finished_drag_is_one_undo_step_that_undo_reverts(drag, qtbot):
    layout = drag.layout
    before = layout.copy()
    drag.begin("knob_speed")
    assert drag.moves_with_part(layout.point("knob_speed")), "the knob is its own part"
    for move in MOVES_M[:-1]:
        drag.update("knob_speed", move)
    with qtbot.waitSignal(drag.finished):
        drag.end("knob_speed", MOVES_M[-1])
    stack = drag.editor.undo_stack
    assert stack.count() == 1 and stack.text(0) == f"Move {before.point('knob_speed').label}"
    assert _centre_z(layout) == pytest.approx(_centre_z(before) + 0.12)
    assert _part_z(layout) == pytest.approx(_part_z(before) + 0.12), "the part moved along"
    assert len(drag.last_times) == len(MOVES_M)
    assert drag.details.cell is not None and drag.details.cell["point"] == "knob_speed"
    stack.undo()
    assert layout == before


def test_a_control_dragged_off_the_screen_brings_the_camera_after_it(drag, qtbot):
    """The camera follows an edit: a knob dragged 1.5 m to the right, out of the front
    view, is in view when the drag ends; a small move leaves the camera where it was."""
    vp = drag.viewport
    vp.view("front")
    camera = vp.renderer.GetActiveCamera()
    camera.Zoom(2.5)  # the panel's middle fills the view
    vp.render_now()

    def end_drag(dx):
        drag.begin("knob_speed")
        with qtbot.waitSignal(drag.finished):
            drag.end("knob_speed", np.array([dx, 0.0, 0.0]))
        vp.render_now()
        return vp.scene.world_to_display(vp.scene.marker_position("knob_speed"))

    before = camera.GetPosition()
    end_drag(0.02)
    assert camera.GetPosition() == before  # still in view: no jump
    x, y = end_drag(1.5)
    w, h = vp.render_window.GetSize()
    assert 0 <= x <= w and 0 <= y <= h, (x, y, w, h)
    assert camera.GetPosition() != before


def test_a_drags_cell_stays_typed_the_files_figures_made_only_for_the_details(
        drag, qtbot, monkeypatch):
    """Issue 12: the results travel in metres and radians; the results file's rounded
    dictionary is made only where it is shown. The mouse moves draw the arm, colour the
    marker and write the status line from the engine's cell; the details panel, refreshed at
    most ten times a second, and the release ask for the dictionary."""
    from workbench.core.results import CellResult
    from workbench.ui import drag as drag_module

    made = []
    real = CellResult.to_dict
    monkeypatch.setattr(CellResult, "to_dict", lambda self: made.append(self) or real(self))
    monkeypatch.setattr(drag_module, "DRAG_PANEL_INTERVAL_S", 1e9)  # no refresh while moving
    drag.begin("knob_speed")
    drawn = []
    real_show = drag.viewport.scene.show_hands
    monkeypatch.setattr(drag.viewport.scene, "show_hands",
                        lambda p, m, hands, status: drawn.append(hands) or real_show(
                            p, m, hands, status))
    for move in MOVES_M:
        drag.update("knob_speed", move)
        assert drag.results.is_live("knob_speed", "50M")
    assert made == [], "no results dictionary at a mouse move"
    assert len(drawn) == len(MOVES_M) and all(len(h) == 1 for h in drawn)
    knob = np.asarray(drag.layout.point("knob_speed").primitive.centre)
    assert np.linalg.norm(drawn[-1][0].grasp - knob) < 0.05  # the arm at the moved knob
    assert drag.messages.current_status().startswith("moving ")
    with qtbot.waitSignal(drag.finished):
        drag.end("knob_speed", MOVES_M[-1])
    assert len(made) == 1  # the details at the release: the file's figures, once
    assert drag.details.cell["point"] == "knob_speed"
