"""The primitive editor on its own: millimetres and degrees on screen, metres in the model,
a signal only for a finished, valid edit."""

from __future__ import annotations

import numpy as np
import pytest
from PySide6.QtCore import Qt
from PySide6.QtWidgets import QComboBox, QDoubleSpinBox, QLabel
from scipy.spatial.transform import Rotation

from workbench.core.primitives import Box, Cylinder, PushPoint, Rod, Sphere
from workbench.ui.primitive_editor import PrimitiveEditor, convert_primitive

KNOB = Cylinder((0.0, -0.0165, 1.42), (0.0, -1.0, 0.0), 0.02, 0.025)


def type_into(qtbot, spin: QDoubleSpinBox, text: str) -> None:
    """Replace a spin box's number the way a person does: select, type, Enter."""
    spin.setFocus()
    spin.selectAll()
    qtbot.keyClicks(spin, text)
    qtbot.keyClick(spin, Qt.Key.Key_Return)


@pytest.fixture
def editor(qtbot):
    e = PrimitiveEditor()
    qtbot.addWidget(e)
    e.show()
    return e


@pytest.fixture
def emitted(editor):
    out = []
    editor.primitive_edited.connect(out.append)
    return out


def spin(editor, name) -> QDoubleSpinBox:
    found = editor.findChild(QDoubleSpinBox, name)
    assert found is not None, name
    return found


def test_shows_millimetres_and_emits_nothing_when_set(editor, emitted):
    editor.set_primitive(KNOB)
    assert editor.findChild(QComboBox, "primitive_kind").currentData() == "cylinder"
    assert spin(editor, "primitive_centre_y").value() == pytest.approx(-16.5)
    assert spin(editor, "primitive_centre_z").value() == pytest.approx(1420.0)
    assert spin(editor, "primitive_axis_y").value() == pytest.approx(-1.0)
    assert spin(editor, "primitive_radius").value() == pytest.approx(20.0)
    assert spin(editor, "primitive_length").value() == pytest.approx(25.0)
    assert editor.primitive() == KNOB
    assert emitted == []
    assert editor.findChild(QLabel, "primitive_error").isVisible() is False


def test_typed_radius_is_emitted_in_metres_and_other_fields_stay_exact(qtbot, editor, emitted):
    odd = Cylinder((0.0123456789, -0.0165, 1.42), (0.1, -1.0, 0.0), 0.0199876543, 0.025)
    editor.set_primitive(odd)
    type_into(qtbot, spin(editor, "primitive_radius"), "25")
    assert len(emitted) == 1
    new = emitted[0]
    assert isinstance(new, Cylinder)
    assert new.radius == pytest.approx(0.025)
    # Fields the user did not touch keep their exact values, not the rounded ones shown.
    assert np.array_equal(new.centre, odd.centre)
    assert np.array_equal(new.axis, odd.axis)
    assert new.length == odd.length
    # Enter again without a change: nothing new.
    qtbot.keyClick(spin(editor, "primitive_radius"), Qt.Key.Key_Return)
    assert len(emitted) == 1


def test_keystrokes_alone_do_not_emit(qtbot, editor, emitted):
    editor.set_primitive(KNOB)
    radius = spin(editor, "primitive_radius")
    radius.setFocus()
    radius.selectAll()
    qtbot.keyClicks(radius, "31")
    assert emitted == []
    qtbot.keyClick(radius, Qt.Key.Key_Return)
    assert [p.radius for p in emitted] == [pytest.approx(0.031)]


def test_centre_in_millimetres(qtbot, editor, emitted):
    editor.set_primitive(KNOB)
    type_into(qtbot, spin(editor, "primitive_centre_x"), "-120.5")
    assert emitted[-1].centre == pytest.approx([-0.1205, -0.0165, 1.42])


def test_axis_is_normalised_on_read(qtbot, editor, emitted):
    editor.set_primitive(KNOB)
    type_into(qtbot, spin(editor, "primitive_axis_z"), "1")
    assert emitted[-1].axis == pytest.approx(np.array([0.0, -1.0, 1.0]) / np.sqrt(2.0))
    # The form shows the axis as the model holds it.
    assert spin(editor, "primitive_axis_z").value() == pytest.approx(1 / np.sqrt(2.0))


def test_zero_axis_shows_the_message_and_emits_nothing(qtbot, editor, emitted):
    editor.set_primitive(Rod((0, 0, 1), (1.0, 0.0, 0.0), 0.005, 0.05))
    type_into(qtbot, spin(editor, "primitive_axis_x"), "0")
    assert emitted == []
    label = editor.findChild(QLabel, "primitive_error")
    assert not label.isHidden()
    assert "axis" in label.text() and "non-zero" in label.text()
    with pytest.raises(ValueError, match="axis"):
        editor.primitive()
    # Correcting it clears the message and emits the valid primitive.
    type_into(qtbot, spin(editor, "primitive_axis_y"), "2")
    assert label.isHidden()
    assert emitted[-1].axis == pytest.approx([0.0, 1.0, 0.0])
    assert isinstance(emitted[-1], Rod)


def test_zero_radius_is_refused(qtbot, editor, emitted):
    editor.set_primitive(Sphere((0.1, 0.2, 0.3), 0.02))
    type_into(qtbot, spin(editor, "primitive_radius"), "0")
    assert emitted == []
    assert "radius: must be > 0" in editor.error()


def test_sphere_and_push_point_show_only_their_fields(editor):
    editor.set_primitive(Sphere((0.1, 0.2, 0.3), 0.02))
    assert spin(editor, "primitive_radius").isVisible()
    assert spin(editor, "primitive_length").isVisible() is False
    assert spin(editor, "primitive_axis_x").isVisible() is False
    assert spin(editor, "primitive_size_x").isVisible() is False
    editor.set_primitive(PushPoint((0.0, -0.01, 1.1), (0.0, -1.0, 0.0)))
    assert spin(editor, "primitive_radius").isVisible() is False
    assert spin(editor, "primitive_axis_x").isVisible()
    assert spin(editor, "primitive_centre_z").value() == pytest.approx(1100.0)
    assert editor.primitive() == PushPoint((0.0, -0.01, 1.1), (0.0, -1.0, 0.0))


def test_push_point_normal_edit(qtbot, editor, emitted):
    editor.set_primitive(PushPoint((0.0, -0.01, 1.1), (0.0, -1.0, 0.0)))
    type_into(qtbot, spin(editor, "primitive_axis_z"), "-1")
    assert isinstance(emitted[-1], PushPoint)
    assert emitted[-1].normal == pytest.approx(np.array([0.0, -1.0, -1.0]) / np.sqrt(2.0))
    assert np.array_equal(emitted[-1].position, [0.0, -0.01, 1.1])


def test_box_rotation_as_euler_degrees(qtbot, editor, emitted):
    rot = Rotation.from_euler("xyz", [10.0, 20.0, 30.0], degrees=True).as_matrix()
    box = Box((0.0, 0.1, 1.0), rot, (0.02, 0.03, 0.1))
    editor.set_primitive(box)
    assert [spin(editor, f"primitive_rotation_{a}").value() for a in "xyz"] == \
        pytest.approx([10.0, 20.0, 30.0])
    assert [spin(editor, f"primitive_size_{a}").value() for a in "xyz"] == \
        pytest.approx([20.0, 30.0, 100.0])
    # Moving the box leaves its rotation bit-identical (no Euler round trip).
    type_into(qtbot, spin(editor, "primitive_centre_x"), "5")
    assert np.array_equal(emitted[-1].rotation, box.rotation)
    assert emitted[-1].centre == pytest.approx([0.005, 0.1, 1.0])
    type_into(qtbot, spin(editor, "primitive_rotation_z"), "90")
    want = Rotation.from_euler("xyz", [10.0, 20.0, 90.0], degrees=True).as_matrix()
    assert emitted[-1].rotation == pytest.approx(want)
    type_into(qtbot, spin(editor, "primitive_size_y"), "45")
    assert emitted[-1].size == pytest.approx([0.02, 0.045, 0.1])


def test_changing_the_kind_converts_in_place(qtbot, editor, emitted):
    editor.set_primitive(KNOB)
    kind = editor.findChild(QComboBox, "primitive_kind")
    kind.setCurrentIndex(kind.findData("push_point"))
    assert len(emitted) == 1
    push = emitted[0]
    assert isinstance(push, PushPoint)
    # The front face of the knob, facing the person.
    assert push.position == pytest.approx([0.0, -0.0165 - 0.0125, 1.42])
    assert push.normal == pytest.approx([0.0, -1.0, 0.0])
    assert editor.kind() == "push_point"
    assert spin(editor, "primitive_radius").isVisible() is False
    kind.setCurrentIndex(kind.findData("rod"))
    assert isinstance(emitted[-1], Rod)


@pytest.mark.parametrize("kind", ["cylinder", "rod", "sphere", "box", "push_point"])
def test_every_conversion_gives_a_valid_primitive_of_that_kind(kind):
    sources = [KNOB, Rod((0, 0, 1), (1, 0, 0), 0.005, 0.05), Sphere((0, 0, 1), 0.02),
               Box((0, 0, 1), np.eye(3), (0.01, 0.02, 0.08)),
               PushPoint((0, 0, 1), (0, -1, 0))]
    for source in sources:
        new = convert_primitive(source, kind)
        assert new.kind == kind
    assert convert_primitive(KNOB, "cylinder") is KNOB


def test_kind_not_editable_and_empty_form(qtbot):
    e = PrimitiveEditor(kind_editable=False)
    qtbot.addWidget(e)
    assert not e.findChild(QComboBox, "primitive_kind").isEnabled()
    with pytest.raises(ValueError):
        e.primitive()
    e.set_primitive(KNOB)
    assert e.primitive() == KNOB
    e.set_primitive(None)
    assert e.kind() is None
    with pytest.raises(ValueError):
        e.primitive()
