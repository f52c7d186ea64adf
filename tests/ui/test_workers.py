"""The analysis runner: off the GUI thread, geometry loaded once, cancel and restart."""

from __future__ import annotations

import dataclasses
import threading

import numpy as np
import pytest
from gui_helpers import BOTTLE_CAP, OPERATION_PANEL

from workbench.io.layout_file import load_layout
from workbench.ui import workers
from workbench.ui.workers import AnalysisRunner

TIMEOUT_MS = 120_000


@pytest.fixture
def runner(qtbot):
    r = AnalysisRunner()
    yield r
    r.shutdown()


@pytest.fixture
def geometry_loads(monkeypatch):
    """Count the worker's geometry builds (and the threads they ran on)."""
    calls = []
    real = workers.GeometryCache.geometry

    def counting(self, layout, *args, **kwargs):
        calls.append(threading.current_thread())
        return real(self, layout, *args, **kwargs)

    monkeypatch.setattr(workers.GeometryCache, "geometry", counting)
    return calls


def test_geometry_is_loaded_once_per_set_of_parts(runner, qtbot, geometry_loads):
    layout = load_layout(BOTTLE_CAP)
    with qtbot.waitSignal(runner.finished, timeout=TIMEOUT_MS) as first:
        runner.start(layout)
    with qtbot.waitSignal(runner.finished, timeout=TIMEOUT_MS) as second:
        runner.start(layout)
    assert len(geometry_loads) == 1 and runner.geometry_loads == 1
    assert geometry_loads[0] is not threading.main_thread()
    assert [c["status"] for c in first.args[0]["cells"]] == [
        c["status"] for c in second.args[0]["cells"]]
    # an edited point does not need the meshes again; another product does
    p = layout.points[0]
    layout.replace_point(dataclasses.replace(p, label="relabelled"))
    with qtbot.waitSignal(runner.finished, timeout=TIMEOUT_MS):
        runner.start(layout)
    assert len(geometry_loads) == 1
    reads = runner.meshes.reads
    with qtbot.waitSignal(runner.finished, timeout=TIMEOUT_MS):
        runner.start(load_layout(OPERATION_PANEL))
    assert len(geometry_loads) == 2 and runner.meshes.reads > reads


def test_a_moved_control_is_placed_anew_not_read_again(runner, qtbot):
    from workbench.core.scene import moved_control

    layout = load_layout(OPERATION_PANEL)
    with qtbot.waitSignal(runner.finished, timeout=TIMEOUT_MS):
        runner.start(layout)
    reads = runner.meshes.reads
    before = np.array(runner.geometry_for(layout)["knob_speed"][0])
    part, points = moved_control(layout, "knob_speed", [0.0, 0.0, 0.3])
    layout.replace_part(part)
    for p in points:
        layout.replace_point(p)
    with qtbot.waitSignal(runner.finished, timeout=TIMEOUT_MS):
        runner.start(layout)
    assert runner.meshes.reads == reads
    after = runner.geometry_for(layout)["knob_speed"][0]
    np.testing.assert_allclose(after, before + np.array([0.0, 0.0, 0.3]), atol=1e-12)


def test_an_incremental_run_analyses_only_the_points_asked(runner, qtbot):
    layout = load_layout(OPERATION_PANEL)
    with qtbot.waitSignal(runner.finished, timeout=TIMEOUT_MS) as sig:
        runner.start(layout, points=("knob_speed",))
    results, _, _, partial = sig.args
    assert partial
    assert {c["point"] for c in results["cells"]} == {"knob_speed"}


def test_the_worker_analyses_a_copy(runner, qtbot):
    layout = load_layout(BOTTLE_CAP)
    with qtbot.waitSignal(runner.finished, timeout=TIMEOUT_MS) as sig:
        runner.start(layout)
        layout.name = "renamed while it runs"  # the GUI may edit on
    results, seconds, analysed, partial = sig.args
    assert not partial
    assert analysed is not layout and analysed.points == layout.points
    assert results["layout"] == analysed.name == "Unscrewing a bottle cap"
    assert seconds > 0


def test_cancel_stops_the_run_and_shows_nothing(runner, qtbot):
    layout = load_layout(OPERATION_PANEL)
    finished = []
    runner.finished.connect(lambda *a: finished.append(a))
    with qtbot.waitSignal(runner.cancelled, timeout=TIMEOUT_MS):
        runner.start(layout)
        runner.cancel()
    qtbot.waitUntil(lambda: not runner.busy, timeout=TIMEOUT_MS)
    qtbot.wait(50)
    assert finished == []


def test_a_run_that_ends_as_the_window_closes_shows_nothing_and_raises_nothing(qtbot):
    """What `workbench gui --quit-after` met: the window closed (shutdown released the
    worker) while the run's result was still queued for the GUI thread."""
    from PySide6.QtCore import QCoreApplication

    runner = AnalysisRunner()
    finished = []
    runner.finished.connect(lambda *a: finished.append(a))
    runner.start(load_layout(OPERATION_PANEL))
    generation = runner._generation
    runner.shutdown()  # cancels and releases the worker
    runner._on_done(generation, {}, None, 0.1)  # the queued result, delivered late
    QCoreApplication.processEvents()
    assert finished == []


def test_a_new_run_supersedes_the_running_one(runner, qtbot):
    """Run, then run again at once (an edit): only the second run's results arrive."""
    layout = load_layout(OPERATION_PANEL)
    finished = []
    runner.finished.connect(lambda *a: finished.append(a))
    runner.start(layout)
    p = layout.point("knob_high")
    layout.replace_point(dataclasses.replace(p, label="the latest label"))
    with qtbot.waitSignal(runner.finished, timeout=TIMEOUT_MS):
        runner.start(layout)
    qtbot.waitUntil(lambda: not runner.busy, timeout=TIMEOUT_MS)
    qtbot.wait(50)
    (only,) = finished
    labels = {p["id"]: p["label"] for p in only[0]["points"]}
    assert labels["knob_high"] == "the latest label"


def test_bad_meshes_are_a_failure_message(runner, qtbot, tmp_path):
    layout = load_layout(BOTTLE_CAP)
    broken = tmp_path / "broken.stl"
    broken.write_bytes(b"solid nothing\nendsolid nothing\n")
    part = layout.parts[0]
    layout.replace_part(dataclasses.replace(
        part, mesh=dataclasses.replace(part.mesh, path=str(broken), sha256=None), node=None))
    with qtbot.waitSignal(runner.failed, timeout=TIMEOUT_MS) as sig:
        runner.start(layout)
    title, message = sig.args
    assert title == "The product's meshes could not be loaded"
    assert "broken.stl" in message


def test_warm_up_runs_in_the_background(runner):
    runner.warm_up()
    assert runner.wait_for_warm_up(120)


def test_warm_up_layout_touches_every_path():
    from workbench.core.analysis import analyze

    layout, geometry = workers._warm_up_layout()
    result = analyze(layout, geometry)
    kinds = {p.primitive.kind for p in layout.points}
    assert kinds == {"cylinder", "rod", "sphere", "push_point", "box"}
    assert {p.hand for p in layout.points} >= {"either", "both", "left", "right"}
    reasons = " ".join(c.reason for c in result.cells)
    assert "out of reach" in reasons and "hits" in reasons
