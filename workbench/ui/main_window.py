"""The main window: the 3D view in the middle, the scene tree, the results table and the
details of the selected cell in docks, menus, a toolbar and a status bar.

It wires views to one model (a :class:`~workbench.core.scene.Layout`) and to the results
shown for it (:class:`~workbench.core.results_model.ResultsModel`, one for the table, the
tree, the details and the 3D view alike); every panel follows the layout's events itself.
The window owns what no single panel does: which file is open, running the analysis
(through :class:`~workbench.ui.workers.AnalysisRunner`, off the GUI thread), the selection
shared by the panels, files in and out, and the window's settings.

Errors a user can cause (a corrupted file, a missing mesh, a folder that cannot be written)
are shown in a critical message box naming the file and every problem; never a traceback.
"""

from __future__ import annotations

import logging
import os
from collections.abc import Callable
from dataclasses import replace
from pathlib import Path

import numpy as np
from PySide6.QtCore import QByteArray, QSettings, Qt, QTimer
from PySide6.QtGui import QAction, QActionGroup, QCloseEvent, QKeySequence, QUndoStack
from PySide6.QtWidgets import (
    QApplication,
    QDockWidget,
    QFileDialog,
    QLabel,
    QMainWindow,
    QMessageBox,
    QProgressBar,
    QProgressDialog,
    QRadioButton,
    QToolButton,
    QWidget,
)

from workbench.core import edits
from workbench.core.results_model import ResultsModel
from workbench.core.scene import Layout, Part
from workbench.io.layout_file import (
    LayoutFileError,
    Session,
    load_document,
    save_layout,
    save_session,
)
from workbench.io.meshes import SUPPORTED_SUFFIXES
from workbench.render.scene_view import MeshSource
from workbench.ui.autosave import Autosaver
from workbench.ui.commands import push_changes
from workbench.ui.details_panel import DetailsPanel
from workbench.ui.manikin_panel import ManikinPanel
from workbench.ui.properties_panel import PropertiesPanel
from workbench.ui.results_table import ResultsTable
from workbench.ui.scene_tree import SceneTree
from workbench.ui.viewport import STANDARD_VIEWS, Viewport
from workbench.ui.workers import AnalysisRunner

__all__ = ["APP_TITLE", "MAX_PROBLEMS_SHOWN", "MAX_RECENT", "MainWindow"]

log = logging.getLogger(__name__)

APP_TITLE = "Ergonomics Workbench"
#: Entries of File > Open Recent.
MAX_RECENT = 10
#: Problems listed in an error box; the rest are counted.
MAX_PROBLEMS_SHOWN = 15

_OPEN_FILTER = "Layouts and sessions (*.json);;All files (*)"

_VIEW_KEYS = {"front": "Ctrl+1", "top": "Ctrl+2", "side": "Ctrl+3", "iso": "Ctrl+4",
              "fit": "Ctrl+0"}


#: Milliseconds between the last edit and the recomputation it causes (edits in a burst,
#: such as typing in a spin box, are analysed once).
RECOMPUTE_DELAY_MS = 300
#: Seconds between refreshes of the details panel during a drag (the 3D view and the
#: marker follow every mouse move; the panel's figures are read at human speed).
DRAG_PANEL_INTERVAL_S = 0.1

#: What the import dialog offers and a drop imports: every suffix the mesh loader reads.
_MESH_SUFFIXES = tuple(SUPPORTED_SUFFIXES)
_MESH_FILTER = ("Meshes and CAD (" + " ".join(f"*{s}" for s in _MESH_SUFFIXES)
                + ");;All files (*)")
_SAVE_FILTERS = {"session": "Sessions, with the results (*.session.json)",
                 "layout": "Layouts (*.json)"}


def _setting_bool(settings: QSettings, key: str, default: bool) -> bool:
    value = settings.value(key, default)
    if isinstance(value, str):  # INI files store booleans as text
        return value.strip().lower() in ("1", "true", "yes", "on")
    return bool(value)


#: The first choice of the import's units question: let ``io.meshes.load_mesh`` decide from
#: the file (glTF's metres, a STEP or COLLADA file's declared unit, else the CAD default mm).
UNITS_FROM_FILE = "as the file says (mm if it does not)"


class _Cancelled(Exception):
    """The user cancelled a long export."""


def _item_label(layout: Layout, kind: str, item_id: str) -> str:
    """How an item is named in undo texts and messages."""
    try:
        if kind == "point":
            return layout.point(item_id).label or item_id
        if kind == "part":
            return layout.part(item_id).name or item_id
        if kind == "manikin":
            return f"manikin {item_id}"
    except KeyError:
        pass
    return item_id


def _read_meshes(paths: list[str], units: str | None) -> list[tuple]:
    """Read mesh files (in a worker thread): ``(path, units, sha256, LoadedMesh)`` each;
    ``units`` None lets the loader decide from the file, and the unit it read in is kept."""
    from workbench.io.meshes import file_sha256, load_mesh

    out = []
    for p in paths:
        loaded = load_mesh(p, units=units)
        out.append((p, loaded.units, file_sha256(p), loaded))
    return out


def _problem_text(intro: str, problems: list[str] | tuple[str, ...]) -> str:
    shown = list(problems[:MAX_PROBLEMS_SHOWN])
    text = intro
    if shown:
        text += "\n\n" + "\n".join(f"- {p}" for p in shown)
    more = len(problems) - len(shown)
    if more > 0:
        text += f"\n... and {more} more (workbench validate FILE lists them all)"
    return text


class MainWindow(QMainWindow):
    """The workbench's window over one layout at a time.

    Parameters
    ----------
    layout : Layout, optional
        The model to show; an empty layout by default.
    path : path-like, optional
        The file ``layout`` was read from (titles, recent files, relative report paths).
    results : dict, optional
        A results document to show at once (a session's).
    settings : QSettings, optional
        Where the window keeps its geometry and recent files; by default ``QSettings()``,
        which ``workbench.app.configure_settings`` points at the right place (tests: a
        temporary folder).
    mesh_loader : callable or mapping, optional
        Where the 3D view and the report pictures get the parts' meshes
        (``render.scene_view.MeshSource``); by default ``viewport.MeshFiles``, which reads
        each file once.
    collisions : bool
        Load the product geometry for the analysis' collision checks.
    """

    def __init__(self, layout: Layout | None = None, path: os.PathLike | str | None = None,
                 results: dict | None = None, *, settings: QSettings | None = None,
                 mesh_loader: MeshSource | None = None, collisions: bool = True,
                 auto_analyse: bool | None = None, autosave: bool = True,
                 parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.setObjectName("MainWindow")
        self.settings = settings if settings is not None else QSettings()
        self.layout = layout if layout is not None else Layout()
        self.path: str | None = None if path is None else os.path.abspath(os.fspath(path))
        #: What File > Save writes to ``path``: ``"layout"`` or ``"session"`` (None: ask).
        self.document_kind: str | None = None if path is None else (
            "session" if results is not None else "layout")
        self.undo_stack = QUndoStack(self)
        self.undo_stack.cleanChanged.connect(self._on_clean_changed)
        if auto_analyse is None:
            auto_analyse = _setting_bool(self.settings, "analysis/auto", True)
        self.state = ResultsModel(self.layout, part_bounds=self._part_bounds)
        self.viewport = Viewport(self.layout, mesh_loader, self, results=self.state)
        # The 3D view is what the window is for: on a small screen the docks give way.
        self.viewport.setMinimumSize(360, 260)
        self.setCentralWidget(self.viewport)
        self.tree = SceneTree(self.layout, self.state)
        self.table = ResultsTable(self.layout, self.state)
        self.details = DetailsPanel()
        self.properties = PropertiesPanel(self.layout)
        self.manikins = ManikinPanel(self.layout)
        self.runner = AnalysisRunner(self, collisions=collisions)
        self.selected_cell: tuple[str, str] | None = None
        self._drag: dict | None = None  # the drag going on (begin_drag .. end_drag)
        #: Seconds each update of the last drag took (the drag benchmark reads them).
        self.last_drag_times: list[float] = []
        self._calls: set = set()  # background calls running (kept alive until they end)
        #: (point, manikin, side, layout items) -> stage postures of that cell's hand
        self._stage_cache: dict[tuple, list[dict]] = {}
        self._closed = False
        self._docks: dict[str, QDockWidget] = {}
        self._add_dock("scene", "Scene", self.tree, Qt.DockWidgetArea.LeftDockWidgetArea)
        self._add_dock("manikins", "Manikins", self.manikins,
                       Qt.DockWidgetArea.LeftDockWidgetArea, scroll=True)
        self._add_dock("details", "Details", self.details,
                       Qt.DockWidgetArea.RightDockWidgetArea)
        self._add_dock("properties", "Properties", self.properties,
                       Qt.DockWidgetArea.RightDockWidgetArea)
        self.tabifyDockWidget(self._docks["details"], self._docks["properties"])
        self.tabifyDockWidget(self._docks["scene"], self._docks["manikins"])
        self._docks["details"].raise_()
        self._docks["scene"].raise_()
        self._add_dock("results", "Results", self.table, Qt.DockWidgetArea.BottomDockWidgetArea)
        self.action_for: dict[str, QAction] = {}
        self._build_actions()
        self._build_menus()
        self._build_toolbar()
        self._build_status_bar()
        self.tree.selected.connect(self._on_tree_selected)
        self._connect_editors()
        self.table.cell_selected.connect(self.select_cell)
        self.state.changed.connect(self._update_summary)
        self.runner.started.connect(self._on_analysis_started)
        self.runner.progress.connect(self._on_analysis_progress)
        self.runner.finished.connect(self._on_analysis_finished)
        self.runner.failed.connect(self._on_analysis_failed)
        self.runner.cancelled.connect(self._on_analysis_cancelled)
        self._recompute_timer = QTimer(self)
        self._recompute_timer.setSingleShot(True)
        self._recompute_timer.setInterval(RECOMPUTE_DELAY_MS)
        self._recompute_timer.timeout.connect(self._recompute_stale)
        self.action_for["auto_analyse"].setChecked(auto_analyse)
        self.state.changed.connect(self._schedule_recompute)
        # a layout never analysed has nothing stale: its edits ask for the first analysis
        self.undo_stack.indexChanged.connect(lambda _i: self._schedule_recompute())
        self.autosaver = Autosaver(self._autosave_snapshot, self.settings, self) \
            if autosave else None
        if self.autosaver is not None:
            self.autosaver.failed.connect(self._on_autosave_failed)
            self.autosaver.recovered.connect(self._on_autosave_recovered)
        self.setAcceptDrops(True)
        self.resize(1280, 860)
        self.resizeDocks([self._docks["scene"], self._docks["details"]], [330, 390],
                         Qt.Orientation.Horizontal)
        self.resizeDocks([self._docks["results"]], [260], Qt.Orientation.Vertical)
        self._restore_window_state()
        if results is not None:
            self.show_results(results)
        self._update_title()
        self._report_load_notes()

    # -- building -----------------------------------------------------------------------
    def _part_bounds(self, part) -> tuple | None:
        """A part's box in the product frame (metres), from the meshes the view holds; None
        when it is not loaded (then every cell is taken as affected by it)."""
        viewport = getattr(self, "viewport", None)
        if viewport is None:
            return None
        try:
            vertices, _ = viewport.meshes.arrays(part)
        except Exception:
            return None
        v = np.asarray(vertices)
        return (v.min(axis=0), v.max(axis=0)) if len(v) else None

    def _connect_editors(self) -> None:
        """The panels only propose new items; every edit is made here, undoably."""
        p, m = self.properties, self.manikins
        p.point_edited.connect(lambda new: self.replace_items(
            f"Edit {_item_label(self.layout, 'point', new.id)}", [new]))
        p.part_edited.connect(self._on_part_edited)
        p.manikin_edited.connect(self._on_manikin_edited)
        p.layout_renamed.connect(self.rename_layout)
        p.delete_requested.connect(self.remove_item)
        m.manikin_added.connect(lambda new: self.add_items(f"Add manikin {new.id}", [new]))
        m.manikin_edited.connect(self._on_manikin_edited)
        m.manikin_remove_requested.connect(lambda mid: self.remove_item("manikin", mid))
        m.manikin_selected.connect(self._on_manikin_selected)
        m.envelope_toggled.connect(self.set_reach_envelope)
        self.details.stage_requested.connect(self.show_stage)
        v = self.viewport
        v.mode_changed.connect(self._on_mode_changed)
        v.part_picked.connect(self.tag_pick)
        v.point_clicked.connect(self._on_point_clicked)
        v.point_drag_started.connect(self.begin_drag)
        v.point_dragged.connect(self.drag_to)
        v.point_drag_finished.connect(self.end_drag)
        v.point_drag_cancelled.connect(self.cancel_drag)

    def _on_part_edited(self, new) -> None:
        """A part's placement moved: the controls on it move with it (one undo step)."""
        from workbench.core.scene import moved_control

        old = self.layout.part(new.id)
        delta = np.asarray(new.mesh.placement)[:3, 3] - np.asarray(old.mesh.placement)[:3, 3]
        same_rotation = np.allclose(new.mesh.placement[:3, :3], old.mesh.placement[:3, :3])
        items = [new]
        if same_rotation and np.any(np.abs(delta) > 0):
            part, points = moved_control(self.layout, new.id, delta)
            items = [replace(new, mesh=part.mesh), *points]
        self.replace_items(f"Edit {_item_label(self.layout, 'part', new.id)}", items)

    def _on_manikin_edited(self, new) -> None:
        self.replace_items(f"Edit manikin {new.id}", [new])

    def _on_manikin_selected(self, manikin_id: str) -> None:
        self._show_properties("manikin", manikin_id)
        if self.selected_cell is not None and manikin_id in self.state.manikin_ids:
            self.select_cell(self.selected_cell[0], manikin_id)

    def set_reach_envelope(self, manikin_id: str, side: str, visible: bool) -> None:
        """Show or hide a manikin's reach envelope (View; the manikin panel's box).

        The envelope is sampled (about a second, once per body) in a worker thread; it is
        drawn when it is ready."""
        from workbench.render.scene_view import cached_envelope
        from workbench.ui.workers import BackgroundCall

        try:
            manikin = self.layout.manikin(manikin_id)
        except KeyError as exc:
            self.statusBar().showMessage(f"no reach envelope: {exc}", 8000)
            return
        if not visible:
            self._show_envelope(manikin_id, side, False)
            return
        self.statusBar().showMessage(f"computing the reach envelope of {manikin_id}...")
        call = BackgroundCall(lambda: cached_envelope(manikin.anthropometry, side), self)
        call.done.connect(lambda _env: self._show_envelope(manikin_id, side, True))
        call.failed.connect(lambda msg: self.statusBar().showMessage(
            f"no reach envelope: {msg}", 8000))
        self._calls.add(call)
        call.finished.connect(lambda c=call: self._calls.discard(c))
        call.start()

    def _show_envelope(self, manikin_id: str, side: str, visible: bool) -> None:
        if self._closed or manikin_id not in self.layout.manikin_ids:
            return
        try:
            self.viewport.scene.set_reach_envelope(manikin_id, side, visible)
        except (KeyError, ValueError) as exc:
            self.statusBar().showMessage(f"no reach envelope: {exc}", 8000)
            return
        if visible:
            self.statusBar().showMessage(f"reach envelope of {manikin_id}, {side} hand", 8000)
        self.viewport.request_render()

    def _show_properties(self, kind: str | None, item_id: str | None) -> None:
        self.properties.show_item(kind, item_id)

    def _add_dock(self, name: str, title: str, widget: QWidget, area,
                  scroll: bool = False) -> None:
        dock = QDockWidget(title, self)
        dock.setObjectName(f"dock_{name}")
        if scroll:  # a form: it scrolls rather than making the window's minimum wide
            from PySide6.QtWidgets import QScrollArea

            area_widget = QScrollArea()
            area_widget.setWidgetResizable(True)
            area_widget.setWidget(widget)
            widget = area_widget
        dock.setWidget(widget)
        self.addDockWidget(area, dock)
        self._docks[name] = dock

    def _action(self, key: str, text: str, slot: Callable, shortcut=None,
                tip: str = "") -> QAction:
        action = QAction(text, self)
        if shortcut is not None:
            action.setShortcut(QKeySequence(shortcut))
        if tip:
            action.setStatusTip(tip)
            action.setToolTip(tip)
        action.triggered.connect(lambda _checked=False: slot())
        self.addAction(action)  # its shortcut works with the menus closed, the toolbar hidden
        self.action_for[key] = action
        return action

    def _build_actions(self) -> None:
        k = QKeySequence.StandardKey
        self._action("new", "&New", self.new_layout, k.New, "Start an empty layout")
        self._action("open", "&Open...", self.open_dialog, k.Open,
                     "Open a layout or a session file")
        self._action("import_mesh", "&Import Meshes...", self.import_mesh_dialog, "Ctrl+I",
                     "Add the parts of mesh or CAD files to the layout (or drop the files "
                     "on the window)")
        self._action("save", "&Save", self.save, k.Save,
                     "Save the layout (or session) to its file")
        self._action("save_session", "Save &As...", self.save_session_dialog,
                     k.SaveAs, "Save as a session (with the results and the view) or a layout")
        undo = self.undo_stack.createUndoAction(self, "&Undo")
        undo.setShortcut(QKeySequence(k.Undo))
        redo = self.undo_stack.createRedoAction(self, "&Redo")
        redo.setShortcuts([QKeySequence(k.Redo), QKeySequence("Ctrl+Y")])
        for key, action in (("undo", undo), ("redo", redo)):
            self.addAction(action)
            self.action_for[key] = action
        self._action("delete", "&Delete", self.delete_selected, k.Delete,
                     "Delete the selected point, part or manikin")
        for mode, text, key, tip in (
                ("navigate", "&Navigate", "Ctrl+Shift+N",
                 "Turn, pan and zoom the view with the mouse"),
                ("tag", "&Tag Control", "Ctrl+T",
                 "Click a part (or a patch of its surface) to tag it as a control"),
                ("move", "&Move Control", "Ctrl+M",
                 "Drag a point's marker to move the control, the posture following live")):
            action = self._action(f"mode_{mode}", text, lambda m=mode: self.set_mode(m),
                                  key, tip)
            action.setCheckable(True)
        self.action_for["mode_navigate"].setChecked(True)
        envelope = self._action("envelope", "Reach &Envelope",
                                lambda: self.toggle_reach_envelope(
                                    self.action_for["envelope"].isChecked()),
                                "Ctrl+E", "Show where the selected manikin's hand can reach")
        envelope.setCheckable(True)
        auto = self._action("auto_analyse", "Recompute &Automatically",
                            lambda: self._set_auto_analyse(
                                self.action_for["auto_analyse"].isChecked()),
                            None, "Analyse again whenever the layout changes")
        auto.setCheckable(True)
        self._action("export_csv", "Export &CSV...", self.export_csv_dialog, None,
                     "Write the results as CSV, one row per point, manikin and hand")
        self._action("export_pdf", "Export &PDF...", self.export_pdf_dialog, None,
                     "Write the PDF report with a picture of every posture")
        self._action("screenshot", "&Screenshot...", self.screenshot_dialog, "Ctrl+Shift+P",
                     "Save the 3D view as a PNG picture")
        self._action("quit", "&Quit", self.close, k.Quit, "Close the workbench")
        for name in STANDARD_VIEWS:
            self._action(f"view_{name}", name.capitalize() if name != "iso" else "Iso",
                         lambda n=name: self.set_view(n), _VIEW_KEYS.get(name),
                         f"The {name} view" if name != "fit" else "Frame everything")
        self._action("run_analysis", "&Run", self.run_analysis, "F5",
                     "Analyse every point for every manikin (in the background)")
        self._action("cancel_analysis", "&Cancel", self.runner.cancel, "Esc",
                     "Stop the running analysis")
        self.action_for["cancel_analysis"].setEnabled(False)
        self.action_for["cancel_analysis"].setShortcutContext(
            Qt.ShortcutContext.WindowShortcut)

    def _build_menus(self) -> None:
        bar = self.menuBar()
        a = self.action_for
        file_menu = bar.addMenu("&File")
        file_menu.addAction(a["new"])
        file_menu.addAction(a["open"])
        self.recent_menu = file_menu.addMenu("Open &Recent")
        self.recent_menu.aboutToShow.connect(self._fill_recent_menu)
        self._fill_recent_menu()
        file_menu.addAction(a["import_mesh"])
        file_menu.addSeparator()
        file_menu.addAction(a["save"])
        file_menu.addAction(a["save_session"])
        file_menu.addSeparator()
        for key in ("export_csv", "export_pdf", "screenshot"):
            file_menu.addAction(a[key])
        file_menu.addSeparator()
        file_menu.addAction(a["quit"])
        edit_menu = bar.addMenu("&Edit")
        for key in ("undo", "redo"):
            edit_menu.addAction(a[key])
        edit_menu.addSeparator()
        edit_menu.addAction(a["delete"])
        edit_menu.addSeparator()
        self._mode_group = QActionGroup(self)
        for mode in ("navigate", "tag", "move"):
            self._mode_group.addAction(a[f"mode_{mode}"])
            edit_menu.addAction(a[f"mode_{mode}"])
        view_menu = bar.addMenu("&View")
        for name in STANDARD_VIEWS:
            view_menu.addAction(a[f"view_{name}"])
        view_menu.addSeparator()
        view_menu.addAction(a["envelope"])
        view_menu.addSeparator()
        for dock in self._docks.values():
            view_menu.addAction(dock.toggleViewAction())
        analysis_menu = bar.addMenu("&Analysis")
        analysis_menu.addAction(a["run_analysis"])
        analysis_menu.addAction(a["cancel_analysis"])
        analysis_menu.addSeparator()
        analysis_menu.addAction(a["auto_analyse"])
        self.menus = {"file": file_menu, "edit": edit_menu, "view": view_menu,
                      "analysis": analysis_menu}

    def _build_toolbar(self) -> None:
        tb = self.addToolBar("Main")
        tb.setObjectName("toolbar_main")
        a = self.action_for
        tb.addAction(a["open"])
        tb.addAction(a["save"])
        tb.addSeparator()
        tb.addAction(a["undo"])
        tb.addAction(a["redo"])
        tb.addSeparator()
        for mode in ("navigate", "tag", "move"):
            tb.addAction(a[f"mode_{mode}"])
        tb.addSeparator()
        tb.addAction(a["run_analysis"])
        tb.addSeparator()
        for name in STANDARD_VIEWS:
            tb.addAction(a[f"view_{name}"])
        tb.addAction(a["envelope"])
        tb.addSeparator()
        tb.addAction(a["screenshot"])

    def _build_status_bar(self) -> None:
        bar = self.statusBar()
        self.progress_bar = QProgressBar()
        self.progress_bar.setMaximumWidth(220)
        self.progress_bar.setTextVisible(True)
        self.progress_bar.hide()
        self.cancel_button = QToolButton()
        self.cancel_button.setDefaultAction(self.action_for["cancel_analysis"])
        self.cancel_button.hide()
        self.summary_label = QLabel()
        bar.addPermanentWidget(self.progress_bar)
        bar.addPermanentWidget(self.cancel_button)
        bar.addPermanentWidget(self.summary_label)
        self._update_summary()

    # -- the model ----------------------------------------------------------------------
    def set_layout(self, layout: Layout, path: os.PathLike | str | None = None,
                   results: dict | None = None, view: dict | None = None,
                   read: list | None = None) -> None:
        """Show another layout (with a session's results and camera, if any; ``read``:
        its mesh files already read, as :meth:`_read_meshes_first` gives them)."""
        self.runner.cancel()
        self.runner.forget_geometry()
        self._recompute_timer.stop()
        self.undo_stack.clear()  # its commands hold the old layout
        self.layout = layout
        self.path = None if path is None else os.path.abspath(os.fspath(path))
        self.document_kind = None if path is None else (
            "session" if results is not None else "layout")
        self.selected_cell = None
        self.state.set_layout(layout)
        self.tree.set_layout(layout)
        self.table.set_layout(layout)
        self.viewport.set_layout(layout, read)
        self.properties.set_layout(layout)
        self.manikins.set_layout(layout)
        self._stage_cache.clear()
        self.details.show_cell(None)
        if results is not None:
            self.show_results(results)
        view = view or {}
        selected = view.get("selected")
        if results is not None and isinstance(selected, list) and len(selected) == 2 \
                and self.state.cell(*map(str, selected)) is not None:
            self.select_cell(str(selected[0]), str(selected[1]))
        camera = view.get("camera")
        if camera:  # after the selection, which frames the posture: the saved view wins
            self.viewport.set_camera_state(camera)
        self._update_title()
        self._report_load_notes()

    def show_results(self, results: dict | None, analysed: Layout | None = None) -> None:
        """Show a results document in every panel (``analysed``: the layout as the analysis
        saw it, so that what was edited since is shown stale)."""
        self.state.set_results(results, analysed)  # every panel and the 3D view follow it
        if self.selected_cell is not None:
            self.select_cell(*self.selected_cell, frame=False)

    def _update_title(self) -> None:
        name = self.layout.name or "Untitled layout"
        where = f" ({Path(self.path).name})" if self.path else ""
        # "[*]" is where Qt shows the modified marker (setWindowModified).
        self.setWindowTitle(f"{name}{where}[*] - {APP_TITLE}")
        self.setWindowFilePath(self.path or "")
        self.setWindowModified(self.modified)

    def _report_load_notes(self) -> None:
        notes = list(self.layout.warnings)
        notes += [f"not drawn: {msg}" for msg in self.viewport.errors.values()]
        if notes:
            self.statusBar().showMessage("; ".join(notes), 15000)
            log.warning("%s", "; ".join(notes))

    def _update_summary(self) -> None:
        s = self.state.summary()
        if s is None:
            self.summary_label.setText("not analysed")
        else:
            stale = "  (some stale: run again)" if self.state.any_stale else ""
            self.summary_label.setText(f"{s['ok']} ok, {s['warning']} warnings, "
                                       f"{s['problem']} problems{stale}")

    # -- editing (every edit goes through the undo stack) -------------------------------
    @property
    def modified(self) -> bool:
        """True when the layout has edits that are not saved."""
        return not self.undo_stack.isClean()

    def edit(self, text: str, changes: list[edits.Change], applied: bool = False) -> bool:
        """Make an undoable edit (``core.edits`` changes); a refused one is explained in a
        message box and leaves the layout as it was. Returns True when something changed."""
        try:
            return push_changes(self.undo_stack, self.layout, text, changes, applied)
        except (ValueError, KeyError) as exc:
            self._critical("Cannot make this change", f"{text}: {exc}")
            return False

    def replace_items(self, text: str, items) -> bool:
        """Put edited items (same ids) into the layout, as one undo step."""
        try:
            changes = edits.replace_changes(self.layout, items)
        except (ValueError, KeyError) as exc:
            self._critical("Cannot make this change", f"{text}: {exc}")
            return False
        return self.edit(text, changes)

    def add_items(self, text: str, items) -> bool:
        """Append new items to the layout, as one undo step."""
        return self.edit(text, edits.add_changes(self.layout, items))

    def remove_item(self, kind: str, item_id: str) -> bool:
        """Remove a point, a manikin or a part (with the points on it), as one undo step."""
        try:
            changes = edits.remove_changes(self.layout, kind, item_id)
        except KeyError as exc:
            self._critical("Cannot delete", str(exc))
            return False
        label = _item_label(self.layout, kind, item_id)
        return self.edit(f"Delete {label}", changes)

    def rename_layout(self, name: str, description: str | None = None) -> bool:
        old = {"name": self.layout.name, "description": self.layout.description}
        new = {"name": name, "description": old["description"] if description is None
               else description}
        if new == old:
            return False
        ok = self.edit("Rename the layout", [edits.Change("layout", old, new)])
        self._update_title()
        return ok

    def delete_selected(self) -> None:
        """Edit > Delete: the item selected in the scene tree."""
        selected = self.tree.selected_item()
        if selected is None or selected[0] not in ("point", "part", "manikin"):
            self.statusBar().showMessage("select a point, a part or a manikin to delete", 8000)
            return
        self.remove_item(*selected)

    def _on_clean_changed(self, _clean: bool) -> None:
        self.setWindowModified(self.modified)

    def confirm_discard(self, doing: str) -> bool:
        """Ask before unsaved edits are lost; True when it is fine to go on."""
        if not self.modified:
            return True
        buttons = QMessageBox.StandardButton
        name = self.layout.name or (Path(self.path).name if self.path else "The layout")
        answer = QMessageBox.question(
            self, "Unsaved changes",
            f"{name} has changes that are not saved.\n\nSave them before {doing}?",
            buttons.Save | buttons.Discard | buttons.Cancel, buttons.Save)
        if answer == buttons.Save:
            return self.save()
        if answer == buttons.Discard:
            if self.autosaver is not None:
                self.autosaver.discard()
            return True
        return False

    def replace_document(self, doing: str, layout: Layout,
                         path: os.PathLike | str | None = None, results: dict | None = None,
                         view: dict | None = None) -> bool:
        """The one way another document takes the window's place (New, Open, Open Recent,
        a dropped file, a recovered autosave): it asks first about unsaved edits, and
        ``set_layout`` follows only when they are saved or the user lets them go.

        Returns True when the document was replaced.
        """
        if not self.confirm_discard(doing):
            return False
        self.set_layout(layout, path, results, view, read=self._read_meshes_first(layout))
        return True

    def _read_meshes_first(self, layout: Layout) -> list:
        """Read the product's mesh files in a worker thread while the window keeps
        answering (a 1.3M-triangle STL takes seconds; a STEP's reader starts a process),
        behind a window-modal progress dialog, so nothing else can change the document
        meanwhile. Returns ``(ref, LoadedMesh or MeshError)`` pairs for the view: a file
        that fails is not read again on the GUI thread (a hung reader would cost its whole
        timeout twice, the second time frozen); the view shows its error."""
        from PySide6.QtCore import QEventLoop
        from PySide6.QtWidgets import QProgressDialog

        from workbench.io.meshes import MeshError, load_mesh
        from workbench.ui.workers import BackgroundCall

        refs = self.viewport.mesh_refs(layout)
        if not refs:
            return []

        def read_all() -> list:
            read = []
            for ref in refs:
                try:
                    read.append((ref, load_mesh(ref.path, units=ref.units)))
                except MeshError as exc:
                    read.append((ref, exc))
            return read

        dialog = QProgressDialog("Reading the product's meshes...", None, 0, 0, self)
        dialog.setWindowTitle("Opening")
        dialog.setWindowModality(Qt.WindowModality.WindowModal)
        dialog.setMinimumDuration(400)
        loop = QEventLoop(self)
        call = BackgroundCall(read_all, self)
        read: list = []
        call.done.connect(read.extend)
        call.finished.connect(loop.quit)
        self._calls.add(call)
        call.finished.connect(lambda c=call: self._calls.discard(c))
        call.start()
        loop.exec()
        dialog.close()
        return read

    def new_layout(self) -> None:
        """File > New: an empty layout (after asking about unsaved edits)."""
        self.replace_document("starting a new layout", Layout())

    # -- recomputing after edits -------------------------------------------------------
    @property
    def auto_analyse(self) -> bool:
        return self.action_for["auto_analyse"].isChecked()

    def _set_auto_analyse(self, on: bool) -> None:
        self.action_for["auto_analyse"].setChecked(on)
        self.settings.setValue("analysis/auto", on)
        if on:
            self._schedule_recompute()

    def _schedule_recompute(self) -> None:
        if self._closed or not self.auto_analyse or not self.layout.points:
            return
        if self.state.results is None or self.state.any_stale:
            self._recompute_timer.start()

    def _recompute_stale(self) -> None:
        """Analyse again what the edits made stale: only those points when the rest still
        holds (``ResultsModel.to_recompute``), merged into the results when done."""
        if self._closed or not self.auto_analyse or not self.layout.points \
                or self._drag is not None:
            return
        points, everything = self.state.to_recompute()
        if everything:
            self.run_analysis()
        elif points:
            self.runner.start(self.layout, self.path, points)

    # -- autosave -----------------------------------------------------------------------
    def _autosave_snapshot(self) -> tuple[Session, str | None, bool]:
        return (Session(self.layout, self.state.results, self._view_state()), self.path,
                self.modified)

    def _view_state(self) -> dict:
        view = {"camera": self.viewport.camera_state()}
        if self.selected_cell is not None:
            view["selected"] = list(self.selected_cell)
        return view

    def offer_recovery(self, folder: Path | None = None) -> bool:
        """Offer to recover what a crashed workbench autosaved (at start-up); True when a
        layout was recovered into this window."""
        from workbench.ui.autosave import leftover_autosaves, recover

        for found in leftover_autosaves(folder):
            buttons = QMessageBox.StandardButton
            answer = QMessageBox.question(
                self, "Recover unsaved changes?",
                f"The workbench did not close properly last time. Unsaved changes of "
                f"{found.description} were kept.\n\nRecover them? (No deletes them.)",
                buttons.Yes | buttons.No, buttons.Yes)
            if answer != buttons.Yes:
                found.path.unlink(missing_ok=True)
                continue
            try:
                session = recover(found)
            except LayoutFileError as exc:
                self._critical("Cannot recover", _problem_text(
                    f"The autosave {found.path} is damaged:", exc.problems))
                found.path.unlink(missing_ok=True)
                continue
            view = {k: v for k, v in session.view.items() if k != "autosave"}
            if not self.replace_document("recovering the autosave", session.layout,
                                         found.original_path, session.results, view):
                return False  # kept: it is offered again at the next start
            self.document_kind = None if found.original_path is None else (
                "session" if str(found.original_path).endswith(".session.json") else "layout")
            found.path.unlink(missing_ok=True)
            # Recovered edits are unsaved edits: the marker shows, and closing asks.
            self.undo_stack.resetClean()
            self.setWindowModified(True)
            self.statusBar().showMessage(f"recovered {found.description}", 15000)
            return True
        return False

    def _on_autosave_failed(self, message: str) -> None:
        """Crash protection is off until an autosave succeeds: say so, once."""
        self.statusBar().showMessage("autosave failed: unsaved edits are not protected", 0)
        QMessageBox.warning(
            self, "Autosave failed",
            f"The unsaved edits could not be autosaved, so they are not protected if the "
            f"workbench stops unexpectedly:\n\n{message}\n\nSave the layout to keep them.")

    def _on_autosave_recovered(self) -> None:
        self.statusBar().showMessage("autosave works again", 8000)

    # -- selection ----------------------------------------------------------------------
    def select_cell(self, point_id: str, manikin_id: str, frame: bool = True) -> None:
        """Select a results cell: its details, its point in the tree and the 3D view, and
        the manikin's posture there, framed (``frame``: the camera moves to it; not when
        the same cell is only refreshed by new results)."""
        self.selected_cell = (point_id, manikin_id)
        cell = self.state.cell(point_id, manikin_id)
        stale = self.state.is_stale(point_id, manikin_id)
        try:
            label = self.layout.point(point_id).label
        except KeyError:
            label = point_id
        self.details.show_cell(cell, label, self.state.manikin_label(manikin_id), stale)
        self.tree.select("point", point_id)
        self._show_properties("point", point_id)
        self._offer_stages()
        self.table.select_cell(point_id, manikin_id, emit=False)
        try:
            self.viewport.highlight(point_id)
            if cell is not None and not stale:
                self.viewport.show_posture(point_id, manikin_id, frame=frame)
            else:
                self.viewport.clear_posture()
        except KeyError as exc:  # a manikin the layout does not have (default family)
            self.statusBar().showMessage(f"posture not shown: {exc}", 8000)

    def _on_tree_selected(self, kind: str, item_id: str) -> None:
        self._show_properties(kind, item_id)
        if kind == "manikin":
            self.manikins.select(item_id)
        if kind != "point":
            return
        if self.state.results is not None and self.state.manikin_ids:
            manikin = self.selected_cell[1] if self.selected_cell else \
                self.state.manikin_ids[0]
            if manikin not in self.state.manikin_ids:
                manikin = self.state.manikin_ids[0]
            self.select_cell(item_id, manikin)
        else:
            self.viewport.highlight(item_id)

    def set_view(self, name: str) -> None:
        """A standard camera (View menu)."""
        self.viewport.view(name)

    # -- modes of the 3D view: navigate, tag, move --------------------------------------
    def set_mode(self, mode: str) -> None:
        """What a left click in the 3D view does (Edit menu, toolbar)."""
        self.viewport.set_mode(mode)

    def _on_mode_changed(self, mode: str) -> None:
        self.action_for[f"mode_{mode}"].setChecked(True)
        hints = {"navigate": "", "tag": "Tag: click a control's part in the view",
                 "move": "Move: drag a point's marker (Shift: along one axis); Esc cancels"}
        if hints[mode]:
            self.statusBar().showMessage(hints[mode], 10000)

    def _current_manikin(self) -> str | None:
        """The manikin whose posture is on show (the selected cell's, else the manikin
        panel's, else the first)."""
        ids = self.state.manikin_ids
        if self.selected_cell is not None and self.selected_cell[1] in ids:
            return self.selected_cell[1]
        chosen = self.manikins.selected_id()
        if chosen in ids:
            return chosen
        return ids[0] if ids else None

    def toggle_reach_envelope(self, visible: bool) -> None:
        """View > Reach Envelope: the current manikin's, for the hand on show."""
        manikin = self._current_manikin()
        if manikin is None or manikin not in self.layout.manikin_ids:
            self.action_for["envelope"].setChecked(False)
            self.statusBar().showMessage("add a manikin to see its reach envelope", 8000)
            return
        side = self.details.shown_hand.get("hand", "right") if self.details.cell else "right"
        side = side if side in ("right", "left") else "right"
        self.manikins.set_envelope_visible(manikin, side, visible)
        self.set_reach_envelope(manikin, side, visible)

    def _on_point_clicked(self, point_id: str) -> None:
        if self.state.results is not None and self._current_manikin() is not None:
            self.select_cell(point_id, self._current_manikin())
        else:
            self.tree.select("point", point_id)
            self._show_properties("point", point_id)
            self.viewport.highlight(point_id)

    # -- tagging a control ---------------------------------------------------------------
    def tag_pick(self, pick) -> None:
        """A part was clicked in tag mode: fit a primitive to it (or to the patch of its
        surface around the click) and ask for the grasp in the tag dialog."""
        from workbench.core.patches import default_scope, grow_patch
        from workbench.ui.tag_dialog import TagDialog

        part = self.layout.part(pick.part_id)
        vertices, faces = self.viewport.meshes.arrays(part)
        patch = grow_patch(vertices, faces, pick.face_id)
        scope = default_scope(vertices)
        dialog = TagDialog(self.layout, part.id, vertices, faces, patch, scope, self,
                           anchor=pick.position)
        dialog.setObjectName("tag_dialog")
        dialog.preview_changed.connect(self.viewport.show_preview)
        self.viewport.show_patch(part.id, patch if scope == "patch" else None)
        patch_choice = dialog.findChild(QRadioButton, "tag_scope_patch")
        if patch_choice is not None:
            patch_choice.toggled.connect(
                lambda on, pid=part.id: self.viewport.show_patch(pid, patch if on else None))
        self.viewport.show_preview(dialog.primitive())
        dialog.finished.connect(lambda result, d=dialog: self._on_tag_finished(d, result))
        self.tag_dialog = dialog
        dialog.open()  # window-modal, and the event loop goes on (the view stays drawn)

    def _on_tag_finished(self, dialog, result: int) -> None:
        from PySide6.QtWidgets import QDialog

        self.viewport.show_preview(None)
        self.viewport.show_patch(None)
        self.tag_dialog = None
        if result == QDialog.DialogCode.Accepted:
            try:
                point = dialog.point()
            except ValueError as exc:
                self._critical("Cannot tag the control", str(exc))
            else:
                if self.add_items(f"Tag {point.label or point.id}", [point]):
                    self.tree.select("point", point.id)
                    self._show_properties("point", point.id)
                    self.viewport.highlight(point.id)
        dialog.deleteLater()

    # -- dragging a control (live posture) ---------------------------------------------
    def _drag_geometry(self) -> dict | None:
        """The product as the collision checks see it, for a drag: the last analysis'
        geometry if it is for these parts, else the 3D view's meshes (already loaded),
        a big part's clustered at once (``io.geometry.quick_collision_copy``)."""
        from workbench.io.geometry import quick_collision_copy

        if not self.runner.collisions:
            return None
        geometry = self.runner.geometry_for(self.layout)
        if geometry is not None:
            return geometry
        out = {}
        for part in self.layout.parts:
            if part.id in self.viewport.errors:
                continue
            try:
                out[part.id] = quick_collision_copy(*self.viewport.meshes.arrays(part))
            except ValueError:
                continue
        return out

    def begin_drag(self, point_id: str) -> None:
        """A marker is being dragged: from now on every mouse move re-solves that point
        for the manikin on show (``core.live.LiveCell``) and redraws its posture."""
        from workbench.core.live import LiveCell

        manikin = self._current_manikin()
        if manikin is None:
            return
        self._recompute_timer.stop()
        point = self.layout.point(point_id)
        on_control = self._moves_with_part(point)
        items = [point] if not on_control else [self.layout.part(point.part)] + [
            p for p in self.layout.points if p.part == point.part]
        live = LiveCell(self.layout, point_id, manikin, self._drag_geometry(),
                        move_part=on_control)
        self._drag = {"point": point_id, "manikin": manikin, "live": live,
                      "before": items, "times": []}
        self.selected_cell = (point_id, manikin)
        self.tree.select("point", point_id)
        self.statusBar().showMessage(f"moving {point.label or point_id}...")

    def _moves_with_part(self, point) -> bool:
        """Dragging a point moves its part too when the part is the control itself (a
        knob, a handle: small, ``core.patches.default_scope``), not a cabinet it sits on."""
        from workbench.core.patches import default_scope

        if point.part is None or point.part not in self.layout.part_ids:
            return False
        try:
            vertices, _ = self.viewport.meshes.arrays(self.layout.part(point.part))
        except ValueError:
            return False
        return default_scope(vertices) == "part"

    def drag_to(self, point_id: str, translation_m) -> None:
        """One mouse move of a drag: the control moves, its posture and flags follow."""
        import time

        drag = self._drag
        if drag is None or drag["point"] != point_id:
            return
        t0 = time.perf_counter()
        live = drag["live"]
        cell = live.update(np.asarray(translation_m, dtype=float))
        part, points = live.moved()
        changes = [edits.Change("point", self.layout.point(p.id), p) for p in points]
        if part is not None:
            changes.insert(0, edits.Change("part", self.layout.part(part.id), part))
        edits.apply_changes(self.layout, changes)  # live, not undoable: end_drag pushes one
        self.state.set_live_cell(point_id, cell)
        manikin = drag["manikin"]
        label = _item_label(self.layout, "point", point_id)
        if t0 - drag.get("details_at", 0.0) > DRAG_PANEL_INTERVAL_S:  # read at human speed
            drag["details_at"] = t0
            self.details.show_cell(cell, label, self.state.manikin_label(manikin))
        try:
            self.viewport.show_posture(point_id, manikin, frame=False)
        except KeyError:
            pass
        drag["times"].append(time.perf_counter() - t0)
        d = np.asarray(translation_m, dtype=float) * 1000.0
        self.statusBar().showMessage(
            f"moving {label}: {d[0]:+.0f}, {d[1]:+.0f}, {d[2]:+.0f} mm - "
            f"{cell['status']}: {cell.get('reason', '')}")

    def end_drag(self, point_id: str, translation_m) -> None:
        """The drag ended: the move becomes one undo step and the analysis catches up."""
        drag = self._drag
        if drag is None or drag["point"] != point_id:
            return
        self.drag_to(point_id, translation_m)
        self._drag = None
        self.details.show_cell(self.state.cell(point_id, drag["manikin"]),
                               _item_label(self.layout, "point", point_id),
                               self.state.manikin_label(drag["manikin"]))
        self.last_drag_times = drag["times"]
        drag["live"].close()
        before = drag["before"]
        now = [self.layout.part(b.id) if isinstance(b, Part) else self.layout.point(b.id)
               for b in before]
        changes = [edits.Change("part" if isinstance(b, Part) else "point", b, n)
                   for b, n in zip(before, now, strict=True) if b != n]
        label = _item_label(self.layout, "point", point_id)
        self.edit(f"Move {label}", changes, applied=True)
        self.statusBar().showMessage(f"moved {label}", 8000)
        self._schedule_recompute()

    def cancel_drag(self, point_id: str) -> None:
        """Esc during a drag: everything goes back to where it was."""
        drag = self._drag
        if drag is None:
            return
        self._drag = None
        drag["live"].close()
        edits.apply_changes(self.layout, edits.replace_changes(self.layout, drag["before"]))
        self.state.set_live_cell(point_id, None)
        self.statusBar().showMessage("move cancelled", 8000)
        if self.selected_cell is not None:
            self.select_cell(*self.selected_cell)

    # -- the algorithm's stages for the selected cell -----------------------------------
    def _offer_stages(self) -> None:
        from workbench.core.stages import stage_postures

        cell = self.details.cell
        if cell is None or self.selected_cell is None or self.state.is_stale(
                *self.selected_cell):
            self.details.set_stages([])
            return
        point_id, manikin_id = self.selected_cell
        side = self.details.shown_hand.get("hand")
        if side not in ("right", "left"):
            self.details.set_stages([])
            return
        key = (point_id, manikin_id, side)
        stamp = (self.layout.point(point_id), self._manikin_item(manikin_id))
        cached = self._stage_cache.get(key)
        if cached is None or cached[0] != stamp:
            try:
                stages = stage_postures(self.layout, point_id, manikin_id, side)
            except (KeyError, ValueError) as exc:
                log.info("no stages for %s/%s: %s", point_id, manikin_id, exc)
                stages = []
            cached = (stamp, stages)
            self._stage_cache[key] = cached
        self.details.set_stages(cached[1])

    def _manikin_item(self, manikin_id: str):
        try:
            return self.layout.manikin(manikin_id)
        except KeyError:
            return manikin_id

    def show_stage(self, index: int) -> None:
        """Draw the posture after stage ``index`` (0-3) of the seed paper's algorithm, or
        the analysed result (-1), for the selected cell's hand on show."""
        if self.selected_cell is None:
            return
        point_id, manikin_id = self.selected_cell
        side = self.details.shown_hand.get("hand")
        try:
            if index < 0:
                self.viewport.scene.show_posture(point_id, manikin_id,
                                                 side if side in ("right", "left") else None)
            else:
                stages = self.details.stages
                cell = self.state.cell(point_id, manikin_id) or {}
                self.viewport.scene.show_hands(point_id, manikin_id, [stages[index]],
                                               cell.get("status"))
        except (KeyError, IndexError) as exc:
            self.statusBar().showMessage(f"stage not shown: {exc}", 8000)
            return
        self.viewport.request_render()

    # -- analysis -----------------------------------------------------------------------
    def run_analysis(self) -> None:
        """Analyse the layout as it is now, off the GUI thread (Analysis > Run)."""
        if not self.layout.points:
            self.statusBar().showMessage("nothing to analyse: the layout has no points", 8000)
            return
        self.runner.start(self.layout, self.path)

    def _on_analysis_started(self) -> None:
        self.progress_bar.setRange(0, 0)
        self.progress_bar.show()
        self.cancel_button.show()
        self.action_for["cancel_analysis"].setEnabled(True)
        self.statusBar().showMessage("analysing...")

    def _on_analysis_progress(self, done: int, total: int, message: str) -> None:
        self.progress_bar.setRange(0, max(total, 1))
        self.progress_bar.setValue(done)
        self.progress_bar.setFormat(f"{message.split(':')[0]} %v/%m")
        self.statusBar().showMessage(message)

    def _analysis_ended(self) -> None:
        self.progress_bar.hide()
        self.cancel_button.hide()
        self.action_for["cancel_analysis"].setEnabled(False)

    def _on_analysis_finished(self, results: dict, seconds: float, analysed,
                              partial: bool = False) -> None:
        self._analysis_ended()
        if partial and self.state.results is not None:
            from workbench.core.analysis import merge_results

            try:
                results = merge_results(self.state.results, results, analysed,
                                        missing="drop")
            except (ValueError, KeyError) as exc:  # results of other settings: start over
                log.info("incremental results not merged (%s): analysing everything", exc)
                self.run_analysis()
                return
        self.show_results(results, analysed)
        self._schedule_recompute()  # edits made while it ran
        s = self.state.summary() or {}
        self.statusBar().showMessage(
            f"analysed {len(results.get('cells', []))} cells in {seconds:.1f} s: "
            f"{s.get('ok', 0)} ok, {s.get('warning', 0)} warnings, "
            f"{s.get('problem', 0)} problems", 15000)

    def _on_analysis_failed(self, title: str, message: str) -> None:
        self._analysis_ended()
        self.statusBar().showMessage(title, 15000)
        QMessageBox.critical(self, title, message)

    def _on_analysis_cancelled(self) -> None:
        self._analysis_ended()
        self.statusBar().showMessage("analysis cancelled", 8000)

    # -- files in -----------------------------------------------------------------------
    def open_dialog(self) -> None:
        start = os.path.dirname(self.path) if self.path else str(Path.cwd())
        path, _ = QFileDialog.getOpenFileName(self, "Open a layout or session", start,
                                              _OPEN_FILTER)
        if path:
            self.open_file(path)

    def open_file(self, path: os.PathLike | str) -> bool:
        """Open a layout or session file; on failure show why and keep what is open.

        The file is read first (a file that cannot be opened does not ask about unsaved
        edits), then :meth:`replace_document` asks before it takes the window's place.
        Returns True when the file was opened.
        """
        path = os.fspath(path)
        try:
            doc = load_document(path)
        except LayoutFileError as exc:
            self._critical("Cannot open the file",
                           _problem_text(f"{path} could not be opened:", exc.problems))
            return False
        except OSError as exc:
            self._critical("Cannot open the file",
                           f"{path} could not be read: {exc.strerror or exc}")
            return False
        except Exception as exc:  # a bug: a message, not a traceback on the user's screen
            log.exception("opening %s failed", path)
            self._critical("Cannot open the file",
                           f"{path} could not be opened: {type(exc).__name__}: {exc}")
            return False
        opened = (self.replace_document("opening another file", doc.layout, path,
                                        doc.results, doc.view)
                  if isinstance(doc, Session)
                  else self.replace_document("opening another file", doc, path))
        if not opened:
            return False
        self.add_recent_file(path)
        if not self.statusBar().currentMessage():
            self.statusBar().showMessage(f"opened {path}", 8000)
        if self.auto_analyse and self.state.results is None and self.layout.points:
            self.run_analysis()
        return True

    # -- importing meshes -------------------------------------------------------------
    def import_mesh_dialog(self) -> None:
        start = os.path.dirname(self.path) if self.path else str(Path.cwd())
        paths, _ = QFileDialog.getOpenFileNames(self, "Import meshes", start, _MESH_FILTER)
        if paths:
            self.import_meshes(paths)

    def _ask_units(self, paths: list[str]) -> str | None:
        """Which units the files' coordinates are in: :data:`UNITS_FROM_FILE` first (many
        files say), or one the user knows better; None when cancelled."""
        from PySide6.QtWidgets import QInputDialog

        from workbench.core.scene import MESH_UNITS

        names = ", ".join(Path(p).name for p in paths[:3]) + (" ..." if len(paths) > 3 else "")
        unit, ok = QInputDialog.getItem(self, "Mesh units",
                                        f"The coordinates of {names} are in:",
                                        [UNITS_FROM_FILE, *MESH_UNITS], 0, False)
        return unit if ok else None

    def import_meshes(self, paths, units: str | None = None) -> bool:
        """Add the parts of mesh files to the layout (read off the GUI thread; one undo
        step per import). ``units`` None asks; :data:`UNITS_FROM_FILE` lets the loader
        decide from the file. Returns False when nothing was started."""
        from workbench.ui.workers import BackgroundCall

        paths = [os.path.abspath(os.fspath(p)) for p in paths]
        if not paths:
            return False
        units = units if units is not None else self._ask_units(paths)
        if units is None:
            return False
        self.statusBar().showMessage(f"reading {', '.join(Path(p).name for p in paths)}...")
        self.progress_bar.setRange(0, 0)
        self.progress_bar.show()
        read_units = None if units == UNITS_FROM_FILE else units
        call = BackgroundCall(lambda: _read_meshes(paths, read_units), self)
        call.done.connect(self._on_meshes_read)
        call.failed.connect(self._on_meshes_failed)
        self._calls.add(call)
        call.finished.connect(lambda c=call: self._calls.discard(c))
        call.start()
        return True

    def _on_meshes_read(self, read: list) -> None:
        if self._closed:
            return
        self.progress_bar.hide()
        from workbench.core.scene import MeshRef

        taken = set(self.layout.part_ids)
        parts = []
        for path, units, sha, loaded in read:
            self.viewport.remember_mesh(MeshRef(Path(path).as_posix(), units, sha), loaded)
            names = list(loaded.part_names)
            nodes = names if len(names) > 1 else [None]
            for node in nodes:
                name = node or Path(path).stem
                pid = edits.unique_id(name, taken)
                taken.add(pid)
                parts.append(Part(pid, name, MeshRef(Path(path).as_posix(), units, sha),
                                  node))
        if self.add_items(f"Import {len(parts)} part(s)", parts):
            self.viewport.view("fit")
            self.statusBar().showMessage(
                f"imported {len(parts)} part(s): {', '.join(p.name for p in parts[:6])}", 10000)

    def _on_meshes_failed(self, message: str) -> None:
        if self._closed:
            return
        self.progress_bar.hide()
        self._critical("Cannot import the mesh", message)

    # -- drag and drop ------------------------------------------------------------------
    @staticmethod
    def _dropped_paths(event) -> list[str]:
        mime = event.mimeData()
        if not mime.hasUrls():
            return []
        return [u.toLocalFile() for u in mime.urls() if u.isLocalFile()]

    def dragEnterEvent(self, event) -> None:
        paths = self._dropped_paths(event)
        if paths and all(Path(p).suffix.lower() in (*_MESH_SUFFIXES, ".json") for p in paths):
            event.acceptProposedAction()
        else:
            event.ignore()

    def dropEvent(self, event) -> None:
        """Dropped layout or session files are opened; dropped meshes imported."""
        paths = self._dropped_paths(event)
        event.acceptProposedAction()
        documents = [p for p in paths if p.lower().endswith(".json")]
        meshes = [p for p in paths if Path(p).suffix.lower() in _MESH_SUFFIXES]
        if documents:
            self.open_file(documents[0])
        elif meshes:
            self.import_meshes(meshes)

    def _critical(self, title: str, text: str) -> None:
        self.statusBar().showMessage(title, 15000)
        QMessageBox.critical(self, title, text)

    # -- recent files (QSettings) -------------------------------------------------------
    def recent_files(self) -> list[str]:
        value = self.settings.value("recent_files", [])
        if isinstance(value, str):  # an INI file stores a one-item list as a string
            value = [value] if value else []
        return [str(v) for v in (value or [])]

    def add_recent_file(self, path: os.PathLike | str) -> None:
        path = os.path.abspath(os.fspath(path))
        files = [path] + [p for p in self.recent_files() if p != path]
        self.settings.setValue("recent_files", files[:MAX_RECENT])
        self._fill_recent_menu()

    def _fill_recent_menu(self) -> None:
        menu = self.recent_menu
        menu.clear()
        files = self.recent_files()
        for i, path in enumerate(files):
            action = menu.addAction(f"&{(i + 1) % 10} {Path(path).name}")
            action.setToolTip(path)
            action.setStatusTip(path)
            action.triggered.connect(lambda _c=False, p=path: self.open_file(p))
        if files:
            menu.addSeparator()
            menu.addAction("Clear the list", self._clear_recent)
        menu.setEnabled(bool(files))

    def _clear_recent(self) -> None:
        self.settings.remove("recent_files")
        self._fill_recent_menu()

    # -- files out ----------------------------------------------------------------------
    def _ask_save_path(self, title: str, suffix: str, file_filter: str) -> str | None:
        base = Path(self.path).with_suffix("") if self.path else Path.cwd() / "layout"
        path, _ = QFileDialog.getSaveFileName(self, title, f"{base}{suffix}", file_filter)
        return path or None

    def _need_results(self, what: str) -> bool:
        if self.state.results is None:
            QMessageBox.information(self, what, "Run the analysis first (Analysis > Run).")
            return False
        return True

    def save(self) -> bool:
        """File > Save: back to the file it came from, as what it was (a layout stays a
        layout, a session a session); a new layout asks where (Save As)."""
        if self.path is None or self.document_kind is None:
            return self.save_session_dialog()
        if self.document_kind == "session":
            return self.save_session(self.path)
        return self.save_layout(self.path)

    def save_session_dialog(self) -> bool:
        """File > Save As: a session (default) or a layout, by the filter chosen."""
        base = Path(self.path).name.removesuffix(".json").removesuffix(".session") \
            if self.path else "layout"
        folder = Path(self.path).parent if self.path else Path.cwd()
        filters = ";;".join(_SAVE_FILTERS.values())
        path, chosen = QFileDialog.getSaveFileName(self, "Save as",
                                                   str(folder / f"{base}.session.json"),
                                                   filters, _SAVE_FILTERS["session"])
        if not path:
            return False
        if chosen == _SAVE_FILTERS["layout"] and not path.endswith(".session.json"):
            return self.save_layout(path)
        return self.save_session(path)

    def _saved(self, path: os.PathLike | str, kind: str) -> None:
        self.path = os.path.abspath(os.fspath(path))
        self.document_kind = kind
        self.undo_stack.setClean()
        self.setWindowModified(False)
        if self.autosaver is not None:
            self.autosaver.discard()
        self.add_recent_file(path)
        self._update_title()
        self.statusBar().showMessage(f"saved {path}", 8000)

    def save_session(self, path: os.PathLike | str) -> bool:
        """Write the layout, its results and the camera to a session file."""
        return self._write("session", path, lambda: save_session(
            Session(self.layout, self.state.results, self._view_state()), path))

    def save_layout(self, path: os.PathLike | str) -> bool:
        """Write the layout alone (no results) to a layout file."""
        return self._write("layout", path, lambda: save_layout(self.layout, path))

    def _write(self, kind: str, path: os.PathLike | str, write: Callable[[], None]) -> bool:
        try:
            write()
        except LayoutFileError as exc:
            self._critical(f"Cannot save the {kind}",
                           _problem_text(f"{path} could not be saved:", exc.problems))
            return False
        self._saved(path, kind)
        return True

    def export_csv_dialog(self) -> None:
        if self._need_results("Export CSV"):
            path = self._ask_save_path("Export CSV", ".csv", "CSV (*.csv)")
            if path:
                self.export_csv(path)

    def export_csv(self, path: os.PathLike | str) -> bool:
        """Write the results as CSV (``workbench.io.report_csv``)."""
        from workbench.io.report_csv import write_results_csv

        try:
            rows = write_results_csv(self.state.results, path)
        except (OSError, ValueError) as exc:
            self._critical("Cannot export the CSV", f"{path} could not be written: {exc}")
            return False
        self.statusBar().showMessage(f"wrote {rows} rows to {path}", 8000)
        return True

    def export_pdf_dialog(self) -> None:
        if self._need_results("Export PDF"):
            path = self._ask_save_path("Export PDF", ".pdf", "PDF (*.pdf)")
            if path:
                self.export_pdf(path)

    def export_pdf(self, path: os.PathLike | str) -> bool:
        """Write the PDF report, with a picture of every cell's posture.

        The pictures are rendered offscreen on the GUI thread (OpenGL contexts are made
        there) from the 3D view's own mesh data, behind a window-modal progress dialog that
        can cancel; events are processed between pictures.
        """
        from workbench.io.report_pdf import write_report_pdf
        from workbench.render.snapshot import report_pictures

        results = self.state.results
        cells = [c for c in results.get("cells", []) if c["point"] in self.layout.point_ids
                 and c["manikin"] in self.layout.manikin_ids]
        dialog = QProgressDialog("Rendering the postures...", "Cancel", 0, len(cells) + 1,
                                 self)
        dialog.setWindowTitle("Export PDF")
        dialog.setWindowModality(Qt.WindowModality.WindowModal)
        dialog.setMinimumDuration(0)

        def progress(done: int, total: int, message: str = "") -> None:
            dialog.setValue(done)
            dialog.setLabelText(message)
            QApplication.processEvents()
            if dialog.wasCanceled():
                raise _Cancelled

        try:
            images, overview = report_pictures(self.layout, results,
                                               mesh_loader=self.viewport.meshes,
                                               progress=progress)
            dialog.setLabelText("Writing the report...")
            dialog.setValue(len(cells) + 1)
            pages = write_report_pdf(results, path, images=images, overview_png=overview)
        except _Cancelled:
            self.statusBar().showMessage("PDF export cancelled", 8000)
            return False
        except (OSError, ValueError, RuntimeError) as exc:
            self._critical("Cannot export the PDF", f"{path} could not be written: {exc}")
            return False
        finally:
            dialog.close()
            dialog.deleteLater()
        self.statusBar().showMessage(f"wrote {pages} pages to {path}", 8000)
        return True

    def screenshot_dialog(self) -> None:
        path = self._ask_save_path("Save a screenshot", ".png", "PNG pictures (*.png)")
        if path:
            self.screenshot(path)

    def screenshot(self, path: os.PathLike | str) -> bool:
        """Save the 3D view as a PNG."""
        if not self.viewport.grab_image().save(os.fspath(path), "PNG"):
            self._critical("Cannot save the screenshot", f"{path} could not be written")
            return False
        self.statusBar().showMessage(f"saved {path}", 8000)
        return True

    def grab_window_image(self):
        """The whole window as a QImage, with the 3D view painted in (``Viewport``)."""
        return self.viewport.grab_image(self)

    # -- settings and teardown ----------------------------------------------------------
    def _restore_window_state(self) -> None:
        geometry = self.settings.value("window/geometry")
        if isinstance(geometry, QByteArray | bytes) and geometry:
            self.restoreGeometry(QByteArray(geometry))
        state = self.settings.value("window/state")
        if isinstance(state, QByteArray | bytes) and state:
            self.restoreState(QByteArray(state))

    def _save_window_state(self) -> None:
        self.settings.setValue("window/geometry", self.saveGeometry())
        self.settings.setValue("window/state", self.saveState())
        self.settings.sync()

    def closeEvent(self, event: QCloseEvent) -> None:
        """Ask about unsaved edits; then stop the analysis, keep the window's state,
        delete the autosave and release VTK (``docs/stack.md``)."""
        if not self._closed and not self.confirm_discard("closing"):
            event.ignore()
            return
        if not self._closed:
            self._closed = True
            self._recompute_timer.stop()
            for call in list(self._calls):  # a mesh read or an envelope still going
                call.wait()
            if self.autosaver is not None:
                self.autosaver.stop()
                self.autosaver.discard()
            self.runner.shutdown()
            self._save_window_state()
            self.tree.close_model()
            self.table.close_model()
            self.properties.close_model()
            self.manikins.close_model()
            self.state.close()
            self.viewport.finalize()
        event.accept()
        super().closeEvent(event)
