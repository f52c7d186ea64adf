"""The results document (``docs/results-format.md``) as a flat CSV table, and read back.

Structure of the file
---------------------
One row per point x manikin x hand used: a cell whose ``chosen_hand`` is ``"both"`` gives two
rows (its ``hands`` in the document's order). A cell the analysis could not evaluate (an
``unsolved`` finding) gives one row with the posture's columns empty: its ``hands`` hold a
stub (``"hand": "none"``, as ``core.analysis`` writes it) or nothing. Rows follow
the layout's point order, then the document's manikin order. Every figure has its own column
with its unit in the header (:data:`FIXED_COLUMNS`, in this order):

- the cell: ``point``, ``point_label``, ``manikin``, ``manikin_label``, ``chosen_hand``,
  ``hand``, ``status`` (the cell's: worst of the chosen hands), ``hand_status`` (this hand's
  worst finding), ``reason`` (the cell's most severe finding), ``choice_reason``;
- the posture: ``converged``, one ``<joint>_deg`` per joint in ``JOINT_NAMES`` order,
  ``shoulder_x_mm`` ... ``grasp_z_mm`` (product frame), ``swivel_deg``,
  ``position_error_mm``, ``orientation_error_deg``, ``shortfall_mm``;
- RULA: ``rula_upper_arm``, ``rula_lower_arm``, ``rula_wrist``, ``rula_wrist_twist``,
  ``rula_posture_score_a``, ``rula_muscle_use``, ``rula_force_load``,
  ``rula_arm_wrist_score``, ``rula_action`` (the action level's words,
  :func:`workbench.core.checks.rula_action`),
  then any further figure of the document's ``rula`` objects (``rula_upper_arm_flexion_deg``
  ...) in order of first appearance;
- clearance: ``min_clearance_mm`` (negative: depth of a collision), ``nearest_part``,
  ``clearance_segment``, ``parts_hit`` (part names joined by ``;``);
- the collision-free posture: ``resolved_found``, ``resolved_swivel_change_deg``,
  ``resolved_spin_change_deg``, ``resolved_max_joint_change_deg``,
  ``resolved_min_clearance_mm``, ``resolved_<joint>_deg``, ``resolved_reason``;
- ``findings`` (``code:severity`` joined by ``; ``) and ``finding_reasons`` (joined by
  `` | ``).

Text that a spreadsheet would run as a formula (a label starting with ``=``, ``+``, ``-``,
``@``, a tab or a carriage return) is written after a single quote, as OWASP recommends
against CSV injection; a text that starts with a quote gets one more, and
:func:`read_results_csv` removes exactly one, so every text reads back as it was.

Encoding: UTF-8 without a byte-order mark, RFC 4180 (the ``csv`` module: CRLF line ends,
fields with commas, quotes or line breaks quoted). An empty field is a missing value
(``null`` in the JSON); booleans are ``true`` / ``false``; floats are written with Python's
shortest round-tripping ``repr``, so a value read back equals the JSON's exactly.

The file is replaced atomically (:func:`workbench.io.atomic.write_atomic`): a write that
fails leaves an existing file as it was. The checks of the document (:func:`check_results`)
are shared with :mod:`workbench.io.report_pdf`. No Qt and no VTK here.
"""

from __future__ import annotations

import csv
import io
import math
import os
from collections.abc import Callable, Iterable, Mapping
from typing import Any

from workbench.core.arm import JOINT_NAMES
from workbench.core.checks import SEVERITIES, rula_action
from workbench.core.transforms import is_number
from workbench.io.atomic import write_atomic

__all__ = [
    "FIXED_COLUMNS",
    "FORMAT",
    "SEVERITIES",
    "SUPPORTED_VERSIONS",
    "check_results",
    "csv_columns",
    "read_results_csv",
    "write_results_csv",
]

#: The ``format`` field of a results document.
FORMAT = "ergonomics-workbench-results"
#: Versions of the document these writers read.
SUPPORTED_VERSIONS = (1,)
_HANDS = ("right", "left")
_STUB_HAND = "none"  # the "hand" of a cell that could not be evaluated
_CHOSEN_HANDS = ("right", "left", "both", "either")
_POSITIONS = ("shoulder", "elbow", "wrist", "grasp")
#: The integer RULA scores every hand carries (McAtamney & Corlett 1993, table A and the
#: arm-and-wrist score); ``muscle_use`` and ``force_load`` may be absent (taken as 0).
_RULA_SCORES = ("upper_arm", "lower_arm", "wrist", "wrist_twist", "posture_score_a",
                "arm_wrist_score")
_RULA_OPTIONAL = ("muscle_use", "force_load")
_RULA_KNOWN = _RULA_SCORES[:-1] + _RULA_OPTIONAL + _RULA_SCORES[-1:]


# ---------------------------------------------------------------------------------------------
# Checking the document at the boundary


def _bad(where: str, problem: str) -> ValueError:
    return ValueError(f"results: {where}: {problem}")


def _get(obj: Mapping, key: str, where: str) -> Any:
    if key not in obj:
        raise _bad(f"{where}.{key}" if where else key, "missing")
    return obj[key]


def _number(obj: Mapping, key: str, where: str, *, nullable: bool = False,
            required: bool = True) -> None:
    name = f"{where}.{key}" if where else key
    if key not in obj:
        if required:
            raise _bad(name, "missing")
        return
    value = obj[key]
    if value is None and nullable:
        return
    if not is_number(value) or not math.isfinite(value):
        raise _bad(name, f"expected a finite number, got {value!r}")


def _integer(obj: Mapping, key: str, where: str, *, required: bool = True) -> None:
    name = f"{where}.{key}"
    if key not in obj:
        if required:
            raise _bad(name, "missing")
        return
    value = obj[key]
    if not (isinstance(value, int) and not isinstance(value, bool)):
        raise _bad(name, f"expected an integer, got {value!r}")


def _string(obj: Mapping, key: str, where: str, *, nullable: bool = False,
            required: bool = True, choices: Iterable[str] | None = None) -> None:
    name = f"{where}.{key}" if where else key
    if key not in obj:
        if required:
            raise _bad(name, "missing")
        return
    value = obj[key]
    if value is None and nullable:
        return
    if not isinstance(value, str):
        raise _bad(name, f"expected a string, got {value!r}")
    if choices is not None and value not in choices:
        raise _bad(name, f"expected one of {', '.join(choices)}, got {value!r}")


def _mapping(obj: Mapping, key: str, where: str, *, nullable: bool = False) -> Mapping | None:
    name = f"{where}.{key}" if where else key
    value = _get(obj, key, where)
    if value is None and nullable:
        return None
    if not isinstance(value, Mapping):
        raise _bad(name, f"expected an object, got {type(value).__name__}")
    return value


def _sequence(obj: Mapping, key: str, where: str) -> list:
    name = f"{where}.{key}" if where else key
    value = _get(obj, key, where)
    if not isinstance(value, list | tuple):
        raise _bad(name, f"expected a list, got {type(value).__name__}")
    return list(value)


def _vec3(obj: Mapping, key: str, where: str) -> None:
    value = _get(obj, key, where)
    if (not isinstance(value, list | tuple) or len(value) != 3
            or not all(is_number(v) and math.isfinite(v) for v in value)):
        raise _bad(f"{where}.{key}", f"expected [x, y, z] in mm, got {value!r}")


def _is_stub(hand: Mapping) -> bool:
    """A hand the analysis could not evaluate: only its findings say why."""
    return hand.get("hand") == _STUB_HAND


def _check_findings(hand: Mapping, where: str) -> None:
    for i, finding in enumerate(_sequence(hand, "findings", where)):
        fw = f"{where}.findings[{i}]"
        if not isinstance(finding, Mapping):
            raise _bad(fw, "expected an object")
        _string(finding, "code", fw)
        _string(finding, "severity", fw, choices=SEVERITIES)
        _string(finding, "reason", fw)


def _check_hand(hand: Mapping, where: str) -> None:
    if not isinstance(hand, Mapping):
        raise _bad(where, "expected an object")
    _string(hand, "hand", where, choices=(*_HANDS, _STUB_HAND))
    if _is_stub(hand):
        _check_findings(hand, where)
        return
    if not isinstance(_get(hand, "converged", where), bool):
        raise _bad(f"{where}.converged", f"expected true or false, got {hand['converged']!r}")
    q = _mapping(hand, "q_deg", where)
    limits = _mapping(hand, "limits_deg", where)
    for joint in JOINT_NAMES:
        _number(q, joint, f"{where}.q_deg")
        pair = _get(limits, joint, f"{where}.limits_deg")
        if (not isinstance(pair, list | tuple) or len(pair) != 2
                or not all(is_number(v) and math.isfinite(v) for v in pair)
                or not pair[0] < pair[1]):
            raise _bad(f"{where}.limits_deg.{joint}",
                       f"expected [lower, upper] with lower < upper, got {pair!r}")
    for point in _POSITIONS:
        _vec3(hand, f"{point}_mm", where)
    _number(hand, "swivel_deg", where)
    _number(hand, "shortfall_mm", where)
    _number(hand, "position_error_mm", where, required=False)
    _number(hand, "orientation_error_deg", where, required=False)

    rula = _mapping(hand, "rula", where)
    for key in _RULA_SCORES:
        _integer(rula, key, f"{where}.rula")
    for key in _RULA_OPTIONAL:
        _integer(rula, key, f"{where}.rula", required=False)
    for key, value in rula.items():
        if key not in _RULA_KNOWN and value is not None and not is_number(value):
            raise _bad(f"{where}.rula.{key}", f"expected a number, got {value!r}")

    clearance = _mapping(hand, "clearance", where, nullable=True)
    if clearance is not None:
        cw = f"{where}.clearance"
        _number(clearance, "min_clearance_mm", cw, nullable=True)
        _string(clearance, "nearest_part", cw, nullable=True)
        _string(clearance, "segment", cw, nullable=True, required=False)
        hit = _sequence(clearance, "parts_hit", cw)
        if not all(isinstance(p, str) for p in hit):
            raise _bad(f"{cw}.parts_hit", f"expected part names, got {hit!r}")

    resolved = _mapping(hand, "resolved", where, nullable=True)
    if resolved is not None:
        rw = f"{where}.resolved"
        if not isinstance(_get(resolved, "found", rw), bool):
            raise _bad(f"{rw}.found", f"expected true or false, got {resolved['found']!r}")
        if resolved["found"]:
            rq = _mapping(resolved, "q_deg", rw)
            for joint in JOINT_NAMES:
                _number(rq, joint, f"{rw}.q_deg")
            _number(resolved, "swivel_change_deg", rw)
        else:
            _number(resolved, "swivel_change_deg", rw, nullable=True, required=False)
        for key in ("spin_change_deg", "max_joint_change_deg", "min_clearance_mm"):
            _number(resolved, key, rw, nullable=True, required=False)
        _string(resolved, "reason", rw, nullable=True, required=False)
    _check_findings(hand, where)


def check_results(results: Mapping) -> None:
    """Check a results document against ``docs/results-format.md``, once, at the boundary.

    Raises
    ------
    ValueError
        Naming the first field that is missing or wrong, as a path into the document
        (``cells[3] (knob_1 x 5F).hands[0].q_deg.elbow_flexion: missing``).

    Notes
    -----
    Required: everything the format's example shows, except ``layout_file`` and
    ``resolved`` (null allowed), ``clearance`` (null: no parts to clear), the manikins' and
    points' descriptive fields, ``choice_reason``, ``position_error_mm`` /
    ``orientation_error_deg``, RULA's ``muscle_use`` / ``force_load`` and the ``summary``.
    A ``summary``, when present, must equal the counts of the cells' statuses. A cell may
    have no ``hands`` only if its status is ``problem`` (the point could not be evaluated);
    a ``both`` cell has two hands, another one, of the chosen side.
    """
    if not isinstance(results, Mapping):
        raise ValueError(f"results: expected a JSON object (dict), got {type(results).__name__}")
    fmt = _get(results, "format", "")
    if fmt != FORMAT:
        raise _bad("format", f"expected {FORMAT!r}, got {fmt!r}")
    version = _get(results, "version", "")
    if version not in SUPPORTED_VERSIONS or isinstance(version, bool):
        raise _bad("version", f"version {version!r} is not supported (this workbench reads "
                   f"{', '.join(map(str, SUPPORTED_VERSIONS))})")
    _string(results, "layout", "")
    _string(results, "layout_file", "", nullable=True, required=False)
    _string(results, "created", "")
    _string(results, "workbench_version", "")
    settings = _mapping(results, "settings", "")
    for key, value in settings.items():
        if not (value is None or isinstance(value, str | bool) or is_number(value)):
            raise _bad(f"settings.{key}", f"expected a number or a string, got {value!r}")

    manikin_ids: list[str] = []
    for i, manikin in enumerate(_sequence(results, "manikins", "")):
        where = f"manikins[{i}]"
        if not isinstance(manikin, Mapping):
            raise _bad(where, "expected an object")
        _string(manikin, "id", where)
        _string(manikin, "label", where)
        _string(manikin, "posture", where, required=False, nullable=True)
        for key in ("stature_mm", "upper_arm_mm", "forearm_mm", "hand_length_mm"):
            _number(manikin, key, where, required=False, nullable=True)
        if manikin["id"] in manikin_ids:
            raise _bad(f"{where}.id", f"duplicate manikin id {manikin['id']!r}")
        manikin_ids.append(manikin["id"])
    if not manikin_ids:
        raise _bad("manikins", "no manikins")

    point_ids: list[str] = []
    for i, point in enumerate(_sequence(results, "points", "")):
        where = f"points[{i}]"
        if not isinstance(point, Mapping):
            raise _bad(where, "expected an object")
        _string(point, "id", where)
        _string(point, "label", where)
        for key in ("primitive", "grasp_mode", "hand", "part"):
            _string(point, key, where, required=False, nullable=True)
        if point.get("position_mm") is not None:
            _vec3(point, "position_mm", where)
        if point["id"] in point_ids:
            raise _bad(f"{where}.id", f"duplicate point id {point['id']!r}")
        point_ids.append(point["id"])

    seen: set[tuple[str, str]] = set()
    counts = dict.fromkeys(SEVERITIES, 0)
    for i, cell in enumerate(_sequence(results, "cells", "")):
        where = f"cells[{i}]"
        if not isinstance(cell, Mapping):
            raise _bad(where, "expected an object")
        _string(cell, "point", where)
        _string(cell, "manikin", where)
        if cell["point"] not in point_ids:
            raise _bad(f"{where}.point", f"{cell['point']!r} is not one of the points")
        if cell["manikin"] not in manikin_ids:
            raise _bad(f"{where}.manikin", f"{cell['manikin']!r} is not one of the manikins")
        key = (cell["point"], cell["manikin"])
        if key in seen:
            raise _bad(where, f"a second cell for point {key[0]!r} and manikin {key[1]!r}")
        seen.add(key)
        where = f"cells[{i}] ({key[0]} x {key[1]})"
        _string(cell, "status", where, choices=SEVERITIES)
        _string(cell, "reason", where, nullable=True)
        _string(cell, "chosen_hand", where, choices=_CHOSEN_HANDS)
        _string(cell, "choice_reason", where, nullable=True, required=False)
        counts[cell["status"]] += 1
        hands = _sequence(cell, "hands", where)
        for j, hand in enumerate(hands):
            _check_hand(hand, f"{where}.hands[{j}]")
        sides = [h["hand"] for h in hands if not _is_stub(h)]
        if not sides:  # not evaluated: the findings (or the reason) say why
            if cell["status"] != "problem":
                raise _bad(f"{where}.hands", "no hand was evaluated, but the cell's status is "
                           f"{cell['status']!r}, not 'problem'")
        elif cell["chosen_hand"] == "both":
            if sorted(sides) != ["left", "right"]:
                raise _bad(f"{where}.hands", f"a 'both' cell needs a right and a left hand, "
                           f"got {sides}")
        elif sides != [cell["chosen_hand"]]:
            raise _bad(f"{where}.hands", f"expected the {cell['chosen_hand']} hand only, "
                       f"got {sides}")

    summary = results.get("summary")
    if summary is not None:
        if not isinstance(summary, Mapping):
            raise _bad("summary", "expected an object")
        for status in SEVERITIES:
            if summary.get(status, 0) != counts[status]:
                raise _bad(f"summary.{status}", f"{summary.get(status)!r} disagrees with the "
                           f"cells ({counts[status]} {status})")


# ---------------------------------------------------------------------------------------------
# Columns

_AXES = ("x", "y", "z")
_CELL_COLUMNS = ("point", "point_label", "manikin", "manikin_label", "chosen_hand", "hand",
                 "status", "hand_status", "reason", "choice_reason")
_POSTURE_COLUMNS = (
    "converged",
    *(f"{j}_deg" for j in JOINT_NAMES),
    *(f"{p}_{a}_mm" for p in _POSITIONS for a in _AXES),
    "swivel_deg", "position_error_mm", "orientation_error_deg", "shortfall_mm",
)
_RULA_COLUMNS = (*(f"rula_{k}" for k in _RULA_KNOWN), "rula_action")
_CLEARANCE_COLUMNS = ("min_clearance_mm", "nearest_part", "clearance_segment", "parts_hit")
_RESOLVED_COLUMNS = (
    "resolved_found", "resolved_swivel_change_deg", "resolved_spin_change_deg",
    "resolved_max_joint_change_deg", "resolved_min_clearance_mm",
    *(f"resolved_{j}_deg" for j in JOINT_NAMES),
    "resolved_reason",
)
_FINDING_COLUMNS = ("findings", "finding_reasons")

#: Every column but the document's extra RULA figures, in file order (those follow the
#: known RULA columns).
FIXED_COLUMNS: tuple[str, ...] = (_CELL_COLUMNS + _POSTURE_COLUMNS + _RULA_COLUMNS
                                  + _CLEARANCE_COLUMNS + _RESOLVED_COLUMNS + _FINDING_COLUMNS)
_BOOL_COLUMNS = frozenset({"converged", "resolved_found"})
_INT_COLUMNS = frozenset(f"rula_{k}" for k in _RULA_KNOWN)
_LIST_COLUMNS = frozenset({"parts_hit"})
_STR_COLUMNS = frozenset(_CELL_COLUMNS) | {"rula_action", "nearest_part", "clearance_segment",
                                           "resolved_reason", "findings", "finding_reasons"}
_PART_SEPARATOR = ";"


def _rula_extras(results: Mapping) -> list[str]:
    extras: dict[str, None] = {}
    for cell in results["cells"]:
        for hand in cell["hands"]:
            if _is_stub(hand):
                continue
            for key in hand["rula"]:
                if key not in _RULA_KNOWN:
                    extras[key] = None
    return list(extras)


def csv_columns(results: Mapping) -> list[str]:
    """The CSV's header for ``results``: :data:`FIXED_COLUMNS` with the extra RULA figures."""
    at = FIXED_COLUMNS.index("rula_action") + 1
    return [*FIXED_COLUMNS[:at], *(f"rula_{k}" for k in _rula_extras(results)),
            *FIXED_COLUMNS[at:]]


def _worst(severities: Iterable[str]) -> str:
    return max(severities, key=SEVERITIES.index, default="ok")


def _hand_row(hand: Mapping | None) -> dict[str, Any]:
    """The hand's figures flat, keyed by column (no cell columns)."""
    if hand is None:
        return {}
    row: dict[str, Any] = {"hand_status": _worst(f["severity"] for f in hand["findings"]),
                           "converged": hand.get("converged", False)}
    row["findings"] = "; ".join(f"{f['code']}:{f['severity']}" for f in hand["findings"])
    row["finding_reasons"] = " | ".join(f["reason"] for f in hand["findings"])
    if _is_stub(hand):
        return row
    for joint in JOINT_NAMES:
        row[f"{joint}_deg"] = hand["q_deg"][joint]
    for point in _POSITIONS:
        for axis, value in zip(_AXES, hand[f"{point}_mm"], strict=True):
            row[f"{point}_{axis}_mm"] = value
    for key in ("swivel_deg", "position_error_mm", "orientation_error_deg", "shortfall_mm"):
        row[key] = hand.get(key)
    rula = hand["rula"]
    for key, value in rula.items():
        row[f"rula_{key}"] = value
    row["rula_action"] = rula_action(rula["arm_wrist_score"])
    clearance = hand["clearance"]
    if clearance is not None:
        row["min_clearance_mm"] = clearance["min_clearance_mm"]
        row["nearest_part"] = clearance["nearest_part"]
        row["clearance_segment"] = clearance.get("segment")
        row["parts_hit"] = list(clearance["parts_hit"])
    resolved = hand["resolved"]
    if resolved is not None:
        row["resolved_found"] = resolved["found"]
        for key in ("swivel_change_deg", "spin_change_deg", "max_joint_change_deg",
                    "min_clearance_mm", "reason"):
            row[f"resolved_{key}"] = resolved.get(key)
        if resolved["found"]:
            for joint in JOINT_NAMES:
                row[f"resolved_{joint}_deg"] = resolved["q_deg"][joint]
    return row


def _rows(results: Mapping) -> Iterable[dict[str, Any]]:
    points = {p["id"]: p for p in results["points"]}
    manikins = {m["id"]: m for m in results["manikins"]}
    point_order = {pid: i for i, pid in enumerate(points)}
    manikin_order = {mid: i for i, mid in enumerate(manikins)}
    cells = sorted(results["cells"], key=lambda c: (point_order[c["point"]],
                                                    manikin_order[c["manikin"]]))
    for cell in cells:
        head = {"point": cell["point"], "point_label": points[cell["point"]]["label"],
                "manikin": cell["manikin"], "manikin_label": manikins[cell["manikin"]]["label"],
                "chosen_hand": cell["chosen_hand"], "status": cell["status"],
                "reason": cell["reason"], "choice_reason": cell.get("choice_reason")}
        for hand in cell["hands"] or [None]:
            yield {**head, "hand": None if hand is None else hand["hand"],
                   **_hand_row(hand)}


#: What a spreadsheet takes for the start of a formula (OWASP, "CSV Injection"), and the
#: quote that neutralises it; a text starting with the quote gets one more, so reading back
#: removes exactly one.
_FORMULA_STARTS = ("=", "+", "-", "@", "\t", "\r", "'")
_TEXT_QUOTE = "'"


def _neutralised(text: str) -> str:
    """A label such as ``=HYPERLINK(...)`` written so that a spreadsheet shows it as text."""
    return _TEXT_QUOTE + text if text.startswith(_FORMULA_STARTS) else text


def _unneutralised(text: str) -> str:
    return text[1:] if text.startswith(_TEXT_QUOTE) else text


def _format(value) -> str:
    if value is None:
        return ""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return repr(value)
    if isinstance(value, int):
        return str(value)
    if isinstance(value, list):
        return _PART_SEPARATOR.join(_neutralised(str(v)) for v in value)
    return _neutralised(str(value))


def write_results_csv(results: dict, path: os.PathLike | str) -> int:
    """Write ``results`` as the CSV table described in this module's docstring.

    Parameters
    ----------
    results
        A results document (``docs/results-format.md``); checked by :func:`check_results`.
    path
        The CSV file; replaced atomically, so a failed write leaves an old file intact.

    Returns
    -------
    int
        The number of data rows written (cells x hands used).
    """
    check_results(results)
    columns = csv_columns(results)
    buffer = io.StringIO()
    writer = csv.writer(buffer)  # RFC 4180: excel dialect, CRLF, minimal quoting
    writer.writerow(columns)
    n = 0
    for row in _rows(results):
        writer.writerow([_format(row.get(c)) for c in columns])
        n += 1
    write_atomic(path, buffer.getvalue().encode("utf-8"))
    return n


def _parse_bool(text: str) -> bool:
    lowered = text.strip().lower()
    if lowered in ("true", "1", "yes"):
        return True
    if lowered in ("false", "0", "no"):
        return False
    raise ValueError(f"expected true or false, got {text!r}")


def _parser(column: str) -> Callable[[str], Any]:
    if column in _BOOL_COLUMNS:
        return _parse_bool
    if column in _LIST_COLUMNS:
        return lambda text: [_unneutralised(t) for t in text.split(_PART_SEPARATOR)]
    if column in _INT_COLUMNS:
        return int
    if column in _STR_COLUMNS:
        return _unneutralised
    if column.endswith(("_deg", "_mm")):
        return float
    if column.startswith("rula_"):  # further RULA scores without a unit
        return lambda text: int(text) if text.lstrip("+-").isdigit() else float(text)
    return _unneutralised


def read_results_csv(path: os.PathLike | str) -> list[dict[str, Any]]:
    """Read a file of :func:`write_results_csv` back, typed.

    Angles and lengths (``*_deg``, ``*_mm``) are floats, RULA scores ints, ``converged`` and
    ``resolved_found`` bools, ``parts_hit`` a list of names; an empty field is ``None``
    (``parts_hit``: an empty list). A byte-order mark (a spreadsheet's re-save) is accepted.

    Raises
    ------
    ValueError
        For a field that does not parse, naming its line and column.
    """
    with open(path, encoding="utf-8-sig", newline="") as handle:
        reader = csv.DictReader(handle)
        if reader.fieldnames is None:
            raise ValueError(f"{os.fspath(path)}: empty file, expected a header line")
        parsers = {c: _parser(c) for c in reader.fieldnames}
        rows = []
        for row in reader:
            typed: dict[str, Any] = {}
            for column, text in row.items():
                if column is None or text is None:
                    raise ValueError(f"{os.fspath(path)}, line {reader.line_num}: expected "
                                     f"{len(reader.fieldnames)} fields")
                if text == "":
                    typed[column] = [] if column in _LIST_COLUMNS else None
                    continue
                try:
                    typed[column] = parsers[column](text)
                except ValueError as exc:
                    raise ValueError(f"{os.fspath(path)}, line {reader.line_num}, column "
                                     f"{column}: {exc}") from None
            rows.append(typed)
    return rows
