"""The composition root: the QApplication, the model, the main window, wired together.

``workbench gui [FILE]`` calls :func:`run`. Nothing else in the workbench creates a
QApplication, reads the environment for settings or decides which file opens first.

Settings (window geometry, recent files) are INI files under the user's configuration folder,
or under ``--settings-dir`` / ``$WORKBENCH_SETTINGS_DIR`` when given: the tests point it at
a temporary folder so that they never read or write the user's real settings
(``docs/architecture.md``, habit 11).
"""

from __future__ import annotations

import logging
import os
import sys
from pathlib import Path

__all__ = ["APPLICATION_NAME", "ORGANIZATION_NAME", "SETTINGS_ENV", "configure_settings",
           "create_window", "display_problem", "run"]

log = logging.getLogger(__name__)

ORGANIZATION_NAME = "ErgonomicsWorkbench"
ORGANIZATION_DOMAIN = "ergonomics-workbench.org"
APPLICATION_NAME = "workbench"
#: An environment variable naming the folder the settings are kept in.
SETTINGS_ENV = "WORKBENCH_SETTINGS_DIR"


def configure_settings(settings_dir: os.PathLike | str | None = None):
    """Name the application for ``QSettings`` and choose where its INI files live.

    Parameters
    ----------
    settings_dir : path-like, optional
        A folder for the settings; by default ``$WORKBENCH_SETTINGS_DIR`` if set, else Qt's
        per-user location (``~/.config/ErgonomicsWorkbench/workbench.ini`` on Linux).

    Returns
    -------
    QSettings
        The application's settings object (user scope, INI format).
    """
    from PySide6.QtCore import QCoreApplication, QSettings

    QCoreApplication.setOrganizationName(ORGANIZATION_NAME)
    QCoreApplication.setOrganizationDomain(ORGANIZATION_DOMAIN)
    QCoreApplication.setApplicationName(APPLICATION_NAME)
    QSettings.setDefaultFormat(QSettings.Format.IniFormat)
    folder = settings_dir if settings_dir is not None else os.environ.get(SETTINGS_ENV)
    if folder:
        folder = os.path.abspath(os.fspath(folder))
        Path(folder).mkdir(parents=True, exist_ok=True)
        # Both scopes: a system-wide file must not leak into a test's (or user's) settings.
        for scope in (QSettings.Scope.UserScope, QSettings.Scope.SystemScope):
            QSettings.setPath(QSettings.Format.IniFormat, scope, folder)
    return QSettings()


def create_window(argv_file: os.PathLike | str | None = None, settings=None):
    """The main window over an empty layout, with ``argv_file`` opened in it if given.

    A file that cannot be opened is reported in the window's error box once the window is
    on screen (the event loop is running), and the window starts empty.
    """
    from PySide6.QtCore import QTimer

    from workbench.ui.main_window import MainWindow

    window = MainWindow(settings=settings)
    window.runner.warm_up()  # the first analysis then does not stall the GUI (workers.py)

    def first_steps() -> None:
        # What a crashed workbench left comes first: recovering it is what the user lost.
        if not window.document.offer_recovery() and argv_file is not None:
            window.open_file(os.fspath(argv_file))

    QTimer.singleShot(0, first_steps)
    return window


def display_problem() -> str | None:
    """Why no window can be shown here, or None (Qt would abort the process instead).

    On Linux and the BSDs a window needs an X11 or Wayland display, unless a Qt platform
    is chosen explicitly (``QT_QPA_PLATFORM=offscreen`` for scripted screenshots).
    """
    if sys.platform.startswith(("linux", "freebsd", "openbsd", "netbsd")):
        if not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")
                or os.environ.get("QT_QPA_PLATFORM")):
            return ("no display to open the window on (neither DISPLAY nor WAYLAND_DISPLAY "
                    "is set). Run it on a desktop, or headless with `workbench analyze`; for "
                    "a virtual display: xvfb-run workbench gui FILE")
    return None


def run(argv_file: os.PathLike | str | None = None, *,
        settings_dir: os.PathLike | str | None = None,
        quit_after_s: float | None = None, screenshot: os.PathLike | str | None = None) -> int:
    """Start the GUI and return its exit status when the window closes.

    Parameters
    ----------
    argv_file : path-like, optional
        A layout or session file to open.
    settings_dir : path-like, optional
        See :func:`configure_settings`.
    quit_after_s : float, optional
        Close the window after this many seconds (smoke tests, scripted screenshots).
    screenshot : path-like, optional
        With ``quit_after_s``: save a picture of the whole window just before closing.
    """
    from PySide6.QtCore import QTimer
    from PySide6.QtWidgets import QApplication

    os.environ.setdefault("MPLBACKEND", "Agg")  # docs/stack.md: never a Qt backend for plots
    app = QApplication.instance() or QApplication(sys.argv[:1])
    settings = configure_settings(settings_dir)
    from workbench.ui.main_window import APP_TITLE

    app.setApplicationDisplayName(APP_TITLE)
    window = create_window(argv_file, settings)
    window.show()
    if quit_after_s is not None:
        def finish() -> None:
            if screenshot is not None:
                window.grab_window_image().save(os.fspath(screenshot), "PNG")
            window.undo_stack.setClean()  # a scripted run has nobody to ask
            window.close()

        QTimer.singleShot(int(quit_after_s * 1000), finish)
    return int(app.exec())
