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
    workbench. Version 1 is the first, so there is no migration yet: the tests exercise the
    machinery with a synthetic version 0 registered inside the test (they monkeypatch the
    registry, :data:`_MIGRATIONS`).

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

No Qt and no VTK here.
"""

from __future__ import annotations

import copy
import decimal
import difflib
import json
import math
import os
import re
import stat
import sys
import warnings
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from decimal import Decimal
from pathlib import Path
from typing import Any

import numpy as np
from jsonschema import Draft202012Validator
from scipy.spatial.transform import Rotation

from workbench.core import anthropometry as anthro
from workbench.core.grasps import COMPATIBLE_MODES, GRASP_MODES
from workbench.core.primitives import primitive_from_dict
from workbench.core.scene import (
    HANDS,
    PLACEMENT_ATOL,
    HandGrasp,
    InteractionPoint,
    Layout,
    ManikinPlacement,
    MeshRef,
    Part,
    Task,
)
from workbench.core.transforms import is_number
from workbench.io.atomic import write_atomic
from workbench.io.layout_schema import (
    COUNT_LIMITS,
    DEPTH_LIMIT,
    DOCUMENT_VALUES_LIMIT,
    LAYOUT_FORMAT,
    LAYOUT_SCHEMA,
    LAYOUT_VALUES_LIMIT,
    LAYOUT_VERSION,
    SESSION_FORMAT,
    SESSION_SCHEMA,
    SESSION_VERSION,
    anthropometry_file_keys,
)
from workbench.io.meshes import MeshError, file_sha256
from workbench.io.results_file import check_results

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

#: Larger files are refused unread, and not written. A layout is tens of kB (one at the count
#: limits about 5 MB); a session holds about 7 kB of results a cell, so 32 MB is some 4,500
#: cells (750 points for 6 manikins). Reading one this size takes seconds and ~0.5 GB.
MAX_FILE_BYTES = 32 * 2**20

#: Intrinsic XYZ Euler angles (scipy's "XYZ"): R = Rx(rx) Ry(ry) Rz(rz).
EULER_SEQUENCE = "XYZ"

_KINDS = {LAYOUT_FORMAT: "layout", SESSION_FORMAT: "session"}
_CURRENT = {"layout": LAYOUT_VERSION, "session": SESSION_VERSION}

_PathT = tuple[str | int, ...]


# ---------------------------------------------------------------------------------------
# Errors and problem lists
# ---------------------------------------------------------------------------------------
class LayoutFileError(ValueError):
    """A layout or session file (or dict) that cannot be read or written.

    Attributes
    ----------
    path : str
        The file (or the ``source`` given to :func:`layout_from_dict`).
    problems : list of str
        Every problem found, each ``"<field path>: <what is wrong>"`` (for example
        ``"points[3].primitive.radius_mm: must be > 0, got -2"``) or, for a problem with the
        file as a whole, just the sentence. ``str(err)`` is ``"<path>: <first problem>"``
        followed by ``" (+N more)"`` when there are more.
    """

    def __init__(self, path: os.PathLike | str, problems: list[str]) -> None:
        self.path = os.fspath(path)
        self.problems = list(problems) or ["is not a valid workbench file"]
        more = len(self.problems) - 1
        super().__init__(
            f"{self.path}: {self.problems[0]}" + (f" (+{more} more)" if more else ""))

    def __reduce__(self):  # survives a process pool (the default would lose ``problems``)
        return (type(self), (self.path, self.problems))


class _Refused(Exception):
    """The whole document is unusable (not JSON, wrong format, newer version)."""

    def __init__(self, problem: str) -> None:
        super().__init__(problem)
        self.problem = problem


def _fmt_path(path: _PathT) -> str:
    out = ""
    for part in path:
        if isinstance(part, int):
            out += f"[{part}]"
        elif _plain_key(part):
            out += ("." if out else "") + part
        else:  # a key that is not short printable text: a JSON string, escaped, clipped
            out += f"[{json.dumps(_clip(part, 60))}]"
    return out


def _plain_key(key: str) -> bool:
    return (0 < len(key) <= 60 and key.isprintable() and "." not in key and "[" not in key)


def _field_order(schema: Any, out: dict[str, int]) -> dict[str, int]:
    """Every property name of the schemas, numbered in the order they are defined: the
    order the writer puts fields in, so problems sort as a person reads the file."""
    if isinstance(schema, dict):
        for key, value in schema.items():
            if key == "properties" and isinstance(value, dict):
                for name in value:
                    out.setdefault(name, len(out))
            _field_order(value, out)
    elif isinstance(schema, list):
        for item in schema:
            _field_order(item, out)
    return out


_FIELD_ORDER = _field_order([SESSION_SCHEMA, LAYOUT_SCHEMA], {})


def _sort_key(path: _PathT) -> tuple:
    def segment(p: str | int) -> tuple:
        if isinstance(p, int):
            return (0, p, "")
        return (1, _FIELD_ORDER.get(p.split("[", 1)[0], len(_FIELD_ORDER)), p)

    return tuple(segment(p) for p in path)


class _Report:
    """Problems as (path, message) so they can be sorted into document order, and
    warnings."""

    def __init__(self) -> None:
        self.problems: list[tuple[_PathT, str]] = []
        self.warnings: list[str] = []
        self.flagged: set[_PathT] = set()  # found before the schema: it says no more there
        self._seen: set[tuple[_PathT, str]] = set()

    def add(self, path: _PathT, message: str) -> None:
        if (path, message) not in self._seen:
            self._seen.add((path, message))
            self.problems.append((path, message))

    def warn(self, path: _PathT, message: str) -> None:
        text = f"{_fmt_path(path)}: {message}" if path else message
        if text not in self.warnings:
            self.warnings.append(text)

    def model_error(self, path: _PathT, exc: ValueError,
                    renames: Mapping[str, str] | None = None) -> None:
        """Attach a model ValueError (``"field[i]: problem"``) to the item at ``path``,
        naming the field as the file does (``centre`` -> ``centre_mm``)."""
        renames = renames or {}
        text = str(exc).lstrip(".")
        head, sep, rest = text.partition(": ")
        base = head.split("[", 1)[0]
        if sep and base.isidentifier():
            self.add((*path, renames.get(base, base) + head[len(base):]), rest)
        else:
            self.add(path, text)

    def formatted(self) -> list[str]:
        ordered = sorted(self.problems, key=lambda pm: _sort_key(pm[0]))
        return [f"{_fmt_path(p)}: {m}" if p else m for p, m in ordered]


# ---------------------------------------------------------------------------------------
# Numbers: millimetres <-> metres without drift
# ---------------------------------------------------------------------------------------
def _decimal_of(value: Any) -> Decimal:
    if isinstance(value, Decimal):
        return value
    if isinstance(value, int | np.integer) and not isinstance(value, bool):
        return Decimal(int(value))
    return Decimal(repr(float(value) + 0.0))  # the shortest decimal that is this float


def _shift(d: Decimal, places: int) -> Decimal:
    """``d * 10**places``, exactly (no context rounding)."""
    if not d.is_finite():
        return d
    sign, digits, exponent = d.as_tuple()
    return Decimal((sign, digits, int(exponent) + places))


def _m_from_mm(value: Any) -> float:
    """File millimetres (int, float or the Decimal the reader parses) -> model metres."""
    return float(_shift(_decimal_of(value), -3)) + 0.0


def _mm_from_m(value: float) -> Decimal:
    """Model metres -> file millimetres, as an exact Decimal (non-finite stays non-finite, for
    the serialiser to refuse with the field's path)."""
    return _shift(_decimal_of(value), 3)


def _num(value: Any) -> float:
    """A unitless file number (axis component, angle) -> float; Decimal rounds correctly.

    An integer beyond a float's range (a 400-digit one) gives +-inf, as a Decimal does, for
    the bounds to refuse, rather than OverflowError."""
    try:
        return float(value) + 0.0
    except OverflowError:
        return math.inf if value > 0 else -math.inf


def _plain(value: Any) -> Any:
    """Decimals -> floats, recursively: what Python callers expect of plain JSON data."""
    if isinstance(value, Decimal):
        return float(value)
    if isinstance(value, dict):
        return {k: v if type(v) in _PLAIN_SCALARS else _plain(v) for k, v in value.items()}
    if isinstance(value, list | tuple):  # no call for a plain number: 16M of them in seconds
        return [v if type(v) in _PLAIN_SCALARS else _plain(v) for v in value]
    return value


_PLAIN_SCALARS = frozenset({int, float, str, bool, type(None)})


# ---------------------------------------------------------------------------------------
# Writing JSON: exact numbers, short arrays on one line, every non-JSON value refused
# ---------------------------------------------------------------------------------------
class _Unserialisable(Exception):
    def __init__(self, path: _PathT, problem: str) -> None:
        self.problem = f"{_fmt_path(path)}: {problem}" if path else problem
        super().__init__(self.problem)


_WIDE = decimal.Context(prec=200)


def _decimal_text(d: Decimal, path: _PathT) -> str:
    if not d.is_finite():
        raise _Unserialisable(path, f"{d} is not a JSON number (NaN or infinite)")
    n = d.normalize(_WIDE)
    if n.is_zero():
        return "0"
    return format(n, "f") if -7 <= n.adjusted() <= 20 else format(n, "e")


def _scalar_text(value: Any, path: _PathT) -> str | None:
    if value is None:
        return "null"
    if isinstance(value, bool | np.bool_):
        return "true" if value else "false"
    if isinstance(value, int | np.integer):
        return str(int(value))
    if isinstance(value, float | np.floating):
        x = float(value)
        if not math.isfinite(x):
            raise _Unserialisable(path, f"{x} is not a JSON number (NaN or infinite)")
        return repr(x + 0.0)
    if isinstance(value, Decimal):
        return _decimal_text(value, path)
    if isinstance(value, str):
        if why := _not_text(value):
            raise _Unserialisable(path, why)
        return json.dumps(value, ensure_ascii=False)
    return None


def _emit(value: Any, depth: int, out: list[str], path: _PathT) -> None:
    text = _scalar_text(value, path)
    if text is not None:
        out.append(text)
        return
    pad, inner = "  " * depth, "  " * (depth + 1)
    if isinstance(value, Mapping):
        if not value:
            out.append("{}")
            return
        out.append("{\n")
        for i, (key, item) in enumerate(value.items()):
            if not isinstance(key, str):
                raise _Unserialisable(path, f"key {key!r} is not a string (JSON keys are)")
            if why := _not_text(key):
                raise _Unserialisable((*path, key), f"the key {why}")
            out.append(f"{inner}{json.dumps(key, ensure_ascii=False)}: ")
            _emit(item, depth + 1, out, (*path, key))
            out.append(",\n" if i < len(value) - 1 else "\n")
        out.append(pad + "}")
    elif isinstance(value, list | tuple):
        if not value:
            out.append("[]")
            return
        scalars = [_scalar_text(v, (*path, i)) for i, v in enumerate(value)]
        if all(s is not None for s in scalars) and sum(len(s) for s in scalars) < 80:
            out.append("[" + ", ".join(scalars) + "]")  # vectors and matrix rows: one line
            return
        out.append("[\n")
        for i, item in enumerate(value):
            out.append(inner)
            _emit(item, depth + 1, out, (*path, i))
            out.append(",\n" if i < len(value) - 1 else "\n")
        out.append(pad + "]")
    else:
        hint = "; convert it with .tolist()" if isinstance(value, np.ndarray) else ""
        raise _Unserialisable(
            path, f"a {type(value).__name__} is not JSON (dict, list, str, number, bool or "
                  f"None){hint}")


def _dumps(doc: Any) -> bytes:
    """The document as indented UTF-8 JSON; raises _Unserialisable naming the bad field."""
    out: list[str] = []
    try:
        _emit(doc, 0, out, ())
    except RecursionError:
        raise _Unserialisable((), "is nested too deeply to be written as JSON") from None
    try:
        return ("".join(out) + "\n").encode("utf-8")
    except UnicodeEncodeError as exc:
        raise _Unserialisable((), f"contains text that is not valid Unicode ({exc.reason})"
                              ) from None


# ---------------------------------------------------------------------------------------
# Reading JSON safely
# ---------------------------------------------------------------------------------------
class _DuplicateKey(Exception):
    pass


class _BadConstant(Exception):
    pass


class _BadNumber(Exception):
    pass


def _decimal_number(text: str) -> Decimal:
    """A JSON number with a fraction or an exponent, exactly. An exponent beyond what a
    Decimal holds (1e99999999999999999999) is refused, not raised as InvalidOperation."""
    try:
        return Decimal(text)
    except decimal.DecimalException:
        raise _BadNumber(text) from None


def _unique_keys(pairs: list[tuple[str, Any]]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for key, value in pairs:
        if key in out:
            raise _DuplicateKey(key)
        out[key] = value
    return out


def _no_constants(name: str) -> Any:
    raise _BadConstant(name)


def _parse(text: str) -> Any:
    """Strict JSON: numbers with a fraction or exponent as exact Decimals; NaN, Infinity and
    duplicate keys refused."""
    try:
        return json.loads(text, parse_float=_decimal_number, parse_constant=_no_constants,
                          object_pairs_hook=_unique_keys)
    except json.JSONDecodeError as exc:
        where = f"{exc.msg}: line {exc.lineno}, column {exc.colno}"
        if exc.pos >= len(text.rstrip()) or _unclosed(text):
            raise _Refused(f"is not valid JSON: it ends too early (truncated?): {where}"
                           ) from None
        raise _Refused(f"is not valid JSON: {where}") from None
    except _DuplicateKey as exc:
        raise _Refused(f"is not valid for the workbench: the key {_show(exc.args[0])} appears "
                       "twice in one object") from None
    except _BadConstant as exc:
        raise _Refused(f"is not valid JSON: {exc.args[0]} is not a JSON number") from None
    except _BadNumber as exc:
        raise _Refused(f"is not valid for the workbench: the number {_clip(exc.args[0])} is "
                       "too large to read") from None
    except RecursionError:
        raise _Refused("is nested too deeply to be a layout or session file") from None
    except ValueError as exc:  # an integer of more than 4300 digits (Python's own limit)
        if "integer string conversion" in str(exc):
            raise _Refused("is not valid for the workbench: it holds an integer of more than "
                           f"{sys.get_int_max_str_digits()} digits") from None
        raise _Refused(f"is not valid JSON: {exc}") from None


def _unclosed(text: str) -> bool:
    """True when the text ends inside a string or with an object or list still open: the
    signature of a file cut short (a crash mid-write by another program, a partial copy)."""
    depth, in_string, escaped = 0, False, False
    for c in text:
        if in_string:
            if escaped:
                escaped = False
            elif c == "\\":
                escaped = True
            elif c == '"':
                in_string = False
        elif c == '"':
            in_string = True
        elif c in "{[":
            depth += 1
        elif c in "}]":
            depth -= 1
    return in_string or depth > 0


def _read_document(path: Path) -> dict[str, Any]:
    """The file's top-level JSON object, or _Refused with one clear sentence."""
    try:
        info = os.stat(path)
    except FileNotFoundError:
        raise _Refused("no such file") from None
    except OSError as exc:
        raise _Refused(f"cannot be read ({exc.strerror or exc})") from None
    except ValueError:  # os.stat refuses a name with a NUL in it
        raise _Refused("is not a file name (it holds a NUL character)") from None
    if stat.S_ISDIR(info.st_mode):
        raise _Refused("is a folder, not a layout or session file")
    if not stat.S_ISREG(info.st_mode):  # a FIFO would block the reader forever
        raise _Refused("is not a regular file (a pipe or a device?)")
    if info.st_size > MAX_FILE_BYTES:
        raise _Refused(f"is too large for a layout or session file ({info.st_size} bytes; "
                       f"the limit is {MAX_FILE_BYTES})")
    try:
        with open(path, "rb") as f:
            data = f.read(MAX_FILE_BYTES + 1)
    except OSError as exc:
        raise _Refused(f"cannot be read ({exc.strerror or exc})") from None
    if len(data) > MAX_FILE_BYTES:  # it grew after the check
        raise _Refused(f"is too large for a layout or session file (over {MAX_FILE_BYTES} "
                       "bytes)")
    if not data.strip():
        raise _Refused("is empty")
    if data[:1] == b"\x80" and data[1:2] in (b"\x02", b"\x03", b"\x04", b"\x05"):
        raise _Refused("is a Python pickle, not JSON; the workbench reads JSON only and never "
                       "unpickles")
    for bom, encoding in ((b"\xff\xfe\x00\x00", "UTF-32"), (b"\x00\x00\xfe\xff", "UTF-32"),
                          (b"\xff\xfe", "UTF-16"), (b"\xfe\xff", "UTF-16")):
        if data.startswith(bom) and _looks_like_json(data, encoding):
            raise _Refused(f"is {encoding} text; the workbench reads UTF-8 JSON (save it as "
                           "UTF-8)")
    if b"\x00" in data:
        raise _Refused("is a binary file, not JSON")
    try:
        text = data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise _Refused(f"is not UTF-8 text, so not JSON (byte {exc.start})") from None
    doc = _parse(text)
    if not isinstance(doc, dict):
        raise _Refused(f"expected a JSON object at the top level, got {_kind_of(doc)}")
    return doc


def _looks_like_json(data: bytes, encoding: str) -> bool:
    """True when ``data`` is JSON in ``encoding`` (what Windows' Notepad calls "Unicode")."""
    try:
        return data.decode(encoding).lstrip("\ufeff \t\r\n")[:1] in ("{", "[")
    except UnicodeDecodeError:
        return False


def _kind_of(value: Any) -> str:
    if isinstance(value, dict):
        return "an object"
    if isinstance(value, list):
        return "a list"
    if isinstance(value, str):
        return "a string"
    if isinstance(value, bool):
        return "true" if value else "false"
    if value is None:
        return "null"
    return "a number"


# ---------------------------------------------------------------------------------------
# Versions and migrations
# ---------------------------------------------------------------------------------------
#: (kind, version) -> function upgrading a document of that version by one step.
_MIGRATIONS: dict[tuple[str, int], Callable[[dict[str, Any]], dict[str, Any]]] = {}


def migration(kind: str, from_version: int):
    """Register a function that upgrades a ``kind`` document from ``from_version`` to the
    next version.

    The function gets a deep copy of the document (so it may edit it in place) and returns
    the upgraded document, with ``"version"`` set to ``from_version + 1``. Loading applies
    the registered functions in a chain until the current version is reached. A session's
    embedded layout is upgraded by the layout chain after the session's own chain.

    Parameters
    ----------
    kind : {"layout", "session"}
    from_version : int
        The version the function reads, >= 0.

    Examples
    --------
    >>> @migration("layout", 1)                        # doctest: +SKIP
    ... def _rename_label(doc):
    ...     for p in doc.get("points", []):
    ...         p["title"] = p.pop("label")
    ...     doc["version"] = 2
    ...     return doc
    """
    if kind not in _CURRENT:
        raise ValueError(f"kind: must be one of {', '.join(_CURRENT)}, got {kind!r}")
    if isinstance(from_version, bool) or not isinstance(from_version, int) or from_version < 0:
        raise ValueError(f"from_version: must be an int >= 0, got {from_version!r}")

    def register(func):
        key = (kind, from_version)
        if key in _MIGRATIONS:
            raise ValueError(f"a {kind} migration from version {from_version} already exists")
        _MIGRATIONS[key] = func
        return func

    return register


def _check_version(doc: Mapping[str, Any], kind: str) -> int:
    version = doc.get("version")
    if "version" not in doc:
        raise _Refused("version: missing (every workbench file says which version it is)")
    if isinstance(version, bool) or not isinstance(version, int) or version < 0:
        raise _Refused(f"version: must be a whole number >= 0, got {_show(version)}")
    current = _CURRENT[kind]
    if version > current:
        raise _Refused(f"version {_show(version)} is newer than this workbench reads ({current}); "
                       "upgrade the workbench")
    return version


def migrate(doc: Mapping[str, Any], kind: str) -> dict[str, Any]:
    """Upgrade a ``kind`` (``"layout"`` or ``"session"``) document to the current version
    through the registered chain.

    Returns a new dict (the input is not changed); a current document comes back as a copy.
    A session's embedded layout is not touched here (loading upgrades it separately).

    Raises
    ------
    LayoutFileError
        For a newer version, a missing step in the chain or a step that fails.
    """
    if kind not in _CURRENT:
        raise ValueError(f"kind: must be one of {', '.join(_CURRENT)}, got {kind!r}")
    try:
        return _migrate(doc, kind, deep=True)
    except _Refused as exc:
        raise LayoutFileError(f"<{kind} document>", [exc.problem]) from None
    except RecursionError:
        raise LayoutFileError(f"<{kind} document>", ["is nested too deeply to be read"]
                              ) from None


def _migrate(doc: Mapping[str, Any], kind: str, deep: bool = False) -> dict[str, Any]:
    """The document upgraded; a current one as a shallow copy (reading never changes the
    items it is given, and a deep copy of a session's results would cost seconds) unless
    ``deep``."""
    version = _check_version(doc, kind)
    current = _CURRENT[kind]
    if version == current and not deep:
        return dict(doc)
    out = copy.deepcopy(dict(doc))
    while version < current:
        step = _MIGRATIONS.get((kind, version))
        if step is None:
            raise _Refused(f"version {version} is too old: this workbench reads {kind} files "
                           f"of version {current} and has no upgrade from version {version}")
        try:
            out = step(out)
        except Exception as exc:  # a bug in a migration must still give a clean message
            raise _Refused(f"upgrading from version {version} failed: {exc}") from exc
        if not isinstance(out, dict) or out.get("version") != version + 1:
            raise _Refused(f"upgrading from version {version} did not give version "
                           f"{version + 1}")
        version += 1
    return out


# ---------------------------------------------------------------------------------------
# Pass 1: the JSON Schema, its errors as field paths
# ---------------------------------------------------------------------------------------
def _inlined(node: Any, defs: Mapping[str, Any]) -> Any:
    """The schema with every ``{"$ref": "#/$defs/name"}`` replaced by its definition (none
    refers to itself): the same rules, validated about twice as fast, since resolving a
    reference costs the validator more than the check it leads to."""
    if isinstance(node, dict):
        if set(node) == {"$ref"}:
            return _inlined(defs[node["$ref"].rsplit("/", 1)[1]], defs)
        return {k: _inlined(v, defs) for k, v in node.items() if k != "$defs"}
    if isinstance(node, list):
        return [_inlined(v, defs) for v in node]
    return node


_VALIDATORS = {
    "layout": Draft202012Validator(_inlined(LAYOUT_SCHEMA, LAYOUT_SCHEMA["$defs"])),
    "session": Draft202012Validator(_inlined(SESSION_SCHEMA, SESSION_SCHEMA["$defs"])),
}

_TYPE_WORDS = {
    "number": "a number", "integer": "a whole number", "string": "a string",
    "array": "a list", "object": "an object", "boolean": "true or false", "null": "null",
}  # fmt: skip


def _show(value: Any) -> str:
    """A value as the file shows it, short (a 4,000-digit number is not quoted whole)."""
    if isinstance(value, Decimal):
        if not value.is_finite():
            return str(value)
        if abs(value.adjusted()) > 20:  # beyond any context's exponent range, too
            return _clip(format(value, "e"))
        return _clip(_decimal_text(value, ()))
    if isinstance(value, bool):
        return "true" if value else "false"
    if value is None:
        return "null"
    if isinstance(value, int):
        digits = len(str(abs(value))) if abs(value) < 10**4000 else 4000
        return repr(value) if digits <= 30 else f"a number of {digits} digits"
    if isinstance(value, float):
        return repr(value)
    if isinstance(value, str):
        return repr(value) if len(value) <= 60 else repr(value[:57] + "...")
    return _kind_of(value)


def _clip(text: str, limit: int = 40) -> str:
    return text if len(text) <= limit else f"{text[:limit - 3]}..."


def _schema_problems(kind: str, doc: Any, report: _Report) -> list[_PathT]:
    """Add every schema error to ``report``; return the paths of the broken items."""
    broken: list[_PathT] = list(report.flagged)
    for err in _VALIDATORS[kind].iter_errors(doc):
        path = tuple(err.absolute_path)
        broken.append(path)
        for where, message in _describe(err, path):
            if where not in report.flagged:
                report.add(where, message)
    return broken


# ---------------------------------------------------------------------------------------
# Pass 0: the limits a schema is too slow or too weak to check (layout_schema, "Limits")
# ---------------------------------------------------------------------------------------
_FLOAT_MAX = Decimal(sys.float_info.max)


def _not_text(text: str) -> str | None:
    """Why ``text`` is not Unicode (it holds a lone surrogate, which a file can spell as the
    escape ``"\\ud800"`` and UTF-8 cannot encode), or None when it is."""
    if text.isascii():
        return None
    try:
        text.encode("utf-8")
    except UnicodeEncodeError as exc:
        return (f"is not valid text: a lone surrogate {json.dumps(text[exc.start])[1:-1]} at "
                f"character {exc.start} (a half of a UTF-16 pair, which no character is)")
    return None


def _limit_problems(kind: str, doc: Mapping[str, Any], report: _Report) -> None:
    """Check, before the schema and cheaply, what would make it or the reader slow, deep or
    wrong: the counts of a layout's lists, the nesting and the number of values (the whole
    document refused); text that is not Unicode anywhere, keys too, and numbers of a
    session's results and view that no float holds (each a problem by its path).

    One pass, by type, with a path built only for a container or a problem: a 32 MB list of
    numbers in a session's results takes seconds, not minutes."""
    layout, prefix = (doc, ()) if kind == "layout" else (doc.get("layout"), ("layout",))
    if isinstance(layout, Mapping):
        for key, limit in COUNT_LIMITS.items():
            seq = layout.get(key)
            if isinstance(seq, list) and len(seq) > limit:
                raise _Refused(f"{_fmt_path((*prefix, key))}: {len(seq)} {key}, more than a "
                               f"layout may have (the limit is {limit})")
    values = everything = 0
    stack: list[tuple[Any, _PathT]] = [(doc, ())]
    while stack:
        value, path = stack.pop()
        if len(path) >= DEPTH_LIMIT:
            raise _Refused(f"is nested more than {DEPTH_LIMIT} levels deep (at "
                           f"{_clip(_fmt_path(path), 120)}), more than a workbench file is")
        everything += len(value)
        if everything > DOCUMENT_VALUES_LIMIT:
            raise _Refused(f"has more than {DOCUMENT_VALUES_LIMIT} values, more than a "
                           "workbench file holds")
        free = kind == "session" and path[:1] in (("results",), ("view",))
        if not free:
            values += len(value)
            if values > LAYOUT_VALUES_LIMIT:
                raise _Refused(f"has more than {LAYOUT_VALUES_LIMIT} values outside its results "
                               "and view, more than a layout at the limits of its lists "
                               f"({_count_limits()})")
        is_list = isinstance(value, list)
        for key, item in (enumerate(value) if is_list else value.items()):
            if not is_list and type(key) is str and not key.isascii() and (
                    why := _not_text(key)):
                report.add((*path, key), f"the key {why}")
                report.flagged.add((*path, key))
            t = type(item)
            if t is str:
                if not item.isascii() and (why := _not_text(item)):
                    report.add((*path, key), why)
                    report.flagged.add((*path, key))
            elif t is int or t is Decimal:
                big = _FLOAT_MAX if t is Decimal else sys.float_info.max  # int <= float: fast
                if not -big <= item <= big and (
                        free or (path == () and key in ("results", "view"))):
                    report.add((*path, key), "must be a number a float holds (|x| < 1.8e308), "
                                             f"got {_show(item)}")
                    report.flagged.add((*path, key))
            elif isinstance(item, dict | list):
                stack.append((item, (*path, key)))


def _count_limits() -> str:
    return ", ".join(f"{n} {key}" for key, n in COUNT_LIMITS.items())


def _describe(err, path: _PathT) -> list[tuple[_PathT, str]]:
    v, expected, inst, schema = err.validator, err.validator_value, err.instance, err.schema
    if v == "required":
        return [((*path, k), "missing (required)") for k in expected
                if isinstance(inst, dict) and k not in inst]
    if v == "additionalProperties":
        known = list(schema.get("properties", {}))
        out = []
        for key in inst:
            if key not in known:
                close = (difflib.get_close_matches(key, known, n=1, cutoff=0.6)
                         if len(key) <= 100 else [])  # difflib is slow on a long key
                hint = f"; did you mean {close[0]!r}?" if close else ""
                out.append(((*path, key), f"unknown field{hint}"))
        return out
    if v == "type":
        types = [expected] if isinstance(expected, str) else list(expected)
        words = " or ".join(_TYPE_WORDS.get(t, t) for t in types)
        return [(path, f"must be {words}, got {_show(inst)}")]
    if v == "enum":
        return [(path, f"must be one of {', '.join(map(str, expected))}, got {_show(inst)}")]
    if v == "const":
        return [(path, f"must be {_show(expected)}, got {_show(inst)}")]
    bounds = {"exclusiveMinimum": ">", "minimum": ">=", "exclusiveMaximum": "<",
              "maximum": "<="}
    if v in bounds:
        return [(path, f"must be {bounds[v]} {expected}, got {_show(inst)}")]
    if v in ("minItems", "maxItems"):
        lo, hi = schema.get("minItems"), schema.get("maxItems")
        want = f"exactly {lo}" if lo == hi else (f"at least {lo}" if v == "minItems"
                                                  else f"at most {hi}")
        return [(path, f"must have {want} items, got {len(inst)}")]
    if v == "minLength":
        return [(path, "must not be empty")]
    if v == "maxLength":
        return [(path, f"must be at most {expected} characters long, got {len(inst)}")]
    if v == "not" and isinstance(inst, str) and "pattern" in expected:
        found = re.search(expected["pattern"], inst)
        where = (f"; found {json.dumps(found.group())} at character {found.start()}"
                 if found else "")
        return [(path, f"must not contain {expected.get('description', 'that')}{where}")]
    if v == "pattern":
        what = schema.get("description", f"match the pattern {expected}")
        return [(path, f"must be {what}, got {_show(inst)}")]
    if v == "oneOf" and all(set(alt) == {"required"} for alt in expected):
        keys = [alt["required"][0] for alt in expected]
        present = [k for k in keys if isinstance(inst, dict) and k in inst]
        choice = ", ".join(keys[:-1]) + " or " + keys[-1]
        if not present:
            return [(path, f"give one of {choice}")]
        return [(path, f"give only one of {choice}, got {' and '.join(present)}")]
    return [(path, _clip(err.message, 200))]


# ---------------------------------------------------------------------------------------
# Pass 2: semantics, and the model built from the file
# ---------------------------------------------------------------------------------------
_PRIMITIVE_MM = {"centre": "centre_mm", "radius": "radius_mm", "length": "length_mm",
                 "size": "size_mm", "position": "position_mm"}
_PRIMITIVE_FILE_TO_MODEL = {v: k for k, v in _PRIMITIVE_MM.items()}
_ANTHRO_KEYS = anthropometry_file_keys()


def _absolute_posix(file_path: str, base_dir: Path) -> str:
    if os.path.isabs(file_path):
        return Path(os.path.normpath(file_path)).as_posix()
    return Path(os.path.normpath(os.path.join(base_dir, file_path))).as_posix()


def _relative_posix(model_path: str, base_dir: Path) -> str:
    if not os.path.isabs(model_path):
        return model_path  # already relative to the file's folder: written as given
    try:
        return Path(os.path.relpath(model_path, base_dir)).as_posix()
    except ValueError:  # another drive (Windows): only an absolute path can say where
        return Path(model_path).as_posix()


def _placement_from_file(doc: Mapping[str, Any] | None) -> np.ndarray:
    doc = doc or {}
    t = np.eye(4)
    t[:3, 3] = [_m_from_mm(v) for v in doc.get("position_mm", (0, 0, 0))]
    angles = [_num(v) for v in doc.get("rotation_deg", (0, 0, 0))]
    if not all(math.isfinite(a) for a in angles):
        raise ValueError(f"rotation_deg: must be finite, got {angles}")
    if any(angles):
        t[:3, :3] = Rotation.from_euler(EULER_SEQUENCE, angles, degrees=True).as_matrix()
    return t


def _readable_angles(rot: np.ndarray) -> list[float]:
    """Euler angles that reproduce ``rot`` to well within PLACEMENT_ATOL, as short as can
    be (90 rather than 90.00000000000001): people read and edit them."""
    if np.array_equal(rot, np.eye(3)):
        return [0.0, 0.0, 0.0]
    with warnings.catch_warnings():  # gimbal lock: scipy still returns a valid triple
        warnings.simplefilter("ignore")
        raw = Rotation.from_matrix(rot).as_euler(EULER_SEQUENCE, degrees=True)
    for decimals in (0, 3, 6, 9, 12):
        angles = np.round(raw, decimals)
        back = Rotation.from_euler(EULER_SEQUENCE, angles, degrees=True).as_matrix()
        if np.max(np.abs(back - rot)) <= PLACEMENT_ATOL / 10:
            return [float(a) + 0.0 for a in angles]
    return [float(a) + 0.0 for a in raw]


def _is_vector3(value: Any) -> bool:
    return isinstance(value, list) and len(value) == 3 and all(is_number(x) for x in value)


def _direction(value: list) -> list[float]:
    """A file direction as floats. Absurdly long ones (1e308) are scaled down first: their
    norm would overflow to inf and the vector normalise to zero. Ordinary directions pass
    unchanged, so unit vectors stay bit-identical."""
    v = [_num(x) for x in value]
    big = max((abs(x) for x in v if math.isfinite(x)), default=0.0)
    return [x / big for x in v] if big > 1e150 else v


def _primitive_from_file(d: Mapping[str, Any]):
    model = {"kind": d["kind"]}
    for key, value in d.items():
        if key == "kind":
            continue
        name = _PRIMITIVE_FILE_TO_MODEL.get(key)
        if key == "rotation":
            model[key] = [[_num(x) for x in row] for row in value]
        elif name is None:  # a direction: axis, normal
            model[key] = _direction(value)
        elif isinstance(value, list):
            model[name] = [_m_from_mm(x) for x in value]
        else:
            model[name] = _m_from_mm(value)
    return primitive_from_dict(model, path="")


def _primitive_to_file(p) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for key, value in p.to_dict().items():
        if key in _PRIMITIVE_MM:
            out[_PRIMITIVE_MM[key]] = (
                [_mm_from_m(x) for x in value] if isinstance(value, list) else _mm_from_m(value)
            )
        else:
            out[key] = value
    return out


class _Reader:
    """Builds model items from a schema-checked document, collecting every problem."""

    def __init__(self, report: _Report, base_dir: Path, check_meshes: bool,
                 broken: list[_PathT], prefix: _PathT) -> None:
        self.report = report
        self.base_dir = base_dir
        self.check_meshes = check_meshes
        self.broken = broken
        self.prefix = prefix
        self._digests: dict[str, str | None] = {}
        self._broken_within: set[_PathT] | None = None

    def is_broken(self, path: _PathT) -> bool:
        """True when the schema (or pass 0) found a problem at ``path`` or inside it."""
        if self._broken_within is None:  # every prefix of every broken path, once
            self._broken_within = {e[:n] for e in self.broken for n in range(len(e) + 1)}
        return path in self._broken_within

    def items(self, doc: Mapping[str, Any], key: str, sound_only: bool = True):
        """(path, item) for every object of a top-level list; only those the schema passed
        unless ``sound_only`` is false (for the checks that run on broken items too)."""
        seq = doc.get(key, [])
        if not isinstance(seq, list):
            return
        for i, item in enumerate(seq):
            path = (*self.prefix, key, i)
            if isinstance(item, dict) and not (sound_only and self.is_broken(path)):
                yield path, item

    def unique_ids(self, doc: Mapping[str, Any], key: str) -> None:
        seq = doc.get(key, [])
        seen: dict[str, int] = {}
        for i, item in enumerate(seq if isinstance(seq, list) else []):
            item_id = item.get("id") if isinstance(item, dict) else None
            if not isinstance(item_id, str):
                continue
            if item_id in seen:
                self.report.add((*self.prefix, key, i, "id"),
                                f"duplicate id {_show(item_id)} (also {key}[{seen[item_id]}])")
            else:
                seen[item_id] = i

    # -- items ------------------------------------------------------------------------------
    def mesh(self, path: _PathT, d: Mapping[str, Any]) -> MeshRef | None:
        try:
            ref = MeshRef(
                path=_absolute_posix(d["path"], self.base_dir),
                units=d["units"],
                sha256=d.get("sha256"),
                placement=_placement_from_file(d.get("placement")),
            )
        except ValueError as exc:
            self.report.model_error(path, exc, {"rotation_deg": "placement.rotation_deg"})
            return None
        if self.check_meshes:
            self._check_mesh_file(path, d["path"], ref)
        return ref

    def _check_mesh_file(self, path: _PathT, shown: str, ref: MeshRef) -> None:
        where = (*path, "path")
        shown, looked = _clip(shown, 200), _clip(ref.path, 200)  # a path may be 4096 long
        if not os.path.exists(ref.path):
            self.report.add(where, f"mesh file not found: {shown} (looked for {looked})")
            return
        if not os.path.isfile(ref.path):
            self.report.add(where, f"{shown} is not a file ({looked})")
            return
        if ref.sha256 is None:
            return
        if ref.path not in self._digests:
            try:
                self._digests[ref.path] = file_sha256(ref.path)
            except MeshError as exc:
                self.report.add(where, str(exc))
                self._digests[ref.path] = None
        digest = self._digests[ref.path]
        if digest is not None and digest != ref.sha256:
            self.report.warn(where, f"{shown} has changed since the layout recorded it (its "
                                    "SHA-256 differs); check the parts and points on it")

    def part(self, path: _PathT, d: Mapping[str, Any], meshes: Mapping[str, MeshRef | None]
             ) -> Part | None:
        mesh_id = d.get("mesh")
        if isinstance(mesh_id, str) and mesh_id not in meshes:
            self.report.add((*path, "mesh"), f"no mesh with id {_show(mesh_id)}")
            return None
        if self.is_broken(path) or meshes.get(mesh_id) is None:
            return None  # its own problems (or its mesh entry's) are reported already
        try:
            return Part(d["id"], d["name"], meshes[mesh_id], d.get("node"))
        except ValueError as exc:  # pragma: no cover - the schema holds every rule
            self.report.model_error(path, exc)
            return None

    def task(self, path: _PathT, d: Mapping[str, Any] | None) -> tuple[bool, Task | None]:
        if d is None:
            return True, None
        try:
            return True, Task(
                d["kind"],
                angle_deg=_num(d["angle_deg"]) if "angle_deg" in d else None,
                distance_m=_m_from_mm(d["distance_mm"]) if "distance_mm" in d else None,
                direction=_direction(d["direction"]) if "direction" in d else None,
            )
        except ValueError as exc:
            self.report.model_error(path, exc, {"distance_m": "distance_mm"})
            return False, None

    def primitive(self, path: _PathT, d: Mapping[str, Any]):
        try:
            return _primitive_from_file(d)
        except ValueError as exc:
            self.report.model_error(path, exc, _PRIMITIVE_MM)
            return None

    # -- semantic checks that need no model: they run on broken items too -------------------
    def nonzero(self, path: _PathT, value: Any) -> None:
        if _is_vector3(value) and math.hypot(*(_num(x) for x in value)) < 1e-12:
            self.report.add(path, "must be a non-zero vector, got [0, 0, 0]")

    def precheck_grasp(self, path: _PathT, primitive: Any, mode: Any) -> None:
        """The grasp mode suits the primitive's kind (``grasps.COMPATIBLE_MODES``); the axis or
        normal is non-zero."""
        if not isinstance(primitive, dict):
            return
        for key in ("axis", "normal"):
            self.nonzero((*path, "primitive", key), primitive.get(key))
        kind = primitive.get("kind")
        if not (isinstance(kind, str) and isinstance(mode, str)):
            return  # the schema reports the wrong types
        if kind in COMPATIBLE_MODES and mode in GRASP_MODES and mode not in COMPATIBLE_MODES[kind]:
            self.report.add((*path, "grasp_mode"), f"{mode!r} does not suit a {kind}; choose one "
                                                   f"of {', '.join(COMPATIBLE_MODES[kind])}")

    def precheck_point(self, path: _PathT, d: Mapping[str, Any], part_ids: set[str]) -> None:
        self.precheck_grasp(path, d.get("primitive"), d.get("grasp_mode"))
        left, hand = d.get("left"), d.get("hand", "either")
        if isinstance(left, dict):
            self.precheck_grasp((*path, "left"), left.get("primitive"), left.get("grasp_mode"))
            if isinstance(hand, str) and hand in HANDS and hand != "both":
                self.report.add((*path, "left"), f"a separate left-hand grasp needs hand "
                                                 f"'both', got {hand!r}")
        part = d.get("part")
        if isinstance(part, str) and part not in part_ids:
            self.report.add((*path, "part"), f"no part with id {_show(part)}")
        task = d.get("task")
        if isinstance(task, dict):
            tpath = (*path, "task")
            kind = task.get("kind") if isinstance(task.get("kind"), str) else None
            if kind in ("push", "pull") and "angle_deg" in task:
                self.report.add((*tpath, "angle_deg"), f"only a turn has an angle, not a {kind}")
            if kind == "turn" and "distance_mm" in task:
                self.report.add((*tpath, "distance_mm"), "a turn has an angle, not a distance")
            angle = task.get("angle_deg")
            if is_number(angle) and _num(angle) == 0.0:
                self.report.add((*tpath, "angle_deg"), "must be non-zero")
            self.nonzero((*tpath, "direction"), task.get("direction"))

    def point(self, path: _PathT, d: Mapping[str, Any], part_ids: set[str]
              ) -> InteractionPoint | None:
        before = len(self.report.problems)
        self.precheck_point(path, d, part_ids)
        if self.is_broken(path) or len(self.report.problems) > before:
            return None
        # What is left for the model to find: non-finite numbers (1e400), a box rotation that
        # is not a rotation.
        primitive = self.primitive((*path, "primitive"), d["primitive"])
        ok = primitive is not None
        left = None
        if d.get("left") is not None:
            left_prim = self.primitive((*path, "left", "primitive"), d["left"]["primitive"])
            if left_prim is None:
                ok = False
            else:
                try:
                    left = HandGrasp(left_prim, d["left"]["grasp_mode"])
                except ValueError as exc:  # pragma: no cover - prechecked
                    self.report.model_error((*path, "left"), exc)
                    ok = False
        task_ok, task = self.task((*path, "task"), d.get("task"))
        if not ok or not task_ok:
            return None
        try:
            return InteractionPoint(
                d["id"], d["label"], primitive, d["grasp_mode"], hand=d.get("hand", "either"),
                part=d.get("part"), task=task, left=left,
            )
        except ValueError as exc:  # pragma: no cover - prechecked
            self.report.model_error(path, exc)
            return None

    def manikin(self, path: _PathT, d: Mapping[str, Any]) -> ManikinPlacement | None:
        try:
            if "preset" in d:
                body = anthro.preset(d["preset"])
            elif "custom" in d:
                c = d["custom"]
                body = anthro.custom(_m_from_mm(c["stature_mm"]), c["sex"], c.get("name"))
            else:
                a = d["anthropometry"]
                body = anthro.Anthropometry.from_dict({
                    name: a[key] if key == name else _m_from_mm(a[key])
                    for name, key in _ANTHRO_KEYS.items()
                })
        except ValueError as exc:
            which = next(k for k in ("preset", "custom", "anthropometry") if k in d)
            self.report.add((*path, which), str(exc))
            return None
        try:
            return ManikinPlacement(
                d["id"], body, posture=d.get("posture", "standing"),
                position=[_m_from_mm(v) for v in d.get("position_mm", (0, 0, 0))],
                heading_deg=_num(d.get("heading_deg", 0)),
            )
        except ValueError as exc:
            self.report.model_error(path, exc, {"position": "position_mm"})
            return None

    # -- the whole layout -------------------------------------------------------------------
    def layout(self, doc: Mapping[str, Any]) -> Layout | None:
        for key in ("meshes", "parts", "points", "manikins"):
            self.unique_ids(doc, key)
        # Ids of entries with problems of their own still exist: a reference to them is not
        # a second problem. Their value stays None.
        meshes: dict[str, MeshRef | None] = dict.fromkeys(self.all_ids(doc, "meshes"))
        for path, d in self.items(doc, "meshes"):
            if meshes[d["id"]] is None:
                meshes[d["id"]] = self.mesh(path, d)
        part_ids = set(self.all_ids(doc, "parts"))
        parts = [self.part(p, d, meshes) for p, d in self.items(doc, "parts", False)]
        used = {d.get("mesh") for _, d in self.items(doc, "parts")}
        for path, d in self.items(doc, "meshes"):
            if d["id"] not in used:
                self.report.warn(path, f"mesh {_show(d['id'])} is used by no part; it is dropped "
                                       "when the layout is saved")
        points = [self.point(p, d, part_ids) for p, d in self.items(doc, "points", False)]
        manikins = [self.manikin(p, d) for p, d in self.items(doc, "manikins")]
        if self.report.problems:
            return None
        try:
            return Layout(doc.get("name", ""), doc.get("description", ""), parts, points,
                          manikins)
        except ValueError as exc:  # pragma: no cover - every rule is checked above
            self.report.add(self.prefix, str(exc))
            return None

    @staticmethod
    def all_ids(doc: Mapping[str, Any], key: str) -> list[str]:
        seq = doc.get(key, [])
        return [item["id"] for item in (seq if isinstance(seq, list) else [])
                if isinstance(item, dict) and isinstance(item.get("id"), str)]


def _check_header(doc: Mapping[str, Any], want: str | None) -> str:
    """The document's kind (``"layout"`` or ``"session"``) from its ``format``."""
    fmt = doc.get("format")
    if "format" not in doc:
        raise _Refused('has no "format", so it is not a workbench layout or session file')
    if not isinstance(fmt, str) or fmt not in _KINDS:
        raise _Refused(f"format {_show(fmt)} is not one this workbench reads ({LAYOUT_FORMAT} "
                       f"or {SESSION_FORMAT})")
    kind = _KINDS[fmt]
    if want is not None and kind != want:
        other = "load_session or load_document" if kind == "session" else "load_layout"
        raise _Refused(f"is a {kind} file, not a {want} file (open it with {other})")
    return kind


def _layout_from_doc(doc: Mapping[str, Any], base_dir: Path, report: _Report,
                     check_meshes: bool, broken: list[_PathT], prefix: _PathT
                     ) -> Layout | None:
    reader = _Reader(report, base_dir, check_meshes, broken, prefix)
    layout = reader.layout(doc)
    if layout is not None:
        layout.warnings = tuple(report.warnings)
    return layout


def _read_any(doc: Any, base_dir: Path, check_meshes: bool, want: str | None
              ) -> tuple[str, Layout | Session | None, _Report]:
    """Header, migrations, both passes. Raises _Refused for a document-level problem."""
    if not isinstance(doc, Mapping):
        raise _Refused(f"expected a JSON object at the top level, got {_kind_of(doc)}")
    kind = _check_header(doc, want)
    doc = _migrate(doc, kind)
    report = _Report()
    if kind == "session":
        inner = doc.get("layout")
        if isinstance(inner, Mapping):
            try:
                if inner.get("format") != LAYOUT_FORMAT:
                    _check_header(inner, "layout")
                doc["layout"] = _migrate(inner, "layout")
            except _Refused as exc:
                raise _Refused(f"layout: {exc.problem}") from None
    _limit_problems(kind, doc, report)
    broken = _schema_problems(kind, doc, report)
    with np.errstate(all="ignore"):  # 1e308 overflows in the model's checks: reported, not warned
        return _build(kind, doc, base_dir, report, check_meshes, broken)


def _build(kind: str, doc: dict[str, Any], base_dir: Path, report: _Report, check_meshes: bool,
           broken: list[_PathT]) -> tuple[str, Layout | Session | None, _Report]:
    if kind == "layout":
        layout = _layout_from_doc(doc, base_dir, report, check_meshes, broken, ())
        return kind, (layout if not report.problems else None), report
    layout = None
    if isinstance(doc.get("layout"), Mapping):
        layout = _layout_from_doc(doc["layout"], base_dir, report, check_meshes, broken,
                                  ("layout",))
    if report.problems or layout is None:
        return kind, None, report
    results = _session_results(_plain(doc.get("results")), report)
    layout.warnings = tuple(report.warnings)  # with the results' own, if any
    return kind, Session(layout, results, _plain(doc.get("view", {}))), report


def _session_results(results: dict | None, report: _Report) -> dict | None:
    """A session's results as the format has them (``io.results_file.check_results``), or
    None with a warning naming the first wrong field: the layout still opens, and the
    analysis can make the results again, where a broken document would fail later in a
    table, a picture or a report."""
    if results is None:
        return None
    try:
        check_results(results)
    except ValueError as exc:
        problem = str(exc).removeprefix("results: ")
        report.warn(("results",), f"{problem}; the results were not loaded (run the analysis "
                    "again)")
        return None
    return results


# ---------------------------------------------------------------------------------------
# Writing the model
# ---------------------------------------------------------------------------------------
def _mesh_ids(layout: Layout) -> tuple[list[tuple[str, MeshRef]], dict[int, str]]:
    """One ``meshes`` entry per distinct MeshRef, named after the file's stem."""
    entries: list[tuple[str, MeshRef]] = []
    by_part: dict[int, str] = {}
    for i, part in enumerate(layout.parts):
        for mesh_id, ref in entries:
            if ref == part.mesh:
                by_part[i] = mesh_id
                break
        else:
            stem = "".join(c if c.isprintable() and not c.isspace() else "_"
                           for c in Path(part.mesh.path).stem[:100]).strip("_") or "mesh"
            taken = {m for m, _ in entries}
            mesh_id, n = stem, 2
            while mesh_id in taken:
                mesh_id, n = f"{stem}_{n}", n + 1
            entries.append((mesh_id, part.mesh))
            by_part[i] = mesh_id
    return entries, by_part


def _manikin_body(a: anthro.Anthropometry) -> dict[str, Any]:
    """The shortest form that rebuilds ``a`` exactly: a preset, a custom stature, or all."""
    if a.name in anthro.PRESET_NAMES and anthro.preset(a.name) == a:
        return {"preset": a.name}
    try:
        rebuilt = anthro.custom(a.stature_m, a.sex, a.name)
    except ValueError:
        rebuilt = None
    if rebuilt == a:
        return {"custom": {"stature_mm": _mm_from_m(a.stature_m), "sex": a.sex, "name": a.name}}
    values = a.to_dict()
    return {"anthropometry": {
        key: values[name] if key == name else _mm_from_m(values[name])
        for name, key in _ANTHRO_KEYS.items()
    }}


def _task_to_file(task: Task) -> dict[str, Any]:
    out: dict[str, Any] = {"kind": task.kind}
    if task.angle_deg is not None:
        out["angle_deg"] = task.angle_deg
    if task.distance_m is not None:
        out["distance_mm"] = _mm_from_m(task.distance_m)
    if task.direction is not None:
        out["direction"] = task.direction.tolist()
    return out


def _point_to_file(p: InteractionPoint) -> dict[str, Any]:
    out: dict[str, Any] = {"id": p.id, "label": p.label}
    if p.part is not None:
        out["part"] = p.part
    out["hand"] = p.hand
    out["grasp_mode"] = p.grasp_mode
    out["primitive"] = _primitive_to_file(p.primitive)
    if p.task is not None:
        out["task"] = _task_to_file(p.task)
    if p.left is not None:
        out["left"] = {"primitive": _primitive_to_file(p.left.primitive),
                       "grasp_mode": p.left.grasp_mode}
    return out


def _layout_doc(layout: Layout, base_dir: Path) -> dict[str, Any]:
    """The file document, with millimetres as exact Decimals."""
    if not isinstance(layout, Layout):
        raise _Unserialisable((), f"expected a Layout, got {type(layout).__name__}")
    entries, by_part = _mesh_ids(layout)
    meshes = []
    for mesh_id, ref in entries:
        entry: dict[str, Any] = {"id": mesh_id, "path": _relative_posix(ref.path, base_dir),
                                 "units": ref.units}
        if ref.sha256 is not None:
            entry["sha256"] = ref.sha256
        entry["placement"] = {
            "position_mm": [_mm_from_m(x) for x in ref.placement[:3, 3]],
            "rotation_deg": _readable_angles(ref.placement[:3, :3]),
        }
        meshes.append(entry)
    parts = []
    for i, part in enumerate(layout.parts):
        entry = {"id": part.id, "name": part.name, "mesh": by_part[i]}
        if part.node is not None:
            entry["node"] = part.node
        parts.append(entry)
    manikins = []
    for m in layout.manikins:
        manikins.append({
            "id": m.id, **_manikin_body(m.anthropometry), "posture": m.posture,
            "position_mm": [_mm_from_m(x) for x in m.position], "heading_deg": m.heading_deg,
        })
    return {
        "format": LAYOUT_FORMAT,
        "version": LAYOUT_VERSION,
        "name": layout.name,
        "description": layout.description,
        "units": {"length": "mm", "angle": "deg"},
        "meshes": meshes,
        "parts": parts,
        "points": [_point_to_file(p) for p in layout.points],
        "manikins": manikins,
    }


def _atomic_write(path: Path, data: bytes) -> None:
    """Write ``data`` to ``path`` atomically (:func:`workbench.io.atomic.write_atomic`), the
    failure as a :class:`LayoutFileError` naming the file."""
    if path.is_dir():
        raise LayoutFileError(path, ["is a folder; give a file name"])
    try:
        write_atomic(path, data)
    except ValueError:  # a NUL in the name
        raise LayoutFileError(path, ["is not a file name (it holds a NUL character)"]
                              ) from None
    except OSError as exc:
        raise LayoutFileError(path, [
            f"cannot be written ({exc.strerror or exc}); the previous file, if any, is "
            "unchanged"]) from exc


def _folder_of(path: os.PathLike | str) -> Path:
    return Path(os.path.abspath(os.fspath(path))).parent


# ---------------------------------------------------------------------------------------
# The public API
# ---------------------------------------------------------------------------------------
@dataclass
class Session:
    """A layout with what was computed on it and how it was viewed.

    Parameters
    ----------
    layout : Layout
    results : dict or None
        The analysis results document (``docs/results-format.md``), stored and restored as
        plain JSON (dicts, lists, str, numbers, bool, None); ``None`` before an analysis.
    view : dict
        Camera and display state, plain JSON, free-form (the GUI owns it).
    """

    layout: Layout
    results: dict | None = None
    view: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        if not isinstance(self.layout, Layout):
            raise ValueError(f"layout: must be a Layout, got {type(self.layout).__name__}")
        if self.results is not None and not isinstance(self.results, dict):
            raise ValueError(f"results: must be a dict or None, got {type(self.results).__name__}")
        if not isinstance(self.view, dict):
            raise ValueError(f"view: must be a dict, got {type(self.view).__name__}")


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
