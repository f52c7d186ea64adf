"""Pictures of the window for the README and the docs, made by driving the real window.

    QT_QPA_PLATFORM=offscreen VTK_DEFAULT_OPENGL_WINDOW=vtkOSOpenGLRenderWindow \
        .venv/bin/python tools/make_screenshots.py [OUT_DIR]

Writes ``workbench_window.png`` (the sample panel analysed, a posture selected),
``workbench_task.png`` (the speed knob's turn played halfway in the details panel),
``workbench_tagging.png`` (a knob being tagged: the fitted cylinder previewed) and
``workbench_drag.png`` (a knob dragged out of the small woman's reach, the flag red) to
OUT_DIR (default ``docs/images``). Settings go to a temporary folder.
"""

from __future__ import annotations

import os
import sys
import tempfile
from pathlib import Path

os.environ.setdefault("QT_QPA_PLATFORM", "offscreen")
os.environ.setdefault("VTK_DEFAULT_OPENGL_WINDOW", "vtkOSOpenGLRenderWindow")
os.environ.setdefault("MPLBACKEND", "Agg")

import numpy as np
from PySide6.QtCore import QEventLoop, Qt, QTimer
from PySide6.QtTest import QTest
from PySide6.QtWidgets import QApplication

ROOT = Path(__file__).resolve().parents[1]
PANEL = ROOT / "layouts" / "operation_panel.json"


def _wait(ms: int) -> None:
    loop = QEventLoop()
    QTimer.singleShot(ms, loop.quit)
    loop.exec()


def _analyse(window) -> None:
    loop = QEventLoop()
    window.runner.finished.connect(loop.quit)
    window.run_analysis()
    loop.exec()
    window.runner.finished.disconnect(loop.quit)


def main(out_dir: Path) -> int:
    app = QApplication.instance() or QApplication(sys.argv[:1])
    from workbench.app import configure_settings

    configure_settings(tempfile.mkdtemp(prefix="workbench-shots-"))
    from workbench.ui.main_window import MainWindow

    out_dir.mkdir(parents=True, exist_ok=True)
    window = MainWindow(auto_analyse=False, autosave=False)
    window.resize(1500, 940)
    window.show()
    if not window.open_file(PANEL):
        return 2
    _analyse(window)
    window.select_cell("knob_high", "5F")
    _wait(300)
    window.grab_window_image().save(str(out_dir / "workbench_window.png"), "PNG")

    # A task played: the speed knob turned 90 deg, shown 45 deg into the turn.
    window.select_cell("knob_speed", "50M")
    player = window.details.motion_player
    player.set_step(len(player._captions) // 2)
    _wait(300)
    window.grab_window_image().save(str(out_dir / "workbench_task.png"), "PNG")

    # Tagging: click the speed knob's face in the front view.
    window.set_view("front")
    window.set_mode("tag")
    vp = window.viewport
    vp.render_now()
    QTest.mouseClick(vp.interactor, Qt.MouseButton.LeftButton, Qt.KeyboardModifier.NoModifier,
                     vp.widget_position((0.0, -0.030, 1.408)))
    _wait(300)
    window.grab_window_image().save(str(out_dir / "workbench_tagging.png"), "PNG")
    if window.tagging.dialog is not None:
        window.tagging.dialog.grab().save(str(out_dir / "workbench_tag_dialog.png"), "PNG")
        window.tagging.dialog.reject()
    _wait(100)

    # Moving: drag the speed knob up, out of the 5th-percentile woman's reach.
    window.select_cell("knob_speed", "5F", frame=False)
    window.set_mode("move")
    vp.render_now()
    marker = vp.scene.marker_position("knob_speed")
    start = vp.widget_position(marker)
    end = vp.widget_position(marker + np.array([0.25, 0.0, 0.45]))
    QTest.mousePress(vp.interactor, Qt.MouseButton.LeftButton,
                     Qt.KeyboardModifier.NoModifier, start)
    for i in range(1, 25):
        QTest.mouseMove(vp.interactor, start + (end - start) * (i / 24))
        app.processEvents()
    _wait(200)
    window.grab_window_image().save(str(out_dir / "workbench_drag.png"), "PNG")
    QTest.mouseRelease(vp.interactor, Qt.MouseButton.LeftButton,
                       Qt.KeyboardModifier.NoModifier, end)
    _wait(200)
    window.undo_stack.setClean()
    window.close()
    print(f"wrote the pictures to {out_dir}")
    return 0


if __name__ == "__main__":
    sys.exit(main(Path(sys.argv[1]) if len(sys.argv) > 1 else ROOT / "docs" / "images"))
