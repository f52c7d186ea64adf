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
- the task followed as a motion (empty for a point held still, from its ``task``
  finding): ``task_travel`` (deg of a turn, mm of a push or pull), ``task_unit``,
  ``task_steps``, ``task_regrasps``, ``task_worst_at`` (where the worst step is),
  ``task_<joint>_min_deg`` and ``task_<joint>_max_deg`` (each joint's range over the task);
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
fails leaves an existing file as it was. The document is checked first by the format's one
validator, :func:`workbench.io.results_file.check_results`. No Qt and no VTK here.
"""

from __future__ import annotations

import csv
import io
import os
from collections.abc import Callable, Iterable, Mapping
from typing import Any

from workbench.core.arm import JOINT_NAMES
from workbench.core.checks import SEVERITIES, rula_action
from workbench.io.atomic import write_atomic
from workbench.io.results_file import (
    POSITIONS,
    RULA_KNOWN,
    check_results,
    is_stub,
)

__all__ = [
    "FIXED_COLUMNS",
    "csv_columns",
    "read_results_csv",
    "write_results_csv",
]

# ---------------------------------------------------------------------------------------------
# Columns

_AXES = ("x", "y", "z")
_CELL_COLUMNS = ("point", "point_label", "manikin", "manikin_label", "chosen_hand", "hand",
                 "status", "hand_status", "reason", "choice_reason")
_POSTURE_COLUMNS = (
    "converged",
    *(f"{j}_deg" for j in JOINT_NAMES),
    *(f"{p}_{a}_mm" for p in POSITIONS for a in _AXES),
    "swivel_deg", "position_error_mm", "orientation_error_deg", "shortfall_mm",
)
_RULA_COLUMNS = (*(f"rula_{k}" for k in RULA_KNOWN), "rula_action")
_CLEARANCE_COLUMNS = ("min_clearance_mm", "nearest_part", "clearance_segment", "parts_hit")
_RESOLVED_COLUMNS = (
    "resolved_found", "resolved_swivel_change_deg", "resolved_spin_change_deg",
    "resolved_max_joint_change_deg", "resolved_min_clearance_mm",
    *(f"resolved_{j}_deg" for j in JOINT_NAMES),
    "resolved_reason",
)
_TASK_COLUMNS = (
    "task_travel", "task_unit", "task_steps", "task_regrasps", "task_worst_at",
    *(f"task_{j}_{end}_deg" for j in JOINT_NAMES for end in ("min", "max")),
)
_FINDING_COLUMNS = ("findings", "finding_reasons")

#: Every column but the document's extra RULA figures, in file order (those follow the
#: known RULA columns).
FIXED_COLUMNS: tuple[str, ...] = (_CELL_COLUMNS + _POSTURE_COLUMNS + _RULA_COLUMNS
                                  + _CLEARANCE_COLUMNS + _RESOLVED_COLUMNS + _TASK_COLUMNS
                                  + _FINDING_COLUMNS)
_BOOL_COLUMNS = frozenset({"converged", "resolved_found"})
_FLOAT_COLUMNS = frozenset({"task_travel", "task_worst_at"})
_INT_COLUMNS = frozenset(f"rula_{k}" for k in RULA_KNOWN) | {"task_steps", "task_regrasps"}
_LIST_COLUMNS = frozenset({"parts_hit"})
_STR_COLUMNS = frozenset(_CELL_COLUMNS) | {"rula_action", "nearest_part", "clearance_segment",
                                           "resolved_reason", "findings", "finding_reasons",
                                           "task_unit"}
_PART_SEPARATOR = ";"


def _rula_extras(results: Mapping) -> list[str]:
    extras: dict[str, None] = {}
    for cell in results["cells"]:
        for hand in cell["hands"]:
            if is_stub(hand):
                continue
            for key in hand["rula"]:
                if key not in RULA_KNOWN:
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
    if is_stub(hand):
        return row
    for joint in JOINT_NAMES:
        row[f"{joint}_deg"] = hand["q_deg"][joint]
    for point in POSITIONS:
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
    task = next((f.get("figures") or {} for f in hand["findings"] if f["code"] == "task"), {})
    if "travel" in task:
        row.update(task_travel=task["travel"], task_unit=task["unit"],
                   task_steps=task["steps"], task_regrasps=len(task["regrasps_at"]),
                   task_worst_at=task.get("worst_at"))
        for joint, (lo, hi) in task["joint_ranges_deg"].items():
            row[f"task_{joint}_min_deg"], row[f"task_{joint}_max_deg"] = lo, hi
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
    if column.endswith(("_deg", "_mm")) or column in _FLOAT_COLUMNS:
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
