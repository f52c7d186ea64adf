"""The panels on their own: build the model, wrap it in the widget, drive it (no 3D view)."""

from __future__ import annotations

import dataclasses
import itertools

import numpy as np
import pytest
from gui_helpers import OPERATION_PANEL, settle
from PySide6.QtCore import Qt

from workbench.core import anthropometry as anthro
from workbench.core.arm import JOINT_NAMES
from workbench.core.primitives import Sphere
from workbench.core.results_model import ResultsModel
from workbench.core.scene import InteractionPoint, ManikinPlacement
from workbench.io.layout_file import load_layout
from workbench.render import colours
from workbench.ui.details_panel import JOINT_COLUMNS, DetailsPanel
from workbench.ui.palette import severity_colour, text_colour
from workbench.ui.results_table import SEVERITY_RANK_ROLE, ResultsTable
from workbench.ui.scene_tree import SceneTree


@pytest.fixture
def layout():
    return load_layout(OPERATION_PANEL)


@pytest.fixture
def state(layout, qtbot):
    s = ResultsModel(layout)
    yield s
    s.close()


@pytest.fixture
def tree(layout, state, qtbot):
    t = SceneTree(layout, state)
    qtbot.addWidget(t)
    yield t
    t.close_model()


@pytest.fixture
def table(layout, state, qtbot):
    t = ResultsTable(layout, state)
    qtbot.addWidget(t)
    t.resize(700, 400)
    t.show()
    yield t
    t.close_model()


def _extra_point(pid="extra"):
    return InteractionPoint(pid, "An extra ball knob", Sphere((0.1, 0.3, 1.2), 0.02),
                            "spherical", "right", "panel_body")


def _status_of(results, point, manikin):
    return next(c["status"] for c in results["cells"]
                if c["point"] == point and c["manikin"] == manikin)


# -- scene tree ----------------------------------------------------------------------------
def test_tree_lists_the_layout(tree, layout):
    assert tree.ids("point") == list(layout.point_ids)
    assert len(tree.ids("point")) == 10
    assert tree.ids("manikin") == ["5F", "50M", "95M"]
    assert tree.ids("part") == list(layout.part_ids)
    item = tree.item_for("point", "knob_speed")
    assert item.text(0) == layout.point("knob_speed").label
    assert "cylinder" in item.text(1)
    assert item.child(0).text(0) == "primitive" and "diameter" in item.child(0).text(1)


def test_tree_follows_the_layout_events(tree, layout):
    layout.add_point(_extra_point())
    assert tree.ids("point")[-1] == "extra"
    assert "(11)" in tree.item_for("point", "extra").parent().text(0)
    layout.remove_point("knob_speed")
    assert "knob_speed" not in tree.ids("point")
    layout.add_manikin(ManikinPlacement("5F_seated", anthro.preset("5F"), "seated"))
    assert tree.ids("manikin")[-1] == "5F_seated"
    layout.name = "Renamed panel"
    assert tree.topLevelItem(0).text(0) == "Renamed panel"


def test_tree_keeps_the_selection_across_a_rebuild(tree, layout):
    tree.select("point", "dial_setpoint")
    layout.add_point(_extra_point())
    assert tree.selected_item() == ("point", "dial_setpoint")


def test_tree_selection_emits_kind_and_id(tree, qtbot):
    with qtbot.waitSignal(tree.selected) as sig:
        tree.item_for("point", "toggle_pump").setSelected(True)
    assert sig.args == ["point", "toggle_pump"]


def test_tree_status_icons_follow_the_results(tree, state, layout, results):
    assert tree.status_shown("knob_high") is None  # grey before an analysis
    state.set_results(results)
    for pid in layout.point_ids:
        worst = colours.worst_status([_status_of(results, pid, m) for m in layout.manikin_ids])
        assert tree.status_shown(pid) == worst
    # an edited point's results are stale: its icon goes grey, the others stay
    p = layout.point("knob_speed")
    layout.replace_point(dataclasses.replace(p, label="Speed knob, moved"))
    assert tree.status_shown("knob_speed") is None
    assert tree.status_shown("knob_high") == "problem"


def test_a_replaced_layout_is_no_longer_followed(tree, state, layout):
    other = load_layout(OPERATION_PANEL)
    state.set_layout(other)
    tree.set_layout(other)
    layout.add_point(_extra_point())  # the old layout: nothing happens
    assert "extra" not in tree.ids("point")
    other.add_point(_extra_point("extra2"))
    assert tree.ids("point")[-1] == "extra2"


# -- results table -------------------------------------------------------------------------
def test_table_before_an_analysis(table):
    assert table.proxy.rowCount() == 10 and table.proxy.columnCount() == 3
    assert table.shown_cell("knob_high", "5F") == "-"
    assert "not analysed" in table.shown_cell("knob_high", "5F", Qt.ItemDataRole.ToolTipRole)


def test_table_words_colours_and_tooltips(table, state, layout, results):
    state.set_results(results)
    assert [table.proxy.headerData(c, Qt.Orientation.Horizontal) for c in range(3)] == [
        "5F", "50M", "95M"]
    assert table.proxy.headerData(1, Qt.Orientation.Vertical) == layout.point("knob_high").label
    for cell in results["cells"]:
        p, m = cell["point"], cell["manikin"]
        assert table.shown_cell(p, m) == cell["status"]
        bg = table.shown_cell(p, m, Qt.ItemDataRole.BackgroundRole)
        assert bg.getRgbF()[:3] == pytest.approx(colours.SEVERITY_RGB[cell["status"]], abs=1e-3)
        fg = table.shown_cell(p, m, Qt.ItemDataRole.ForegroundRole)
        assert fg == text_colour(severity_colour(cell["status"]))
        assert cell["reason"] in table.shown_cell(p, m, Qt.ItemDataRole.ToolTipRole)


def test_table_sorts_by_severity(table, state, layout, results, qtbot):
    state.set_results(results)
    order = list(layout.point_ids)
    rank = {p: colours.SEVERITY_ORDER.index(_status_of(results, p, "5F")) for p in order}
    header = table.horizontalHeader()
    qtbot.mouseClick(header.viewport(), Qt.MouseButton.LeftButton,
                     pos=header.rect().topLeft() + _section_centre(header, 0))
    shown = table.shown_points()
    assert [rank[p] for p in shown] == sorted(rank[p] for p in shown)
    # ties keep the layout's order (a stable sort)
    for a, b in itertools.pairwise(shown):
        if rank[a] == rank[b]:
            assert order.index(a) < order.index(b)
    qtbot.mouseClick(header.viewport(), Qt.MouseButton.LeftButton,
                     pos=header.rect().topLeft() + _section_centre(header, 0))
    shown = table.shown_points()
    assert [rank[p] for p in shown] == sorted((rank[p] for p in shown), reverse=True)
    # the row headers follow the rows
    assert table.proxy.headerData(0, Qt.Orientation.Vertical) == layout.point(shown[0]).label
    assert table.proxy.index(0, 0).data(SEVERITY_RANK_ROLE) == 2.0


def _section_centre(header, logical):
    from PySide6.QtCore import QPoint

    x = header.sectionViewportPosition(logical) + header.sectionSize(logical) // 2
    return QPoint(x, header.height() // 2)


def test_table_click_emits_the_cell_whatever_the_sort(table, state, results, qtbot):
    state.set_results(results)
    table.sortByColumn(1, Qt.SortOrder.DescendingOrder)
    index = table.proxy.mapFromSource(table.results_model.index_of("lever_feed", "50M"))
    with qtbot.waitSignal(table.cell_selected) as sig:
        qtbot.mouseClick(table.viewport(), Qt.MouseButton.LeftButton,
                         pos=table.visualRect(index).center())
    assert sig.args == ["lever_feed", "50M"]


def test_table_marks_edited_points_stale(table, state, layout, results):
    state.set_results(results)
    p = layout.point("dial_setpoint")
    layout.replace_point(dataclasses.replace(p, label="moved"))
    assert table.shown_cell("dial_setpoint", "5F") == "stale"
    bg = table.shown_cell("dial_setpoint", "5F", Qt.ItemDataRole.BackgroundRole)
    assert bg.getRgbF()[:3] == pytest.approx(colours.UNKNOWN_RGB, abs=1e-3)
    assert "run it again" in table.shown_cell("dial_setpoint", "5F",
                                              Qt.ItemDataRole.ToolTipRole)
    assert table.shown_cell("knob_high", "5F") == "problem"
    m = layout.manikin("95M")
    layout.replace_manikin(dataclasses.replace(m, heading_deg=10.0))
    assert table.shown_cell("knob_high", "95M") == "stale"
    assert state.summary()["problem"] < results["summary"]["problem"]


def test_table_follows_added_and_removed_points(table, state, layout, results):
    state.set_results(results)
    layout.add_point(_extra_point())
    assert table.proxy.rowCount() == 11
    assert table.shown_cell("extra", "5F") == "-"
    layout.remove_point("extra")
    layout.remove_point("knob_speed")
    assert table.proxy.rowCount() == 9


def test_results_of_an_edited_copy_are_stale_on_arrival(state, layout, results):
    analysed = layout.copy()  # what the worker analysed ...
    p = layout.point("toggle_pump")  # ... while the user moved a control
    layout.replace_point(dataclasses.replace(p, label="moved while analysing"))
    state.set_results(results, analysed)
    assert state.is_stale("toggle_pump", "5F")
    assert not state.is_stale("knob_high", "5F")


# -- details panel -------------------------------------------------------------------------
def test_details_show_a_cell_in_full(qtbot, results):
    panel = DetailsPanel()
    qtbot.addWidget(panel)
    panel.resize(400, 800)
    panel.show()
    assert panel.placeholder.isVisible()
    # The recessed reset button is beyond the 5F's reach: stretched for it, joints are at
    # their limits.
    cell = next(c for c in results["cells"]
                if c["point"] == "button_reset" and c["manikin"] == "5F")
    panel.show_cell(cell, "Reset button", "5F")
    settle(qtbot)
    hand = cell["hands"][0]
    shown = panel.joint_angles_shown()
    assert shown == pytest.approx(hand["q_deg"], abs=0.051)
    # Her body's finding first (every hand of hers carries it), then the hand's.
    assert panel.findings_shown() == [f["reason"] for f in cell["placement"]
                                      + hand["findings"]]
    assert cell["placement"][0]["code"] == "body"
    assert panel.rula_shown()["Arm and wrist score"] == str(hand["rula"]["arm_wrist_score"])
    assert "PROBLEM" in panel.status_label.text() and cell["reason"] in panel.status_label.text()
    # a joint at its limit is flagged in the joint table, in the problem colour
    joint = next(f["figures"]["joint"] for f in hand["findings"]
                 if f["code"] == "joint_limit" and f["severity"] == "problem")
    row = list(shown).index(joint)
    state_item = panel.joint_table.item(row, JOINT_COLUMNS.index("State"))
    assert state_item.text() == "at its limit"
    assert state_item.background().color() == severity_colour("problem")
    lo, hi = hand["limits_deg"][joint]
    assert panel.joint_table.item(row, JOINT_COLUMNS.index("Range")).text() == \
        f"{lo:.0f} to {hi:.0f}"


def test_details_show_each_joints_range_over_the_task(qtbot, results):
    """A point with a task (the speed knob is turned 90 deg) shows what each joint does
    over the motion beside its angle; a point without one has no such column."""
    panel = DetailsPanel()
    qtbot.addWidget(panel)
    panel.resize(500, 800)
    panel.show()
    cell = next(c for c in results["cells"]
                if c["point"] == "knob_speed" and c["manikin"] == "50M")
    panel.show_cell(cell, "Speed knob", "50M")
    settle(qtbot)
    hand = cell["hands"][0]
    task = next(f for f in hand["findings"] if f["code"] == "task")
    assert not panel.joint_table.isColumnHidden(JOINT_COLUMNS.index("Task"))
    for row in range(panel.joint_table.rowCount()):
        name = JOINT_NAMES[row]
        lo, hi = task["figures"]["joint_ranges_deg"][name]
        assert panel.joint_table.item(row, JOINT_COLUMNS.index("Task")).text() == \
            f"{lo:.0f}\u2013{hi:.0f}"
        motion = np.array(hand["motion"]["q_deg"])[:, row]  # the steps' own angles
        assert lo == pytest.approx(motion.min(), abs=0.051)
        assert hi == pytest.approx(motion.max(), abs=0.051)
    static = dict(cell, hands=[{**hand, "findings": [f for f in hand["findings"]
                                                     if f["code"] != "task"]}])
    panel.show_cell(static, "Speed knob", "50M")
    settle(qtbot)
    assert panel.joint_table.isColumnHidden(JOINT_COLUMNS.index("Task"))


def test_details_hand_chooser_shows_the_other_hand(qtbot, results):
    panel = DetailsPanel()
    qtbot.addWidget(panel)
    cell = next(c for c in results["cells"] if c["alternatives"])
    panel.show_cell(cell)
    assert panel.hand_choice.count() == 2 and panel.hand_choice.isEnabled()
    panel.hand_choice.setCurrentIndex(1)
    other = cell["alternatives"][0]
    assert panel.joint_angles_shown() == pytest.approx(other["q_deg"], abs=0.051)
    assert panel.findings_shown() == [f["reason"] for f in cell["placement"]
                                      + other["findings"]]


def test_details_of_an_unsolved_cell(qtbot):
    panel = DetailsPanel()
    qtbot.addWidget(panel)
    cell = {"point": "p", "manikin": "50M", "status": "problem", "reason": "not evaluated: x",
            "hands": [{"hand": "none", "converged": False, "status": "problem",
                       "findings": [{"code": "unsolved", "severity": "problem",
                                     "reason": "not evaluated: x"}]}], "alternatives": []}
    panel.show_cell(cell)
    assert panel.joint_table.rowCount() == 0
    assert panel.findings_shown() == ["not evaluated: x"]
    assert "not checked" in panel.clearance_label.text()


def test_text_colour_contrasts():
    assert text_colour(severity_colour("warning")).name() == "#000000"  # amber is light
    assert text_colour(severity_colour("problem")).name() == "#ffffff"
    assert np.isclose(severity_colour(None).redF(), colours.UNKNOWN_RGB[0], atol=1e-3)


def test_details_show_a_stage_beyond_a_limit_as_such(qtbot, results):
    """Stepping through the stages shows each stage's joints against the limits: a stage
    beyond one says so, in the problem colour (not a green 'ok')."""
    from workbench.core.stages import stage_postures

    layout = load_layout(OPERATION_PANEL)
    panel = DetailsPanel()
    qtbot.addWidget(panel)
    for cell in results["cells"]:
        hand = cell["hands"][0]
        if hand["hand"] == "none":
            continue
        stages = stage_postures(layout, cell["point"], cell["manikin"], hand["hand"])
        hit = [(k, f) for k, s in enumerate(stages) for f in s["joint_findings"]
               if " beyond its " in f["reason"]]
        if hit:
            break
    else:
        raise AssertionError("no stage beyond a limit in the sample")
    k, finding = hit[0]
    panel.show_cell(cell)
    panel.set_stages(stages)
    panel.stage_choice.setCurrentIndex(k + 1)
    row = list(JOINT_NAMES).index(finding["figures"]["joint"])
    state = panel.joint_table.item(row, JOINT_COLUMNS.index("State"))
    assert state.text() == "beyond its limit"
    assert state.background().color() == severity_colour("problem")


def test_the_task_player_steps_the_joint_angles_through_the_motion(qtbot, results):
    """Play, scrub and loop a turn: the joint table shows each step's angles, and the panel
    asks for each step to be drawn; a point with no task has nothing to play."""
    panel = DetailsPanel()
    qtbot.addWidget(panel)
    panel.show()
    cell = next(c for c in results["cells"]
                if c["point"] == "knob_speed" and c["manikin"] == "50M")
    panel.show_cell(cell, "Speed knob", "50M")
    settle(qtbot)
    motion = cell["hands"][0]["motion"]
    player = panel.motion_player
    assert player.isEnabled() and player.step == 0
    asked = []
    panel.motion_step_requested.connect(asked.append)
    last = len(motion["q_deg"]) - 1
    player.set_step(last)  # scrub to the end
    assert asked[-1] == last
    shown = panel.joint_angles_shown()
    assert [shown[n] for n in JOINT_NAMES] == pytest.approx(motion["q_deg"][last], abs=0.051)
    assert "90 of 90 deg" in player.caption.text()
    player.loop.setChecked(True)
    player.play()  # at the end: from the start again, then on
    qtbot.waitUntil(lambda: len(asked) > 4, timeout=5000)
    assert asked[-1] != last and player.playing
    player.pause()
    assert not player.playing
    still = next(c for c in results["cells"]
                 if c["point"] == "knob_speed" and c["manikin"] == "50M")
    without = dict(still, hands=[{**h, "motion": None} for h in still["hands"]])
    panel.show_cell(without, "Speed knob", "50M")
    assert not player.isEnabled()
