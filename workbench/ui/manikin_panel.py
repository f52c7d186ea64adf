"""The manikins of a layout: a list to add, remove and pick them, and the editor of one.

Like every view of the model (``docs/architecture.md``) the panel never edits the layout: it
emits :attr:`ManikinPanel.manikin_added` with a new placement, :attr:`manikin_edited` with
a changed one and :attr:`manikin_remove_requested` with an id, and the main window turns
them into undoable commands. It follows ``layout.events`` to show what the layout holds
(after an undo as after an edit).

:class:`ManikinEditor` is the form of one placement; the properties panel shows the same
class when a manikin is selected in the scene tree.
"""

from __future__ import annotations

import dataclasses
import re

import numpy as np
from PySide6.QtCore import Qt, Signal
from PySide6.QtWidgets import (
    QCheckBox,
    QComboBox,
    QDialog,
    QDialogButtonBox,
    QDoubleSpinBox,
    QFormLayout,
    QGridLayout,
    QHBoxLayout,
    QLabel,
    QLineEdit,
    QListWidget,
    QListWidgetItem,
    QMenu,
    QPushButton,
    QSizePolicy,
    QToolButton,
    QVBoxLayout,
    QWidget,
)

from workbench.core import anthropometry as anthro
from workbench.core.edits import unique_id
from workbench.core.scene import SIDES, Layout, ManikinPlacement, connect_all, disconnect_all
from workbench.io.layout_schema import POSITION_LIMIT_MM
from workbench.ui.primitive_editor import ERROR_STYLE, ExactValues, VectorRow, make_spin

__all__ = ["CustomManikinDialog", "ManikinEditor", "ManikinPanel", "unique_manikin_id"]

_ROLE = Qt.ItemDataRole.UserRole


def unique_manikin_id(base: str, taken) -> str:
    """``base`` if it is free, else ``base_2``, ``base_3``... (``core.edits.unique_id``)."""
    return unique_id(base, taken, fallback="manikin")


def describe_anthropometry(a: anthro.Anthropometry) -> str:
    """One line for people: name, sex and stature in millimetres."""
    return f"{a.name}, {a.sex}, stature {a.stature_m * 1000.0:.0f} mm"


class ManikinEditor(QWidget):
    """The form of one manikin placement: posture, position (mm) and heading (deg).

    The anthropometry is shown, not edited: a different body is a different manikin (add
    one). The editor does not follow the layout itself; its owner calls
    :meth:`set_manikin` when the model changes.

    Signals
    -------
    manikin_edited(object)
        A new :class:`ManikinPlacement` with the same id, when the user has finished an edit
        that changed it; never for :meth:`set_manikin` or invalid input.

    Notes
    -----
    Child object names: ``manikin_id`` and ``manikin_anthropometry`` (QLabel),
    ``manikin_posture`` (QComboBox), ``manikin_x``, ``manikin_y``, ``manikin_z`` (mm) and
    ``manikin_heading`` (deg) (QDoubleSpinBox), ``manikin_error`` (QLabel).
    """

    manikin_edited = Signal(object)

    def __init__(self, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self._current: ManikinPlacement | None = None
        self._exact = ExactValues()
        self._loading = False
        form = QFormLayout(self)
        form.setContentsMargins(0, 0, 0, 0)
        self.id_label = QLabel()
        self.id_label.setObjectName("manikin_id")
        self.id_label.setTextInteractionFlags(Qt.TextInteractionFlag.TextSelectableByMouse)
        self.anthropometry_label = QLabel()
        self.anthropometry_label.setObjectName("manikin_anthropometry")
        self.anthropometry_label.setWordWrap(True)
        self.posture_combo = QComboBox()
        self.posture_combo.setObjectName("manikin_posture")
        self.posture_combo.addItems(list(anthro.POSTURES))
        row = VectorRow("manikin", -POSITION_LIMIT_MM, POSITION_LIMIT_MM, 1, 1.0)
        self.position_spins = row.spins
        self.heading_spin = make_spin(-3600.0, 3600.0, 2, 5.0, " deg", "manikin_heading")
        self.heading_spin.setToolTip("Rotation about +z, counter-clockwise seen from above; "
                                     "0 faces +y (the product)")
        self.error_label = QLabel()
        self.error_label.setObjectName("manikin_error")
        self.error_label.setStyleSheet(ERROR_STYLE)
        self.error_label.setWordWrap(True)
        self.error_label.hide()
        form.addRow("Id:", self.id_label)
        form.addRow("Body:", self.anthropometry_label)
        form.addRow("Posture:", self.posture_combo)
        form.addRow("Position (mm):", row)
        form.addRow("Heading:", self.heading_spin)
        form.addRow(self.error_label)
        self.posture_combo.currentIndexChanged.connect(self._on_committed)
        for spin in (*self.position_spins, self.heading_spin):
            spin.valueChanged.connect(self._on_committed)
        self.set_manikin(None)

    def set_manikin(self, manikin: ManikinPlacement | None) -> None:
        """Show a placement (None: an empty, disabled form); emits nothing."""
        self._loading = True
        try:
            self._current = manikin
            self._exact.clear()
            self._set_error("")
            for w in (self.posture_combo, *self.position_spins, self.heading_spin):
                w.setEnabled(manikin is not None)
            if manikin is None:
                self.id_label.setText("")
                self.anthropometry_label.setText("")
                return
            self.id_label.setText(manikin.id)
            self.anthropometry_label.setText(describe_anthropometry(manikin.anthropometry))
            self.posture_combo.setCurrentIndex(anthro.POSTURES.index(manikin.posture))
            for spin, value in zip(self.position_spins, manikin.position, strict=True):
                self._load(spin, float(value), 1000.0)
            self._load(self.heading_spin, manikin.heading_deg, 1.0)
        finally:
            self._loading = False

    def current(self) -> ManikinPlacement | None:
        """The placement last shown (or emitted)."""
        return self._current

    def _load(self, spin: QDoubleSpinBox, exact: float, scale: float) -> None:
        self._exact.load(spin, exact, scale)

    def _read(self, spin: QDoubleSpinBox, scale: float) -> float:
        return self._exact.read(spin, scale)

    def _set_error(self, message: str) -> None:
        self.error_label.setText(message)
        self.error_label.setVisible(bool(message))

    def error(self) -> str:
        """The message shown for invalid input ("" when valid)."""
        return self.error_label.text() if not self.error_label.isHidden() else ""

    def manikin(self) -> ManikinPlacement:
        """The placement the form describes (metres, degrees); ValueError if invalid."""
        if self._current is None:
            raise ValueError("manikin: none shown")
        position = np.array([self._read(s, 1000.0) for s in self.position_spins])
        return dataclasses.replace(
            self._current, posture=self.posture_combo.currentText(), position=position,
            heading_deg=self._read(self.heading_spin, 1.0))

    def _on_committed(self, *_args) -> None:
        if self._loading or self._current is None:
            return
        try:
            new = self.manikin()
        except ValueError as exc:
            self._set_error(str(exc))
            return
        self._set_error("")
        if new != self._current:
            self.set_manikin(new)
            self.manikin_edited.emit(new)


class CustomManikinDialog(QDialog):
    """Asks for a stature (mm) and a sex, and makes the manikin with ``anthropometry.custom``.

    OK stays disabled while the values are refused (a stature outside the range the scaling
    is valid for), with the reason shown in red.

    Notes
    -----
    Child object names: ``custom_stature`` (QDoubleSpinBox, mm), ``custom_sex`` (QComboBox),
    ``custom_name`` (QLineEdit, optional label), ``custom_error`` (QLabel),
    ``custom_buttons`` (QDialogButtonBox).
    """

    def __init__(self, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.setWindowTitle("Add a custom manikin")
        form = QFormLayout(self)
        self.stature_spin = make_spin(0.0, 5000.0, 0, 5.0, " mm", "custom_stature")
        self.stature_spin.setKeyboardTracking(True)  # validate while typing: OK follows
        self.stature_spin.setValue(1750.0)
        self.sex_combo = QComboBox()
        self.sex_combo.setObjectName("custom_sex")
        self.sex_combo.addItems(list(anthro.SEXES))
        self.sex_combo.setCurrentText("male")
        self.name_edit = QLineEdit()
        self.name_edit.setObjectName("custom_name")
        self.name_edit.setPlaceholderText("default: custom <stature> mm <sex>")
        self.error_label = QLabel()
        self.error_label.setObjectName("custom_error")
        self.error_label.setStyleSheet(ERROR_STYLE)
        self.error_label.setWordWrap(True)
        self.buttons = QDialogButtonBox(
            QDialogButtonBox.StandardButton.Ok | QDialogButtonBox.StandardButton.Cancel)
        self.buttons.setObjectName("custom_buttons")
        self.buttons.accepted.connect(self.accept)
        self.buttons.rejected.connect(self.reject)
        low, high = anthro.STATURE_RANGE_M
        form.addRow(QLabel(f"Body dimensions are scaled from the stature by ANSUR II's "
                           f"mean ratios ({low * 1000:.0f}-{high * 1000:.0f} mm)."))
        form.addRow("Stature:", self.stature_spin)
        form.addRow("Sex:", self.sex_combo)
        form.addRow("Name:", self.name_edit)
        form.addRow(self.error_label)
        form.addRow(self.buttons)
        self.stature_spin.valueChanged.connect(self._validate)
        self.sex_combo.currentIndexChanged.connect(self._validate)
        self.name_edit.textChanged.connect(self._validate)
        self._validate()

    def anthropometry(self) -> anthro.Anthropometry:
        """The manikin the values describe; ValueError with the reason if refused."""
        name = self.name_edit.text().strip() or None
        return anthro.custom(self.stature_spin.value() / 1000.0, self.sex_combo.currentText(),
                             name)

    def _validate(self, *_args) -> None:
        try:
            self.anthropometry()
        except ValueError as exc:
            message = str(exc)
        else:
            message = ""
        self.error_label.setText(message)
        self.error_label.setVisible(bool(message))
        self.buttons.button(QDialogButtonBox.StandardButton.Ok).setEnabled(not message)


def _id_base(a: anthro.Anthropometry) -> str:
    """A short id for a new manikin: the preset name, or ``custom_1755M`` for a custom one."""
    if a.name in anthro.PRESET_NAMES:
        return a.name
    if a.name.startswith("custom "):
        return f"custom_{a.stature_m * 1000.0:.0f}{a.sex[0].upper()}"
    cleaned = re.sub(r"[^0-9A-Za-z]+", "_", a.name).strip("_")
    return cleaned or "manikin"


class ManikinPanel(QWidget):
    """The layout's manikins, the buttons to add and remove them, and the selected one's form.

    Parameters
    ----------
    layout : Layout, optional
        Shown at once; :meth:`set_layout` shows another one.
    parent : QWidget, optional

    Signals
    -------
    manikin_added(object)
        A new :class:`ManikinPlacement` with a unique id, placed like the selected manikin
        (or the first one, or standing at the origin facing +y).
    manikin_edited(object)
        A changed placement, same id (from the editor).
    manikin_remove_requested(str)
        The id of the manikin the user wants removed.
    manikin_selected(str)
        The user picked a manikin in the list (not emitted by :meth:`select`).
    envelope_toggled(str, str, bool)
        ``(manikin id, side, visible)``: the user wants that arm's reach envelope shown.

    Notes
    -----
    Child object names: ``manikin_list`` (QListWidget), ``manikin_add_preset`` (QToolButton
    with a menu whose actions are named ``add_preset_<name>``), ``manikin_add_custom``,
    ``manikin_duplicate``, ``manikin_remove`` (QPushButton), ``manikin_editor``
    (:class:`ManikinEditor`), ``manikin_envelope`` (QCheckBox), ``manikin_envelope_side``
    (QComboBox).
    """

    manikin_added = Signal(object)
    manikin_edited = Signal(object)
    manikin_remove_requested = Signal(str)
    manikin_selected = Signal(str)
    envelope_toggled = Signal(str, str, bool)

    def __init__(self, layout: Layout | None = None, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self._layout: Layout | None = None
        self._connections: list[tuple] = []
        self._emitting = True
        self._pending_select: str | None = None
        #: (manikin id, side) whose envelope the user asked to see
        self._envelopes: set[tuple[str, str]] = set()

        outer = QVBoxLayout(self)
        self.list = QListWidget()
        self.list.setObjectName("manikin_list")
        outer.addWidget(self.list, 1)
        buttons = QGridLayout()
        self.add_preset_button = QToolButton()
        self.add_preset_button.setObjectName("manikin_add_preset")
        self.add_preset_button.setText("Add preset...")
        self.add_preset_button.setPopupMode(QToolButton.ToolButtonPopupMode.InstantPopup)
        menu = QMenu(self.add_preset_button)
        self.preset_actions = {}
        for name in anthro.PRESET_NAMES:
            a = anthro.preset(name)
            action = menu.addAction(f"{name} ({a.sex}, {a.stature_m * 1000.0:.0f} mm)")
            action.setObjectName(f"add_preset_{name}")
            action.triggered.connect(lambda _checked=False, n=name: self.add_preset(n))
            self.preset_actions[name] = action
        self.add_preset_button.setMenu(menu)
        self.add_custom_button = QPushButton("Add custom...")
        self.add_custom_button.setObjectName("manikin_add_custom")
        self.duplicate_button = QPushButton("Duplicate")
        self.duplicate_button.setObjectName("manikin_duplicate")
        self.remove_button = QPushButton("Remove")
        self.remove_button.setObjectName("manikin_remove")
        # two rows of two: the panel shares a narrow dock with the scene tree
        for i, b in enumerate((self.add_preset_button, self.add_custom_button,
                               self.duplicate_button, self.remove_button)):
            b.setSizePolicy(QSizePolicy.Policy.Expanding, QSizePolicy.Policy.Fixed)
            buttons.addWidget(b, i // 2, i % 2)
        outer.addLayout(buttons)
        self.editor = ManikinEditor()
        self.editor.setObjectName("manikin_editor")
        outer.addWidget(self.editor)
        envelope = QHBoxLayout()
        self.envelope_check = QCheckBox("Reach envelope")
        self.envelope_check.setObjectName("manikin_envelope")
        self.envelope_side = QComboBox()
        self.envelope_side.setObjectName("manikin_envelope_side")
        self.envelope_side.addItems(list(SIDES))
        envelope.addWidget(self.envelope_check)
        envelope.addWidget(self.envelope_side)
        envelope.addStretch(1)
        outer.addLayout(envelope)

        self.list.itemSelectionChanged.connect(self._on_selection)
        self.add_custom_button.clicked.connect(self._on_add_custom)
        self.duplicate_button.clicked.connect(self._on_duplicate)
        self.remove_button.clicked.connect(self._on_remove)
        self.editor.manikin_edited.connect(self.manikin_edited)
        self.envelope_check.toggled.connect(self._on_envelope_toggled)
        self.envelope_side.currentIndexChanged.connect(self._show_envelope_state)
        if layout is not None:
            self.set_layout(layout)
        else:
            self._update_enabled()

    # -- the model ------------------------------------------------------------------------
    @property
    def layout_model(self) -> Layout | None:
        """The layout shown (``layout`` is QWidget's own method)."""
        return self._layout

    def set_layout(self, layout: Layout | None) -> None:
        """Show another layout (the old one is no longer followed); selects nothing."""
        self._disconnect()
        self._layout = layout
        self._envelopes.clear()
        self._pending_select = None
        if layout is not None:
            ev = layout.events
            self._connections += connect_all(((ev.manikin_added, self._on_added),
                                              (ev.manikin_removed, self._on_removed),
                                              (ev.manikin_changed, self._on_changed)))
        self._rebuild(keep=None)

    def close_model(self) -> None:
        """Stop following the layout (the window is closing)."""
        self._disconnect()

    def _disconnect(self) -> None:
        disconnect_all(self._connections)

    def _on_added(self, manikin_id: str) -> None:
        keep = self.selected_id()
        if manikin_id == self._pending_select:
            self._pending_select = None
            self._rebuild(keep=manikin_id)
            self.manikin_selected.emit(manikin_id)  # the user's add: follow it
        else:
            self._rebuild(keep=keep)

    def _on_removed(self, manikin_id: str) -> None:
        self._envelopes = {e for e in self._envelopes if e[0] != manikin_id}
        keep = self.selected_id()
        self._rebuild(keep=None if keep == manikin_id else keep)

    def _on_changed(self, manikin_id: str) -> None:
        self._rebuild(keep=self.selected_id())

    # -- building -------------------------------------------------------------------------
    def _rebuild(self, keep: str | None) -> None:
        self._emitting = False
        try:
            self.list.clear()
            for m in (self._layout.manikins if self._layout is not None else ()):
                item = QListWidgetItem(f"{m.id}: {m.anthropometry.name}, {m.posture}")
                item.setData(_ROLE, m.id)
                item.setToolTip(describe_anthropometry(m.anthropometry))
                self.list.addItem(item)
                if m.id == keep:
                    item.setSelected(True)
                    self.list.setCurrentItem(item)
        finally:
            self._emitting = True
        self._show_selected()

    def _show_selected(self) -> None:
        sel = self.selected_id()
        self.editor.set_manikin(None if sel is None else self._layout.manikin(sel))
        self._show_envelope_state()
        self._update_enabled()

    def _update_enabled(self) -> None:
        has_layout = self._layout is not None
        has_sel = self.selected_id() is not None
        self.add_preset_button.setEnabled(has_layout)
        self.add_custom_button.setEnabled(has_layout)
        self.duplicate_button.setEnabled(has_sel)
        self.remove_button.setEnabled(has_sel)
        self.envelope_check.setEnabled(has_sel)
        self.envelope_side.setEnabled(has_sel)

    def ids(self) -> list[str]:
        """The ids listed, in order."""
        return [self.list.item(i).data(_ROLE) for i in range(self.list.count())]

    # -- selection ------------------------------------------------------------------------
    def selected_id(self) -> str | None:
        """The id of the manikin selected in the list, or None."""
        items = self.list.selectedItems()
        return items[0].data(_ROLE) if items else None

    def select(self, manikin_id: str | None) -> None:
        """Select from code (another view's selection); emits nothing."""
        self._emitting = False
        try:
            self.list.clearSelection()
            for i in range(self.list.count()):
                item = self.list.item(i)
                if item.data(_ROLE) == manikin_id:
                    item.setSelected(True)
                    self.list.setCurrentItem(item)
                    self.list.scrollToItem(item)
        finally:
            self._emitting = True
        self._show_selected()

    def _on_selection(self) -> None:
        if not self._emitting:
            return
        self._show_selected()
        sel = self.selected_id()
        if sel is not None:
            self.manikin_selected.emit(sel)

    # -- adding and removing --------------------------------------------------------------
    def _template(self) -> ManikinPlacement | None:
        if self._layout is None or not self._layout.manikins:
            return None
        sel = self.selected_id()
        return self._layout.manikin(sel) if sel is not None else self._layout.manikins[0]

    def new_placement(self, anthropometry: anthro.Anthropometry) -> ManikinPlacement:
        """A placement of ``anthropometry`` with a unique id, placed like :meth:`_template`."""
        if self._layout is None:
            raise ValueError("layout: none shown")
        new_id = unique_manikin_id(_id_base(anthropometry), self._layout.manikin_ids)
        like = self._template()
        if like is None:
            return ManikinPlacement(new_id, anthropometry)
        return ManikinPlacement(new_id, anthropometry, like.posture, like.position,
                                like.heading_deg)

    def _emit_added(self, anthropometry: anthro.Anthropometry) -> None:
        placement = self.new_placement(anthropometry)
        self._pending_select = placement.id
        self.manikin_added.emit(placement)

    def add_preset(self, name: str) -> None:
        """What the "Add preset" menu does: emit a new manikin of that preset."""
        if self._layout is not None:
            self._emit_added(anthro.preset(name))

    def _on_add_custom(self) -> None:
        dialog = CustomManikinDialog(self)
        try:
            if dialog.exec() == QDialog.DialogCode.Accepted:
                self._emit_added(dialog.anthropometry())
        finally:
            dialog.deleteLater()

    def _on_duplicate(self) -> None:
        sel = self.selected_id()
        if sel is None or self._layout is None:
            return
        old = self._layout.manikin(sel)
        new_id = unique_manikin_id(old.id, self._layout.manikin_ids)
        placement = dataclasses.replace(old, id=new_id)
        self._pending_select = new_id
        self.manikin_added.emit(placement)

    def _on_remove(self) -> None:
        sel = self.selected_id()
        if sel is not None:
            self.manikin_remove_requested.emit(sel)

    # -- reach envelopes ------------------------------------------------------------------
    def envelope_visible(self, manikin_id: str, side: str) -> bool:
        """Whether the panel shows that envelope as switched on."""
        return (manikin_id, side) in self._envelopes

    def set_envelope_visible(self, manikin_id: str, side: str, visible: bool) -> None:
        """Record from code that an envelope is shown or hidden; emits nothing."""
        if visible:
            self._envelopes.add((manikin_id, side))
        else:
            self._envelopes.discard((manikin_id, side))
        self._show_envelope_state()

    def _show_envelope_state(self, *_args) -> None:
        sel = self.selected_id()
        blocker = self.envelope_check.blockSignals(True)
        try:
            self.envelope_check.setChecked(
                sel is not None and (sel, self.envelope_side.currentText()) in self._envelopes)
        finally:
            self.envelope_check.blockSignals(blocker)

    def _on_envelope_toggled(self, checked: bool) -> None:
        sel = self.selected_id()
        if sel is None:
            return
        side = self.envelope_side.currentText()
        if checked:
            self._envelopes.add((sel, side))
        else:
            self._envelopes.discard((sel, side))
        self.envelope_toggled.emit(sel, side, bool(checked))
