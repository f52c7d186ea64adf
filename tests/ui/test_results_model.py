"""What an edit makes stale (core.results_model: one rule for every view), live cells during
a drag, and the throttle of redraws."""

from __future__ import annotations

import numpy as np
import pytest
from gui_helpers import OPERATION_PANEL

from workbench.core.results import CellResult, UnsolvedHand
from workbench.core.results_model import ResultsModel
from workbench.core.scene import moved_control
from workbench.io.geometry import load_layout_geometry
from workbench.io.layout_file import load_layout
from workbench.ui.throttle import Throttle


def _state(results, bounds=True):
    layout = load_layout(OPERATION_PANEL)
    geometry = load_layout_geometry(layout)

    original = {p.id: p for p in layout.parts}

    def part_bounds(part):  # the box of the part where it is now (moves are translations)
        v = geometry[part.id][0]
        shift = np.asarray(part.mesh.placement)[:3, 3] - np.asarray(
            original[part.id].mesh.placement)[:3, 3]
        return v.min(0) + shift, v.max(0) + shift

    state = ResultsModel(layout, part_bounds=part_bounds if bounds else None)
    state.set_results(results, layout.copy())
    return layout, state


def _move(layout, part_id, t):
    part, points = moved_control(layout, part_id, t)
    layout.replace_part(part)
    for p in points:
        layout.replace_point(p)


def test_moving_a_knob_makes_stale_only_the_cells_near_it(qapp, results):
    layout, state = _state(results)
    assert not state.any_stale
    _move(layout, "knob_speed", [0.0, 0.0, 0.02])
    stale = {(p, m) for p in layout.point_ids for m in layout.manikin_ids
             if state.is_stale(p, m)}
    assert {("knob_speed", m) for m in layout.manikin_ids} <= stale
    assert 0 < len(stale) < 30
    points, everything = state.to_recompute()
    assert "knob_speed" in points and not everything


def test_without_part_extents_a_moved_part_makes_everything_stale(qapp, results):
    layout, state = _state(results, bounds=False)
    _move(layout, "knob_speed", [0.0, 0.0, 0.02])
    assert all(state.is_stale(p, m) for p in layout.point_ids for m in layout.manikin_ids)


def test_a_live_cell_is_current_until_the_results_come(qapp, results):
    layout, state = _state(results)
    _move(layout, "knob_speed", [0.0, 0.0, 0.5])
    assert state.status("knob_speed", "5F") is None  # stale
    live = CellResult("knob_speed", "5F", (UnsolvedHand("the grasp does not fit"),), (),
                      "right", "the point names the right hand")  # a drag's, typed
    state.set_live_cell("knob_speed", live)
    assert state.status("knob_speed", "5F") == "problem"
    assert state.reason("knob_speed", "5F") == live.reason
    assert state.cell("knob_speed", "5F") == live.to_dict()  # the file's form, on asking
    assert state.poses("knob_speed", "5F") == []  # a hand not solved has no posture
    assert state.status("knob_speed", "50M") is None
    with pytest.raises(TypeError, match="CellResult"):
        state.set_live_cell("knob_speed", live.to_dict())
    state.set_results(results)
    assert not state.is_live("knob_speed", "5F")
    assert state.cell("knob_speed", "5F") == next(
        c for c in results["cells"] if (c["point"], c["manikin"]) == ("knob_speed", "5F"))


def test_the_3d_view_and_the_panels_agree_on_what_a_moved_part_made_stale(make_window,
                                                                          results):
    """One results model: after a knob is moved, the 3D view's markers, the table and the
    tree say the same for every point (the view used to keep its own staleness rule, which
    ignored moved parts)."""
    window = make_window(OPERATION_PANEL)
    window.analysis.show_results(results, window.layout.copy())
    assert not window.state.any_stale
    _move(window.layout, "knob_speed", [0.0, 0.0, 0.02])
    assert window.state.any_stale
    scene = window.viewport.scene
    for point_id in window.layout.point_ids:
        assert scene.status_of(point_id) == window.state.worst(point_id), point_id
        for manikin_id in window.state.manikin_ids:
            stale = window.state.is_stale(point_id, manikin_id)
            assert (scene.cell(point_id, manikin_id) is None) == (
                stale or window.state.cell(point_id, manikin_id) is None)
    assert scene.status_of("knob_speed") is None  # grey: its result is no longer true


def test_the_throttle_calls_at_once_then_once_at_the_end(qtbot):
    calls = []
    throttle = Throttle(lambda: calls.append(1), 50)
    throttle()
    assert calls == [1]
    for _ in range(10):
        throttle()
    assert calls == [1]
    qtbot.waitUntil(lambda: len(calls) == 2, timeout=30_000)
    qtbot.wait(120)
    assert len(calls) == 2
