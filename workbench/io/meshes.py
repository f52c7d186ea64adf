"""Mesh files in, clean named triangle meshes in metres out.

One loader per backend turns a file into plain arrays in the file's own units; a registry
keyed by suffix (:data:`MESH_FORMATS`) picks it, as trimesh's ``exchange/load.py``
merges its per-format tables. Everything after that is shared: the unit decision, the
conversion to metres, the checks for non-finite coordinates, the cleaning (each step
counted in :attr:`LoadedMesh.report`), the split into parts and the placement.

Backends and why:

- **trimesh** reads STL, OBJ, PLY, OFF, glTF/GLB and 3MF in-process (pure Python/numpy,
  no crash risk; 3MF needs lxml and networkx). Its time and memory are bounded by
  bounding its input before it parses: see :func:`_check_trimesh_input`.
- **cascadio** (OpenCASCADE) reads STEP and IGES into a GLB that trimesh parses, in a
  child process (:mod:`workbench.io._loader_runner`): one misspelt entity name in a STEP
  segfaults OpenCASCADE, and an absurd coordinate makes it loop or allocate for minutes.
  OpenCASCADE reads a damaged STEP in part without an error, so a STEP is refused when
  it refers to entities it never defines (a file cut short; checked before the child
  starts) or when OpenCASCADE's output says entities failed to parse.
- **pymeshlab** reads 3DS, COLLADA, VRML, X3D and OpenCTM, which trimesh lacks, in a
  child process too: its loaders segfault, abort or hang on broken files
  (``docs/stack.md``; a 3DS with bad face indices segfaults).

A child process has a wall-clock limit (:data:`LOAD_TIMEOUT_S`) and a memory limit
(:data:`LOAD_MEMORY_LIMIT_MB`); a crash, a hang or a runaway allocation costs an error
message, never the application.

Coordinates are kept as the file stores them: no format's up-axis convention is applied
(glTF's +Y up, COLLADA's ``up_axis``); orienting a product is the placement's job.

The parts: :mod:`workbench.io.mesh_formats` (formats, units, limits, the mesh types),
:mod:`workbench.io._mesh_backends` (one reader per library), :mod:`workbench.io.simplify`
(collision copies); this module reads a file through them and is the public API.
No Qt and no VTK here.
"""

from __future__ import annotations

import hashlib
import os
import pathlib
from dataclasses import dataclass

import numpy as np

from workbench.core.transforms import check_transform
from workbench.io import _mesh_clean as clean
from workbench.io import mesh_store
from workbench.io._cad_text import DeclaredUnit, iges_declared_unit, step_declared_units
from workbench.io._mesh_backends import _LOADERS, _count, _RawPart, _RawScene
from workbench.io._reading_order import reading_names, reading_order
from workbench.io.mesh_formats import (
    _SPLITS,
    _UNITS_FIXED_BY_READER,
    LOAD_MEMORY_LIMIT_MB,
    LOAD_TIMEOUT_S,
    MAX_3MF_XML_MB,
    MAX_FILE_MB,
    MESH_FORMATS,
    SUPPORTED_SUFFIXES,
    UNITS_TO_M,
    LoadedMesh,
    MeshError,
    MeshFormat,
    MeshPart,
    _error,
    canonical_units,
)
from workbench.io.simplify import CLUSTER_CELL_M, DECIMATE_TIMEOUT_S, decimate

__all__ = [
    "CLUSTER_CELL_M",
    "DECIMATE_TIMEOUT_S",
    "LOAD_MEMORY_LIMIT_MB",
    "LOAD_TIMEOUT_S",
    "MAX_3MF_XML_MB",
    "MAX_FILE_MB",
    "MESH_FORMATS",
    "SUPPORTED_SUFFIXES",
    "UNITS_TO_M",
    "CadUnits",
    "LoadedMesh",
    "MeshError",
    "MeshFormat",
    "MeshPart",
    "cad_units",
    "canonical_units",
    "decimate",
    "file_sha256",
    "load_mesh",
]


def _check_placement(path: pathlib.Path, placement) -> np.ndarray | None:
    """``placement`` as a proper rigid 4x4 (``core.transforms.check_transform``: scaling
    belongs to ``units`` and mirroring would turn faces inside out), or fail naming the file
    and the defect."""
    if placement is None:
        return None
    try:
        return check_transform(placement, "placement")
    except ValueError as exc:
        raise _error(path, str(exc)) from exc


def _decide_units(path: pathlib.Path, raw: _RawScene, units: str | None) -> tuple[str, str]:
    """Pick the unit the coordinates are read in and say why, for the report."""
    if units is None:
        if raw.unit_problem:
            raise _error(
                path,
                f"declares a unit of {raw.unit_problem}, not one of mm, cm, m, in; "
                "pass units= to say what its coordinates are in",
            )
        if raw.declared_units:
            return raw.declared_units, raw.unit_source
        return "mm", "the file has no unit, so the CAD default; pass units= if wrong"
    if raw.unit_problem:
        return units, f"as asked, although the file declares {raw.unit_problem}"
    if raw.declared_units and units != raw.declared_units:
        return units, f"as asked, although the file says {raw.declared_units} ({raw.unit_source})"
    return units, "as asked"


@dataclass(frozen=True)
class CadUnits:
    """The unit a STEP or IGES file declares, and what a ``units`` given for it means
    (:func:`cad_units`). OpenCASCADE reads such a file in the unit it declares and hands
    the coordinates over in one of its own (metres for a STEP, millimetres for an IGES), so
    a ``units`` can only say the file's unit, never choose another.

    Attributes
    ----------
    verdict : {"agrees", "reader", "unread", "contradicts"}
        ``units`` is None or names the unit the file declares; names the unit the reader
        hands over in, which layouts had to say before the file's own unit was read (taken
        as "the file's unit"); the file's unit could not be read (``units`` is taken,
        unchecked); ``units`` names another unit than the file's.
    declared : str
        The file's unit as a person reads it (``millimetres (SI_UNIT(.MILLI.,.METRE.))``),
        empty when it could not be read.
    unit : str or None
        The file's unit as ``units`` spells it (``"mm"``); None when the file declares one
        no ``units`` names (a foot, or different units for different parts) or none.
    handed_over : str
        The unit the reader hands the coordinates over in.
    fmt : str
        ``"STEP"`` or ``"IGES"``.
    """

    verdict: str
    declared: str
    unit: str | None
    handed_over: str
    fmt: str

    @property
    def write(self) -> str:
        """What a layout's ``units`` should say: the file's unit, or the reader's when no
        ``units`` names the file's."""
        return self.unit or self.handed_over


def _declared_cad_units(path: pathlib.Path, suffix: str) -> tuple[DeclaredUnit, ...]:
    if MESH_FORMATS[suffix].name == "IGES":
        unit = iges_declared_unit(path)
        return (unit,) if unit else ()
    try:
        return step_declared_units(path.read_bytes())
    except OSError:  # the reader says why, in its own words
        return ()


def cad_units(path: os.PathLike | str, units: str | None = None) -> CadUnits | None:
    """What ``units`` means for a STEP or IGES file, from the unit its text declares (the
    ``SI_UNIT`` or ``CONVERSION_BASED_UNIT`` of a STEP's unit contexts, an IGES's Global
    unit flag), without reading its geometry: ``workbench validate`` and the loader judge
    a layout's units alike. None for a file of another format (by its suffix).

    Raises
    ------
    ValueError
        For a ``units`` that is no unit (:func:`canonical_units`).
    """
    path = pathlib.Path(path)
    suffix = path.suffix.lower()
    if suffix not in _UNITS_FIXED_BY_READER:
        return None
    if units is not None:
        units = canonical_units(units)
    handed_over, _ = _UNITS_FIXED_BY_READER[suffix]
    fmt = MESH_FORMATS[suffix].name
    declared = _declared_cad_units(path, suffix)
    if not declared:
        return CadUnits("unread", "", None, handed_over, fmt)
    unit = declared[0].name if len(declared) == 1 else None
    text = " and ".join(d.describe() for d in declared)
    if len(declared) > 1:
        text += ", for different parts"
    if units is None or units == unit:
        verdict = "agrees"
    elif units == handed_over:
        verdict = "reader"
    else:
        verdict = "contradicts"
    return CadUnits(verdict, text, unit, handed_over, fmt)


def _cad_read_units(cad: CadUnits, units: str | None) -> tuple[str, str]:
    """The unit a STEP's or IGES's coordinates are recorded in, and why, for the report."""
    if cad.verdict == "unread":
        return units or cad.handed_over, ("its unit could not be read from the file, so "
                                          "OpenCASCADE's reading of it is taken")
    if cad.verdict == "reader":
        return units, (f"as asked, the unit OpenCASCADE hands a {cad.fmt} over in; the file "
                       f"declares {cad.declared}")
    if units is not None:
        return units, f"as asked, and as the file declares: {cad.declared}"
    return cad.write, f"the file declares {cad.declared}"


def _cad_units_problem(cad: CadUnits, units: str) -> str:
    """Why ``units`` cannot apply to a STEP or IGES whose own unit contradicts it."""
    if cad.unit is None:
        say = f"leave units out or say {cad.handed_over!r}, the unit OpenCASCADE hands it over in"
    else:
        say = f"leave units out or say {cad.unit!r}"
    return (f"units={units!r} contradicts the file, which declares {cad.declared}: "
            f"OpenCASCADE reads a {cad.fmt} in the unit it declares; {say}")


def _clean_part(
    vertices: np.ndarray, faces: np.ndarray
) -> tuple[np.ndarray, np.ndarray, dict[str, int]]:
    """Merge duplicates, drop degenerate faces, drop unused vertices; count each step."""
    vertices, faces, merged = clean.merge_duplicate_vertices(vertices, faces)
    degenerate = clean.degenerate_face_mask(vertices, faces)
    faces = faces[~degenerate]
    vertices, faces, unreferenced = clean.remove_unreferenced_vertices(vertices, faces)
    counts = {"merged": merged, "degenerate": int(degenerate.sum()), "unused": unreferenced}
    return vertices, faces, counts


def _concatenate(parts: list[_RawPart]) -> tuple[np.ndarray, np.ndarray]:
    offsets = np.cumsum([0] + [len(part.vertices) for part in parts[:-1]])
    vertices = np.concatenate([part.vertices for part in parts])
    faces = np.concatenate(
        [np.asarray(p.faces, dtype=np.int64) + o for p, o in zip(parts, offsets, strict=True)]
    )
    return vertices, faces


def _unique_names(names: list[str]) -> list[str]:
    """Make names unique by numbering repeats ``name_2``, ``name_3``... in order."""
    used: set[str] = set()
    out = []
    for name in names:
        base = name or "part"
        candidate, k = base, 1
        while candidate in used:
            k += 1
            candidate = f"{base}_{k}"
        used.add(candidate)
        out.append(candidate)
    return out


def _common_colour(parts: list[_RawPart]) -> np.ndarray | None:
    colours = {None if p.colour is None else tuple(p.colour) for p in parts}
    return np.array(colours.pop()) if len(colours) == 1 and None not in colours else None


def _check_readable(path: pathlib.Path) -> None:
    """Fail before any library sees the file when it is missing, unreadable or empty."""
    if not path.exists():
        raise _error(path, "no such file")
    if not path.is_file():
        raise _error(path, "not a regular file")
    try:
        size = path.stat().st_size
        with path.open("rb"):
            pass
    except OSError as exc:
        raise _error(path, f"cannot be read: {exc.strerror or exc}") from exc
    if size == 0:
        raise _error(path, "the file is empty (0 bytes)")
    if size > MAX_FILE_MB * 2**20:
        raise _error(
            path,
            f"the file has {size / 2**20:.0f} MB, more than the {MAX_FILE_MB} MB the "
            "workbench reads (MAX_FILE_MB); decimate it in a CAD or mesh tool first",
        )


def _scaled_parts(
    path: pathlib.Path, parts: list[_RawPart], scale: float, units: str, suffix: str
) -> list[_RawPart]:
    """Check the raw arrays once and convert them to metres.

    Non-finite coordinates are refused, not repaired: they mean a broken exporter and a
    silently dropped vertex would leave a hole nobody knows about.
    """
    parts = [p for p in parts if len(p.faces)]
    if not parts:
        raise _error(path, f"contains no triangles (read as {MESH_FORMATS[suffix].name})")
    for part in parts:
        # A damaged file can make a reader hand over 2-D points or ragged faces.
        for what, array in (("vertices", part.vertices), ("faces", part.faces)):
            shape = np.shape(array)
            if len(shape) != 2 or shape[1] != 3:
                problem = f"part {part.name!r} has {what} of shape {shape}, not (n, 3)"
                raise _error(path, f"{problem}; the file is damaged")
    bad = sum(int((~np.isfinite(p.vertices)).any(axis=1).sum()) for p in parts)
    if bad:
        counted = _count(bad, "vertex has", "vertices have")
        raise _error(path, f"{counted} NaN or infinite coordinates; refusing to guess them")
    scaled = []
    for part in parts:
        vertices = np.asarray(part.vertices, dtype=np.float64) * scale
        faces = np.asarray(part.faces, dtype=np.int64)
        if faces.min() < 0 or faces.max() >= len(vertices):
            raise _error(
                path, f"part {part.name!r} has face indices outside its {len(vertices)} vertices"
            )
        scaled.append(_RawPart(part.name, vertices, faces, part.colour))
    largest = max(float(np.abs(p.vertices).max()) for p in scaled)
    if largest > clean.MAX_COORDINATE_M:
        raise _error(
            path,
            f"coordinates reach {largest:.3g} m after reading them in {units}; "
            "the file is garbage or the unit is wrong",
        )
    return scaled


def load_mesh(
    path: os.PathLike | str,
    units: str | None = None,
    placement: np.ndarray | None = None,
    split: str = "auto",
    *,
    timeout_s: float = LOAD_TIMEOUT_S,
    memory_limit_mb: float = LOAD_MEMORY_LIMIT_MB,
) -> LoadedMesh:
    """Read a mesh or CAD file into clean, named triangle meshes in metres.

    Parameters
    ----------
    path : path-like
        A file with one of the :data:`SUPPORTED_SUFFIXES` (case-insensitive).
    units : str, optional
        What the file's coordinates are in (``"mm"``, ``"cm"``, ``"m"``, ``"in"`` or a
        spelling like ``"millimeters"``). By default the unit the file or its format
        declares: metres for glTF (the specification), the 3MF ``unit`` attribute, the
        COLLADA ``<unit>``. For STEP and IGES OpenCASCADE applies the unit the file
        declares itself, so ``units`` may only say that unit (or, as layouts had to
        before, the one OpenCASCADE hands over: ``"m"`` for STEP, ``"mm"`` for IGES);
        another is refused (:func:`cad_units`). Formats without a unit (STL, OBJ, PLY,
        OFF, 3DS, VRML, X3D, OpenCTM) are read as millimetres, the CAD default; scans
        such as the YCB objects are in metres and need ``units="m"``.
    placement : (4, 4) float, optional
        Rigid product-frame placement in metres, applied after the unit conversion.
    split : {"auto", "components", "none"}
        ``"auto"``: a file with several scene-graph nodes (STEP assembly, glTF, 3MF
        objects, OBJ objects, ASCII STL solids) gives one part per node, named after it
        (a STEP's after its products, :mod:`workbench.io._assembly_names`); a single-body
        file gives one part named after the file stem. ``"components"``:
        the whole mesh split into its connected components (bodies), in reading order:
        rows top to bottom, each left to right, in the mesh's main plane, named
        ``<stem> 1``, ``<stem> 2``... when they make one row and ``<stem> row 2 #3``
        otherwise (:mod:`workbench.io._reading_order`). ``"none"``: one part named after
        the stem.
    timeout_s : float
        Wall-clock limit (s) for a reader run in a child process: cascadio for STEP and
        IGES, pymeshlab for 3DS, COLLADA, VRML, X3D and OpenCTM.
    memory_limit_mb : float
        Memory (address-space) limit (MiB) for such a child. The formats trimesh reads
        in-process are bounded by their input instead (:data:`MAX_FILE_MB`).

    Returns
    -------
    LoadedMesh
        Parts in metres; ``report`` says which backend read the file, which unit was
        assumed and why, and what cleaning changed.

    Raises
    ------
    MeshError
        For a missing, empty, unreadable, truncated or unsupported file, one larger than
        :data:`MAX_FILE_MB` or whose header promises more than it holds, a STEP that
        refers to entities it never defines or that OpenCASCADE reads only in part, a
        crashed loader or one that ran past its time or memory limit, a missing backend
        (naming what to pip install), non-finite coordinates, a file without triangles,
        a STEP or IGES whose declared unit ``units`` contradicts (naming both), or a bad
        argument. The message starts with the file and says what the problem is.

    Notes
    -----
    Cleaning, in metres, per part: vertices within 1 nm are merged (this also closes
    STEP tessellations, which cascadio splits per B-rep face), faces whose height is at
    most 1 nm are dropped, and vertices no face uses are removed. Non-finite coordinates
    are never repaired: they mean a broken exporter, and the user should know.

    A file read before (the same bytes and name, read with the same ``units`` and
    ``split`` by the same workbench) is taken as it was read from the store on disk of
    :mod:`workbench.io.mesh_store`, its reader not run; the report's last line but the
    placement's says so.
    """
    path = pathlib.Path(path)
    if split not in _SPLITS:
        raise _error(path, f"split must be one of {_SPLITS}, got {split!r}")
    if units is not None:
        try:
            units = canonical_units(units)
        except ValueError as exc:
            raise _error(path, str(exc)) from None
    matrix = _check_placement(path, placement)
    suffix = path.suffix.lower()
    if suffix not in SUPPORTED_SUFFIXES:
        known = ", ".join(sorted(SUPPORTED_SUFFIXES))
        given = path.suffix or "(no suffix)"
        raise _error(path, f"unsupported file type {given!r}; supported: {known}")
    _check_readable(path)
    cad = cad_units(path, units)  # before reading: a big STEP takes a while to tessellate
    if cad is not None and cad.verdict == "contradicts":
        raise _error(path, _cad_units_problem(cad, units))

    # The same bytes read with the same options before: as they were read (io.mesh_store).
    folder = mesh_store.cache_dir()
    stamp = _stamp(path)  # before the hash: a file changed while it is read is not kept
    entry = None if folder is None else mesh_store.Entry(folder, file_sha256(path), path.name,
                                                         units, split)
    reading = None if entry is None else entry.get()
    if reading is None:
        reading = _read(path, suffix, units, split, cad, timeout_s, memory_limit_mb)
        if entry is not None and _stamp(path) == stamp:
            entry.put(reading)
    parts = [MeshPart(*p) for p in reading.parts]
    report = list(reading.report)
    if matrix is not None:
        rotation, translation = matrix[:3, :3], matrix[:3, 3]
        parts = [
            MeshPart(p.name, p.vertices @ rotation.T + translation, p.faces, p.colour)
            for p in parts
        ]
        report.append(
            "placed in the product frame (translation "
            + ", ".join(f"{x:g}" for x in translation)
            + " m)"
        )
    return LoadedMesh(path=path, units=reading.units, parts=tuple(parts), report=tuple(report))


def _stamp(path: pathlib.Path) -> tuple[int, int] | None:
    """The file's size and modification time (ns), to tell whether it changed."""
    try:
        st = path.stat()
    except OSError:
        return None
    return st.st_size, st.st_mtime_ns


def _read(path: pathlib.Path, suffix: str, units: str | None, split: str,
          cad: CadUnits | None, timeout_s: float, memory_limit_mb: float
          ) -> mesh_store.Reading:
    """The file read by its backend, in metres, cut into parts as ``split`` says and
    cleaned, before any placement (:func:`load_mesh`)."""
    raw = _LOADERS[SUPPORTED_SUFFIXES[suffix]](path, suffix, timeout_s, memory_limit_mb)
    report = [f"read as {MESH_FORMATS[suffix].name} by {raw.backend}"]
    report += raw.notes

    if cad is not None:
        read_units, why = _cad_read_units(cad, units)
        scale = UNITS_TO_M[cad.handed_over]
        report.append(f"coordinates in {read_units}: {why}; OpenCASCADE applied it and "
                      f"handed them over in {cad.handed_over}, scaled by {scale:g} to metres")
    else:
        read_units, why = _decide_units(path, raw, units)
        scale = UNITS_TO_M[read_units]
        report.append(f"coordinates read in {read_units}: {why}; scaled by {scale:g} to metres")

    raw_parts = _scaled_parts(path, raw.parts, scale, read_units, suffix)

    stem = path.stem
    if split == "auto" and len(raw_parts) > 1:
        names = _unique_names([p.name for p in raw_parts])
        pieces = [
            (name, p.vertices, p.faces, p.colour) for name, p in zip(names, raw_parts, strict=True)
        ]
        report.append(f"{len(pieces)} parts from the file's scene graph")
    else:
        vertices, faces = _concatenate(raw_parts)
        pieces = [(stem, vertices, faces, _common_colour(raw_parts))]
        if len(raw_parts) > 1:
            report.append(f"{len(raw_parts)} scene-graph parts joined into one (split={split!r})")

    totals = {"merged": 0, "degenerate": 0, "unused": 0}
    parts: list[MeshPart] = []
    for name, vertices, faces, colour in pieces:
        vertices, faces, counts = _clean_part(vertices, faces)
        for key in totals:
            totals[key] += counts[key]
        if len(faces) == 0:
            report.append(f"dropped part {name!r}: no faces left after cleaning")
            continue
        parts.append(MeshPart(name, vertices, faces, colour))
    if not parts:
        raise _error(path, "contains only degenerate triangles")
    where = f" in {len(parts)} parts" if len(parts) > 1 else ""
    if totals["merged"]:
        merged = _count(totals["merged"], "duplicate vertex", "duplicate vertices")
        report.append(f"merged {merged}{where}")
    if totals["degenerate"]:
        dropped = _count(
            totals["degenerate"], "degenerate (zero-area) face", "degenerate (zero-area) faces"
        )
        report.append(f"dropped {dropped}{where}")
    if totals["unused"]:
        removed = _count(totals["unused"], "unreferenced vertex", "unreferenced vertices")
        report.append(f"removed {removed}{where}")
    if not any(totals.values()):
        report.append("no duplicate vertices, degenerate faces or unreferenced vertices")

    if split == "components":
        parts = _split_components(parts[0], stem)
        report.append(f"split into {len(parts)} connected components")

    return mesh_store.Reading(read_units, tuple((p.name, p.vertices, p.faces, p.colour)
                                                for p in parts), tuple(report))


def _split_components(part: MeshPart, stem: str) -> list[MeshPart]:
    """One part per connected component, in reading order and named by it
    (:mod:`workbench.io._reading_order`: ``<stem> 3``, ``<stem> row 2 #3``)."""
    count, labels = clean.face_components(part.faces, len(part.vertices))
    bodies = []
    for i in range(count):
        vertices, faces, _ = clean.remove_unreferenced_vertices(
            part.vertices, part.faces[labels == i]
        )
        bodies.append((vertices, faces))
    order = reading_order(np.array([v.min(axis=0) for v, _ in bodies]),
                          np.array([v.max(axis=0) for v, _ in bodies]))
    names = reading_names(stem, order)
    return [MeshPart(name, *bodies[i], part.colour)
            for name, (i, _, _) in zip(names, order, strict=True)]


def file_sha256(path: os.PathLike | str) -> str:
    """The SHA-256 of a file as lowercase hex, read in 1 MiB blocks.

    Layout files record it so that a changed product file is noticed on reload.

    Raises
    ------
    MeshError
        If the file cannot be read; the message names it.
    """
    digest = hashlib.sha256()
    try:
        with open(path, "rb") as f:
            for block in iter(lambda: f.read(1 << 20), b""):
                digest.update(block)
    except OSError as exc:
        raise _error(path, f"cannot be read: {exc.strerror or exc}") from exc
    return digest.hexdigest()
