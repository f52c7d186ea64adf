"""The tag dialog on the sample panel's real speed-knob mesh: the automatic fit, refits by kind
and scope, numeric adjustment, the new point's defaults and validation."""

from __future__ import annotations

import numpy as np
import pytest
from gui_helpers import OPERATION_PANEL
from PySide6.QtCore import Qt
from PySide6.QtWidgets import (
    QComboBox,
    QDialogButtonBox,
    QDoubleSpinBox,
    QLabel,
    QLineEdit,
    QRadioButton,
)

from workbench.core.grasps import COMPATIBLE_MODES
from workbench.core.patches import grow_patch
from workbench.core.primitives import Cylinder, PushPoint, Sphere
from workbench.core.scene import InteractionPoint
from workbench.io.layout_file import load_layout
from workbench.io.meshes import load_mesh
from workbench.ui.primitive_editor import PrimitiveEditor
from workbench.ui.tag_dialog import TagDialog, unique_point_id


def type_into(qtbot, spin: QDoubleSpinBox, text: str) -> None:
    spin.setFocus()
    spin.selectAll()
    qtbot.keyClicks(spin, text)
    qtbot.keyClick(spin, Qt.Key.Key_Return)


@pytest.fixture(scope="module")
def knob_mesh():
    layout = load_layout(OPERATION_PANEL)
    part = layout.part("knob_speed")
    loaded = load_mesh(part.mesh.path, units=part.mesh.units, placement=part.mesh.placement)
    (mesh,) = [p for p in loaded.parts if p.name == part.node]
    return mesh.vertices, mesh.faces


@pytest.fixture
def layout():
    return load_layout(OPERATION_PANEL)


def side_faces(vertices, faces) -> np.ndarray:
    """The knob's grip surface: faces whose normal is across its (y) axis."""
    tri = vertices[faces]
    n = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    n /= np.linalg.norm(n, axis=1)[:, None]
    return np.flatnonzero(np.abs(n[:, 1]) < 0.3)


@pytest.fixture
def dialog(qtbot, layout, knob_mesh):
    vertices, faces = knob_mesh
    d = TagDialog(layout, "knob_speed", vertices, faces, side_faces(vertices, faces))
    qtbot.addWidget(d)
    d.show()
    return d


def child(widget, cls, name):
    found = widget.findChild(cls, name)
    assert found is not None, name
    return found


def ok_button(dialog):
    return child(dialog, QDialogButtonBox, "tag_buttons").button(
        QDialogButtonBox.StandardButton.Ok)


def test_automatic_fit_is_the_knob_cylinder(dialog, layout):
    prim = dialog.primitive()
    knob = layout.point("knob_speed").primitive
    assert isinstance(prim, Cylinder)
    assert prim.radius == pytest.approx(knob.radius, abs=0.003)
    assert abs(float(prim.axis @ knob.axis)) == pytest.approx(1.0, abs=1e-3)
    assert prim.centre == pytest.approx(knob.centre, abs=0.005)
    quality = child(dialog, QLabel, "tag_fit_quality").text()
    assert "RMS" in quality and "mm" in quality
    assert dialog.fit_result().rms_m < 0.001
    assert child(dialog, QComboBox, "tag_kind").currentData() is None
    assert child(dialog, QRadioButton, "tag_scope_part").isChecked()


def test_defaults_of_the_new_point(dialog, layout):
    grasp = child(dialog, QComboBox, "tag_grasp_mode")
    assert [grasp.itemData(i) for i in range(grasp.count())] == list(COMPATIBLE_MODES["cylinder"])
    # the knob is 30 mm long: too short for a power grip, proposed as a pinch
    assert grasp.currentData() == "pad_to_pad"
    assert child(dialog, QComboBox, "tag_hand").currentText() == "either"
    assert child(dialog, QLineEdit, "tag_label").text() == layout.part("knob_speed").name
    # "knob_speed" is taken by the sample's own point.
    assert child(dialog, QLineEdit, "tag_id").text() == "knob_speed_2"
    point = dialog.point()
    assert isinstance(point, InteractionPoint)
    assert point.part == "knob_speed" and point.id == "knob_speed_2"
    assert point.id not in layout.point_ids
    assert point.grasp_mode == "pad_to_pad" and point.hand == "either"
    layout.add_point(point)  # the layout accepts it as it is
    assert ok_button(dialog).isEnabled()


def test_kind_sphere_refits(qtbot, dialog):
    previews = []
    dialog.preview_changed.connect(previews.append)
    kind = child(dialog, QComboBox, "tag_kind")
    kind.setCurrentIndex(kind.findData("sphere"))
    assert isinstance(dialog.primitive(), Sphere)
    assert len(previews) == 1 and isinstance(previews[0], Sphere)
    grasp = child(dialog, QComboBox, "tag_grasp_mode")
    assert grasp.currentData() == "pad_to_pad"  # the pinch proposed for the knob suits a sphere
    assert child(dialog, QComboBox, "primitive_kind").currentData() == "sphere"
    assert "Sphere" in child(dialog, QLabel, "tag_fit_quality").text()
    kind.setCurrentIndex(kind.findData("push_point"))
    assert isinstance(dialog.primitive(), PushPoint)
    assert dialog.point().grasp_mode == "fingertip_push"


def test_grasp_choice_survives_a_refit_when_it_suits(dialog):
    grasp = child(dialog, QComboBox, "tag_grasp_mode")
    grasp.setCurrentIndex(grasp.findData("pad_to_pad"))
    kind = child(dialog, QComboBox, "tag_kind")
    kind.setCurrentIndex(kind.findData("sphere"))  # pad-to-pad suits a sphere too
    assert grasp.currentData() == "pad_to_pad"


def test_patch_scope_refits(dialog, knob_mesh):
    previews = []
    dialog.preview_changed.connect(previews.append)
    patch = child(dialog, QRadioButton, "tag_scope_patch")
    assert patch.isEnabled()
    patch.setChecked(True)
    assert dialog.scope() == "patch"
    assert len(previews) == 1
    assert "patch" in child(dialog, QLabel, "tag_fit_quality").text()
    assert isinstance(dialog.primitive(), Cylinder)
    child(dialog, QRadioButton, "tag_scope_part").setChecked(True)
    assert dialog.scope() == "part"
    assert len(previews) == 2


def test_no_patch_disables_the_patch_scope(qtbot, layout, knob_mesh):
    d = TagDialog(layout, "knob_speed", *knob_mesh, None, scope="patch")
    qtbot.addWidget(d)
    assert not child(d, QRadioButton, "tag_scope_patch").isEnabled()
    assert d.scope() == "part"


def test_numeric_adjustment_previews_and_goes_into_the_point(qtbot, dialog):
    previews = []
    dialog.preview_changed.connect(previews.append)
    editor = child(dialog, PrimitiveEditor, "tag_primitive")
    assert not child(editor, QComboBox, "primitive_kind").isEnabled()
    type_into(qtbot, child(editor, QDoubleSpinBox, "primitive_radius"), "22")
    assert dialog.isVisible()  # Enter in a field does not close the dialog
    assert previews[-1].radius == pytest.approx(0.022)
    assert dialog.point().primitive.radius == pytest.approx(0.022)
    # An invalid value disables OK until corrected.
    type_into(qtbot, child(editor, QDoubleSpinBox, "primitive_length"), "0")
    assert not ok_button(dialog).isEnabled()
    assert previews[-1] is None
    with pytest.raises(ValueError, match="length"):
        dialog.point()
    type_into(qtbot, child(editor, QDoubleSpinBox, "primitive_length"), "28")
    assert ok_button(dialog).isEnabled()
    assert dialog.point().primitive.length == pytest.approx(0.028)


def test_taken_or_empty_id_disables_ok(qtbot, dialog):
    ident = child(dialog, QLineEdit, "tag_id")
    ident.setText("knob_high")
    assert not ok_button(dialog).isEnabled()
    assert "already exists" in child(dialog, QLabel, "tag_error").text()
    dialog.accept()
    assert dialog.isVisible()  # refused while invalid
    ident.setText("")
    assert not ok_button(dialog).isEnabled()
    ident.setText("speed_knob_new")
    assert ok_button(dialog).isEnabled()
    child(dialog, QComboBox, "tag_hand").setCurrentText("right")
    child(dialog, QLineEdit, "tag_label").setText("New knob")
    point = dialog.point()
    assert (point.id, point.hand, point.label) == ("speed_knob_new", "right", "New knob")
    dialog.accept()
    assert dialog.result() == TagDialog.DialogCode.Accepted


def test_unique_point_id():
    assert unique_point_id("knob_speed", []) == "knob_speed"
    assert unique_point_id("knob_speed", ["knob_speed", "knob_speed_2"]) == "knob_speed_3"


# -- fits that do not mislead (issue 14) -------------------------------------------------
def front_faces(vertices, faces) -> np.ndarray:
    """The knob's flat front, as a click on it picks it (``grow_patch``): the Ø40 mm face at
    y = -29 mm, without the pointer line standing 1 mm proud of it."""
    tri = vertices[faces]
    n = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    n /= np.linalg.norm(n, axis=1)[:, None]
    y = tri[:, :, 1].mean(axis=1)
    seed = int(np.flatnonzero((n[:, 1] < -0.99) & (np.abs(y + 0.029) < 1e-6))[0])
    return grow_patch(vertices, faces, seed)


def test_the_fitted_axis_points_towards_the_manikins(dialog, layout):
    # The knob is its own part: nothing on it tells its front from its back, so the axis
    # points to the manikins in front of the panel (-y), as the layout's own point does.
    knob = layout.point("knob_speed").primitive
    assert float(dialog.primitive().axis @ knob.axis) == pytest.approx(1.0, abs=1e-3)
    assert "towards the person" in child(dialog, QLabel, "tag_fit_quality").text()
    assert child(dialog, QLabel, "tag_fit_warning").isHidden()  # a clean fit: no warning


def test_a_cylinder_on_the_flat_front_is_refused_and_says_why(qtbot, layout, knob_mesh):
    vertices, faces = knob_mesh
    d = TagDialog(layout, "knob_speed", vertices, faces, front_faces(vertices, faces),
                  scope="patch")
    qtbot.addWidget(d)
    assert isinstance(d.primitive(), PushPoint)  # automatic: the flat face is a button
    previews = []
    d.preview_changed.connect(previews.append)
    kind = child(d, QComboBox, "tag_kind")
    kind.setCurrentIndex(kind.findData("cylinder"))
    text = child(d, QLabel, "tag_fit_quality").text()
    assert text.startswith("No cylinder: the patch is flat")
    assert "choose a box or a push point" in text and "mm" in text
    assert previews == [None] and not ok_button(d).isEnabled()
    kind.setCurrentIndex(kind.findData("box"))  # the box takes the knob's depth behind it
    box = d.primitive()
    # the Ø40 mm face, and the 29 mm of knob and skirt behind it (front y = -29, back y = 0)
    np.testing.assert_allclose(np.sort(box.size), [0.029, 0.04, 0.04], atol=2e-4)
    assert "behind the face" in child(d, QLabel, "tag_fit_quality").text()
    assert ok_button(d).isEnabled()


def test_a_forced_sphere_shows_a_warning(qtbot, dialog):
    kind = child(dialog, QComboBox, "tag_kind")
    kind.setCurrentIndex(kind.findData("sphere"))
    warning = child(dialog, QLabel, "tag_fit_warning")
    assert not warning.isHidden()
    assert warning.text().startswith("Check the fit: the part is not a sphere")
    assert ok_button(dialog).isEnabled()  # a warning, not a refusal
    kind.setCurrentIndex(kind.findData("cylinder"))
    assert warning.isHidden()
