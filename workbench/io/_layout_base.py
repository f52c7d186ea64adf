"""What the layout and session files' reader and writer share: the file kinds and versions,
the size limit, and the problem list every check reports into (:mod:`workbench.io.layout_file`)."""

from __future__ import annotations

import json
import os
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

from workbench.core.scene import (
    Layout,
)
from workbench.io.layout_schema import (
    LAYOUT_FORMAT,
    LAYOUT_SCHEMA,
    LAYOUT_VERSION,
    SESSION_FORMAT,
    SESSION_SCHEMA,
    SESSION_VERSION,
)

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


def _clip(text: str, limit: int = 40) -> str:
    return text if len(text) <= limit else f"{text[:limit - 3]}..."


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
