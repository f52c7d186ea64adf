"""The results document (``docs/results-format.md``) checked at the boundary: once, where a
document comes in (a session file, a report's input), naming the first field that is wrong.

The one validator of the format, for the CSV and PDF writers (:mod:`workbench.io.report_csv`,
:mod:`workbench.io.report_pdf`) and the session reader (:mod:`workbench.io.layout_file`).
No Qt and no VTK here.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from typing import Any

from workbench.core.arm import JOINT_NAMES
from workbench.core.checks import SEVERITIES
from workbench.core.results import RESULTS_FORMAT, RESULTS_VERSION
from workbench.core.scene import TASK_KINDS
from workbench.core.transforms import is_number
from workbench.io._layout_json import _show

__all__ = [
    "FORMAT",
    "POSITIONS",
    "RULA_KNOWN",
    "SUPPORTED_VERSIONS",
    "check_results",
    "is_stub",
]

#: The ``format`` field of a results document (the analysis writes it: one fact).
FORMAT = RESULTS_FORMAT
#: Versions of the document the readers and writers here take.
SUPPORTED_VERSIONS = (RESULTS_VERSION,)
_HANDS = ("right", "left")
_STUB_HAND = "none"  # the "hand" of a cell that could not be evaluated
_CHOSEN_HANDS = ("right", "left", "both", "either")
POSITIONS = ("shoulder", "elbow", "wrist", "grasp")
#: The integer RULA scores every hand carries (McAtamney & Corlett 1993, table A and the
#: arm-and-wrist score); ``muscle_use`` and ``force_load`` may be absent (taken as 0).
_RULA_SCORES = ("upper_arm", "lower_arm", "wrist", "wrist_twist", "posture_score_a",
                "arm_wrist_score")
_RULA_OPTIONAL = ("muscle_use", "force_load")
RULA_KNOWN = _RULA_SCORES[:-1] + _RULA_OPTIONAL + _RULA_SCORES[-1:]


# ---------------------------------------------------------------------------------------------
# Checking the document at the boundary


def _named(value: Any) -> str:
    """An id in a field's path: as it is, if short and printable; else as the file shows it,
    quoted and clipped (``_show``), so that no message quotes a 5,000-character id whole."""
    text = str(value)
    return text if len(text) <= 40 and text.isprintable() else _show(value)


def _bad(where: str, problem: str) -> ValueError:
    return ValueError(f"results: {where}: {problem}")


def _get(obj: Mapping, key: str, where: str) -> Any:
    if key not in obj:
        raise _bad(f"{where}.{key}" if where else key, "missing")
    return obj[key]


def _field(obj: Mapping, key: str, where: str, required: bool, nullable: bool
           ) -> tuple[str, Any] | None:
    """``(path, value)`` of a field to check, or None when there is nothing to check (an
    optional field left out, or a null where null is allowed)."""
    name = f"{where}.{key}" if where else key
    if key not in obj:
        if required:
            raise _bad(name, "missing")
        return None
    value = obj[key]
    return None if value is None and nullable else (name, value)


def _number(obj: Mapping, key: str, where: str, *, nullable: bool = False,
            required: bool = True) -> None:
    if (found := _field(obj, key, where, required, nullable)) is None:
        return
    name, value = found
    if not is_number(value) or not math.isfinite(value):
        raise _bad(name, f"expected a finite number, got {_show(value)}")


def _integer(obj: Mapping, key: str, where: str, *, required: bool = True) -> None:
    if (found := _field(obj, key, where, required, False)) is None:
        return
    name, value = found
    if not (isinstance(value, int) and not isinstance(value, bool)):
        raise _bad(name, f"expected an integer, got {_show(value)}")


def _string(obj: Mapping, key: str, where: str, *, nullable: bool = False,
            required: bool = True, choices: Iterable[str] | None = None) -> None:
    if (found := _field(obj, key, where, required, nullable)) is None:
        return
    name, value = found
    if not isinstance(value, str):
        raise _bad(name, f"expected a string, got {_show(value)}")
    if choices is not None and value not in choices:
        raise _bad(name, f"expected one of {', '.join(choices)}, got {_show(value)}")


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
        raise _bad(f"{where}.{key}", f"expected [x, y, z] in mm, got {_show(value)}")


def is_stub(hand: Mapping) -> bool:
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


def _check_clearance(clearance: Mapping, cw: str) -> None:
    """A clearance (``Clearance.to_dict``): what a view draws from it must be there."""
    _number(clearance, "min_clearance_mm", cw, nullable=True)
    _string(clearance, "nearest_part", cw, nullable=True)
    _string(clearance, "segment", cw, nullable=True, required=False)
    hit = _sequence(clearance, "parts_hit", cw)
    if not all(isinstance(p, str) for p in hit):
        raise _bad(f"{cw}.parts_hit", f"expected part names, got {_show(hit)}")
    if clearance.get("hits") is not None:
        for k, h in enumerate(_sequence(clearance, "hits", cw)):
            hw = f"{cw}.hits[{k}]"
            if not isinstance(h, Mapping):
                raise _bad(hw, "expected an object")
            _string(h, "segment", hw)
            _string(h, "part", hw)
            _number(h, "depth_mm", hw, nullable=True)


def _check_placements(results: Mapping, manikin_ids: list[str]) -> None:
    """Each manikin's placement (``PlacementCheck.to_dict``), the run's notes and the parts'
    names, where the document has them (results from before issue 14 have none)."""
    placements = results.get("placements")
    if placements is not None:
        if not isinstance(placements, Mapping):
            raise _bad("placements", "expected an object")
        for mid, check in placements.items():
            where = f"placements.{_named(mid)}"
            if mid not in manikin_ids:
                raise _bad(where, f"{_show(mid)} is not one of the manikins")
            if not isinstance(check, Mapping):
                raise _bad(where, "expected an object")
            _string(check, "status", where, choices=SEVERITIES)
            _number(check, "floor_z_mm", where, required=False)
            _number(check, "shank_tilt_deg", where, required=False)
            clearance = _mapping(check, "clearance", where, nullable=True)
            if clearance is not None:
                _check_clearance(clearance, f"{where}.clearance")
            _check_findings(check, where)
    notes = results.get("notes")
    if notes is not None and not (isinstance(notes, list)
                                  and all(isinstance(n, str) for n in notes)):
        raise _bad("notes", f"expected a list of sentences, got {_show(notes)}")
    parts = results.get("parts")
    if parts is not None and not (isinstance(parts, Mapping) and all(
            isinstance(k, str) and isinstance(v, str) for k, v in parts.items())):
        raise _bad("parts", "expected an object of part id -> name")


def _check_hand(hand: Mapping, where: str) -> None:
    if not isinstance(hand, Mapping):
        raise _bad(where, "expected an object")
    _string(hand, "hand", where, choices=(*_HANDS, _STUB_HAND))
    if is_stub(hand):
        _check_findings(hand, where)
        return
    if not isinstance(_get(hand, "converged", where), bool):
        raise _bad(f"{where}.converged", f"expected true or false, got {_show(hand['converged'])}")
    q = _mapping(hand, "q_deg", where)
    limits = _mapping(hand, "limits_deg", where)
    for joint in JOINT_NAMES:
        _number(q, joint, f"{where}.q_deg")
        pair = _get(limits, joint, f"{where}.limits_deg")
        if (not isinstance(pair, list | tuple) or len(pair) != 2
                or not all(is_number(v) and math.isfinite(v) for v in pair)
                or not pair[0] < pair[1]):
            raise _bad(f"{where}.limits_deg.{joint}",
                       f"expected [lower, upper] with lower < upper, got {_show(pair)}")
    for point in POSITIONS:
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
        if key not in RULA_KNOWN and value is not None and not is_number(value):
            raise _bad(f"{where}.rula.{key}", f"expected a number, got {_show(value)}")

    clearance = _mapping(hand, "clearance", where, nullable=True)
    if clearance is not None:
        _check_clearance(clearance, f"{where}.clearance")

    resolved = _mapping(hand, "resolved", where, nullable=True)
    if resolved is not None:
        rw = f"{where}.resolved"
        if not isinstance(_get(resolved, "found", rw), bool):
            raise _bad(f"{rw}.found", f"expected true or false, got {_show(resolved['found'])}")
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
    if hand.get("motion") is not None:
        _check_motion(_mapping(hand, "motion", where), f"{where}.motion")
    _check_findings(hand, where)


def _check_motion(motion: Mapping, where: str) -> None:
    """A hand's motion over its task: as many steps of progress, joint angles and reached
    flags, the angles seven finite numbers a step."""
    _string(motion, "kind", where, choices=(*TASK_KINDS, "path"))
    _string(motion, "unit", where, choices=("deg", "mm"))
    progress = _sequence(motion, "progress", where)
    q = _sequence(motion, "q_deg", where)
    reached = _sequence(motion, "reached", where)
    if not progress or not all(is_number(v) and math.isfinite(v) for v in progress):
        raise _bad(f"{where}.progress", "expected the steps' progress, numbers")
    if len(q) != len(progress) or len(reached) != len(progress):
        raise _bad(where, f"expected one q_deg and one reached per step ({len(progress)}), "
                          f"got {len(q)} and {len(reached)}")
    for i, row in enumerate(q):
        if (not isinstance(row, list | tuple) or len(row) != len(JOINT_NAMES)
                or not all(is_number(v) and math.isfinite(v) for v in row)):
            raise _bad(f"{where}.q_deg[{i}]", f"expected {len(JOINT_NAMES)} joint angles in "
                                              f"degrees, got {_show(row)}")
    if not all(isinstance(r, bool) for r in reached):
        raise _bad(f"{where}.reached", "expected true or false for each step")
    at = _sequence(motion, "regrasps_at", where)
    if not all(is_number(v) and math.isfinite(v) for v in at):
        raise _bad(f"{where}.regrasps_at", f"expected the re-grasps' progress, got {_show(at)}")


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
        raise _bad("format", f"expected {FORMAT!r}, got {_show(fmt)}")
    version = _get(results, "version", "")
    if version not in SUPPORTED_VERSIONS or isinstance(version, bool):
        raise _bad("version", f"version {_show(version)} is not supported (this workbench reads "
                   f"{', '.join(map(str, SUPPORTED_VERSIONS))})")
    _string(results, "layout", "")
    _string(results, "layout_file", "", nullable=True, required=False)
    _string(results, "created", "")
    _string(results, "workbench_version", "")
    settings = _mapping(results, "settings", "")
    for key, value in settings.items():
        if not (value is None or isinstance(value, str | bool) or is_number(value)):
            raise _bad(f"settings.{key}", f"expected a number or a string, got {_show(value)}")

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
            raise _bad(f"{where}.id", f"duplicate manikin id {_show(manikin['id'])}")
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
            raise _bad(f"{where}.id", f"duplicate point id {_show(point['id'])}")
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
            raise _bad(f"{where}.point", f"{_show(cell['point'])} is not one of the points")
        if cell["manikin"] not in manikin_ids:
            raise _bad(f"{where}.manikin", f"{_show(cell['manikin'])} is not one of the manikins")
        key = (cell["point"], cell["manikin"])
        if key in seen:
            raise _bad(where, f"a second cell for point {_show(key[0])} and manikin "
                              f"{_show(key[1])}")
        seen.add(key)
        where = f"cells[{i}] ({_named(key[0])} x {_named(key[1])})"
        _string(cell, "status", where, choices=SEVERITIES)
        _string(cell, "reason", where, nullable=True)
        _string(cell, "chosen_hand", where, choices=_CHOSEN_HANDS)
        _string(cell, "choice_reason", where, nullable=True, required=False)
        counts[cell["status"]] += 1
        if cell.get("placement") is not None:
            _check_findings({"findings": cell["placement"]}, f"{where}.placement")
        hands = _sequence(cell, "hands", where)
        for j, hand in enumerate(hands):
            _check_hand(hand, f"{where}.hands[{j}]")
        sides = [h["hand"] for h in hands if not is_stub(h)]
        if not sides:  # not evaluated: the findings (or the reason) say why
            if cell["status"] != "problem":
                raise _bad(f"{where}.hands", "no hand was evaluated, but the cell's status is "
                           f"{_show(cell['status'])}, not 'problem'")
        elif cell["chosen_hand"] == "both":
            if sorted(sides) != ["left", "right"]:
                raise _bad(f"{where}.hands", f"a 'both' cell needs a right and a left hand, "
                           f"got {sides}")
        elif sides != [cell["chosen_hand"]]:
            raise _bad(f"{where}.hands", f"expected the {cell['chosen_hand']} hand only, "
                       f"got {sides}")

    _check_placements(results, manikin_ids)
    summary = results.get("summary")
    if summary is not None:
        if not isinstance(summary, Mapping):
            raise _bad("summary", "expected an object")
        for status in SEVERITIES:
            if summary.get(status, 0) != counts[status]:
                raise _bad(f"summary.{status}", f"{_show(summary.get(status))} disagrees with the "
                           f"cells ({counts[status]} {status})")
