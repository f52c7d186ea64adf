"""Ergonomic checks of one posture: reach, joint limits, RULA comfort.

Each check returns :class:`Finding` objects: a code, a severity (``ok``, ``warning``,
``problem``), a reason a designer understands and the figures behind it. The thresholds are
the :class:`Settings` fields; their sources are in ``docs/sources.md`` (Analysis). Collision is
in :mod:`workbench.core.collision`; :mod:`workbench.core.analysis` runs them all.

Angles in radians inside, degrees in reasons and figures.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field, fields

import numpy as np

from workbench.core.arm import JOINT_NAMES, JOINT_SHORT, LIMIT_NAMES, Arm, humerus_back_margin

__all__ = [
    "DEFAULT_SETTINGS",
    "SEVERITIES",
    "Finding",
    "RulaScore",
    "Settings",
    "joint_limit_bands",
    "joint_limit_findings",
    "joint_limit_severity",
    "part_names",
    "reach_finding",
    "rula_finding",
    "rula_score",
    "setting_meaning",
    "status_meanings",
    "upper_arm_finding",
    "worst",
    "worst_status",
]

SEVERITIES = ("ok", "warning", "problem")

# RULA Table A (McAtamney & Corlett 1993, Table A): rows (upper arm 1-6) x (lower arm 1-3),
# columns (wrist 1-4) x (wrist twist 1-2). Transcribed from two independent public
# implementations that agree entry by entry (docs/sources.md, RULA).
RULA_TABLE_A = np.array([
    [1, 2, 2, 2, 2, 3, 3, 3],
    [2, 2, 2, 2, 3, 3, 3, 3],
    [2, 3, 3, 3, 3, 3, 4, 4],
    [2, 3, 3, 3, 3, 4, 4, 4],
    [3, 3, 3, 3, 3, 4, 4, 4],
    [3, 4, 4, 4, 4, 4, 5, 5],
    [3, 3, 4, 4, 4, 4, 5, 5],
    [3, 4, 4, 4, 4, 4, 5, 5],
    [4, 4, 4, 4, 4, 5, 5, 5],
    [4, 4, 4, 4, 4, 5, 5, 5],
    [4, 4, 4, 4, 4, 5, 5, 5],
    [4, 4, 4, 5, 5, 5, 6, 6],
    [5, 5, 5, 5, 5, 6, 6, 7],
    [5, 6, 6, 6, 6, 6, 7, 7],
    [6, 6, 6, 7, 7, 7, 7, 8],
    [7, 7, 7, 7, 7, 8, 8, 9],
    [8, 8, 8, 8, 8, 9, 9, 9],
    [9, 9, 9, 9, 9, 9, 9, 9],
])
RULA_TABLE_A.setflags(write=False)

#: RULA's action levels for the arm and wrist score (the grand score's bands, RULA93).
RULA_ACTION = {1: "acceptable", 2: "acceptable", 3: "investigate further",
               4: "investigate further", 5: "investigate and change soon",
               6: "investigate and change soon"}


def rula_action(score: int) -> str:
    return RULA_ACTION.get(int(score), "investigate and change now")


def _setting(default, meaning: str):
    """A :class:`Settings` field and what it means to a report's reader: the one place that
    says so, so that every setting the analysis has is explained where its value is shown
    (:func:`setting_meaning`)."""
    return field(default=default, metadata={"meaning": meaning})


@dataclass(frozen=True)
class Settings:
    """Thresholds of the analysis (docs/sources.md, Analysis thresholds)."""

    #: A reached target beyond this fraction of the arm's reach is "near the edge of reach".
    reach_margin_fraction: float = _setting(
        0.10, "a target reached beyond 1 - this fraction of the arm's reach is a warning (the "
              "edge of reach)")
    #: A joint within this fraction of its range from a limit is "near its limit", and within
    #: this fraction "at its limit" (an extreme position, ISO 11226's "not acceptable"; joint
    #: ranges are measured to a few degrees).
    near_limit_fraction: float = _setting(
        0.10, "a joint within this fraction of its range from a limit is a warning (the pale "
              "ends of the joint charts)")
    at_limit_fraction: float = _setting(
        0.02, "a joint within this fraction of its range from a limit is at its limit, a "
              "problem (an extreme position)")
    #: ISO 11226 (2000) 4.3.2: an upper arm raised more than 60 deg is not acceptable for a
    #: held posture (a warning: brief, occasional operation only); raised above the
    #: shoulder (beyond 90 deg), a problem (docs/sources.md, Analysis thresholds).
    upper_arm_warning_elevation_deg: float = _setting(
        60.0, "an upper arm raised more than this is a warning (ISO 11226: brief, occasional "
              "operation only)")
    upper_arm_problem_elevation_deg: float = _setting(
        90.0, "an upper arm raised more than this (above the shoulder) is a problem")
    #: ISO 11226 (2000) 4.3.2 rates upper-arm retroflexion (the elbow behind the trunk)
    #: not acceptable: counted from RULA's first extension band (20 deg behind the frontal
    #: plane), a warning (the tool knows no durations), a problem when marked (beyond 45).
    upper_arm_retroflexion_warning_deg: float = _setting(
        20.0, "an upper arm swung further than this behind the body is a warning (ISO 11226: "
              "retroflexion)")
    upper_arm_retroflexion_problem_deg: float = _setting(
        45.0, "an upper arm swung further than this behind the body is a problem")
    #: A clearance below this (and above zero) between an arm segment and a part: warning.
    clearance_warning_mm: float = _setting(
        10.0, "an arm segment closer than this to a part is a warning")
    #: The body (torso, thighs, knees...: workbench.core.body) against the product: nearer
    #: than this is a warning; inside a part by up to the tolerance, a warning too (soft
    #: tissue and clothing give, and the body's shapes are sized to a few millimetres),
    #: deeper a problem. ENGINEERING ESTIMATES (docs/sources.md, Analysis thresholds).
    body_clearance_warning_mm: float = _setting(
        10.0, "a body segment (chest, thigh, knee...) closer than this to a part is a warning")
    body_contact_tolerance_mm: float = _setting(
        10.0, "a body segment inside a part by up to this is a warning (it touches: soft "
              "tissue and clothing give), deeper a problem")
    #: What shoes add to ANSUR's barefoot popliteal height, for whether a seated person's
    #: feet reach the floor (docs/sources.md, Analysis thresholds).
    shoe_allowance_mm: float = _setting(
        25.0, "shoes add this to the barefoot popliteal height: a seat higher than that "
              "above the floor leaves the feet short of it (a footrest is needed)")
    #: RULA arm-and-wrist scores from which a warning, and a problem, are raised (see
    #: docs/sources.md, Analysis: RULA's action levels are for the grand score).
    rula_warning_score: int = _setting(
        5, "a RULA arm-and-wrist score from this on is a warning")
    rula_problem_score: int = _setting(
        7, "a RULA arm-and-wrist score from this on is a problem")
    #: RULA: the upper arm counts as abducted beyond this angle out of the sagittal plane.
    rula_abduction_deg: float = _setting(
        20.0, "RULA: the upper arm counts as abducted beyond this angle")
    #: RULA: the wrist is "neutral" within this flexion/extension.
    rula_wrist_neutral_deg: float = _setting(
        5.0, "RULA: the wrist is neutral within this flexion / extension")
    #: RULA: the wrist is "bent from the midline" beyond this radial/ulnar deviation.
    rula_wrist_deviation_deg: float = _setting(
        10.0, "RULA: the wrist is bent from the midline beyond this radial / ulnar deviation")
    #: RULA: "mid-range" wrist twist is within this fraction of the pronation/supination range.
    rula_twist_midrange_fraction: float = _setting(
        0.5, "RULA: the wrist twist is mid-range within this fraction of the pronation / "
             "supination range")
    #: RULA: the hand works "out to the side" beyond this lateral offset from the shoulder.
    rula_out_to_side_m: float = _setting(
        0.15, "RULA: the hand works out to the side beyond this lateral offset from the "
              "shoulder (metres)")
    #: Swivel step (deg) and the widest swivel change searched for a collision-free posture.
    collision_search_step_deg: float = _setting(
        5.0, "the swivel step of the search for a collision-free posture")
    collision_search_max_deg: float = _setting(
        120.0, "the widest swivel change searched for a collision-free posture")

    def to_dict(self) -> dict:
        return asdict(self)


_MEANINGS = {f.name: f.metadata["meaning"] for f in fields(Settings)}


def setting_meaning(name: str) -> str:
    """What the :class:`Settings` field ``name`` means, in a sentence for a report's reader;
    "" for a name that is no setting (a document from another version may carry one)."""
    return _MEANINGS.get(name, "")


DEFAULT_SETTINGS = Settings()


@dataclass(frozen=True)
class Finding:
    """One judgement of a posture: what, how bad, why (for people), and the figures."""

    code: str
    severity: str
    reason: str
    figures: dict = field(default_factory=dict)

    def __post_init__(self):
        if self.severity not in SEVERITIES:
            raise ValueError(f"severity: must be one of {SEVERITIES}, got {self.severity!r}")

    def to_dict(self) -> dict:
        return {"code": self.code, "severity": self.severity, "reason": self.reason,
                "figures": dict(self.figures)}


def status_meanings(settings: Settings = DEFAULT_SETTINGS) -> dict[str, str]:
    """What each status means, for a legend (the 3D view's, the report's), with the
    thresholds of ``settings``."""
    w, p = settings.rula_warning_score, settings.rula_problem_score
    band = f"{w}-{p - 1}" if p - 1 > w else f"{w}"
    return {
        "ok": "nothing to act on",
        "warning": f"near a joint limit, the edge of reach or a part, or RULA {band}",
        "problem": f"out of reach, at a joint limit, a collision, RULA {p}+ or not evaluated",
    }


def part_names(part_ids, names=None) -> str:
    """The parts ``part_ids`` as a person reads them: the names the layout gave them
    (``names``: part id -> name; an id without one stays as it is), each once, in order."""
    names = names or {}
    return ", ".join(dict.fromkeys(names.get(pid, pid) for pid in part_ids))


def worst_status(statuses) -> str | None:
    """The most severe of some statuses (``None`` for none, unknown strings ignored)."""
    ranks = [SEVERITIES.index(s) for s in statuses if s in SEVERITIES]
    return SEVERITIES[max(ranks)] if ranks else None


def worst(findings) -> str:
    """The most severe severity of some findings (``ok`` for none)."""
    level = 0
    for f in findings:
        level = max(level, SEVERITIES.index(f.severity))
    return SEVERITIES[level]


# -- reach ----------------------------------------------------------------------------------
def reach_finding(solution, arm: Arm, settings: Settings = Settings(),
                  position_reachable: bool | None = None) -> Finding:
    """Out of reach (problem, with the shortfall), near the edge (warning), or ok.

    ``position_reachable``: for a target that fixes the hand's orientation and was not
    reached, whether the grasp point alone can be reached; then the problem is the hand's
    orientation, not the distance, and the reason says so.
    """
    if not solution.converged:
        short_mm = solution.shortfall_m * 1000.0
        figures = {"shortfall_mm": round(short_mm, 1),
                   "orientation_shortfall_deg": round(solution.orientation_error_deg, 1),
                   "position_reachable": position_reachable}
        if position_reachable:
            reason = ("within reach, but not with the hand turned as the grasp needs: the "
                      f"closest posture within the joint limits is {short_mm:.0f} mm and "
                      f"{solution.orientation_error_deg:.0f} deg off")
        else:
            reason = f"out of reach by {short_mm:.0f} mm"
        return Finding("reach", "problem", reason, figures)
    distance = float(np.linalg.norm(solution.wrist))
    fraction = distance / arm.reach_m
    figures = {"wrist_distance_mm": round(distance * 1000.0, 1),
               "reach_mm": round(arm.reach_m * 1000.0, 1),
               "reach_fraction": round(fraction, 3)}
    if fraction > 1.0 - settings.reach_margin_fraction:
        return Finding("reach", "warning",
                       f"at the edge of reach: the wrist at {fraction:.0%} of the arm's reach",
                       figures)
    return Finding("reach", "ok", f"within reach ({fraction:.0%} of the arm's reach)", figures)


# -- joint limits ----------------------------------------------------------------------------
def joint_limit_findings(q_deg, arm: Arm, settings: Settings = Settings()) -> list[Finding]:
    """A problem per joint at its limit (within ``settings.at_limit_fraction`` of its range:
    an extreme position), a warning per joint near one (by name and angle)."""
    q = np.asarray(q_deg, dtype=float)
    lo, hi = arm.lower_deg, arm.upper_deg
    span = hi - lo
    out = []
    for j, name in enumerate(JOINT_NAMES):
        for bound, side, motion in ((lo[j], "lower", LIMIT_NAMES[j][0]),
                                    (hi[j], "upper", LIMIT_NAMES[j][1])):
            gap = abs(q[j] - bound)
            figures = {"joint": name, "angle_deg": round(float(q[j]), 1),
                       "limit_deg": round(float(bound), 1), "limit": side}
            beyond = q[j] < bound - 0.05 if side == "lower" else q[j] > bound + 0.05
            if beyond:  # an intermediate stage of the algorithm may be (the result never is)
                out.append(Finding("joint_limit", "problem",
                                   f"{JOINT_SHORT[j]} beyond its {motion} limit "
                                   f"({q[j]:.0f} of {bound:.0f} deg)", figures))
            elif gap <= max(settings.at_limit_fraction * span[j], 0.05):
                out.append(Finding("joint_limit", "problem",
                                   f"{JOINT_SHORT[j]} at its {motion} limit ({q[j]:.0f} deg)",
                                   figures))
            elif gap < settings.near_limit_fraction * span[j]:
                out.append(Finding("joint_limit", "warning",
                                   f"{JOINT_SHORT[j]} near its {motion} limit "
                                   f"({q[j]:.0f} of {bound:.0f} deg)", figures))
    # The upper arm's one limit that no joint range holds: how far behind the body it points.
    margin = float(humerus_back_margin(np.radians(q)))
    figures = {"joint": "upper_arm_direction", "back_margin": round(margin, 3)}
    if margin <= BACK_AT_LIMIT:
        out.append(Finding("joint_limit", "problem",
                           "upper arm at its limit behind the body", figures))
    elif margin < BACK_NEAR_LIMIT:
        out.append(Finding("joint_limit", "warning",
                           "upper arm near its limit behind the body", figures))
    return out


def joint_limit_severity(q_deg, arm: Arm, settings: Settings = Settings()) -> np.ndarray:
    """The worst severity of :func:`joint_limit_findings` for each of many postures, as an
    index of ``SEVERITIES`` (0 ok, 1 near a limit, 2 at or beyond one): the same bands,
    for the steps of a motion and the candidates of a search, without the words.

    ``q_deg``: (n, 7) degrees. Returns (n,) int.
    """
    q = np.asarray(q_deg, dtype=float)
    bands = joint_limit_bands(q, arm, settings)
    margin = humerus_back_margin(np.radians(q))
    back = np.where(margin <= BACK_AT_LIMIT, 2, np.where(margin < BACK_NEAR_LIMIT, 1, 0))
    return np.maximum(bands.max(axis=-1), back)


def joint_limit_bands(q_deg, arm: Arm, settings: Settings = Settings()) -> np.ndarray:
    """Each joint's band of :func:`joint_limit_findings` for many postures: (n, 7) int,
    0 ok, 1 near a limit, 2 at or beyond one (the upper arm's limit behind the body, which
    is no joint's, is left to :func:`joint_limit_severity`)."""
    q = np.asarray(q_deg, dtype=float)
    lo, hi = arm.lower_deg, arm.upper_deg
    span = hi - lo
    gap = np.minimum(q - lo, hi - q)  # negative beyond a limit
    at = (q < lo - 0.05) | (q > hi + 0.05) | (gap <= np.maximum(
        settings.at_limit_fraction * span, 0.05))
    near = gap < settings.near_limit_fraction * span
    return np.where(at, 2, np.where(near, 1, 0))


#: ``humerus_back_margin`` at which the upper arm is "at" its limit behind the body (the
#: engine keeps it >= 0), and below which it is "near" it (0.1: about 6 deg of the arm's
#: direction), as for the joint ranges (ENGINEERING CHOICES, docs/sources.md).
BACK_AT_LIMIT = 1e-3
BACK_NEAR_LIMIT = 0.1


# -- ISO 11226: upper-arm elevation ---------------------------------------------------------
def upper_arm_finding(elbow, settings: Settings = Settings()) -> Finding:
    """ISO 11226 (2000) 4.3.2 on the upper arm's elevation (its angle from the downward
    vertical): up to 60 deg acceptable (with a holding-time limit from 20 deg), beyond 60 deg
    not acceptable for a held posture (a warning: the tool knows no durations), beyond
    ``settings.upper_arm_problem_elevation_deg`` (the hand above the shoulder) a problem.
    Retroflexion, the elbow behind the trunk (its angle behind the frontal plane), is not
    acceptable either: beyond ``upper_arm_retroflexion_warning_deg`` a warning, beyond
    ``upper_arm_retroflexion_problem_deg`` a problem; the worse of the two is the finding.

    ``elbow``: the elbow in the arm's shoulder frame (metres, y forward; either arm's frame,
    neither angle depends on the side)."""
    u = np.asarray(elbow, dtype=float)
    u = u / max(np.linalg.norm(u), 1e-12)
    elevation = math.degrees(math.acos(max(-1.0, min(1.0, -u[2]))))
    behind = math.degrees(math.asin(max(0.0, min(1.0, -u[1]))))
    figures = {"upper_arm_elevation_deg": round(elevation, 1),
               "upper_arm_retroflexion_deg": round(behind, 1)}
    if behind > settings.upper_arm_retroflexion_problem_deg:
        return Finding("upper_arm", "problem",
                       f"upper arm swung {behind:.0f} deg behind the body: retroflexion is not "
                       "acceptable (ISO 11226)", figures)
    if elevation > settings.upper_arm_problem_elevation_deg:
        return Finding("upper_arm", "problem",
                       f"upper arm raised above the shoulder ({elevation:.0f} deg): not "
                       "acceptable (ISO 11226), even for brief operation", figures)
    if elevation > settings.upper_arm_warning_elevation_deg:
        return Finding("upper_arm", "warning",
                       f"upper arm raised {elevation:.0f} deg: ISO 11226 accepts it only for "
                       "brief, occasional operation, not held", figures)
    if behind > settings.upper_arm_retroflexion_warning_deg:
        return Finding("upper_arm", "warning",
                       f"upper arm swung {behind:.0f} deg behind the body: ISO 11226 rates "
                       "retroflexion not acceptable held (brief, occasional operation only)",
                       figures)
    return Finding("upper_arm", "ok", f"upper arm raised {elevation:.0f} deg", figures)


# -- RULA ------------------------------------------------------------------------------------
@dataclass(frozen=True)
class RulaScore:
    """RULA group A (upper arm, lower arm, wrist, wrist twist) for one arm (RULA93)."""

    upper_arm: int
    lower_arm: int
    wrist: int
    wrist_twist: int
    posture_score_a: int
    muscle_use: int
    force_load: int
    arm_wrist_score: int
    upper_arm_elevation_deg: float
    upper_arm_flexion_deg: float
    upper_arm_abduction_deg: float
    elbow_flexion_deg: float
    wrist_flexion_deg: float
    wrist_deviation_deg: float
    forearm_rotation_deg: float

    @property
    def action(self) -> str:
        return rula_action(self.arm_wrist_score)

    def to_dict(self) -> dict:
        d = asdict(self)
        for k, v in d.items():
            if isinstance(v, float):
                d[k] = round(v, 1)
        return d


def rula_score(q_deg, elbow, wrist, arm: Arm, midline_offset_m: float,
               settings: Settings = Settings(), muscle_use: int = 0,
               force_load: int = 0) -> RulaScore:
    """RULA group A from a posture (in the engine's right-arm shoulder frame).

    Parameters
    ----------
    q_deg : (7,)
        Joint angles, degrees.
    elbow, wrist : (3,)
        Joint positions in the arm's shoulder frame, metres, **mirrored to the right arm**
        for a left arm (x lateral positive), as the engine works.
    midline_offset_m
        How far the body's midline is medial of this shoulder (half the shoulder distance):
        a hand beyond it works across the midline (+1 on the lower arm).
    muscle_use, force_load
        RULA's muscle-use (0/1) and force/load (0-3) scores, from the task.

    The upper arm is scored by its elevation from the downward vertical (extension when it
    points behind the body), not by the engine's Euler angles, which are not the angles RULA
    measures.
    """
    q = np.asarray(q_deg, dtype=float)
    u = np.asarray(elbow, dtype=float)
    u = u / max(np.linalg.norm(u), 1e-12)
    elevation = math.degrees(math.acos(max(-1.0, min(1.0, -u[2]))))
    flexion = math.degrees(math.atan2(u[1], -u[2]))
    abduction = math.degrees(math.asin(max(-1.0, min(1.0, u[0]))))
    if u[1] < 0 and elevation > 20.0:
        upper = 2  # extension beyond 20 deg
    elif elevation <= 20.0:
        upper = 1
    elif elevation <= 45.0:
        upper = 2
    elif elevation <= 90.0:
        upper = 3
    else:
        upper = 4
    if abduction > settings.rula_abduction_deg:
        upper += 1
    elbow_flex = float(q[3])
    lower = 1 if 60.0 <= elbow_flex <= 100.0 else 2
    w = np.asarray(wrist, dtype=float)
    if w[0] < -midline_offset_m or w[0] > settings.rula_out_to_side_m:
        lower += 1
    wflex = float(q[5])
    if abs(wflex) <= settings.rula_wrist_neutral_deg:
        wscore = 1
    elif abs(wflex) <= 15.0:
        wscore = 2
    else:
        wscore = 3
    if abs(q[6]) > settings.rula_wrist_deviation_deg:
        wscore += 1
    pron = float(q[4])
    half_range = arm.upper_deg[4] if pron >= 0 else -arm.lower_deg[4]
    twist = 1 if abs(pron) <= settings.rula_twist_midrange_fraction * half_range else 2
    upper, lower, wscore = min(upper, 6), min(lower, 3), min(wscore, 4)
    score_a = int(RULA_TABLE_A[(upper - 1) * 3 + (lower - 1), (wscore - 1) * 2 + (twist - 1)])
    return RulaScore(upper, lower, wscore, twist, score_a, int(muscle_use), int(force_load),
                     score_a + int(muscle_use) + int(force_load), elevation, flexion, abduction,
                     elbow_flex, wflex, float(q[6]), pron)


def rula_finding(score: RulaScore, settings: Settings = DEFAULT_SETTINGS) -> Finding:
    """RULA's arm and wrist score as a finding, with RULA's own action text.

    RULA's action levels belong to the grand score, which needs the neck, trunk and legs the
    workbench does not model; with those neutral and no load (score 1 each), RULA's Table C
    gives a grand score of 3-4 ("investigate") for arm-and-wrist scores 3 to 6 and 5 ("change
    soon") from 7. The paper's functional wrist (20 deg extension) alone scores 3. So a warning
    is raised from ``settings.rula_warning_score`` (5) and a problem from
    ``settings.rula_problem_score`` (7); the reason always quotes the score and its text.
    """
    s = score.arm_wrist_score
    severity = ("problem" if s >= settings.rula_problem_score
                else "warning" if s >= settings.rula_warning_score else "ok")
    return Finding("rula", severity, f"RULA arm and wrist score {s}: {score.action}",
                   {"arm_wrist_score": s, "posture_score_a": score.posture_score_a,
                    "upper_arm": score.upper_arm, "lower_arm": score.lower_arm,
                    "wrist": score.wrist, "wrist_twist": score.wrist_twist})
