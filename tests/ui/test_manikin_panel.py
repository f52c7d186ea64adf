"""The manikin panel: list, add (preset, custom, duplicate), remove, edit, reach envelopes."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from gui_helpers import OPERATION_PANEL
from PySide6.QtCore import Qt
from PySide6.QtWidgets import (
    QCheckBox,
    QComboBox,
    QDialog,
    QDialogButtonBox,
    QDoubleSpinBox,
    QLabel,
    QListWidget,
    QPushButton,
    QToolButton,
)

from workbench.core import anthropometry as anthro
from workbench.core.scene import Layout, ManikinPlacement
from workbench.io.layout_file import load_layout
from workbench.ui.manikin_panel import (
    CustomManikinDialog,
    ManikinEditor,
    ManikinPanel,
    unique_manikin_id,
)


def type_into(qtbot, spin: QDoubleSpinBox, text: str) -> None:
    spin.setFocus()
    spin.selectAll()
    qtbot.keyClicks(spin, text)
    qtbot.keyClick(spin, Qt.Key.Key_Return)


@pytest.fixture
def layout():
    return load_layout(OPERATION_PANEL)


@pytest.fixture
def panel(layout, qtbot):
    p = ManikinPanel(layout)
    qtbot.addWidget(p)
    p.resize(420, 600)
    p.show()
    yield p
    p.close_model()


@pytest.fixture
def signals(panel):
    out = []
    for name in ("manikin_added", "manikin_edited", "manikin_remove_requested",
                 "manikin_selected", "envelope_toggled"):
        getattr(panel, name).connect(lambda *args, n=name: out.append((n, args)))
    return out


def child(panel, cls, name):
    found = panel.findChild(cls, name)
    assert found is not None, name
    return found


def click_row(qtbot, panel, manikin_id):
    view = child(panel, QListWidget, "manikin_list")
    row = panel.ids().index(manikin_id)
    rect = view.visualItemRect(view.item(row))
    qtbot.mouseClick(view.viewport(), Qt.MouseButton.LeftButton, pos=rect.center())


def test_lists_the_manikins(panel, layout, signals):
    view = child(panel, QListWidget, "manikin_list")
    assert panel.ids() == ["5F", "50M", "95M"]
    assert view.item(1).text() == "50M: 50M, standing"
    assert panel.selected_id() is None
    assert not child(panel, QPushButton, "manikin_remove").isEnabled()
    assert not child(panel, QComboBox, "manikin_posture").isEnabled()
    assert signals == []


def test_user_selection_shows_the_editor_and_emits(qtbot, panel, signals):
    click_row(qtbot, panel, "95M")
    assert panel.selected_id() == "95M"
    assert signals == [("manikin_selected", ("95M",))]
    assert child(panel, QLabel, "manikin_id").text() == "95M"
    assert "stature" in child(panel, QLabel, "manikin_anthropometry").text()
    assert child(panel, QDoubleSpinBox, "manikin_y").value() == pytest.approx(-400.0)
    # Selecting from code emits nothing.
    panel.select("5F")
    assert panel.selected_id() == "5F"
    assert child(panel, QLabel, "manikin_id").text() == "5F"
    panel.select(None)
    assert panel.selected_id() is None
    assert len(signals) == 1


def test_editing_position_heading_and_posture(qtbot, panel, layout, signals):
    panel.select("50M")
    type_into(qtbot, child(panel, QDoubleSpinBox, "manikin_x"), "250")
    type_into(qtbot, child(panel, QDoubleSpinBox, "manikin_heading"), "-30")
    child(panel, QComboBox, "manikin_posture").setCurrentText("seated")
    edited = [args[0] for name, args in signals if name == "manikin_edited"]
    assert len(edited) == 3
    assert edited[0].position == pytest.approx([0.25, -0.4, 0.0])
    assert edited[0].heading_deg == 0.0
    assert edited[1].heading_deg == pytest.approx(-30.0)
    assert edited[2].posture == "seated"
    assert all(m.id == "50M" and m.anthropometry == layout.manikin("50M").anthropometry
               for m in edited)


def test_outside_change_refreshes_without_emitting(panel, layout, signals):
    panel.select("50M")
    moved = dataclasses.replace(layout.manikin("50M"), position=(0.1, -0.5, 0.0),
                                heading_deg=45.0)
    layout.replace_manikin(moved)
    assert panel.selected_id() == "50M"
    assert child(panel, QDoubleSpinBox, "manikin_x").value() == pytest.approx(100.0)
    assert child(panel, QDoubleSpinBox, "manikin_heading").value() == pytest.approx(45.0)
    assert panel.editor.manikin() == moved
    assert signals == []


def test_add_preset_gets_a_unique_id_and_the_selected_placement(qtbot, panel, layout, signals):
    layout.replace_manikin(dataclasses.replace(layout.manikin("95M"), position=(0.2, -0.6, 0.0),
                                               heading_deg=10.0, posture="seated"))
    panel.select("95M")
    button = child(panel, QToolButton, "manikin_add_preset")
    actions = {a.objectName(): a for a in button.menu().actions()}
    assert set(actions) == {f"add_preset_{n}" for n in anthro.PRESET_NAMES}
    actions["add_preset_50M"].trigger()
    added = [args[0] for name, args in signals if name == "manikin_added"]
    assert len(added) == 1
    new = added[0]
    assert isinstance(new, ManikinPlacement)
    assert new.id == "50M_2"
    assert new.anthropometry == anthro.preset("50M")
    assert (new.posture, new.heading_deg) == ("seated", 10.0)
    assert new.position == pytest.approx([0.2, -0.6, 0.0])
    # The main window adds it: the list shows it and selects it.
    layout.add_manikin(new)
    assert panel.ids() == ["5F", "50M", "95M", "50M_2"]
    assert panel.selected_id() == "50M_2"
    assert signals[-1] == ("manikin_selected", ("50M_2",))
    actions["add_preset_95F"].trigger()
    assert signals[-1][1][0].id == "95F"


def test_add_to_an_empty_layout_stands_at_the_origin(qtbot):
    empty = Layout("empty")
    panel = ManikinPanel(empty)
    qtbot.addWidget(panel)
    got = []
    panel.manikin_added.connect(got.append)
    panel.add_preset("5F")
    assert got[0].id == "5F"
    assert got[0].posture == "standing" and got[0].heading_deg == 0.0
    assert np.array_equal(got[0].position, [0.0, 0.0, 0.0])
    panel.close_model()


def test_add_custom(qtbot, panel, monkeypatch, signals):
    def fake_exec(dialog):
        stature = dialog.findChild(QDoubleSpinBox, "custom_stature")
        type_into(qtbot, stature, "3000")  # out of range: refused, OK disabled
        ok = dialog.findChild(QDialogButtonBox, "custom_buttons").button(
            QDialogButtonBox.StandardButton.Ok)
        assert not ok.isEnabled()
        assert "stature" in dialog.findChild(QLabel, "custom_error").text()
        type_into(qtbot, stature, "1650")
        dialog.findChild(QComboBox, "custom_sex").setCurrentText("female")
        assert ok.isEnabled()
        return QDialog.DialogCode.Accepted

    monkeypatch.setattr(CustomManikinDialog, "exec", fake_exec)
    qtbot.mouseClick(child(panel, QPushButton, "manikin_add_custom"),
                     Qt.MouseButton.LeftButton)
    added = [args[0] for name, args in signals if name == "manikin_added"]
    assert len(added) == 1
    assert added[0].id == "custom_1650F"
    assert added[0].anthropometry.stature_m == pytest.approx(1.65)
    assert added[0].anthropometry.sex == "female"
    assert added[0].position == pytest.approx([0.0, -0.4, 0.0])  # like the first manikin


def test_custom_dialog_cancelled_adds_nothing(qtbot, panel, monkeypatch, signals):
    monkeypatch.setattr(CustomManikinDialog, "exec",
                        lambda dialog: QDialog.DialogCode.Rejected)
    qtbot.mouseClick(child(panel, QPushButton, "manikin_add_custom"),
                     Qt.MouseButton.LeftButton)
    assert signals == []


def test_duplicate_and_remove(qtbot, panel, signals):
    panel.select("5F")
    qtbot.mouseClick(child(panel, QPushButton, "manikin_duplicate"), Qt.MouseButton.LeftButton)
    qtbot.mouseClick(child(panel, QPushButton, "manikin_remove"), Qt.MouseButton.LeftButton)
    assert signals[0][0] == "manikin_added" and signals[0][1][0].id == "5F_2"
    assert signals[1] == ("manikin_remove_requested", ("5F",))


def test_removal_clears_the_selection(panel, layout, signals):
    panel.select("95M")
    layout.remove_manikin("95M")
    assert panel.ids() == ["5F", "50M"]
    assert panel.selected_id() is None
    assert child(panel, QLabel, "manikin_id").text() == ""
    assert signals == []


def test_reach_envelope_per_manikin_and_side(qtbot, panel, signals):
    check = child(panel, QCheckBox, "manikin_envelope")
    side = child(panel, QComboBox, "manikin_envelope_side")
    assert not check.isEnabled()
    panel.select("5F")
    check.setChecked(True)
    side.setCurrentText("left")
    assert not check.isChecked()  # the left arm's envelope is still off
    check.setChecked(True)
    panel.select("50M")
    assert not check.isChecked()
    panel.select("5F")
    assert check.isChecked()
    check.setChecked(False)
    assert [args for name, args in signals if name == "envelope_toggled"] == [
        ("5F", "right", True), ("5F", "left", True), ("5F", "left", False)]
    assert panel.envelope_visible("5F", "right")
    panel.set_envelope_visible("50M", "left", True)
    panel.select("50M")
    assert check.isChecked()
    assert len([s for s in signals if s[0] == "envelope_toggled"]) == 3


def test_set_layout_and_close_model(panel, layout, signals):
    other = Layout("other", manikins=[ManikinPlacement("X", anthro.preset("5M"))])
    panel.set_layout(other)
    assert panel.ids() == ["X"]
    layout.remove_manikin("5F")
    assert panel.ids() == ["X"]
    panel.close_model()
    other.remove_manikin("X")
    assert panel.ids() == ["X"]
    assert signals == []


def test_editor_on_its_own(qtbot):
    editor = ManikinEditor()
    qtbot.addWidget(editor)
    with pytest.raises(ValueError):
        editor.manikin()
    m = ManikinPlacement("A", anthro.preset("50F"), "seated", (0.0123456, 0.5, 0.4), 12.345678)
    editor.set_manikin(m)
    assert editor.manikin() == m  # exact, though the fields show rounded values


def test_unique_ids():
    assert unique_manikin_id("50M", ["5F"]) == "50M"
    assert unique_manikin_id("50M", ["50M", "50M_2"]) == "50M_3"
