"""The analysis controller on its own, over a results model and two status widgets: a run
fills the results and the summary, an edit re-analyses only what it made stale, and a drag
holds the re-analysis until it ends."""

from __future__ import annotations

import copy
import threading
from dataclasses import replace

import pytest
from gui_helpers import OPERATION_PANEL
from PySide6.QtCore import QSettings
from PySide6.QtWidgets import QLabel, QProgressBar

from workbench.core.results_model import ResultsModel
from workbench.io.layout_file import load_layout
from workbench.ui.analysis_control import RECOMPUTE_DELAY_MS, AnalysisController

TIMEOUT_MS = 120_000


@pytest.fixture
def analysis(messages):
    """An AnalysisController over the operation panel, re-analysing after edits."""
    results = ResultsModel(load_layout(OPERATION_PANEL))
    controller = AnalysisController(
        results, messages, QSettings(), layout_file=lambda: str(OPERATION_PANEL),
        progress=QProgressBar(), summary=QLabel(), auto=True)
    yield controller
    controller.shutdown()


def _summary_text(summary: dict) -> str:
    return f"{summary['ok']} ok, {summary['warning']} warnings, {summary['problem']} problems"


def test_a_run_fills_the_results_and_the_summary_off_the_gui_thread(
        analysis, qtbot, panel_results, analysis_threads):
    assert analysis.summary.text() == "not analysed"
    running = []
    analysis.running_changed.connect(running.append)
    with qtbot.waitSignal(analysis.results_shown, timeout=TIMEOUT_MS):
        analysis.run()
    assert analysis_threads and analysis_threads[0] is not threading.main_thread()
    assert running == [True, False] and not analysis.progress.isVisible()
    # the cells are the analysis' own, run directly (conftest.panel_results)
    shown = {(c["point"], c["manikin"]): c["status"] for c in analysis.results.results["cells"]}
    assert shown == {(c["point"], c["manikin"]): c["status"] for c in panel_results["cells"]}
    assert analysis.summary.text() == _summary_text(panel_results["summary"])


def test_an_edit_reanalyses_only_the_point_it_made_stale(analysis, qtbot, results,
                                                         monkeypatch):
    layout = analysis.layout
    analysis.show_results(results, layout.copy())
    started = []
    real = analysis.runner.start
    monkeypatch.setattr(analysis.runner, "start",
                        lambda layout, path=None, points=None: (started.append(points),
                                                                real(layout, path, points)))
    point = layout.point("handle_door")
    layout.replace_point(replace(point, label="Door handle"))
    assert analysis.results.is_stale("handle_door", "5F")
    assert analysis.summary.text().endswith("(some stale: run again)")
    with qtbot.waitSignal(analysis.results_shown, timeout=TIMEOUT_MS):
        pass  # the recompute starts by itself once the edits' delay is over
    assert started == [("handle_door",)]
    assert not analysis.results.any_stale
    assert len(analysis.results.results["cells"]) == len(results["cells"]) == 30
    # a new label changes nothing the checks judge
    assert analysis.summary.text() == _summary_text(results["summary"])


def test_a_drag_holds_the_reanalysis_until_it_ends(analysis, qtbot, results):
    layout = analysis.layout
    analysis.show_results(copy.deepcopy(results), layout.copy())
    analysis.hold()
    point = layout.point("knob_speed")
    layout.replace_point(replace(point, label="Speed"))
    qtbot.wait(3 * RECOMPUTE_DELAY_MS)
    assert not analysis.runner.busy and analysis.results.any_stale
    with qtbot.waitSignal(analysis.results_shown, timeout=TIMEOUT_MS):
        analysis.release()
    assert not analysis.results.any_stale


def test_a_point_its_part_left_behind_is_said_after_the_run(messages, qtbot, tmp_path):
    """The bottle moved 200 mm along the table in the file, its points left where they
    were: the status bar names them after the run (as ``workbench analyze`` warns), and
    where a manikin's seat leaves her feet short of the floor."""
    import json

    sample = OPERATION_PANEL.parent / "bottle_cap.json"
    doc = json.loads(sample.read_text())
    for mesh in doc["meshes"]:
        mesh["path"] = str((sample.parent / mesh["path"]).resolve())
        if mesh["id"] == "bottle_with_cap":
            mesh["placement"]["position_mm"][0] += 200
    moved = tmp_path / "moved.json"
    moved.write_text(json.dumps(doc))
    results = ResultsModel(load_layout(moved))
    controller = AnalysisController(
        results, messages, QSettings(), layout_file=lambda: str(moved),
        progress=QProgressBar(), summary=QLabel(), auto=False)
    try:
        with qtbot.waitSignal(controller.results_shown, timeout=TIMEOUT_MS):
            controller.run()
        status = messages.current_status()
        assert "lies 184 mm from its part 'Cap'" in status
        assert "lies 165 mm from its part 'Bottle'" in status
        # and what no cell says: the 5F's feet short of the floor from the 450 mm seat
        assert "5F: the feet do not reach the floor (75 mm short" in status
    finally:
        controller.shutdown()
