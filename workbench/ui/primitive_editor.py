"""Numeric editing of one primitive (cylinder, rod, sphere, box or push point).

People read and type millimetres and degrees; the model keeps metres (``docs/kinematics.md``).
The editor converts at its edge and never edits a layout: it emits
:attr:`PrimitiveEditor.primitive_edited` with a *new* primitive and its owner decides what to
do with it (the properties panel builds a new interaction point, the tag dialog a preview).

A spin box shows a rounded value (0.001 mm), so a primitive read back naively would change
in the ninth decimal every time another field is edited, and an undo record would hold
changes nobody made. The editor therefore remembers the exact value behind every field it
showed and reads that value back for every field the user has not touched.
"""

from __future__ import annotations

import math

import numpy as np
from PySide6.QtCore import Signal
from PySide6.QtWidgets import (
    QComboBox,
    QDoubleSpinBox,
    QFormLayout,
    QHBoxLayout,
    QLabel,
    QWidget,
)
from scipy.spatial.transform import Rotation

from workbench.core.primitives import (
    PRIMITIVE_KINDS,
    Box,
    Cylinder,
    Primitive,
    PushPoint,
    Rod,
    Sphere,
)
from workbench.io.layout_schema import POSITION_LIMIT_MM, SIZE_LIMIT_MM

__all__ = [
    "EULER_SEQUENCE",
    "KIND_TITLES",
    "ExactValues",
    "PrimitiveEditor",
    "VectorRow",
    "convert_primitive",
    "make_spin",
]

#: The Euler convention of the box rotation fields: extrinsic x, then y, then z (scipy's
#: lowercase ``"xyz"``), the convention of the layout file's ``rotation_deg``.
EULER_SEQUENCE = "xyz"
#: What each kind is called on screen.
KIND_TITLES: dict[str, str] = {
    "cylinder": "Cylinder", "rod": "Rod", "sphere": "Sphere", "box": "Box",
    "push_point": "Push point"}

_AXES = ("x", "y", "z")
#: Where a converted primitive's new direction points when the old one had none: towards the
#: person (-y in the product frame), the way most panel controls face.
_TOWARDS_PERSON = np.array([0.0, -1.0, 0.0])
#: Sizes given to a push point turned into a solid (m): a typical small knob.
_DEFAULT_RADIUS_M = 0.015
_DEFAULT_LENGTH_M = 0.02

ERROR_STYLE = "color: #b00020"


def make_spin(minimum: float, maximum: float, decimals: int, step: float,
              suffix: str = "", name: str | None = None) -> QDoubleSpinBox:
    """A spin box that commits on Enter, focus loss or a step, not on every keystroke.

    ``keyboardTracking`` off is what makes ``valueChanged`` mean "the user finished typing".
    """
    spin = QDoubleSpinBox()
    spin.setRange(minimum, maximum)
    spin.setDecimals(decimals)
    spin.setSingleStep(step)
    spin.setKeyboardTracking(False)
    spin.setAccelerated(True)
    if suffix:
        spin.setSuffix(suffix)
    if name:
        spin.setObjectName(name)
    return spin


def _perpendicular_basis(axis: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    helper = np.array([1.0, 0.0, 0.0]) if abs(axis[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    e1 = np.cross(axis, helper)
    e1 /= np.linalg.norm(e1)
    return e1, np.cross(axis, e1)


def _frame_with_z(axis: np.ndarray) -> np.ndarray:
    """A rotation whose third column is ``axis`` (a box whose size[2] runs along it)."""
    e1, e2 = _perpendicular_basis(axis)
    return np.column_stack([e1, e2, axis])


def convert_primitive(prim: Primitive, kind: str) -> Primitive:
    """The primitive of another kind that best stands for ``prim`` (same place and size).

    Switching a control's kind in the editor keeps it where it was: an axis stays the axis
    (a box's long edge, a push point's normal), a radius stays the radius.

    Parameters
    ----------
    prim : Primitive
    kind : str
        One of :data:`~workbench.core.primitives.PRIMITIVE_KINDS`.

    Returns
    -------
    Primitive
        ``prim`` itself when it already is of ``kind``.
    """
    if kind not in PRIMITIVE_KINDS:
        raise ValueError(f"kind: must be one of {', '.join(PRIMITIVE_KINDS)}, got {kind!r}")
    if prim.kind == kind:
        return prim
    # What every kind can be described by: a centre, a direction, a radius and a length.
    if isinstance(prim, Cylinder | Rod):
        centre, axis, radius, length = prim.centre, prim.axis, prim.radius, prim.length
    elif isinstance(prim, Sphere):
        centre, axis, radius, length = prim.centre, _TOWARDS_PERSON, prim.radius, 2 * prim.radius
    elif isinstance(prim, Box):
        long_i = int(np.argmax(prim.size))
        axis = prim.rotation[:, long_i]
        others = np.delete(prim.size, long_i)
        centre, radius, length = prim.centre, float(np.mean(others)) / 2.0, float(prim.size[long_i])
        if kind == "push_point":  # a key or tab is pressed on its broad face
            axis = prim.thin_axis
            if axis @ _TOWARDS_PERSON < 0.0:
                axis = -axis
            length = prim.thickness
        elif kind == "sphere":
            radius = float(np.mean(prim.size)) / 2.0
    else:  # PushPoint: a solid behind the pressed surface
        axis, radius, length = prim.normal, _DEFAULT_RADIUS_M, _DEFAULT_LENGTH_M
        centre = prim.position - prim.normal * (length / 2.0)
        if kind == "sphere":
            centre = prim.position - prim.normal * radius
    if kind == "cylinder":
        return Cylinder(centre, axis, radius, length)
    if kind == "rod":
        return Rod(centre, axis, radius, length)
    if kind == "sphere":
        return Sphere(centre, radius)
    if kind == "box":
        return Box(centre, _frame_with_z(axis), (2 * radius, 2 * radius, length))
    return PushPoint(np.asarray(centre) + np.asarray(axis) * (length / 2.0), axis)


class ExactValues:
    """The model's exact values behind spin boxes that show them rounded.

    A field the user has not changed reads back the exact value it was loaded with, so that
    looking at an item in a form and editing another field never rounds it (a saved layout
    keeps its numbers). Shared by every form of the window.
    """

    def __init__(self) -> None:
        self._shown: dict[QDoubleSpinBox, tuple[float, float]] = {}

    def clear(self) -> None:
        self._shown.clear()

    def load(self, spin: QDoubleSpinBox, exact: float, scale: float = 1.0) -> None:
        """Show ``exact * scale`` in ``spin`` and remember ``exact`` behind it."""
        spin.setValue(float(exact) * scale)
        self._shown[spin] = (spin.value(), float(exact))

    def read(self, spin: QDoubleSpinBox, scale: float = 1.0) -> float:
        """The field in model units: the exact value if the user has not changed it."""
        shown = self._shown.get(spin)
        if shown is not None and spin.value() == shown[0]:
            return shown[1]
        return spin.value() / scale

    def untouched(self, spins) -> bool:
        """True when none of ``spins`` was changed since it was loaded."""
        return all(s in self._shown and s.value() == self._shown[s][0] for s in spins)


class VectorRow(QWidget):
    """Three spin boxes in a row (x, y, z), named ``<prefix>_x`` etc. (``.spins``): a
    position or a direction in every form of the window."""

    def __init__(self, prefix: str, minimum: float, maximum: float, decimals: int,
                 step: float, suffix: str = "") -> None:
        super().__init__()
        box = QHBoxLayout(self)
        box.setContentsMargins(0, 0, 0, 0)
        box.setSpacing(4)
        self.spins = [make_spin(minimum, maximum, decimals, step, suffix, f"{prefix}_{a}")
                      for a in _AXES]
        for axis, spin in zip(_AXES, self.spins, strict=True):
            spin.setToolTip(axis)
            spin.setMinimumWidth(48)
            box.addWidget(spin, 1)


class PrimitiveEditor(QWidget):
    """Numeric fields of one primitive, in millimetres and degrees.

    The box rotation is editable as three Euler angles in degrees, extrinsic ``"xyz"``
    (:data:`EULER_SEQUENCE`): the convention of the layout file, so that the numbers match
    what a person sees in a saved layout.

    Parameters
    ----------
    parent : QWidget, optional
    kind_editable : bool
        Whether the kind combo may be changed (switching kind converts the primitive with
        :func:`convert_primitive`). The tag dialog turns it off: there a new kind is a refit.

    Signals
    -------
    primitive_edited(object)
        A new, valid primitive, when the user has finished an edit that changed it. Never
        emitted by :meth:`set_primitive`, nor for invalid input (the message is shown in
        the ``primitive_error`` label instead).
    input_rejected(str)
        The message, when the user finished an edit that makes the form invalid (for an
        owner that enables an OK button).

    Notes
    -----
    Child object names: ``primitive_kind`` (QComboBox), ``primitive_centre_x/y/z`` (centre,
    or a push point's position), ``primitive_axis_x/y/z`` (axis, or a push point's normal),
    ``primitive_radius``, ``primitive_length``, ``primitive_size_x/y/z``,
    ``primitive_rotation_x/y/z`` (degrees) and ``primitive_error`` (QLabel).
    """

    primitive_edited = Signal(object)
    input_rejected = Signal(str)

    def __init__(self, parent: QWidget | None = None, *, kind_editable: bool = True) -> None:
        super().__init__(parent)
        self._current: Primitive | None = None
        #: spin box -> (the value it showed, the exact value behind it in model units)
        self._exact = ExactValues()
        self._loading = False

        self._form = form = QFormLayout(self)
        form.setContentsMargins(0, 0, 0, 0)
        self.kind_combo = QComboBox()
        self.kind_combo.setObjectName("primitive_kind")
        for kind in PRIMITIVE_KINDS:
            self.kind_combo.addItem(KIND_TITLES[kind], kind)
        self.kind_combo.setEnabled(kind_editable)
        self.centre_row = VectorRow("primitive_centre", -POSITION_LIMIT_MM, POSITION_LIMIT_MM,
                                    3, 0.1)
        self.axis_row = VectorRow("primitive_axis", -1000.0, 1000.0, 6, 0.1)
        self.radius_spin = make_spin(0.0, SIZE_LIMIT_MM, 3, 0.1, " mm", "primitive_radius")
        self.length_spin = make_spin(0.0, SIZE_LIMIT_MM, 3, 0.1, " mm", "primitive_length")
        self.size_row = VectorRow("primitive_size", 0.0, SIZE_LIMIT_MM, 3, 0.1)
        self.rotation_row = VectorRow("primitive_rotation", -360.0, 360.0, 3, 1.0)
        self.error_label = QLabel()
        self.error_label.setObjectName("primitive_error")
        self.error_label.setStyleSheet(ERROR_STYLE)
        self.error_label.setWordWrap(True)
        self.error_label.hide()

        self._centre_label = QLabel("Centre (mm):")
        self._axis_label = QLabel("Axis:")
        form.addRow("Kind:", self.kind_combo)
        form.addRow(self._centre_label, self.centre_row)
        form.addRow(self._axis_label, self.axis_row)
        form.addRow("Radius:", self.radius_spin)
        form.addRow("Length:", self.length_spin)
        form.addRow("Size (mm):", self.size_row)
        form.addRow("Rotation (deg, xyz):", self.rotation_row)
        form.addRow(self.error_label)
        self.rotation_row.setToolTip("Euler angles in degrees, extrinsic x, then y, then z")

        self.kind_combo.currentIndexChanged.connect(self._on_kind_chosen)
        for spin in self._spins():
            spin.valueChanged.connect(self._on_value_committed)
        self._show_rows(None)

    # -- queries --------------------------------------------------------------------------
    def _spins(self) -> list[QDoubleSpinBox]:
        return [*self.centre_row.spins, *self.axis_row.spins, self.radius_spin,
                self.length_spin, *self.size_row.spins, *self.rotation_row.spins]

    def kind(self) -> str | None:
        """The kind the form shows (None when it shows nothing)."""
        return None if self._current is None else self.kind_combo.currentData()

    def error(self) -> str:
        """The message shown for invalid input ("" when the input is valid)."""
        return self.error_label.text() if not self.error_label.isHidden() else ""

    # -- showing --------------------------------------------------------------------------
    def set_primitive(self, prim: Primitive | None) -> None:
        """Show ``prim`` (None: an empty, disabled form); emits nothing."""
        self._loading = True
        try:
            self._current = prim
            self._exact.clear()
            self._set_error("")
            self._show_rows(prim)
            for spin in self._spins():
                spin.setEnabled(prim is not None)
            if prim is None:
                return
            self.kind_combo.setCurrentIndex(PRIMITIVE_KINDS.index(prim.kind))
            if isinstance(prim, PushPoint):
                centre, axis = prim.position, prim.normal
            else:
                centre, axis = prim.centre, getattr(prim, "axis", None)
            self._load_vector(self.centre_row, centre, 1000.0)
            if axis is not None:
                self._load_vector(self.axis_row, axis, 1.0)
            if isinstance(prim, Cylinder | Rod | Sphere):
                self._load(self.radius_spin, prim.radius, 1000.0)
            if isinstance(prim, Cylinder | Rod):
                self._load(self.length_spin, prim.length, 1000.0)
            if isinstance(prim, Box):
                self._load_vector(self.size_row, prim.size, 1000.0)
                angles = Rotation.from_matrix(prim.rotation).as_euler(EULER_SEQUENCE,
                                                                      degrees=True)
                self._load_vector(self.rotation_row, angles, 1.0)
        finally:
            self._loading = False

    def _load(self, spin: QDoubleSpinBox, exact: float, scale: float) -> None:
        self._exact.load(spin, exact, scale)

    def _load_vector(self, row: VectorRow, values, scale: float) -> None:
        for spin, value in zip(row.spins, np.asarray(values, dtype=float), strict=True):
            self._load(spin, value, scale)

    def _show_rows(self, prim: Primitive | None) -> None:
        kind = None if prim is None else prim.kind
        axial = kind in ("cylinder", "rod")
        self._centre_label.setText("Position (mm):" if kind == "push_point" else "Centre (mm):")
        self._axis_label.setText("Normal:" if kind == "push_point" else "Axis:")
        rows = ((self.axis_row, axial or kind == "push_point"),
                (self.radius_spin, axial or kind == "sphere"),
                (self.length_spin, axial),
                (self.size_row, kind == "box"),
                (self.rotation_row, kind == "box"))
        for widget, visible in rows:
            self._form.setRowVisible(widget, visible)

    def _set_error(self, message: str) -> None:
        self.error_label.setText(message)
        self.error_label.setVisible(bool(message))

    # -- reading --------------------------------------------------------------------------
    def _read(self, spin: QDoubleSpinBox, scale: float) -> float:
        return self._exact.read(spin, scale)

    def _read_vector(self, row: VectorRow, scale: float) -> np.ndarray:
        return np.array([self._read(spin, scale) for spin in row.spins])

    def _untouched(self, row: VectorRow) -> bool:
        return self._exact.untouched(row.spins)

    def _read_direction(self, name: str) -> np.ndarray:
        if self._untouched(self.axis_row) and self._current is not None:
            return np.array(self._read_vector(self.axis_row, 1.0))
        v = np.array([s.value() for s in self.axis_row.spins])
        norm = math.hypot(*v)
        if norm < 1e-9:
            raise ValueError(f"{name}: must be a non-zero vector, got (0, 0, 0)")
        return v / norm

    def _positive_mm(self, spin: QDoubleSpinBox, name: str) -> float:
        value = self._read(spin, 1000.0)
        if not value > 0.0:
            raise ValueError(f"{name}: must be > 0 mm, got {spin.value():g} mm")
        return value

    def primitive(self) -> Primitive:
        """The primitive the form describes, in metres.

        Raises
        ------
        ValueError
            If the form is empty or a value is invalid (a zero axis, a radius of 0), with a
            message that names the field.
        """
        if self._current is None:
            raise ValueError("primitive: none shown")
        kind = self.kind_combo.currentData()
        centre = self._read_vector(self.centre_row, 1000.0)
        if kind == "push_point":
            return PushPoint(centre, self._read_direction("normal"))
        if kind == "sphere":
            return Sphere(centre, self._positive_mm(self.radius_spin, "radius"))
        if kind == "box":
            size = np.array([self._positive_mm(s, f"size[{i}]")
                             for i, s in enumerate(self.size_row.spins)])
            if self._untouched(self.rotation_row) and isinstance(self._current, Box):
                rotation = self._current.rotation
            else:
                angles = [s.value() for s in self.rotation_row.spins]
                rotation = Rotation.from_euler(EULER_SEQUENCE, angles, degrees=True).as_matrix()
            return Box(centre, rotation, size)
        cls = Rod if kind == "rod" else Cylinder
        return cls(centre, self._read_direction("axis"),
                   self._positive_mm(self.radius_spin, "radius"),
                   self._positive_mm(self.length_spin, "length"))

    # -- edits ----------------------------------------------------------------------------
    def _on_value_committed(self, _value: float) -> None:
        if self._loading or self._current is None:
            return
        try:
            prim = self.primitive()
        except ValueError as exc:
            self._set_error(str(exc))
            self.input_rejected.emit(str(exc))
            return
        self._accept(prim)

    def _on_kind_chosen(self, _index: int) -> None:
        if self._loading or self._current is None:
            return
        kind = self.kind_combo.currentData()
        try:
            source = self._form_primitive_or_current()
            prim = convert_primitive(source, kind)
        except ValueError as exc:
            self._set_error(str(exc))
            self.input_rejected.emit(str(exc))
            return
        self._accept(prim)

    def _form_primitive_or_current(self) -> Primitive:
        """What the form shows, before the kind combo changed (the last valid one if not)."""
        previous = self._current
        kind = self.kind_combo.currentData()
        self._loading = True
        try:
            self.kind_combo.setCurrentIndex(PRIMITIVE_KINDS.index(previous.kind))
            try:
                return self.primitive()
            except ValueError:
                return previous
        finally:
            self.kind_combo.setCurrentIndex(PRIMITIVE_KINDS.index(kind))
            self._loading = False

    def _accept(self, prim: Primitive) -> None:
        """Show the valid primitive as the model will hold it, and announce it if new."""
        changed = prim != self._current
        self.set_primitive(prim)  # normalised axis, the rows of a new kind; clears the error
        if changed:
            self.primitive_edited.emit(prim)
