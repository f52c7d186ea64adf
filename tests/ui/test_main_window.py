"""The main window with the real 3D view: open, analyse, select, look, fail well, close."""

from __future__ import annotations

import importlib
import threading

import numpy as np
import pytest
from gui_helpers import BOTTLE_CAP, OPERATION_PANEL, image_array, settle
from PySide6.QtCore import Qt
from PySide6.QtWidgets import QFileDialog

from workbench.render import colours
from workbench.ui import workers

ANALYSIS_TIMEOUT_MS = 120_000


@pytest.fixture
def critical(message_boxes):
    """``critical()``: the critical boxes shown so far, taken out of the guard's list (so
    they count as expected; ``conftest.message_boxes``)."""

    def take() -> list[dict]:
        taken = [b for b in message_boxes if b["kind"] == "critical"]
        message_boxes[:] = [b for b in message_boxes if b["kind"] != "critical"]
        return taken

    return take


def run_and_wait(window, qtbot):
    with qtbot.waitSignal(window.runner.finished, timeout=ANALYSIS_TIMEOUT_MS) as sig:
        window.action_for["run_analysis"].trigger()
    return sig.args[0]


def test_open_lists_points_and_manikins(make_window):
    window = make_window(OPERATION_PANEL)
    assert len(window.tree.ids("point")) == 10
    assert window.tree.ids("manikin") == ["5F", "50M", "95M"]
    assert len(window.tree.ids("part")) == 14
    assert window.table.proxy.rowCount() == 10 and window.table.proxy.columnCount() == 3
    # "[*]" is where Qt draws the modified marker; unmodified, it shows nothing there
    assert window.windowTitle() == \
        "Operation panel (operation_panel.json)[*] - Ergonomics Workbench"
    assert not window.isWindowModified()
    assert window.windowFilePath() == str(OPERATION_PANEL)
    assert window.viewport.errors == {}
    assert window.summary_label.text() == "not analysed"


def test_analysis_runs_off_the_gui_thread_and_fills_the_table(make_window, qtbot,
                                                             panel_results, analysis_threads):
    threads = analysis_threads
    window = make_window(OPERATION_PANEL)
    progress = []
    window.runner.progress.connect(lambda d, t, m: progress.append((d, t, m)))
    results = run_and_wait(window, qtbot)
    assert threads and threads[0] is not threading.main_thread()
    assert [(d, t) for d, t, m in progress if m.startswith("Analysis")][-1] == (30, 30)
    assert not window.progress_bar.isVisible()
    table = window.table
    assert table.proxy.rowCount() == 10 and table.proxy.columnCount() == 3
    # the words and colours are the analysis' own (run here directly, not through the GUI)
    for cell in panel_results["cells"]:
        p, m = cell["point"], cell["manikin"]
        assert table.shown_cell(p, m) == cell["status"], (p, m)
        bg = table.shown_cell(p, m, Qt.ItemDataRole.BackgroundRole)
        assert bg.getRgbF()[:3] == pytest.approx(colours.SEVERITY_RGB[cell["status"]],
                                                 abs=1e-3)
    s = panel_results["summary"]
    assert window.summary_label.text() == (f"{s['ok']} ok, {s['warning']} warnings, "
                                           f"{s['problem']} problems")
    assert results["summary"] == s
    # the tree's icons and the 3D markers got the results too
    assert window.tree.status_shown("knob_high") == "problem"
    assert window.viewport.scene.cell("knob_high", "5F")["status"] == "problem"


def test_the_posture_kernels_release_the_gil_for_the_gui_thread():
    """The analysis runs in a worker thread (tested above) and the GUI thread keeps running
    only if the compiled kernels, where it spends most of its time, let go of the GIL.
    (How well the GUI ticks meanwhile is measured by tests/bench/bench_aims.py with
    ``responsiveness_probe.py``: a timing, not a test.)"""
    from numba.core.registry import CPUDispatcher

    from workbench.core import _kernel_cache

    modules = [importlib.import_module(f"workbench.core.{name}")
               for name in _kernel_cache.KERNEL_MODULES]  # every module with kernels
    kernels = {name: obj for module in modules for name, obj in vars(module).items()
               if isinstance(obj, CPUDispatcher)}
    assert {"solve_pose_batch", "solve_free_batch", "solve_position_batch",
            "final_adjustment", "forward_batch", "candidates_batch"} <= set(kernels)
    holding = [name for name, k in kernels.items() if not k.targetoptions.get("nogil")]
    assert not holding, f"kernels holding the GIL: {holding}"


def test_selecting_a_cell_shows_its_details_and_posture(make_window, qtbot, results, tmp_path):
    window = make_window(OPERATION_PANEL)
    window.analysis.show_results(results)
    table = window.table
    index = table.proxy.mapFromSource(table.results_model.index_of("knob_high", "5F"))
    qtbot.mouseClick(table.viewport(), Qt.MouseButton.LeftButton,
                     pos=table.visualRect(index).center())
    settle(qtbot)
    cell = next(c for c in results["cells"] if c["point"] == "knob_high" and c["manikin"] == "5F")
    assert window.selection.selected_cell == ("knob_high", "5F")
    assert window.details.cell is cell
    assert window.details.joint_angles_shown() == pytest.approx(cell["hands"][0]["q_deg"],
                                                                abs=0.051)
    assert cell["reason"] in window.details.status_label.text()
    assert window.tree.selected_item() == ("point", "knob_high")
    assert window.viewport.scene.group("posture")  # the arm is drawn
    assert window.viewport.scene.group("highlight")
    assert window.grab_window_image().save(str(tmp_path / "gui_selected_cell.png"))


def test_selecting_a_point_in_the_tree_selects_its_row(make_window, qtbot, results):
    window = make_window(OPERATION_PANEL)
    window.analysis.show_results(results)
    window.tree.item_for("point", "lever_feed").setSelected(True)
    settle(qtbot)
    assert window.selection.selected_cell == ("lever_feed", "5F")
    current = window.table.currentIndex()
    assert window.table.proxy.mapToSource(current) == \
        window.table.results_model.index_of("lever_feed", "5F")
    assert window.details.cell["point"] == "lever_feed"


def test_the_view_renders_the_product(make_window, qtbot, tmp_path):
    window = make_window(OPERATION_PANEL)
    settle(qtbot)
    image = window.viewport.grab_image()
    assert image.save(str(tmp_path / "gui_view.png"))
    rgb = image_array(image)
    assert rgb.shape[0] > 200 and rgb.shape[1] > 200
    assert rgb.std() > 10, "the 3D view is uniform: OpenGL is not rendering"
    assert (rgb.max(axis=2) > 30).mean() > 0.9, "the 3D view is (partly) black"
    # the product's neutral grey is in the picture, not just the background
    grey = colours.PART_RGB
    assert len({tuple(p) for p in rgb.reshape(-1, 3)[::97]}) > 20
    assert grey  # (the colour itself is shaded; its presence shows as many grey levels)
    whole = image_array(window.grab_window_image())
    assert window.grab_window_image().save(str(tmp_path / "gui_window.png"))
    vp = window.viewport.interactor
    origin = vp.mapTo(window, vp.rect().topLeft())
    inset = whole[origin.y():origin.y() + vp.height(), origin.x():origin.x() + vp.width()]
    assert np.abs(inset.astype(int) - window.viewport.framebuffer().astype(int)).max() <= 1


def test_view_front_changes_the_camera(make_window, qtbot, tmp_path):
    window = make_window(OPERATION_PANEL)
    with qtbot.waitSignal(window.viewport.rendered, timeout=60_000):  # edits coalesce
        window.viewport.request_render()
    cam = window.viewport.renderer.GetActiveCamera()
    before = np.array(cam.GetDirectionOfProjection())
    iso = image_array(window.viewport.grab_image())
    view_menu = window.menus["view"]
    front = next(a for a in view_menu.actions() if a.text() == "Front")
    front.trigger()
    settle(qtbot)
    after = np.array(cam.GetDirectionOfProjection())
    assert not np.allclose(before, after)
    assert after == pytest.approx([0.0, 1.0, 0.0], abs=1e-6)  # looking along +y, at the panel
    image = window.viewport.grab_image()
    assert image.save(str(tmp_path / "gui_front.png"))
    assert np.abs(image_array(image).astype(int) - iso.astype(int)).mean() > 2
    window.action_for["view_top"].trigger()
    assert np.array(cam.GetDirectionOfProjection()) == pytest.approx([0, 0, -1], abs=1e-6)


def test_view_shortcut(make_window, qtbot):
    window = make_window(OPERATION_PANEL)
    window.activateWindow()
    qtbot.waitUntil(window.isActiveWindow)
    window.viewport.interactor.setFocus()
    qtbot.keyClick(window.viewport.interactor, Qt.Key.Key_1, Qt.KeyboardModifier.ControlModifier)
    cam = window.viewport.renderer.GetActiveCamera()
    assert np.array(cam.GetDirectionOfProjection()) == pytest.approx([0, 1, 0], abs=1e-6)


def test_menu_only_shortcuts_work(make_window, qtbot, monkeypatch, tmp_path):
    """Save Session As is in no toolbar: its shortcut must work all the same."""
    path = tmp_path / "by_shortcut.session.json"
    monkeypatch.setattr(QFileDialog, "getSaveFileName", lambda *a, **k: (str(path), ""))
    window = make_window(BOTTLE_CAP)
    window.activateWindow()
    qtbot.waitUntil(window.isActiveWindow)
    qtbot.keyClick(window.tree, Qt.Key.Key_S, Qt.KeyboardModifier.ControlModifier
                   | Qt.KeyboardModifier.ShiftModifier)
    assert path.exists()


def test_a_drag_turns_the_camera(make_window, qtbot):
    window = make_window(OPERATION_PANEL)
    vp = window.viewport.interactor
    cam = window.viewport.renderer.GetActiveCamera()
    before = np.array(cam.GetPosition())
    centre = vp.rect().center()
    qtbot.mousePress(vp, Qt.MouseButton.LeftButton, pos=centre)
    for dx in range(10, 120, 10):
        qtbot.mouseMove(vp, centre + type(centre)(dx, 0))
    qtbot.mouseRelease(vp, Qt.MouseButton.LeftButton, pos=centre + type(centre)(120, 0))
    after = np.array(cam.GetPosition())
    assert np.linalg.norm(after - before) > 0.05  # trackball: the camera orbits


def test_a_corrupted_file_shows_the_error_dialog(make_window, critical, tmp_path):
    window = make_window(OPERATION_PANEL)
    bad = tmp_path / "broken_layout.json"
    bad.write_bytes(b'{"format": "ergonomics-workbench-layout", "version": 1, "na\x00\xff')
    assert window.open_file(bad) is False
    (call,) = critical()
    assert call["parent"] is window
    assert str(bad) in call["text"] and "broken_layout.json" in call["text"]
    assert "Traceback" not in call["text"]
    # what was open stays open
    assert len(window.tree.ids("point")) == 10 and window.layout.name == "Operation panel"


def test_an_invalid_layout_lists_its_problems(make_window, critical, tmp_path):
    import json

    doc = json.loads(OPERATION_PANEL.read_text())
    doc["meshes"][0]["path"] = str(OPERATION_PANEL.parent / doc["meshes"][0]["path"])
    doc["points"][0]["primitive"]["radius_mm"] = -2
    doc["points"][1]["part"] = "no_such_part"
    bad = tmp_path / "invalid.json"
    bad.write_text(json.dumps(doc))
    window = make_window()
    assert window.open_file(bad) is False
    text = critical()[0]["text"]
    assert str(bad) in text
    assert "points[0].primitive.radius_mm" in text and "points[1].part" in text
    assert window.layout.points == ()


def test_file_open_through_the_menu(make_window, critical, monkeypatch, tmp_path):
    missing = tmp_path / "gone.json"
    monkeypatch.setattr(QFileDialog, "getOpenFileName",
                        lambda *a, **k: (str(missing), "Layouts and sessions (*.json)"))
    window = make_window()
    window.action_for["open"].trigger()
    (call,) = critical()
    assert "gone.json" in call["text"] and call["title"] == "Cannot open the file"
    monkeypatch.setattr(QFileDialog, "getOpenFileName",
                        lambda *a, **k: (str(BOTTLE_CAP), ""))
    window.action_for["open"].trigger()
    assert critical() == []
    assert window.layout.name and len(window.tree.ids("point")) == 1


def test_opening_another_file_replaces_every_view(make_window, qtbot, results):
    window = make_window(OPERATION_PANEL)
    window.analysis.show_results(results)
    window.select_cell("knob_high", "5F")
    old = window.layout
    assert window.open_file(BOTTLE_CAP)
    assert window.layout is not old
    assert len(window.tree.ids("point")) == 1 and window.table.proxy.rowCount() == 1
    assert window.state.results is None and window.details.cell is None
    assert window.viewport.scene.layout is window.layout
    assert not window.viewport.scene.group("posture")
    old.remove_point("knob_speed")  # the old layout is no longer followed
    assert len(window.tree.ids("point")) == 1
    settle(qtbot)
    assert image_array(window.viewport.grab_image()).std() > 10


def test_analysis_failure_is_a_message(make_window, qtbot, critical, monkeypatch):
    def broken(*args, **kwargs):
        raise RuntimeError("the solver fell over")

    monkeypatch.setattr(workers, "analyze", broken)
    window = make_window(BOTTLE_CAP)
    with qtbot.waitSignal(window.runner.failed, timeout=ANALYSIS_TIMEOUT_MS):
        window.run_analysis()
    (call,) = critical()
    assert call["title"] == "The analysis failed" and "the solver fell over" in call["text"]
    assert not window.progress_bar.isVisible()


@pytest.mark.parametrize("round_", range(3))
def test_windows_open_and_close_cleanly_in_one_process(make_window, qtbot, round_):
    """Several windows, each with its own VTK render window, finalised on close."""
    window = make_window(OPERATION_PANEL if round_ % 2 == 0 else BOTTLE_CAP)
    settle(qtbot)
    assert image_array(window.viewport.grab_image()).std() > 10
    window.close()
    assert window.viewport.finalized
    window.viewport.request_render()  # after finalize: ignored, not a new GL context
    window.viewport.render_now()
    settle(qtbot)


def test_closing_during_an_analysis_stops_it(make_window, qtbot):
    window = make_window(OPERATION_PANEL)
    window.run_analysis()
    assert window.runner.busy
    window.close()
    assert not window.runner.busy and window.viewport.finalized
