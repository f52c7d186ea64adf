"""Confirming a new interaction point after a pick in the 3D view ("tagging" a control).

The 3D view hands over the picked part's mesh and the patch of faces around the picked face;
the dialog fits a primitive to the whole part or to the patch (``fitting.fit_primitive``),
says how well it fits, warns when the fit may mislead (a rounded rim taken for a sphere, an
axis whose sign nothing on the part decides) and says why a kind was refused (a cylinder on a
flat face), and lets the user adjust it numerically, choose the grasp and the hand, and name
the point. It edits nothing: :meth:`TagDialog.point` is the new point, which
the main window adds as an undoable command. :attr:`TagDialog.preview_changed` lets the 3D
view draw the proposed primitive while the dialog is open.

A fit takes a fraction of a second on a knob-sized part, so it runs on the GUI thread.
"""

from __future__ import annotations

import numpy as np
from PySide6.QtCore import Qt, Signal
from PySide6.QtWidgets import (
    QButtonGroup,
    QComboBox,
    QDialog,
    QDialogButtonBox,
    QFormLayout,
    QHBoxLayout,
    QLabel,
    QLineEdit,
    QPushButton,
    QRadioButton,
    QVBoxLayout,
    QWidget,
)

from workbench.core.edits import unique_id
from workbench.core.fitting import DegenerateFit, FitResult, fit_primitive
from workbench.core.grasps import COMPATIBLE_MODES, suggested_mode
from workbench.core.patches import anchored
from workbench.core.primitives import PRIMITIVE_KINDS, Primitive
from workbench.core.scene import HANDS, InteractionPoint, Layout
from workbench.ui.primitive_editor import ERROR_STYLE, KIND_TITLES, PrimitiveEditor

__all__ = ["TagDialog", "person_position", "unique_point_id"]

#: The colour of a fit's warning: a caution, not an error (the point can still be made).
WARNING_STYLE = "color: #8a5a00"


def unique_point_id(base: str, taken) -> str:
    """``base`` if no point has it, else ``base_2``, ``base_3``... (``core.edits.unique_id``)."""
    return unique_id(base, taken, fallback="point")


def describe_fit(result: FitResult) -> str:
    """The fit quality for people, in millimetres, with how it was made (the note)."""
    text = (f"RMS {result.rms_m * 1000.0:.2f} mm, max {result.max_m * 1000.0:.2f} mm "
            f"over {result.n_points} surface samples")
    return f"{text}; {result.note}" if result.note else text


def person_position(layout: Layout) -> np.ndarray | None:
    """Where the person is, for the sign of a fitted axis (metres, product frame): the mean of
    the layout's manikins' shoulder midpoints; None without a manikin (the fit then takes the
    product frame's convention, the person towards -y)."""
    mids = [0.5 * (m.shoulder2world("right")[:3, 3] + m.shoulder2world("left")[:3, 3])
            for m in layout.manikins]
    return np.mean(mids, axis=0) if mids else None


class TagDialog(QDialog):
    """Fit, adjust and name a new interaction point on a picked part.

    Parameters
    ----------
    layout : Layout
        Read only: the part's name (default label) and the ids already taken.
    part_id : str
        The picked part; the new point's ``part``.
    vertices : (n, 3) float
        The part's mesh vertices, metres, product frame.
    faces : (m, 3) int
        Its triangles.
    face_ids_patch : sequence of int or None
        The faces of the surface patch around the picked face; None or empty disables the
        "Surface patch" scope.
    scope : {"part", "patch"}
        What is fitted first.
    parent : QWidget, optional
    anchor : (3,) float, optional
        Where the part was clicked (metres, product frame): a push point fitted to a patch
        is put there (``core.patches.anchored``), not at the patch's centroid.

    Signals
    -------
    preview_changed(object)
        The primitive currently proposed (None when the fit failed or a typed value is
        invalid), after every refit and every numeric edit: for the 3D view's preview. The
        first fit is made in the constructor, before anyone can connect: read
        :meth:`primitive` for the first preview.

    Notes
    -----
    Child object names: ``tag_scope_part``, ``tag_scope_patch`` (QRadioButton), ``tag_kind``
    (QComboBox: "Automatic", data None, then the kinds), ``tag_fit_quality`` (QLabel: the
    fit's quality and how it was made, or why there is none), ``tag_fit_warning`` (QLabel,
    hidden when the fit gives no warning),
    ``tag_primitive`` (:class:`PrimitiveEditor`, kind not editable: a kind is a refit),
    ``tag_grasp_mode``, ``tag_hand`` (QComboBox), ``tag_label``, ``tag_id`` (QLineEdit),
    ``tag_error`` (QLabel), ``tag_buttons`` (QDialogButtonBox).
    """

    preview_changed = Signal(object)

    def __init__(self, layout: Layout, part_id: str, vertices, faces, face_ids_patch=None,
                 scope: str = "part", parent: QWidget | None = None, *,
                 anchor=None) -> None:
        super().__init__(parent)
        #: Where the part was clicked (metres): a push point fitted to a patch goes there.
        self._anchor = None if anchor is None else np.asarray(anchor, dtype=float)
        if scope not in ("part", "patch"):
            raise ValueError(f"scope: must be 'part' or 'patch', got {scope!r}")
        self._layout = layout
        self._part_id = part_id
        self._vertices = np.asarray(vertices, dtype=float)
        self._faces = np.asarray(faces)
        patch = None if face_ids_patch is None else np.asarray(face_ids_patch, dtype=np.int64)
        self._patch = patch if patch is not None and patch.size else None
        self._fit: FitResult | None = None
        self._loading = False
        part = layout.part(part_id)
        self.setWindowTitle(f"Tag a control on {part.name or part.id}")

        self.scope_part = QRadioButton("Whole part")
        self.scope_part.setObjectName("tag_scope_part")
        self.scope_patch = QRadioButton("Surface patch")
        self.scope_patch.setObjectName("tag_scope_patch")
        self.scope_patch.setEnabled(self._patch is not None)
        if self._patch is not None:
            self.scope_patch.setToolTip(f"{self._patch.size} faces around the picked one")
        group = QButtonGroup(self)
        group.addButton(self.scope_part)
        group.addButton(self.scope_patch)
        (self.scope_patch if scope == "patch" and self._patch is not None
         else self.scope_part).setChecked(True)
        scope_row = QWidget()
        hbox = QHBoxLayout(scope_row)
        hbox.setContentsMargins(0, 0, 0, 0)
        hbox.addWidget(self.scope_part)
        hbox.addWidget(self.scope_patch)
        hbox.addStretch(1)
        self.kind_combo = QComboBox()
        self.kind_combo.setObjectName("tag_kind")
        self.kind_combo.addItem("Automatic", None)
        for kind in PRIMITIVE_KINDS:
            self.kind_combo.addItem(KIND_TITLES[kind], kind)
        self.fit_label = QLabel()
        self.fit_label.setObjectName("tag_fit_quality")
        self.fit_label.setWordWrap(True)
        self.fit_warning = QLabel()
        self.fit_warning.setObjectName("tag_fit_warning")
        self.fit_warning.setWordWrap(True)
        self.fit_warning.setTextFormat(Qt.TextFormat.PlainText)
        self.fit_warning.setStyleSheet(WARNING_STYLE)
        self.fit_warning.hide()
        #: Where the person is (the manikins' shoulders): the side a fitted axis points to.
        self._person = person_position(layout)
        self.editor = PrimitiveEditor(kind_editable=False)
        self.editor.setObjectName("tag_primitive")
        self.grasp_combo = QComboBox()
        self.grasp_combo.setObjectName("tag_grasp_mode")
        self.hand_combo = QComboBox()
        self.hand_combo.setObjectName("tag_hand")
        self.hand_combo.addItems(list(HANDS))
        self.hand_combo.setCurrentText("either")
        self.label_edit = QLineEdit(part.name)
        self.label_edit.setObjectName("tag_label")
        self.id_edit = QLineEdit(unique_point_id(part_id, layout.point_ids))
        self.id_edit.setObjectName("tag_id")
        self.error_label = QLabel()
        self.error_label.setObjectName("tag_error")
        self.error_label.setStyleSheet(ERROR_STYLE)
        self.error_label.setWordWrap(True)
        self.error_label.setTextFormat(Qt.TextFormat.PlainText)
        self.error_label.hide()
        self.buttons = QDialogButtonBox(
            QDialogButtonBox.StandardButton.Ok | QDialogButtonBox.StandardButton.Cancel)
        self.buttons.setObjectName("tag_buttons")
        self.buttons.accepted.connect(self.accept)
        self.buttons.rejected.connect(self.reject)

        box = QVBoxLayout(self)
        form = QFormLayout()
        form.addRow("Fit to:", scope_row)
        form.addRow("Primitive:", self.kind_combo)
        form.addRow("Fit:", self.fit_label)
        form.addRow(self.fit_warning)
        box.addLayout(form)
        box.addWidget(self.editor)
        form2 = QFormLayout()
        form2.addRow("Grasp:", self.grasp_combo)
        form2.addRow("Hand:", self.hand_combo)
        form2.addRow("Label:", self.label_edit)
        form2.addRow("Id:", self.id_edit)
        box.addLayout(form2)
        box.addWidget(self.error_label)
        box.addWidget(self.buttons)

        self.scope_part.toggled.connect(self._on_refit)
        self.kind_combo.currentIndexChanged.connect(self._on_refit)
        self.editor.primitive_edited.connect(self._on_primitive_edited)
        self.editor.input_rejected.connect(self._on_input_rejected)
        for combo in (self.grasp_combo, self.hand_combo):
            combo.currentIndexChanged.connect(self._validate)
        self.label_edit.textChanged.connect(self._validate)
        self.id_edit.textChanged.connect(self._validate)
        self.refit()

    # -- queries --------------------------------------------------------------------------
    def scope(self) -> str:
        """``"part"`` or ``"patch"``: what is fitted."""
        return "patch" if self.scope_patch.isChecked() else "part"

    def fit_result(self) -> FitResult | None:
        """How well the last fit fits (None if it failed)."""
        return self._fit

    def primitive(self) -> Primitive:
        """The primitive proposed (fitted, then edited); ValueError if there is none."""
        return self.editor.primitive()

    def error(self) -> str:
        """Why OK is disabled ("" when the point is valid)."""
        return self.error_label.text() if not self.error_label.isHidden() else ""

    def point(self) -> InteractionPoint:
        """The new interaction point on ``part_id``.

        Raises
        ------
        ValueError
            If the fit failed, a value is invalid or the id is taken, with the reason.
        """
        point_id = self.id_edit.text().strip()
        if point_id in self._layout.point_ids:
            raise ValueError(f"id: a point with id {point_id!r} already exists")
        return InteractionPoint(point_id, self.label_edit.text(), self.primitive(),
                                self.grasp_combo.currentData(), self.hand_combo.currentText(),
                                self._part_id)

    # -- fitting --------------------------------------------------------------------------
    def refit(self) -> None:
        """Fit the chosen kind (or the best one) to the chosen scope and show it."""
        kind = self.kind_combo.currentData()
        face_ids = self._patch if self.scope() == "patch" else None
        try:
            prim, self._fit = fit_primitive(self._vertices, self._faces, face_ids, kind,
                                            person_at_m=self._person)
            if face_ids is not None and self._anchor is not None:
                prim = anchored(prim, self._anchor)
        except ValueError as exc:
            self._fit = None
            self.editor.set_primitive(None)
            refused = isinstance(exc, DegenerateFit)
            self.fit_label.setText(f"No {KIND_TITLES[exc.kind].lower()}: {exc}" if refused
                                   else f"No fit: {exc}")
            self._show_warning("")
            self._validate()
            self.preview_changed.emit(None)
            return
        what = "whole part" if face_ids is None else f"patch of {len(face_ids)} faces"
        self.fit_label.setText(f"{KIND_TITLES[prim.kind]} fitted to the {what}: "
                               f"{describe_fit(self._fit)}")
        self._show_warning(self._fit.warning)
        self.editor.set_primitive(prim)
        self._fill_grasp(prim)
        self._validate()
        self.preview_changed.emit(prim)

    def _on_refit(self, *_args) -> None:
        self.refit()

    def _show_warning(self, text: str) -> None:
        self.fit_warning.setText(f"Check the fit: {text}" if text else "")
        self.fit_warning.setVisible(bool(text))

    def _fill_grasp(self, prim: Primitive) -> None:
        """The modes that suit the kind; the current one kept if it suits, else the default."""
        previous = self.grasp_combo.currentData()
        modes = COMPATIBLE_MODES[prim.kind]
        mode = previous if previous in modes else suggested_mode(prim)
        blocker = self.grasp_combo.blockSignals(True)
        try:
            self.grasp_combo.clear()
            for m in modes:
                self.grasp_combo.addItem(m.replace("_", " "), m)
            self.grasp_combo.setCurrentIndex(self.grasp_combo.findData(mode))
        finally:
            self.grasp_combo.blockSignals(blocker)

    def _on_primitive_edited(self, prim: Primitive) -> None:
        self._validate()
        self.preview_changed.emit(prim)

    def _on_input_rejected(self, _message: str) -> None:
        self._validate()
        self.preview_changed.emit(None)

    def _validate(self, *_args) -> None:
        try:
            self.point()
        except ValueError as exc:
            message = str(exc)
        else:
            message = ""
        self.error_label.setText(message)
        self.error_label.setVisible(bool(message))
        self.buttons.button(QDialogButtonBox.StandardButton.Ok).setEnabled(not message)

    def keyPressEvent(self, event) -> None:
        """Enter in a field commits the value typed (a spin box's edit); it must not also
        close the dialog through the default button."""
        if (event.key() in (Qt.Key.Key_Return, Qt.Key.Key_Enter)
                and not isinstance(self.focusWidget(), QPushButton)):
            event.accept()
            return
        super().keyPressEvent(event)

    def accept(self) -> None:
        """Close with OK only while the point is valid (Enter in a field must not bypass it)."""
        try:
            self.point()
        except ValueError:
            return
        super().accept()
