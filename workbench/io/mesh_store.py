"""The meshes read before, kept on disk: a file read again (a layout opened or analysed
again) comes back as it was read, without its reader.

Reading is the slow part of opening a product: importing trimesh alone takes 0.6 s, a STEP
is tessellated by OpenCASCADE in a child process for seconds, and the cleaning runs over
every vertex. What :func:`workbench.io.meshes.load_mesh` makes of a file depends only on
the file's bytes, the reading's options (its units and split) and the code that reads it,
so an entry is keyed by all three: the file's SHA-256 and name (a single body is named
after it), the options, and a digest of this package's sources and of the readers'
versions (:func:`reader_digest`). A changed file, a changed option or an updated
workbench misses and reads the file anew. The parts are kept
before their placement, which a layout edits often and costs nothing to apply.

An entry is one ``.npz`` file of plain arrays and a JSON account (read with
``allow_pickle=False``: nothing in it can run); it is written to a temporary name and
renamed, so a reader never sees half of one. One that cannot be read (damaged, truncated,
from another version) is deleted and the file read instead; the store never makes a
reading fail. At most :data:`MAX_ENTRIES` entries and :data:`MAX_TOTAL_MB` are kept, the
least recently used going first.

``WORKBENCH_MESH_CACHE``: ``off`` (or ``0``) reads every file every time; a folder keeps
the entries there. By default they go to the user's cache folder
(``$XDG_CACHE_HOME/ergonomics-workbench/meshes``, ``~/.cache/...`` when unset).

No Qt and no VTK here.
"""

from __future__ import annotations

import functools
import hashlib
import importlib.metadata
import json
import os
import pathlib
import sys
import time
from dataclasses import dataclass

import numpy as np

__all__ = [
    "CACHE_ENV",
    "MAX_ENTRIES",
    "MAX_TOTAL_MB",
    "Reading",
    "cache_dir",
    "reader_digest",
]

#: The environment variable that turns the store off (``off``) or puts it in a folder.
CACHE_ENV = "WORKBENCH_MESH_CACHE"
#: How many readings are kept, and how many MiB in all (an ENGINEERING CHOICE: a few
#: dozen products of a few hundred thousand triangles each).
MAX_ENTRIES = 64
MAX_TOTAL_MB = 2048
#: Bump when the entries' layout changes (older entries are then misses).
_FORMAT = 1
#: The packages whose code reads a mesh: a new version may read a file otherwise.
_READERS = ("trimesh", "cascadio", "pymeshlab", "numpy")
_SUFFIX = ".npz"


def cache_dir() -> pathlib.Path | None:
    """The folder of the store, or None when ``WORKBENCH_MESH_CACHE`` turns it off."""
    chosen = os.environ.get(CACHE_ENV, "").strip()
    if chosen.lower() in ("off", "0", "no", "false"):
        return None
    if chosen:
        return pathlib.Path(chosen)
    if sys.platform == "win32":
        base = os.environ.get("LOCALAPPDATA") or pathlib.Path.home() / "AppData" / "Local"
    elif sys.platform == "darwin":
        base = pathlib.Path.home() / "Library" / "Caches"
    else:
        base = os.environ.get("XDG_CACHE_HOME") or pathlib.Path.home() / ".cache"
    return pathlib.Path(base) / "ergonomics-workbench" / "meshes"


@functools.cache
def reader_digest() -> str:
    """SHA-256 of the workbench's version, the sources of ``workbench.io`` (the readers,
    the cleaning, the unit rules) and the reading packages' versions: what a reading's
    result depends on besides the file and its options."""
    from workbench import __version__

    h = hashlib.sha256(f"format {_FORMAT}, workbench {__version__}".encode())
    here = pathlib.Path(__file__).resolve().parent
    for source in sorted(here.glob("*.py")):
        h.update(source.name.encode())
        h.update(source.read_bytes())
    for package in _READERS:
        try:
            version = importlib.metadata.version(package)
        except importlib.metadata.PackageNotFoundError:
            version = "absent"
        h.update(f"{package} {version}".encode())
    return h.hexdigest()


@dataclass(frozen=True)
class Reading:
    """What a file's reading made of it, before its placement: the unit it was read in, its
    parts ``(name, vertices (n, 3) m, faces (m, 3), colour (4,) or None)`` and the account
    of what was done (``LoadedMesh.report``'s lines)."""

    units: str
    parts: tuple[tuple[str, np.ndarray, np.ndarray, np.ndarray | None], ...]
    report: tuple[str, ...]


class Entry:
    """The store's place for one reading: a file's bytes, under its name (a single body is
    named after the file's stem), read with these options."""

    def __init__(self, folder: pathlib.Path, file_sha256: str, file_name: str,
                 units: str | None, split: str):
        key = hashlib.sha256(json.dumps(
            [file_sha256, file_name, units, split, reader_digest()]).encode()).hexdigest()
        self.folder, self.file_sha256 = folder, file_sha256
        self.path = folder / f"{key}{_SUFFIX}"

    def get(self) -> Reading | None:
        """The reading kept here, or None (none kept, or one that cannot be read: then it
        is deleted). A reading found is marked as just used."""
        try:
            with open(self.path, "rb") as f, np.load(f, allow_pickle=False) as z:
                meta = json.loads(bytes(z["meta"]).decode("utf-8"))
                if meta.get("format") != _FORMAT:
                    raise ValueError("another format")
                parts = []
                for i, (name, coloured) in enumerate(zip(meta["names"], meta["coloured"],
                                                         strict=True)):
                    vertices, faces = z[f"v{i}"], z[f"f{i}"]
                    if vertices.ndim != 2 or vertices.shape[1] != 3 or faces.ndim != 2 \
                            or faces.shape[1] != 3:
                        raise ValueError(f"part {i}: arrays of the wrong shape")
                    parts.append((str(name), vertices, faces, z[f"c{i}"] if coloured else None))
                when = time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime(meta["read_at"]))
                report = (*meta["report"],
                          f"taken from the store of meshes read before ({self.folder}): the "
                          f"same bytes, read with the same options on {when}")
                reading = Reading(str(meta["units"]), tuple(parts), report)
        except OSError:  # none kept (or no folder to keep it in)
            return None
        except Exception:  # damaged, truncated, foreign: the file is read anew
            _drop(self.path)
            return None
        try:
            os.utime(self.path)  # the least recently used go first
        except OSError:
            pass
        return reading

    def put(self, reading: Reading) -> None:
        """Keep a reading (atomically), then drop the least recently used beyond the
        store's limits. Never raises: a store that cannot be written is no store."""
        meta = {"format": _FORMAT, "units": reading.units, "report": list(reading.report),
                "names": [p[0] for p in reading.parts],
                "coloured": [p[3] is not None for p in reading.parts],
                "read_at": time.time()}
        arrays = {"meta": np.frombuffer(json.dumps(meta).encode("utf-8"), dtype=np.uint8)}
        for i, (_, vertices, faces, colour) in enumerate(reading.parts):
            arrays[f"v{i}"], arrays[f"f{i}"] = vertices, faces
            if colour is not None:
                arrays[f"c{i}"] = colour
        tmp = self.path.with_name(f"{self.path.stem}.{os.getpid()}.tmp")
        try:
            self.folder.mkdir(parents=True, exist_ok=True)
            with open(tmp, "wb") as f:
                np.savez(f, **arrays)
            os.replace(tmp, self.path)
        except OSError:
            _drop(tmp)
            return
        _evict(self.folder)


def _drop(path: pathlib.Path) -> None:
    try:
        path.unlink(missing_ok=True)
    except OSError:
        pass


def _evict(folder: pathlib.Path) -> None:
    """Delete the least recently used entries beyond :data:`MAX_ENTRIES` and
    :data:`MAX_TOTAL_MB`."""
    try:
        entries = []
        for p in folder.glob(f"*{_SUFFIX}"):
            st = p.stat()
            entries.append((st.st_mtime, st.st_size, p))
    except OSError:
        return
    entries.sort(reverse=True)  # the most recently used first
    total = 0
    for i, (_, size, p) in enumerate(entries):
        total += size
        if i >= MAX_ENTRIES or total > MAX_TOTAL_MB * 2**20:
            _drop(p)
