"""Benchmark: dragging a control in the real window, updates per second.

The window is opened on the sample operation panel (offscreen Qt, VTK on OSMesa as in the
tests), analysed, a cell selected and the control's marker dragged in move mode by real
mouse events (QTest) on the VTK widget: 150 moves of 2 px straight up from the marker, in
the front view, so that the control travels from in reach to out of reach. Three controls
(the speed knob, the low pull-out handle, the guarded knob) for the 5F and the 50M.

For each drag, side by side in the same run:

- ``LiveCell``: ``core.live.LiveCell.update`` alone for the same translations, made as the
  drag makes it (the static posture and its checks, collisions included, the task's motion
  left to the analysis the release starts): the floor of what a drag can cost;
- ``window``: the window's whole update per mouse move (``DragController.update``: LiveCell,
  the layout edited, the part's and point's actors moved, the arm redrawn, the marker,
  table and tree following), timed inside the handler; this is the rate the window can
  follow a pointer at when drawing a frame is cheap (a GPU draws this scene in a few ms);
- ``window + frame``: the same with the view drawn as the window's event loop draws it (its
  render timer, one frame for the moves of one pass of the loop: the frames drawn are
  counted), in this machine's software renderer (OSMesa / llvmpipe): what a display
  without a GPU shows. Until 2026-12-24 (night) the bench drew a second frame of its own
  after every move, which halved this column.

    QT_QPA_PLATFORM=offscreen VTK_DEFAULT_OPENGL_WINDOW=vtkOSOpenGLRenderWindow \
        python tests/bench/bench_drag.py
"""

from __future__ import annotations

import os
import sys
import tempfile
import time
from pathlib import Path

os.environ.setdefault("QT_QPA_PLATFORM", "offscreen")
os.environ.setdefault("VTK_DEFAULT_OPENGL_WINDOW", "vtkOSOpenGLRenderWindow")
os.environ.setdefault("MPLBACKEND", "Agg")

import numpy as np

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]
sys.path.insert(0, str(ROOT))

PANEL = ROOT / "layouts" / "operation_panel.json"
DRAGS = (("knob_speed", "5F"), ("knob_speed", "50M"), ("handle_low", "5F"),
         ("handle_low", "50M"), ("knob_guarded", "5F"), ("knob_guarded", "50M"))
MOVES = 150
STEP_PX = 2


def _window():
    from PySide6.QtCore import QEventLoop
    from PySide6.QtWidgets import QApplication

    app = QApplication.instance() or QApplication(sys.argv[:1])
    from workbench.app import configure_settings

    configure_settings(tempfile.mkdtemp(prefix="workbench-bench-"))
    from workbench.ui.main_window import MainWindow

    window = MainWindow(auto_analyse=False, autosave=False)
    window.resize(1280, 860)
    window.show()
    window.open_file(PANEL)
    loop = QEventLoop()
    window.runner.finished.connect(loop.quit)
    window.run_analysis()
    loop.exec()
    return app, window


def _drag(app, window, point_id: str, manikin_id: str, render: bool):
    """One drag by mouse events; returns (seconds per update inside the handler, wall
    seconds per move, the translations the drag went through, the last status)."""
    from PySide6.QtCore import QPoint, Qt
    from PySide6.QtTest import QTest

    window.select_cell(point_id, manikin_id)
    window.set_view("front")
    window.set_mode("move")
    vp = window.viewport
    vp.render_now()
    app.processEvents()
    widget = vp.interactor
    start = vp.widget_position(vp.scene.marker_position(point_id))
    translations = []

    def record(_point_id, t) -> None:
        translations.append(np.array(t))

    vp.point_dragged.connect(record)
    no = Qt.KeyboardModifier.NoModifier
    if not render:  # frames cost nothing (as on a GPU): only the window's own work is timed
        vp._render_timer.timeout.disconnect(vp.render_now)
        widget.setUpdatesEnabled(False)
    frames = [0]
    observer = vp.render_window.AddObserver("StartEvent",
                                            lambda *_: frames.__setitem__(0, frames[0] + 1))
    QTest.mousePress(widget, Qt.MouseButton.LeftButton, no, start)
    t0 = time.perf_counter()
    for i in range(1, MOVES + 1):
        QTest.mouseMove(widget, start + QPoint(0, -STEP_PX * i))
        app.processEvents()  # the view's render timer draws the frame the move asked for
    wall = (time.perf_counter() - t0) / MOVES
    vp.render_window.RemoveObserver(observer)
    QTest.mouseRelease(widget, Qt.MouseButton.LeftButton, no,
                       start + QPoint(0, -STEP_PX * MOVES))
    vp.point_dragged.disconnect(record)
    if not render:
        vp._render_timer.timeout.connect(vp.render_now)
        widget.setUpdatesEnabled(True)
    times = list(window.drag.last_times)
    status = window.state.cell(point_id, manikin_id)["status"]
    window.undo_stack.undo()  # back where it was for the next drag
    app.processEvents()
    return times, (wall, frames[0]), translations, status


def _live_rate(window, point_id, manikin_id, translations) -> float:
    from workbench.core.live import LiveCell

    # as the drag makes it (``ui.drag.DragController.begin``): the static posture only
    live = LiveCell(window.layout, point_id, manikin_id, window.drag.collision_geometry(),
                    move_part=window.drag.moves_with_part(window.layout.point(point_id)),
                    follow_tasks=False)
    live.update(translations[0])  # warm
    t0 = time.perf_counter()
    for t in translations:
        live.update(t)
    return len(translations) / (time.perf_counter() - t0)


def main() -> str:
    app, window = _window()
    _drag(app, window, "knob_speed", "50M", render=False)  # warm up every path
    rows = []
    for point_id, manikin_id in DRAGS:
        times, _, translations, status = _drag(app, window, point_id, manikin_id,
                                               render=False)
        _, (wall, frames), _, _ = _drag(app, window, point_id, manikin_id, render=True)
        live = _live_rate(window, point_id, manikin_id, translations)
        med = float(np.median(times))
        p90 = float(np.percentile(times, 90))
        rows.append((point_id, manikin_id, live, 1.0 / med, med * 1e3, p90 * 1e3,
                     1.0 / wall, frames, status, float(np.linalg.norm(translations[-1]))))
    size = window.viewport.render_window.GetSize()
    window.undo_stack.setClean()
    window.close()
    lines = ["## Dragging a control in the window", "",
             f"{MOVES} mouse moves of {STEP_PX} px per drag (QTest events on the VTK widget, "
             f"front view, the 3D view {size[0]} x {size[1]} px, OSMesa software rendering), "
             "collisions on.", "",
             "| point | manikin | LiveCell | window | window: median / p90 per update | "
             "window + frame (software): moves / frames drawn | dragged | status at the end |",
             "|---|---|---:|---:|---:|---:|---:|---|"]
    for pid, mid, live, rate, med, p90, framed, frames, status, dist in rows:
        lines.append(f"| {pid} | {mid} | {live:.0f}/s | {rate:.0f}/s | {med:.1f} / {p90:.1f} ms"
                     f" | {framed:.0f}/s / {frames} | {dist * 1000:.0f} mm | {status} |")
    rates = [r[3] for r in rows]
    lines += ["", f"The window's update rate: {min(rates):.0f}-{max(rates):.0f}/s "
              f"(median of the per-update times of each drag)."]
    return "\n".join(lines)


if __name__ == "__main__":
    print(main())
