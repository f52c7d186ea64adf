"""Layout and session files: versioned JSON in millimetres and degrees, validated, saved atomically.

A **layout file** stores a :class:`~workbench.core.scene.Layout` (the product's meshes and
parts, its interaction points, the manikins); a **session file** stores a layout together
with the analysis results and the view. ``docs/layout-format.md`` describes both field by
field; the JSON Schemas are in :mod:`workbench.io.layout_schema`.

Why the file differs from the model
    People read and edit these files, so lengths are millimetres and angles degrees, with the
    unit in the key (``radius_mm``, ``heading_deg``), and a placement is a position and three
    Euler angles rather than a 4x4 matrix. The model is in metres; the conversion happens
    here and nowhere else.

Exact round trips
    ``load_layout(save_layout(layout))`` equals ``layout`` bit for bit (placements to 1e-12,
    see ``scene.PLACEMENT_ATOL``). Millimetres are written as the exact decimal shift of the
    metre value's shortest repr (0.1 m -> ``100``, 0.30000000000000004 m ->
    ``300.00000000000004``) and read back by shifting the decimal the other way before the one
    rounding to a float, so no value drifts however often a layout is saved. (``layout_to_dict``
    returns ordinary floats for Python callers; feeding it to ``layout_from_dict`` is exact
    whenever the metre values have at most 15 significant digits.)

Validation, in two passes, all problems at once
    Reading never stops at the first problem: a hand-edited file gets every problem, each
    named by its field path (``points[3].primitive.radius_mm: must be > 0, got -2``). The first
    pass is the JSON Schema (structure and types); the second is semantic (unique ids, parts
    and meshes that exist, a grasp mode that suits the primitive, a non-zero axis, mesh files
    on disk). Items the first pass found broken are not given to the second, so one typo does
    not echo as five problems.

A changed mesh is a warning, not a problem
    When a mesh file's SHA-256 differs from the one recorded, the layout still loads and the
    fact is in ``layout.warnings``: CAD files are revised while a study goes on, and the
    designer has to open the layout to see which points moved. A *missing* mesh file is a
    problem (``check_meshes=False`` skips both checks, e.g. to inspect a layout without its
    product).

Versions and migrations
    Every file carries ``format`` and ``version``. Older versions are upgraded on load by a
    chain of functions registered with :func:`migration` (napari's ``@migrator`` habit),
    one version step each; a newer version is refused with a message saying to upgrade the
    workbench. Version 2 added optional fields only (a mesh's ``split``, a left-hand
    grasp's ``part``), so its migration from 1 only sets the version; the tests exercise the
    machinery further with synthetic versions (they monkeypatch the registry,
    ``_layout_migrations._MIGRATIONS``).

Safety
    Only JSON is read (``json.loads``: no pickle, no eval, no object hooks that import), NaN
    and Infinity and duplicate keys are refused, pipes and devices are not opened, and file
    size is capped. Saving is atomic: the document is fully serialised first, written to a
    temporary file in the target's folder, flushed and fsynced, then ``os.replace``-d over the
    target; on any failure the previous file is untouched and the temporary file removed.

Limits: bad input gets a message, never a traceback or a hang
    Every number, text and list has a bound (:mod:`workbench.io.layout_schema`, "Limits"):
    positions within +-100 m, sizes up to 10 m, angles within +-3600 deg, at most 1,000
    points, 64 levels of nesting, 32 MB a file. The file's size is checked before it is read,
    the counts and the nesting ("pass 0") before the schema; text that is not Unicode (a lone
    surrogate, ``"\\ud800"``) is refused wherever it is, by field path. Saving checks the
    document by the same rules before the first byte is written, so whatever loads saves and
    whatever saves loads.

The parts, one job each: :mod:`workbench.io._layout_base` (kinds, versions, the problem
list), :mod:`~workbench.io._layout_json` (exact numbers, safe JSON in and out),
:mod:`~workbench.io._layout_migrations`, :mod:`~workbench.io._layout_checks` (passes 0 and
1), :mod:`~workbench.io._layout_reader` (pass 2 and the model) and
:mod:`~workbench.io._layout_writer`; this module is the public API.

No Qt and no VTK here.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from workbench.core.scene import (
    Layout,
)
from workbench.io._layout_base import MAX_FILE_BYTES, LayoutFileError, Session, _Refused, _Report
from workbench.io._layout_checks import _limit_problems, _schema_problems
from workbench.io._layout_json import _dumps, _plain, _read_document, _Unserialisable
from workbench.io._layout_migrations import migrate, migration
from workbench.io._layout_reader import _read_any
from workbench.io._layout_writer import _atomic_write, _folder_of, _layout_doc
from workbench.io.layout_schema import (
    LAYOUT_FORMAT,
    LAYOUT_VERSION,
    SESSION_FORMAT,
    SESSION_VERSION,
)

__all__ = [
    "LAYOUT_FORMAT",
    "LAYOUT_VERSION",
    "MAX_FILE_BYTES",
    "SESSION_FORMAT",
    "SESSION_VERSION",
    "FileCheck",
    "LayoutFileError",
    "Session",
    "check_file",
    "layout_from_dict",
    "layout_to_dict",
    "load_document",
    "load_layout",
    "load_session",
    "migrate",
    "migration",
    "save_layout",
    "save_session",
    "validate_file",
]

# ---------------------------------------------------------------------------------------
# The public API
# ---------------------------------------------------------------------------------------
@dataclass(frozen=True)
class FileCheck:
    """What :func:`check_file` found.

    Attributes
    ----------
    path : str
    kind : str or None
        ``"layout"`` or ``"session"``; ``None`` when the file is not a workbench file at all.
    problems : tuple of str
        As :attr:`LayoutFileError.problems`; empty when the file is valid.
    warnings : tuple of str
        Not problems: a mesh changed since it was recorded, a mesh no part uses.
    document : Layout, Session or None
        What was read, when there were no problems.
    """

    path: str
    kind: str | None
    problems: tuple[str, ...]
    warnings: tuple[str, ...]
    document: Layout | Session | None

    @property
    def ok(self) -> bool:
        """True when the file has no problems (warnings allowed)."""
        return not self.problems

    @property
    def layout(self) -> Layout | None:
        """The layout read (a session's own), or None."""
        if isinstance(self.document, Session):
            return self.document.layout
        return self.document


def check_file(path: os.PathLike | str, check_meshes: bool = True) -> FileCheck:
    """Read and validate a layout or session file, collecting every problem; never raises
    for a bad file.

    Parameters
    ----------
    path : path-like
    check_meshes : bool
        Check that the referenced mesh files exist and whether they changed (their SHA-256).
    """
    return _check(path, check_meshes, None)


def _check(path: os.PathLike | str, check_meshes: bool, want: str | None) -> FileCheck:
    p = Path(path)
    try:
        doc = _read_document(p)
        kind, document, report = _read_any(doc, _folder_of(p), check_meshes, want)
    except _Refused as exc:
        return FileCheck(os.fspath(path), None, (exc.problem,), (), None)
    except RecursionError:
        return FileCheck(os.fspath(path), None, ("is nested too deeply to be read",), (), None)
    return FileCheck(os.fspath(path), kind, tuple(report.formatted()), tuple(report.warnings),
                     document)


def validate_file(path: os.PathLike | str, check_meshes: bool = True) -> list[str]:
    """Every problem of a layout or session file by field path; ``[]`` when it is valid.

    The problems are not prefixed with the file (``workbench validate`` adds it). Warnings
    (a changed mesh) are not problems: see :func:`check_file` for them.
    """
    return list(check_file(path, check_meshes).problems)


def _raise_if_bad(check: FileCheck) -> FileCheck:
    if check.problems:
        raise LayoutFileError(check.path, list(check.problems))
    return check


def load_layout(path: os.PathLike | str, check_meshes: bool = True) -> Layout:
    """Read a layout file.

    Parameters
    ----------
    path : path-like
    check_meshes : bool
        Refuse a layout whose mesh files are missing, and note in ``layout.warnings`` those
        whose SHA-256 differs from the one recorded.

    Returns
    -------
    Layout
        Mesh paths are absolute (resolved against the file's folder), so the layout can be
        saved anywhere.

    Raises
    ------
    LayoutFileError
        Listing every problem: missing or unreadable file, not JSON (garbage, truncated),
        not an object, wrong ``format``, a newer ``version``, wrong fields or types, bad
        references, missing meshes.
    """
    return _raise_if_bad(_check(path, check_meshes, "layout")).document  # type: ignore[return-value]


def load_session(path: os.PathLike | str, check_meshes: bool = True) -> Session:
    """Read a session file; as :func:`load_layout`, mesh paths relative to its folder."""
    return _raise_if_bad(_check(path, check_meshes, "session")).document  # type: ignore[return-value]


def load_document(path: os.PathLike | str, check_meshes: bool = True) -> Layout | Session:
    """Read a layout or a session file, whichever its ``format`` says it is."""
    return _raise_if_bad(check_file(path, check_meshes)).document  # type: ignore[return-value]


def layout_from_dict(doc: Mapping[str, Any], base_dir: os.PathLike | str,
                     source: str = "<dict>", check_meshes: bool = False) -> Layout:
    """Build a layout from a layout document (as :func:`layout_to_dict` gives or a file holds).

    Parameters
    ----------
    doc : mapping
        A layout document of any version this workbench reads (older ones are migrated).
    base_dir : path-like
        The folder relative mesh paths are relative to.
    source : str
        Names the document in errors (``LayoutFileError.path``).
    check_meshes : bool
        As for :func:`load_layout`; off by default, because a dict is often built before
        its meshes are on disk.

    Raises
    ------
    LayoutFileError
        Listing every problem.
    """
    try:
        _, layout, report = _read_any(doc, Path(os.path.abspath(base_dir)), check_meshes,
                                      "layout")
    except _Refused as exc:
        raise LayoutFileError(source, [exc.problem]) from None
    except RecursionError:
        raise LayoutFileError(source, ["is nested too deeply to be read"]) from None
    if report.problems or layout is None:
        raise LayoutFileError(source, report.formatted())
    return layout  # type: ignore[return-value]


def layout_to_dict(layout: Layout, base_dir: os.PathLike | str) -> dict[str, Any]:
    """The layout as a plain layout document (millimetres and degrees, ordinary floats).

    Parameters
    ----------
    layout : Layout
    base_dir : path-like
        The folder the document will live in: absolute mesh paths are written relative to
        it (relative ones are kept as they are).
    """
    try:
        return _plain(_layout_doc(layout, Path(os.path.abspath(base_dir))))
    except _Unserialisable as exc:
        raise LayoutFileError("<layout>", [exc.problem]) from None


def _save(path: os.PathLike | str, kind: str, build: Callable[[Path], Any]) -> None:
    """Build, check and serialise the document, all before the first byte is written: what
    the reader would refuse (a bound, a count, text that is not Unicode, a file too large)
    is refused here, by field path, so that every file saved can be read back."""
    p = Path(path)
    try:
        doc = build(_folder_of(p))
        data = _dumps(doc)  # first: it names a value that is not JSON (NaN, an array)
        problems = _unreadable(kind, doc)
        if problems:
            raise LayoutFileError(p, [f"cannot be saved: {x}" for x in problems])
    except _Unserialisable as exc:
        raise LayoutFileError(p, [f"cannot be saved: {exc.problem}"]) from None
    except (ValueError, TypeError) as exc:  # a model item broken behind its validation
        if isinstance(exc, LayoutFileError):
            raise
        raise LayoutFileError(p, [f"cannot be saved: {exc}"]) from exc
    if len(data) > MAX_FILE_BYTES:
        raise LayoutFileError(p, [
            f"cannot be saved: it would be {len(data)} bytes, more than a {kind} file may be "
            f"({MAX_FILE_BYTES}, the limit the reader refuses above); the previous file, if "
            "any, is unchanged"])
    _atomic_write(p, data)


def _unreadable(kind: str, doc: Any) -> list[str]:
    """What the reader's pass 0 and schema would refuse in a document about to be written."""
    report = _Report()
    try:
        _limit_problems(kind, doc, report)
    except _Refused as exc:
        return [exc.problem]
    _schema_problems(kind, doc, report)
    return report.formatted()


def save_layout(layout: Layout, path: os.PathLike | str) -> None:
    """Write a layout file atomically (see the module docstring).

    Mesh paths are written relative to the file's folder. On any failure (a model that
    cannot be serialised, a full disk, no permission) :class:`LayoutFileError` is raised,
    the previous file is left byte for byte as it was, and no temporary file remains.
    """
    _save(path, "layout", lambda folder: _layout_doc(layout, folder))


def save_session(session: Session, path: os.PathLike | str) -> None:
    """Write a session file atomically; mesh paths relative to the session file's folder.

    ``results`` and ``view`` must be plain JSON (a NumPy array is refused, naming where it
    is: convert it with ``.tolist()``).
    """
    def build(folder: Path) -> dict[str, Any]:
        if not isinstance(session, Session):
            raise _Unserialisable((), f"expected a Session, got {type(session).__name__}")
        return {
            "format": SESSION_FORMAT,
            "version": SESSION_VERSION,
            "layout": _layout_doc(session.layout, folder),
            "results": session.results,
            "view": session.view,
        }

    _save(path, "session", build)
