"""The properties panel on the sample layout: typed values become new items in metres, refused
edits are explained and not emitted, model changes from elsewhere refresh the form silently."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from gui_helpers import BOTTLE_CAP, OPERATION_PANEL
from PySide6.QtCore import Qt
from PySide6.QtWidgets import (
    QComboBox,
    QDoubleSpinBox,
    QLabel,
    QLineEdit,
    QPlainTextEdit,
    QPushButton,
    QStackedWidget,
)

from workbench.core.grasps import COMPATIBLE_MODES
from workbench.core.primitives import Cylinder, PushPoint
from workbench.core.scene import InteractionPoint, Part, Task
from workbench.io.layout_file import load_layout
from workbench.ui.manikin_panel import ManikinEditor
from workbench.ui.primitive_editor import PrimitiveEditor
from workbench.ui.properties_panel import PropertiesPanel


def type_into(qtbot, spin: QDoubleSpinBox, text: str) -> None:
    spin.setFocus()
    spin.selectAll()
    qtbot.keyClicks(spin, text)
    qtbot.keyClick(spin, Qt.Key.Key_Return)


def retype(qtbot, edit: QLineEdit, text: str) -> None:
    edit.setFocus()
    edit.selectAll()
    qtbot.keyClicks(edit, text)
    qtbot.keyClick(edit, Qt.Key.Key_Return)


def choose(combo: QComboBox, data) -> None:
    index = combo.findData(data)
    assert index >= 0, (data, [combo.itemData(i) for i in range(combo.count())])
    combo.setCurrentIndex(index)


@pytest.fixture
def layout():
    return load_layout(OPERATION_PANEL)


@pytest.fixture
def panel(layout, qtbot):
    p = PropertiesPanel(layout)
    qtbot.addWidget(p)
    p.resize(420, 900)
    p.show()
    yield p
    p.close_model()


@pytest.fixture
def signals(panel):
    """Every signal the panel emits, in order, as (name, args)."""
    out = []
    for name in ("point_edited", "part_edited", "manikin_edited", "layout_renamed",
                 "delete_requested"):
        getattr(panel, name).connect(lambda *args, n=name: out.append((n, args)))
    return out


def child(panel, cls, name):
    found = panel.findChild(cls, name)
    assert found is not None, name
    return found


def spin(panel, name) -> QDoubleSpinBox:
    return child(panel, QDoubleSpinBox, name)


def edited_points(signals) -> list[InteractionPoint]:
    return [args[0] for name, args in signals if name == "point_edited"]


# -- points ---------------------------------------------------------------------------------
def test_shows_the_point_and_emits_nothing(panel, layout, signals):
    panel.show_item("point", "knob_speed")
    point = layout.point("knob_speed")
    assert panel.shown() == ("point", "knob_speed")
    assert child(panel, QStackedWidget, "properties_stack").currentWidget().isVisible()
    assert child(panel, QLabel, "point_id").text() == "knob_speed"
    assert child(panel, QLineEdit, "point_label").text() == point.label
    assert child(panel, QComboBox, "point_hand").currentText() == "right"
    grasp = child(panel, QComboBox, "point_grasp_mode")
    assert [grasp.itemData(i) for i in range(grasp.count())] == list(COMPATIBLE_MODES["cylinder"])
    assert grasp.currentData() == "pad_to_pad"
    assert child(panel, QComboBox, "point_part").currentData() == "knob_speed"
    assert child(panel, QComboBox, "point_task_kind").currentData() == "turn"
    assert spin(panel, "point_task_angle").value() == pytest.approx(90.0)
    assert spin(panel, "primitive_radius").value() == pytest.approx(20.0)
    assert isinstance(child(panel, PrimitiveEditor, "point_primitive"), PrimitiveEditor)
    assert panel.point_from_form() == point
    assert signals == []


def test_label_hand_and_grasp_edits(qtbot, panel, layout, signals):
    panel.show_item("point", "knob_speed")
    old = layout.point("knob_speed")
    retype(qtbot, child(panel, QLineEdit, "point_label"), "Speed knob")
    hand = child(panel, QComboBox, "point_hand")
    hand.setCurrentText("left")
    choose(child(panel, QComboBox, "point_grasp_mode"), "cylindrical")
    points = edited_points(signals)
    assert [p.id for p in points] == ["knob_speed"] * 3
    assert points[0] == dataclasses.replace(old, label="Speed knob")
    assert points[1].hand == "left" and points[1].label == "Speed knob"
    assert points[2].grasp_mode == "cylindrical"
    assert points[2].primitive == old.primitive and points[2].task == old.task
    assert panel.error() == ""


def test_primitive_edit_in_millimetres(qtbot, panel, layout, signals):
    panel.show_item("point", "knob_speed")
    type_into(qtbot, spin(panel, "primitive_radius"), "25")
    type_into(qtbot, spin(panel, "primitive_centre_z"), "1400")
    points = edited_points(signals)
    assert len(points) == 2
    assert points[0].primitive.radius == pytest.approx(0.025)
    assert np.array_equal(points[0].primitive.centre, layout.point("knob_speed").primitive.centre)
    assert points[1].primitive.centre == pytest.approx([0.0, -0.0165, 1.4])
    assert points[1].primitive.radius == pytest.approx(0.025)


def test_incompatible_kind_is_explained_and_not_emitted(qtbot, panel, layout, signals):
    panel.show_item("point", "knob_speed")
    kind = child(panel, QComboBox, "primitive_kind")
    choose(kind, "push_point")
    assert edited_points(signals) == []
    message = child(panel, QLabel, "properties_error")
    assert not message.isHidden()
    assert "grasp_mode" in message.text() and "push_point" in message.text()
    # The form keeps what the user chose ...
    assert kind.currentData() == "push_point"
    grasp = child(panel, QComboBox, "point_grasp_mode")
    assert grasp.currentData() == "pad_to_pad"
    assert "fingertip_push" in [grasp.itemData(i) for i in range(grasp.count())]
    # ... so that choosing a grasp that suits makes it valid.
    choose(grasp, "fingertip_push")
    points = edited_points(signals)
    assert len(points) == 1
    assert isinstance(points[0].primitive, PushPoint)
    assert points[0].grasp_mode == "fingertip_push"
    assert points[0].task == layout.point("knob_speed").task
    assert message.isHidden()
    assert [grasp.itemData(i) for i in range(grasp.count())] == ["fingertip_push"]


def test_an_invalid_primitive_field_blocks_other_edits(qtbot, panel, signals):
    panel.show_item("point", "knob_speed")
    type_into(qtbot, spin(panel, "primitive_radius"), "0")
    assert edited_points(signals) == []
    retype(qtbot, child(panel, QLineEdit, "point_label"), "x")
    assert edited_points(signals) == []
    assert "radius" in panel.error()


def test_part_and_task_edits(qtbot, panel, layout, signals):
    panel.show_item("point", "knob_speed")
    choose(child(panel, QComboBox, "point_part"), "panel_body")
    choose(child(panel, QComboBox, "point_part"), None)
    type_into(qtbot, spin(panel, "point_task_angle"), "-180")
    task_kind = child(panel, QComboBox, "point_task_kind")
    choose(task_kind, "push")
    assert spin(panel, "point_task_distance").isVisible()
    assert not spin(panel, "point_task_angle").isVisible()
    type_into(qtbot, spin(panel, "point_task_distance"), "12")
    choose(task_kind, None)
    points = edited_points(signals)
    assert [p.part for p in points[:2]] == ["panel_body", None]
    assert points[2].task == Task("turn", angle_deg=-180.0)
    assert points[3].task == Task("push")  # the distance is not given yet
    assert points[4].task == Task("push", distance_m=0.012)
    assert points[5].task is None
    assert all(p.id == "knob_speed" for p in points)


def test_task_direction_is_kept(qtbot, panel, layout, signals):
    panel.show_item("point", "handle_door")
    assert child(panel, QLabel, "point_task_direction").text() == "(0.000, -1.000, 0.000)"
    type_into(qtbot, spin(panel, "point_task_distance"), "150")
    task = edited_points(signals)[0].task
    assert task.kind == "pull" and task.distance_m == pytest.approx(0.15)
    assert task.direction == pytest.approx([0.0, -1.0, 0.0])


def test_a_levers_pivot_is_kept_when_its_angle_is_edited(qtbot, panel, layout, signals):
    old = layout.point("knob_speed")
    pivot = np.asarray(old.primitive.centre) + np.array([0.0, 0.0, -0.1])
    layout.replace_point(dataclasses.replace(old, task=Task(
        "turn", angle_deg=90.0, direction=(1.0, 0.0, 0.0), pivot=pivot)))
    panel.show_item("point", "knob_speed")
    type_into(qtbot, spin(panel, "point_task_angle"), "45")
    task = edited_points(signals)[0].task
    assert task.angle_deg == pytest.approx(45.0)
    assert task.pivot == pytest.approx(pivot) and task.direction == pytest.approx([1, 0, 0])


def test_outside_change_refreshes_without_emitting(qtbot, panel, layout, signals):
    panel.show_item("point", "knob_speed")
    old = layout.point("knob_speed")
    new = dataclasses.replace(
        old, label="Changed elsewhere", hand="either",
        primitive=Cylinder(old.primitive.centre, old.primitive.axis, 0.03, 0.04))
    layout.replace_point(new)
    assert child(panel, QLineEdit, "point_label").text() == "Changed elsewhere"
    assert child(panel, QComboBox, "point_hand").currentText() == "either"
    assert spin(panel, "primitive_radius").value() == pytest.approx(30.0)
    assert panel.point_from_form() == new
    # An undo to the old point, likewise (the form follows edits in quick succession at
    # most every 100 ms: a drag edits at every mouse move).
    layout.replace_point(old)
    qtbot.waitUntil(lambda: child(panel, QLineEdit, "point_label").text() == old.label,
                    timeout=30_000)
    assert signals == []


def test_applied_edit_round_trip(qtbot, panel, layout, signals):
    """As the main window does: the edit goes to the layout, whose event refreshes the form;
    the refresh must not emit again."""
    panel.point_edited.connect(layout.replace_point)
    panel.show_item("point", "knob_speed")
    type_into(qtbot, spin(panel, "primitive_length"), "30")
    assert len(edited_points(signals)) == 1
    assert layout.point("knob_speed").primitive.length == pytest.approx(0.03)
    assert spin(panel, "primitive_length").value() == pytest.approx(30.0)


def test_removed_point_shows_nothing_and_delete_button(qtbot, panel, layout, signals):
    panel.show_item("point", "button_start")
    qtbot.mouseClick(child(panel, QPushButton, "point_delete"), Qt.MouseButton.LeftButton)
    assert signals == [("delete_requested", ("point", "button_start"))]
    layout.remove_point("button_start")
    assert panel.shown() is None
    panel.show_item("point", "no_such_point")
    assert panel.shown() is None


def test_parts_list_follows_the_layout(panel, layout, signals):
    panel.show_item("point", "knob_speed")
    extra = dataclasses.replace(layout.part("ledge"), id="extra", name="Extra part")
    layout.add_part(extra)
    parts = child(panel, QComboBox, "point_part")
    assert parts.findData("extra") >= 0
    assert parts.currentData() == "knob_speed"
    assert signals == []


# -- parts ----------------------------------------------------------------------------------
def test_part_page(qtbot, panel, layout, signals):
    panel.show_item("part", "knob_speed")
    part = layout.part("knob_speed")
    assert child(panel, QLabel, "part_id").text() == "knob_speed"
    assert child(panel, QLineEdit, "part_name").text() == part.name
    for name, text in (("part_mesh_path", part.mesh.path), ("part_units", "m"),
                       ("part_node", "knob_speed")):
        edit = child(panel, QLineEdit, name)
        assert edit.isReadOnly() and edit.text() == text
    retype(qtbot, child(panel, QLineEdit, "part_name"), "Speed knob")
    type_into(qtbot, spin(panel, "part_offset_x"), "100")
    parts = [args[0] for name, args in signals if name == "part_edited"]
    assert len(parts) == 2
    assert parts[0] == dataclasses.replace(part, name="Speed knob")
    moved = parts[1]
    assert isinstance(moved, Part) and moved.id == "knob_speed"
    assert moved.mesh is not part.mesh
    assert moved.mesh.placement[:3, 3] == pytest.approx([0.1, 0.0, 0.0])
    assert np.array_equal(moved.mesh.placement[:3, :3], part.mesh.placement[:3, :3])
    assert (moved.mesh.path, moved.mesh.units, moved.mesh.sha256) == \
        (part.mesh.path, part.mesh.units, part.mesh.sha256)
    qtbot.mouseClick(child(panel, QPushButton, "part_delete"), Qt.MouseButton.LeftButton)
    assert signals[-1] == ("delete_requested", ("part", "knob_speed"))


def test_part_refresh_and_removal(panel, layout, signals):
    panel.show_item("part", "ledge")
    layout.replace_part(dataclasses.replace(layout.part("ledge"), name="Shelf"))
    assert child(panel, QLineEdit, "part_name").text() == "Shelf"
    layout.remove_part("ledge")
    assert panel.shown() is None
    assert signals == []


# -- manikins and the layout ----------------------------------------------------------------
def test_manikin_page(qtbot, panel, layout, signals):
    panel.show_item("manikin", "50M")
    editor = child(panel, ManikinEditor, "properties_manikin_editor")
    assert editor.isVisible()
    assert child(panel, QLabel, "manikin_id").text() == "50M"
    assert spin(panel, "manikin_y").value() == pytest.approx(-400.0)
    type_into(qtbot, spin(panel, "manikin_heading"), "15")
    edited = [args[0] for name, args in signals if name == "manikin_edited"]
    assert len(edited) == 1
    assert edited[0].id == "50M" and edited[0].heading_deg == pytest.approx(15.0)
    assert np.array_equal(edited[0].position, layout.manikin("50M").position)
    layout.replace_manikin(dataclasses.replace(layout.manikin("50M"), posture="seated"))
    assert child(panel, QComboBox, "manikin_posture").currentText() == "seated"
    layout.remove_manikin("50M")
    assert panel.shown() is None
    assert len(signals) == 1


def test_layout_page(qtbot, panel, layout, signals):
    panel.show_item("layout", None)
    name = child(panel, QLineEdit, "layout_name")
    assert name.text() == layout.name
    description = child(panel, QPlainTextEdit, "layout_description")
    assert description.toPlainText() == layout.description
    retype(qtbot, name, "Panel B")
    assert signals == [("layout_renamed", ("Panel B", layout.description))]
    description.setPlainText("New words")
    qtbot.mouseClick(child(panel, QPushButton, "layout_apply"), Qt.MouseButton.LeftButton)
    assert signals[-1] == ("layout_renamed", ("Panel B", "New words"))
    layout.name = "From outside"
    assert name.text() == "From outside"
    assert len(signals) == 2


def test_set_layout_stops_following_the_old_one(panel, layout, signals):
    panel.show_item("point", "knob_speed")
    other = load_layout(OPERATION_PANEL)
    panel.set_layout(other)
    assert panel.shown() is None
    layout.remove_point("knob_speed")  # the old layout: no effect
    panel.show_item("point", "knob_speed")
    assert panel.shown() == ("point", "knob_speed")
    layout.replace_part(dataclasses.replace(layout.part("ledge"), name="x"))
    assert panel.shown() == ("point", "knob_speed")
    panel.close_model()
    other.remove_point("knob_speed")
    assert panel.shown() == ("point", "knob_speed")
    assert signals == []


def test_bad_kind_is_refused(panel):
    with pytest.raises(ValueError, match="kind"):
        panel.show_item("bogus", "x")


@pytest.mark.parametrize("path", [OPERATION_PANEL, BOTTLE_CAP], ids=["panel", "bottle_cap"])
def test_every_item_reads_back_unchanged(qtbot, path):
    """Showing an item and reading the form back gives the item itself, bit for bit: the
    rounded numbers on screen must not leak into an edit of another field."""
    layout = load_layout(path)
    panel = PropertiesPanel(layout)
    qtbot.addWidget(panel)
    emitted = []
    panel.point_edited.connect(emitted.append)
    panel.part_edited.connect(emitted.append)
    for point in layout.points:
        panel.show_item("point", point.id)
        assert panel.point_from_form() == point
        assert child(panel, QLabel, "point_left").isHidden() == (point.left is None)
    for part in layout.parts:
        panel.show_item("part", part.id)
        assert panel.part_from_form() == part
    for manikin in layout.manikins:
        panel.show_item("manikin", manikin.id)
        assert panel.manikin_editor.manikin() == manikin
    assert emitted == []
    panel.close_model()


def test_leaving_both_hands_drops_the_left_grasp(qtbot):
    layout = load_layout(BOTTLE_CAP)
    panel = PropertiesPanel(layout)
    qtbot.addWidget(panel)
    emitted = []
    panel.point_edited.connect(emitted.append)
    panel.show_item("point", "unscrew_cap")
    assert "on" in child(panel, QLabel, "point_left").text()
    child(panel, QComboBox, "point_hand").setCurrentText("right")
    assert len(emitted) == 1
    assert emitted[0].hand == "right" and emitted[0].left is None
    assert emitted[0].primitive == layout.point("unscrew_cap").primitive
    panel.close_model()
