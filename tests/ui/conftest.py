"""GUI tests: the real window, offscreen, driven by pytest-qt's ``qtbot``.

Qt runs on its offscreen platform and VTK on OSMesa (``docs/stack.md``: offscreen alone
renders a black view), set here before Qt or VTK is imported, as the Makefile does. Every
test gets its own settings folder, so no test reads or writes the user's real settings
(``docs/architecture.md``, habit 11), and every window is closed at the end of its test,
which finalises its VTK render window (several windows in one process then stay safe).
"""

from __future__ import annotations

import os

os.environ.setdefault("QT_QPA_PLATFORM", "offscreen")
os.environ.setdefault("VTK_DEFAULT_OPENGL_WINDOW", "vtkOSOpenGLRenderWindow")
os.environ.setdefault("MPLBACKEND", "Agg")

import copy
from pathlib import Path

import pytest
from gui_helpers import OPERATION_PANEL
from PySide6.QtCore import QSettings
from PySide6.QtWidgets import QFileDialog, QMessageBox

from workbench.app import configure_settings


@pytest.fixture(autouse=True)
def settings_dir(tmp_path, qapp):
    """A fresh settings folder for the test; fails the test if the settings went elsewhere."""
    folder = tmp_path / "settings"
    configure_settings(folder)
    yield folder
    where = Path(QSettings().fileName()).resolve()
    assert folder.resolve() in where.parents, f"settings escaped to {where}"


@pytest.fixture(autouse=True)
def message_boxes(monkeypatch):
    """Modal boxes would block a test for ever: they are recorded instead.

    A test that expects one inspects and empties the list (``message_boxes.pop()``); any box
    left in it at the end fails the test, so an unexpected error dialog cannot pass unseen.
    A file dialog the test did not replace fails at once.
    """
    shown: list[dict] = []

    def recorder(kind):
        def record(parent, title, text, *args, **kwargs):
            shown.append({"kind": kind, "parent": parent, "title": title, "text": text})
            return QMessageBox.StandardButton.Ok

        return record

    for kind in ("critical", "warning", "information", "question"):
        monkeypatch.setattr(QMessageBox, kind, recorder(kind))

    def no_file_dialog(*args, **kwargs):
        raise AssertionError("a file dialog was opened; replace it in the test")

    for name in ("getOpenFileName", "getSaveFileName"):
        monkeypatch.setattr(QFileDialog, name, no_file_dialog)
    yield shown
    assert not shown, f"unexpected message boxes: {shown}"


@pytest.fixture
def make_window(qtbot):
    """``make_window(path=None, **kwargs)``: a shown MainWindow, closed after the test."""
    from workbench.ui.main_window import MainWindow

    windows = []

    def make(path=None, **kwargs):
        # Analysing on open is switched on where a test is about it.
        kwargs.setdefault("auto_analyse", False)
        window = MainWindow(settings=QSettings(), **kwargs)
        # Not qtbot.addWidget: qtbot would close it before this fixture marks it clean.
        window.show()
        qtbot.waitExposed(window)
        if path is not None:
            assert window.open_file(path), f"could not open {path}"
        windows.append(window)
        return window

    yield make
    for window in windows:
        window.undo_stack.setClean()  # tests that edit are not asked to save at the end
        window.close()
        assert window.viewport.finalized, "closing the window must finalise VTK"


@pytest.fixture
def messages(qtbot):
    """A ``ui.messages.Messages`` over a widget of its own, for a controller tested without
    the window: its status bar is read back with ``messages.current_status()``."""
    from PySide6.QtWidgets import QStatusBar, QWidget

    from workbench.ui.messages import Messages

    host = QWidget()
    qtbot.addWidget(host)
    return Messages(host, QStatusBar(host))


@pytest.fixture
def make_viewport(qtbot):
    """``make_viewport(layout, results)``: a shown 3D view of its own over a results model,
    finalised after the test (as the window finalises its own)."""
    from workbench.ui.viewport import Viewport

    made = []

    def make(layout, results):
        viewport = Viewport(layout, results=results)
        viewport.resize(640, 480)
        viewport.show()
        qtbot.waitExposed(viewport)
        made.append(viewport)
        return viewport

    yield make
    for viewport in made:
        viewport.finalize()
        viewport.deleteLater()


@pytest.fixture
def analysis_threads(monkeypatch):
    """The threads ``workers.analyze`` ran in, in order (the analysis must not run on the
    GUI thread)."""
    import threading

    from workbench.ui import workers

    threads = []
    real = workers.analyze

    def spy(*args, **kwargs):
        threads.append(threading.current_thread())
        return real(*args, **kwargs)

    monkeypatch.setattr(workers, "analyze", spy)
    return threads


@pytest.fixture(scope="session")
def panel_results():
    """The operation panel analysed directly (not through the GUI): what the GUI must show."""
    from workbench.core.analysis import analyze
    from workbench.io.geometry import load_layout_geometry
    from workbench.io.layout_file import load_layout

    layout = load_layout(OPERATION_PANEL)
    return analyze(layout, load_layout_geometry(layout)).to_dict()


@pytest.fixture
def results(panel_results):
    return copy.deepcopy(panel_results)
