"""File > Import Meshes (and mesh files dropped on the window): the parts of mesh and CAD
files added to the layout.

The files are read off the GUI thread (a STEP's reader runs in a child process for up to
minutes, ``docs/reliability.md``); the 3D view keeps what was read, so drawing the new parts
reads nothing again, and the parts are added as one undo step.
"""

from __future__ import annotations

import os
from collections.abc import Callable
from pathlib import Path

from PySide6.QtWidgets import QFileDialog, QInputDialog, QProgressBar

from workbench.core import edits
from workbench.core.scene import MESH_UNITS, MeshRef, Part
from workbench.io.meshes import SUPPORTED_SUFFIXES
from workbench.ui.editing import LayoutEditor
from workbench.ui.messages import Messages, dialog_folder
from workbench.ui.viewport import Viewport
from workbench.ui.workers import BackgroundCalls

__all__ = ["MESH_SUFFIXES", "UNITS_FROM_FILE", "MeshImporter", "is_mesh_file"]

#: The first choice of the import's units question: let ``io.meshes.load_mesh`` decide from
#: the file (glTF's metres, a STEP or COLLADA file's declared unit, else the CAD default mm).
UNITS_FROM_FILE = "as the file says (mm if it does not)"
#: What the import dialog offers and a drop imports: every suffix the mesh loader reads.
MESH_SUFFIXES = tuple(SUPPORTED_SUFFIXES)
_MESH_FILTER = ("Meshes and CAD (" + " ".join(f"*{s}" for s in MESH_SUFFIXES)
                + ");;All files (*)")


def is_mesh_file(path: str) -> bool:
    return Path(path).suffix.lower() in MESH_SUFFIXES


def _read_meshes(paths: list[str], units: str | None) -> list[tuple]:
    """Read mesh files (in a worker thread): ``(path, units, sha256, LoadedMesh)`` each;
    ``units`` None lets the loader decide from the file, and the unit it read in is kept."""
    from workbench.io.meshes import file_sha256, load_mesh

    out = []
    for p in paths:
        loaded = load_mesh(p, units=units)
        out.append((p, loaded.units, file_sha256(p), loaded))
    return out


class MeshImporter:
    """Adds the parts of mesh files to the layout.

    Parameters
    ----------
    editor : LayoutEditor
        Adds the parts (one undo step) to the layout on show.
    viewport : Viewport
        Keeps the meshes read, and frames the product with the new parts.
    messages : Messages
    calls : BackgroundCalls
        Where the files are read.
    progress : QProgressBar
        Busy while the files are read.
    path : callable
        The document's file, or None: the dialog starts in its folder.
    """

    def __init__(self, editor: LayoutEditor, viewport: Viewport, messages: Messages,
                 calls: BackgroundCalls, progress: QProgressBar, *,
                 path: Callable[[], str | None]) -> None:
        self.editor, self.viewport, self.messages = editor, viewport, messages
        self.calls, self.progress = calls, progress
        self._path = path

    def import_dialog(self) -> None:
        paths, _ = QFileDialog.getOpenFileNames(self.messages.parent, "Import meshes",
                                                dialog_folder(self._path()), _MESH_FILTER)
        if paths:
            self.import_meshes(paths)

    def ask_units(self, paths: list[str]) -> str | None:
        """Which units the files' coordinates are in: :data:`UNITS_FROM_FILE` first (many
        files say), or one the user knows better; None when cancelled."""
        names = ", ".join(Path(p).name for p in paths[:3]) + (" ..." if len(paths) > 3 else "")
        unit, ok = QInputDialog.getItem(self.messages.parent, "Mesh units",
                                        f"The coordinates of {names} are in:",
                                        [UNITS_FROM_FILE, *MESH_UNITS], 0, False)
        return unit if ok else None

    def import_meshes(self, paths, units: str | None = None) -> bool:
        """Add the parts of mesh files to the layout. ``units`` None asks;
        :data:`UNITS_FROM_FILE` lets the loader decide from the file. Returns False when
        nothing was started."""
        paths = [os.path.abspath(os.fspath(p)) for p in paths]
        if not paths:
            return False
        units = units if units is not None else self.ask_units(paths)
        if units is None:
            return False
        self.messages.status(f"reading {', '.join(Path(p).name for p in paths)}...")
        self.progress.setRange(0, 0)
        self.progress.show()
        read_units = None if units == UNITS_FROM_FILE else units
        self.calls.start(lambda: _read_meshes(paths, read_units), done=self._on_read,
                         failed=self._on_failed)
        return True

    def _on_read(self, read: list) -> None:
        self.progress.hide()
        taken = set(self.editor.layout.part_ids)
        parts = []
        for path, units, sha, loaded in read:
            ref = MeshRef(Path(path).as_posix(), units, sha)
            self.viewport.remember_mesh(ref, loaded)
            names = list(loaded.part_names)
            for node in names if len(names) > 1 else [None]:
                name = node or Path(path).stem
                pid = edits.unique_id(name, taken)
                taken.add(pid)
                parts.append(Part(pid, name, ref, node))
        if self.editor.add_items(f"Import {len(parts)} part(s)", parts):
            self.viewport.view("fit")
            self.messages.status(
                f"imported {len(parts)} part(s): {', '.join(p.name for p in parts[:6])}", 10000)

    def _on_failed(self, message: str) -> None:
        self.progress.hide()
        self.messages.critical("Cannot import the mesh", message)
