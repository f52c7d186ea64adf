"""The interaction point's page of the properties panel: its fields, how the point fills
them, and the point the form describes (its grasp modes those that suit the primitive, its
part one of the layout's, its task), emitted as ``point_edited`` unless the model refuses it.
A part of :class:`~workbench.ui.properties_panel.PropertiesPanel` (a mixin: it reads the
panel's layout, the item shown and its exact values, and emits its signals).
"""

from __future__ import annotations

from PySide6.QtCore import Qt
from PySide6.QtWidgets import QComboBox, QFormLayout, QLabel, QLineEdit, QPushButton, QWidget

from workbench.core.grasps import COMPATIBLE_MODES
from workbench.core.scene import HANDS, TASK_KINDS, InteractionPoint, Task
from workbench.io.layout_schema import SIZE_LIMIT_MM
from workbench.ui.primitive_editor import KIND_TITLES, PrimitiveEditor, make_spin
from workbench.ui.scene_tree import describe_primitive

__all__ = ["PointPage"]


def _section_form(page: QWidget) -> QFormLayout:
    form = QFormLayout(page)
    form.setContentsMargins(0, 0, 0, 0)
    form.setFieldGrowthPolicy(QFormLayout.FieldGrowthPolicy.AllNonFixedFieldsGrow)
    return form


class PointPage:
    """The point page, mixed into ``PropertiesPanel`` (see the module)."""

    # -- the page -------------------------------------------------------------------------
    def _build_point_page(self) -> QWidget:
        page = QWidget()
        form = _section_form(page)
        self.point_id = QLabel()
        self.point_id.setObjectName("point_id")
        self.point_id.setTextInteractionFlags(Qt.TextInteractionFlag.TextSelectableByMouse)
        self.point_label = QLineEdit()
        self.point_label.setObjectName("point_label")
        self.point_hand = QComboBox()
        self.point_hand.setObjectName("point_hand")
        self.point_hand.addItems(list(HANDS))
        self.point_grasp = QComboBox()
        self.point_grasp.setObjectName("point_grasp_mode")
        self.point_part = QComboBox()
        self.point_part.setObjectName("point_part")
        self.point_primitive = PrimitiveEditor()
        self.point_primitive.setObjectName("point_primitive")
        self.point_left = QLabel()
        self.point_left.setObjectName("point_left")
        self.point_left.setWordWrap(True)
        self.point_task_kind = QComboBox()
        self.point_task_kind.setObjectName("point_task_kind")
        self.point_task_kind.addItem("none", None)
        for kind in TASK_KINDS:
            self.point_task_kind.addItem(kind, kind)
        self.point_task_angle = make_spin(-3600.0, 3600.0, 2, 15.0, " deg", "point_task_angle")
        self.point_task_angle.setToolTip("How far to turn, right-handed about the axis; "
                                         "0 = not given")
        self.point_task_distance = make_spin(0.0, SIZE_LIMIT_MM, 1, 1.0, " mm",
                                             "point_task_distance")
        self.point_task_distance.setSpecialValueText("not given")
        self.point_task_direction = QLabel()
        self.point_task_direction.setObjectName("point_task_direction")
        self.point_delete = QPushButton("Delete point")
        self.point_delete.setObjectName("point_delete")
        form.addRow("Id:", self.point_id)
        form.addRow("Label:", self.point_label)
        form.addRow("Hand:", self.point_hand)
        form.addRow("Grasp:", self.point_grasp)
        form.addRow("On part:", self.point_part)
        form.addRow(QLabel("Primitive:"))
        form.addRow(self.point_primitive)
        form.addRow("Left hand:", self.point_left)
        form.addRow("Task:", self.point_task_kind)
        form.addRow("Turn by:", self.point_task_angle)
        form.addRow("Travel:", self.point_task_distance)
        form.addRow("Direction:", self.point_task_direction)
        form.addRow(self.point_delete)
        self._point_form = form

        self.point_label.editingFinished.connect(self._commit_point)
        for combo in (self.point_hand, self.point_grasp, self.point_part):
            combo.currentIndexChanged.connect(self._commit_point)
        self.point_task_kind.currentIndexChanged.connect(self._on_task_kind)
        self.point_task_angle.valueChanged.connect(self._commit_point)
        self.point_task_distance.valueChanged.connect(self._commit_point)
        self.point_primitive.primitive_edited.connect(self._on_primitive_edited)
        self.point_delete.clicked.connect(lambda: self._request_delete("point"))
        return page

    # -- points ---------------------------------------------------------------------------
    def _load_point(self, point: InteractionPoint) -> None:
        self.title.setText(f"Interaction point {point.label or point.id}")
        self.point_id.setText(point.id)
        self.point_label.setText(point.label)
        self.point_hand.setCurrentIndex(HANDS.index(point.hand))
        self.point_primitive.set_primitive(point.primitive)
        self._fill_grasp(point.primitive.kind, point.grasp_mode)
        self._fill_parts(point.part)
        if point.left is not None:
            self.point_left.setText(f"{point.left.grasp_mode.replace('_', ' ')} on "
                                    f"{describe_primitive(point.left.primitive)}")
        self._point_form.setRowVisible(self.point_left, point.left is not None)
        task = point.task
        self.point_task_kind.setCurrentIndex(0 if task is None
                                             else 1 + TASK_KINDS.index(task.kind))
        angle = task.angle_deg if task is not None and task.angle_deg is not None else 0.0
        distance = task.distance_m if task is not None and task.distance_m is not None else 0.0
        self._load(self.point_task_angle, angle, 1.0)
        self._load(self.point_task_distance, distance, 1000.0)
        self._show_task_rows()

    def _fill_grasp(self, kind: str, mode: str | None) -> None:
        """The modes that suit ``kind``; a current mode that does not is kept, marked, so
        that the form still shows what the point has (and the model's refusal says why)."""
        combo = self.point_grasp
        blocker = combo.blockSignals(True)
        try:
            combo.clear()
            modes = COMPATIBLE_MODES[kind]
            if mode is not None and mode not in modes:
                combo.addItem(f"{mode.replace('_', ' ')} (does not suit a "
                              f"{KIND_TITLES[kind].lower()})", mode)
            for m in modes:
                combo.addItem(m.replace("_", " "), m)
            combo.setCurrentIndex(max(combo.findData(mode), 0))
        finally:
            combo.blockSignals(blocker)

    def _names_of_parts(self) -> tuple:
        return tuple((p.id, p.name) for p in self._layout.parts)

    def _fill_parts(self, selected: str | None) -> None:
        combo = self.point_part
        blocker = combo.blockSignals(True)
        self._parts_listed = self._names_of_parts()
        try:
            combo.clear()
            combo.addItem("(none)", None)
            for part in self._layout.parts:
                combo.addItem(f"{part.name or part.id} ({part.id})", part.id)
            index = combo.findData(selected) if selected is not None else 0
            if index < 0:  # the point's part has gone: show it, the model will refuse it
                combo.addItem(f"{selected} (missing)", selected)
                index = combo.count() - 1
            combo.setCurrentIndex(index)
        finally:
            combo.blockSignals(blocker)

    def _show_task_rows(self) -> None:
        kind = self.point_task_kind.currentData()
        self._point_form.setRowVisible(self.point_task_angle, kind == "turn")
        self._point_form.setRowVisible(self.point_task_distance, kind in ("push", "pull"))
        task = self._layout.point(self._id).task if self._kind == "point" else None
        direction = task.direction if task is not None and task.kind == kind else None
        self.point_task_direction.setText(
            "along the primitive (default)" if direction is None
            else "(" + ", ".join(f"{c:.3f}" for c in direction) + ")")
        self._point_form.setRowVisible(self.point_task_direction, kind is not None)

    def _on_task_kind(self, _index: int) -> None:
        if self._kind == "point":
            self._show_task_rows()
        self._commit_point()

    def _on_primitive_edited(self, prim) -> None:
        if self._loading or self._kind != "point":
            return
        self._fill_grasp(prim.kind, self.point_grasp.currentData())
        self._commit_point()

    def _task(self, old: Task | None) -> Task | None:
        kind = self.point_task_kind.currentData()
        if kind is None:
            return None
        # What the form does not show (the direction, a lever's pivot) is kept while the
        # kind stays: editing a lever's angle must not drop its pivot.
        same = old is not None and old.kind == kind
        direction = old.direction if same else None
        pivot = old.pivot if same else None
        angle = distance = None
        if kind == "turn":
            angle = self._read(self.point_task_angle, 1.0) or None
        else:
            distance = self._read(self.point_task_distance, 1000.0) or None
        return Task(kind, angle, distance, direction, pivot)

    def point_from_form(self) -> InteractionPoint:
        """The point the form describes; ValueError (the model's message) if refused."""
        old = self._layout.point(self._id)
        hand = self.point_hand.currentText()
        # A separate left-hand grasp only exists for two-handed points: leaving "both"
        # drops it (undo brings it back).
        left = old.left if hand == "both" else None
        return InteractionPoint(
            old.id, self.point_label.text(), self.point_primitive.primitive(),
            self.point_grasp.currentData(), hand, self.point_part.currentData(),
            self._task(old.task), left)

    def _commit_point(self, *_args) -> None:
        if self._loading or self._kind != "point":
            return
        try:
            new = self.point_from_form()
            if new.part is not None and new.part not in self._layout.part_ids:
                raise ValueError(f"part: no part with id {new.part!r}")
        except ValueError as exc:
            self._set_error(str(exc))
            return
        self._set_error("")
        self._fill_grasp(new.primitive.kind, new.grasp_mode)  # drop a refused mode's entry
        if new != self._layout.point(self._id):
            self.point_edited.emit(new)
