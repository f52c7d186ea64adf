"""The results of an analysis: one hand's posture and judgement, a cell, the whole run,
and which cells a moved part can make stale.

Typed objects in metres and radians-or-degrees as the engine gives them; ``to_dict`` makes
the JSON of ``docs/results-format.md`` (millimetres and degrees, rounded), the file format.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from workbench import __version__
from workbench.core.arm import JOINT_NAMES, Arm
from workbench.core.candidates import FreedomChoice
from workbench.core.checks import (
    SEVERITIES,
    Finding,
    RulaScore,
    Settings,
    worst,
)
from workbench.core.collision import Clearance
from workbench.core.motion import Motion
from workbench.core.posture import Solution
from workbench.core.scene import InteractionPoint, ManikinPlacement

__all__ = [
    "AFFECTED_WITHIN_M",
    "RESULTS_FORMAT",
    "RESULTS_VERSION",
    "AnalysisResult",
    "ArmSamples",
    "CellResult",
    "HandResult",
    "MotionError",
    "Natural",
    "Resolved",
    "UnsolvedHand",
    "cell_verdict",
    "cells_near",
    "manikin_dict",
    "manikin_notes",
    "motion_captions",
    "motion_dict",
    "motion_step",
    "named_joints",
    "point_dict",
    "step_hands",
    "to_mm",
    "with_placement",
]

RESULTS_FORMAT = "ergonomics-workbench-results"
RESULTS_VERSION = 1


@dataclass(frozen=True)
class Resolved:
    """The collision-free posture nearest the natural one, or that none was found."""

    found: bool
    reason: str
    q_deg: np.ndarray | None = None
    elbow: np.ndarray | None = None  # product frame, metres
    wrist: np.ndarray | None = None
    swivel_change_deg: float = 0.0
    spin_change_deg: float = 0.0
    max_joint_change_deg: float = 0.0
    clearance: Clearance | None = None
    hand2grasp: np.ndarray | None = None  # the posture's hand (fingers as it has them)
    checked: int = 0  # collision queries the search made
    exhausted: bool = False  # it stopped for its budget, not for having found the best
    #: What the posture chose of the hand's freedom (``candidates.FreedomChoice``, as
    #: ``candidates.solution_at`` takes it); None where the search found none.
    choice: FreedomChoice | None = None
    #: Where none was found: what stopped the postures checked, (segment, part id, how
    #: many), most often first.
    blocked: tuple[tuple[str, str, int], ...] = ()

    def to_dict(self) -> dict:
        if not self.found:
            return {"found": False, "reason": self.reason,
                    "blocked": [{"segment": seg, "part": part, "postures": n}
                                for seg, part, n in self.blocked]}
        return {
            "found": True, "reason": self.reason,
            "q_deg": named_joints(self.q_deg), "elbow_mm": to_mm(self.elbow),
            "wrist_mm": to_mm(self.wrist),
            "swivel_change_deg": round(self.swivel_change_deg, 1),
            "spin_change_deg": round(self.spin_change_deg, 1),
            "max_joint_change_deg": round(self.max_joint_change_deg, 1),
            "min_clearance_mm": round(self.clearance.min_clearance_m * 1000.0, 1),
        }


@dataclass(frozen=True)
class Natural:
    """The natural posture (the engine's, before collisions) where it collides and a
    collision-free one is reported instead (positions in the product frame)."""

    solution: Solution
    elbow: np.ndarray
    wrist: np.ndarray
    grasp: np.ndarray
    clearance: Clearance

    def to_dict(self) -> dict:
        return {"q_deg": named_joints(self.solution.q), "elbow_mm": to_mm(self.elbow),
                "wrist_mm": to_mm(self.wrist), "grasp_mm": to_mm(self.grasp[:3, 3]),
                "swivel_deg": round(float(self.solution.swivel_deg), 1),
                "clearance": self.clearance.to_dict()}


@dataclass(frozen=True)
class HandResult:
    """One hand's posture at a control and its judgement (positions in the product frame)."""

    hand: str
    arm: Arm
    solution: Solution
    shoulder: np.ndarray
    elbow: np.ndarray
    wrist: np.ndarray
    grasp: np.ndarray  # 4x4, product frame
    rula: RulaScore
    clearance: Clearance | None
    resolved: Resolved | None
    findings: tuple[Finding, ...]
    natural: Natural | None = None  # the colliding natural posture, where a clear one exists
    motion: Motion | None = None  # the posture along the point's task, where it has one

    @property
    def status(self) -> str:
        return worst(self.findings)

    def to_dict(self) -> dict:
        sol = self.solution
        return {
            "hand": self.hand, "converged": bool(sol.converged),
            "q_deg": named_joints(sol.q),
            "limits_deg": {n: [round(float(lo), 1), round(float(hi), 1)] for n, lo, hi in
                           zip(JOINT_NAMES, self.arm.lower_deg, self.arm.upper_deg, strict=True)},
            "shoulder_mm": to_mm(self.shoulder), "elbow_mm": to_mm(self.elbow),
            "wrist_mm": to_mm(self.wrist), "grasp_mm": to_mm(self.grasp[:3, 3]),
            "grasp_axes": np.round(self.grasp[:3, :3], 6).tolist(),
            "swivel_deg": round(float(sol.swivel_deg), 1),
            "position_error_mm": round(float(sol.position_error_m) * 1000.0, 3),
            "orientation_error_deg": round(float(sol.orientation_error_deg), 3),
            "shortfall_mm": round(float(sol.shortfall_m) * 1000.0, 1),
            "rula": self.rula.to_dict(),
            "clearance": None if self.clearance is None else self.clearance.to_dict(),
            "resolved": None if self.resolved is None else self.resolved.to_dict(),
            "natural": None if self.natural is None else self.natural.to_dict(),
            "grasp_choice": dict(sol.grasp_choice),
            "note": sol.note,
            "findings": [f.to_dict() for f in self.findings],
            "status": self.status,
            "motion": None if self.motion is None else motion_dict(self.motion),
        }


@dataclass(frozen=True)
class CellResult:
    """A point x manikin: the hand(s) used, the status and the reason for people."""

    point: str
    manikin: str
    hands: tuple[HandResult, ...]  # the hands used (one, or two for "both")
    alternatives: tuple[HandResult, ...]  # for "either": the hand not chosen
    chosen_hand: str
    choice_reason: str
    #: The manikin's placement findings every cell of hers carries (her body against the
    #: product: ``PlacementCheck.cell_findings``).
    placement: tuple[Finding, ...] = ()

    @property
    def findings(self) -> tuple[Finding, ...]:
        return (*self.placement, *(f for h in self.hands for f in h.findings))

    @property
    def status(self) -> str:
        return worst(self.findings)

    @property
    def reason(self) -> str:
        return cell_verdict([(h.hand, h.findings) for h in self.hands], self.placement)[1]

    def hand(self, side: str) -> HandResult:
        for h in (*self.hands, *self.alternatives):
            if h.hand == side:
                return h
        raise KeyError(side)

    def to_dict(self) -> dict:
        return {"point": self.point, "manikin": self.manikin, "status": self.status,
                "reason": self.reason, "chosen_hand": self.chosen_hand,
                "choice_reason": self.choice_reason,
                "placement": [f.to_dict() for f in self.placement],
                "hands": [h.to_dict() for h in self.hands],
                "alternatives": [h.to_dict() for h in self.alternatives]}


def manikin_notes(results: dict) -> list[str]:
    """What is not ok about where the manikins are that no cell says (her feet short of the
    floor: a ``seat`` finding), one sentence each, for a status line: ``"5F: ..."``."""
    return [f"{mid}: {f.get('reason', '')}"
            for mid, check in (results.get("placements") or {}).items()
            for f in check.get("findings", ())
            if f.get("severity") != "ok" and f.get("code") != "body"]


def with_placement(cell: dict, placement: dict) -> dict:
    """A results cell (``CellResult.to_dict``) carrying its manikin's placement findings as
    ``placement`` (``PlacementCheck.to_dict``) has them, its status and reason made anew."""
    def findings(items):
        return [Finding(f["code"], f["severity"], f["reason"], f.get("figures", {}))
                for f in items]

    carried = [f for f in placement.get("findings", ()) if f.get("code") == "body"]
    status, reason = cell_verdict([(h.get("hand", "none"), findings(h.get("findings", ())))
                                   for h in cell.get("hands", ())], findings(carried))
    return {**cell, "status": status, "reason": reason, "placement": carried}


#: What an ok cell's reason says, in this order: how far the hand reaches and how clear it
#: is (each finding's first clause), so that "ok" tells a designer what was checked.
_OK_REASON_CODES = ("reach", "collision")


def _ok_reason(hands, prefix: bool) -> str:
    texts = [(f"{side} hand: " if prefix else "") + f.reason.split(";")[0]
             for side, findings in hands for code in _OK_REASON_CODES
             for f in findings if f.code == code]
    return "; ".join(texts) or "ok"


def cell_verdict(hands, placement=()) -> tuple[str, str]:
    """A cell's status and its reason for people, from its hands' findings (``(side,
    findings)`` pairs) and its manikin's placement findings: the worst severity, and every
    finding at it (the placement's first, then each hand's, named when there are two); an ok
    cell's reason says how it reaches and how clear it is, not only "ok"."""
    everything = [*placement, *(f for _, findings in hands for f in findings)]
    status = worst(everything)
    level = SEVERITIES.index(status)
    prefix = len(hands) > 1
    if level == 0:
        return status, _ok_reason(hands, prefix)
    texts = [f.reason for f in placement if SEVERITIES.index(f.severity) == level]
    texts += [(f"{side} hand: " if prefix else "") + f.reason for side, findings in hands
              for f in findings if SEVERITIES.index(f.severity) == level]
    return status, "; ".join(dict.fromkeys(texts))


@dataclass(frozen=True)
class AnalysisResult:
    layout_name: str
    layout_file: str | None
    created: str
    settings: Settings
    manikins: tuple[ManikinPlacement, ...]
    points: tuple[InteractionPoint, ...]
    cells: tuple[CellResult, ...]
    timings_s: dict = field(default_factory=dict)
    #: manikin id -> ``core.placement.PlacementCheck``: her body and seat, judged.
    placements: dict = field(default_factory=dict)
    #: What the run noticed about the layout itself, for people (a point left behind by
    #: its part's mesh: ``core.placement.points_off_their_parts``).
    notes: tuple[str, ...] = ()
    #: part id -> the name a person gave it: what the reports call the parts the figures
    #: name by id (a clearance's nearest part, a point's part).
    part_names: dict = field(default_factory=dict)

    def cell(self, point: str, manikin: str) -> CellResult:
        for c in self.cells:
            if c.point == point and c.manikin == manikin:
                return c
        raise KeyError(f"no cell for point {point!r} and manikin {manikin!r}")

    @property
    def summary(self) -> dict:
        out = dict.fromkeys(SEVERITIES, 0)
        for c in self.cells:
            out[c.status] += 1
        return out

    def to_dict(self) -> dict:
        return {
            "format": RESULTS_FORMAT, "version": RESULTS_VERSION,
            "layout": self.layout_name, "layout_file": self.layout_file,
            "created": self.created, "workbench_version": __version__,
            "settings": self.settings.to_dict(),
            "manikins": [manikin_dict(m) for m in self.manikins],
            "points": [point_dict(p) for p in self.points],
            "summary": self.summary,
            "cells": [c.to_dict() for c in self.cells],
            "placements": {mid: check.to_dict() for mid, check in self.placements.items()},
            "notes": list(self.notes),
            "parts": dict(self.part_names),
        }




def motion_dict(motion: Motion) -> dict:
    """A hand's motion over its task as the results file holds it (docs/results-format.md):
    each step's progress (deg of a turn, mm of a push or pull) and joint angles."""
    path = motion.path
    return {
        "kind": path.kind, "unit": path.unit,
        "progress": [round(path.shown(i), 1) for i in range(len(path))],
        "q_deg": np.round(motion.q_deg, 1).tolist(),
        "reached": [bool(r) for r in motion.reached],
        "regrasps_at": [round(path.shown(i), 1) for i in motion.regrasps],
        "joint_states": motion.joint_bands.tolist(),
        **({} if motion.elbow is None else {
            "elbow_mm": [to_mm(p) for p in motion.elbow],
            "wrist_mm": [to_mm(p) for p in motion.wrist],
            "grasp_mm": [to_mm(g[:3, 3]) for g in motion.grasp],
            "grasp_axes": [np.round(g[:3, :3], 6).tolist() for g in motion.grasp]}),
    }


def motion_step(hand: dict, i: int) -> dict:
    """A results hand (``HandResult.to_dict``) as it is at step ``i`` of its motion: the
    step's joint angles and positions in the hand's own fields, what a view draws."""
    motion = hand["motion"]
    step = {**hand, "q_deg": named_joints(motion["q_deg"][i]),
            "elbow_mm": motion["elbow_mm"][i], "wrist_mm": motion["wrist_mm"][i],
            "grasp_mm": motion["grasp_mm"][i], "shortfall_mm": 0.0}
    if motion.get("grasp_axes"):  # the grasp as held then (the fingers drawn as they hold)
        step["grasp_axes"] = motion["grasp_axes"][i]
    return step


class MotionError(ValueError):
    """The cell has no motion to show (no task, or the control out of reach)."""


def step_hands(cell: dict) -> list[list[dict]]:
    """The hands to draw at each step of the cell's motion: a moving hand at its step, a
    hand that holds still (the bottle's, in the two-handed cap task) as it is.

    Raises
    ------
    MotionError
        If no hand of the cell follows a task.
    """
    hands = [h for h in cell.get("hands", []) if "elbow_mm" in h]
    moving = [h for h in hands if h.get("motion") and h["motion"].get("elbow_mm")]
    if not moving:
        raise MotionError(
            f"point {cell.get('point')!r} has no motion for manikin {cell.get('manikin')!r}: "
            "it has no task (a turn by an angle, a push or a pull by a distance), or the "
            "control is out of reach")
    n = max(len(h["motion"]["progress"]) for h in moving)
    return [[motion_step(h, min(i, len(h["motion"]["progress"]) - 1))
             if h in moving else h for h in hands] for i in range(n)]


def motion_captions(cell: dict, point_label: str) -> list[str]:
    """One caption a step: the point and the manikin, then the task and how far it has gone
    (two lines)."""
    moving = next(h for h in cell["hands"] if h.get("motion") and h["motion"].get("elbow_mm"))
    motion = moving["motion"]
    unit = motion["unit"]
    verb = {"turn": "turned", "push": "pushed", "pull": "pulled",
            "path": "moved"}[motion["kind"]]
    total = abs(motion["progress"][-1])
    regrasps = set(motion.get("regrasps_at") or ())
    out = []
    for p in motion["progress"]:
        text = f"{point_label} ({cell['manikin']})\n{verb} {abs(p):.0f} of {total:.0f} {unit}"
        if p in regrasps:
            text += " - re-grasped"
        out.append(text)
    return out


def to_mm(p) -> list[float]:
    return [round(float(v) * 1000.0, 1) for v in p]


def named_joints(q_deg) -> dict:
    return {n: round(float(v), 2) for n, v in zip(JOINT_NAMES, q_deg, strict=True)}


def manikin_dict(m: ManikinPlacement) -> dict:
    a = m.anthropometry
    return {"id": m.id, "label": a.name, "sex": a.sex, "posture": m.posture,
            "position_mm": to_mm(m.position), "heading_deg": round(float(m.heading_deg), 1),
            "stature_mm": round(a.stature_m * 1000, 1),
            "upper_arm_mm": round(a.upper_arm_m * 1000, 1),
            "forearm_mm": round(a.forearm_m * 1000, 1),
            "hand_length_mm": round(a.hand_length_m * 1000, 1)}


def point_dict(p: InteractionPoint) -> dict:
    prim = p.primitive
    return {"id": p.id, "label": p.label, "primitive": prim.kind, "grasp_mode": p.grasp_mode,
            "hand": p.hand, "part": p.part, "position_mm": to_mm(prim.location),
            "task": None if p.task is None else p.task.kind}


@dataclass(frozen=True)
class UnsolvedHand:
    """A hand that could not be evaluated (its grasp does not fit the primitive...)."""

    reason: str
    hand: str = "none"

    @property
    def findings(self) -> tuple[Finding, ...]:
        return (Finding("unsolved", "problem", f"not evaluated: {self.reason}"),)

    @property
    def status(self) -> str:
        return "problem"

    def to_dict(self) -> dict:
        return {"hand": self.hand, "converged": False, "status": "problem",
                "findings": [f.to_dict() for f in self.findings]}


#: How near (metres) a moved part must come to a cell's arm for the cell's result to be in
#: question: the clearance search's horizon (``CollisionWorld.arm_clearance``'s ``far_m``,
#: 0.1 m), plus the thickest arm segment and the palm box around the hand (0.15 m).
AFFECTED_WITHIN_M = 0.25


class ArmSamples:
    """Points sampled along the arms of every cell of a results document, for asking which
    cells a moved part can affect (:meth:`near`) at every mouse move of a drag: one
    vectorised box test instead of a loop over cells.

    The arm is sampled from the shoulder to the grasp (shoulder-elbow, elbow-wrist and
    wrist-grasp segments) of every hand and alternative; a cell whose posture collides, or
    whose hand was not evaluated, is always near (its search for a clear posture may go
    anywhere).
    """

    def __init__(self, results: dict, samples: int = 16) -> None:
        t = np.linspace(0.0, 1.0, samples)[None, :, None]
        self.keys: list[tuple[str, str]] = []
        self.always: list[tuple[str, str]] = []
        points, owners = [], []
        for cell in results.get("cells", []):
            key = (cell["point"], cell["manikin"])
            hands = list(cell.get("hands", [])) + list(cell.get("alternatives", []))
            try:
                if not hands or any(
                        f.get("code") == "collision" and f.get("severity") == "problem"
                        for h in hands for f in h.get("findings", [])):
                    raise KeyError
                joints = np.array([[h[k] for k in ("shoulder_mm", "elbow_mm", "wrist_mm",
                                                   "grasp_mm")] for h in hands],
                                  dtype=float) / 1000.0  # (hands, 4, 3)
            except KeyError:
                self.always.append(key)
                continue
            a, b = joints[:, :-1].reshape(-1, 1, 3), joints[:, 1:].reshape(-1, 1, 3)
            pts = (a + t * (b - a)).reshape(-1, 3)
            owners.append(np.full(len(pts), len(self.keys)))
            points.append(pts)
            self.keys.append(key)
        self._points = np.concatenate(points) if points else np.zeros((0, 3))
        self._owners = np.concatenate(owners) if owners else np.zeros(0, dtype=int)

    def near(self, lo_m, hi_m, within_m: float = AFFECTED_WITHIN_M) -> list[tuple[str, str]]:
        """The cells with an arm within ``within_m`` of the box [lo_m, hi_m] (metres,
        product frame), and those always near; in results order, then the always-near."""
        lo = np.asarray(lo_m, dtype=float).reshape(3)
        hi = np.asarray(hi_m, dtype=float).reshape(3)
        gap = np.maximum(np.maximum(lo - self._points, self._points - hi), 0.0)
        hit = np.einsum("ij,ij->i", gap, gap) <= within_m * within_m
        owners = np.unique(self._owners[hit])
        return [self.keys[i] for i in owners] + list(self.always)


def cells_near(results: dict, lo_m, hi_m, within_m: float = AFFECTED_WITHIN_M
               ) -> list[tuple[str, str]]:
    """The cells of a results document whose result a part in the box [lo_m, hi_m] could
    change: an arm (shoulder-elbow, elbow-wrist, wrist-grasp, the hand's and the chosen
    alternative's) within ``within_m`` of the box, or a posture that collides (its search
    for a clear posture may go anywhere).

    What an edit that moves a part makes stale, instead of every cell: the checks measure
    clearance only within 0.1 m, so an arm far from the part cannot feel it move. For many
    questions about one document, keep an :class:`ArmSamples`.
    """
    return ArmSamples(results).near(lo_m, hi_m, within_m)
