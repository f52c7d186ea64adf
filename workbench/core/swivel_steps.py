"""The postures a moving hand may take next, compiled: a grasp's swivel family at many elbow
swivels, each judged in one pass (inside the joint ranges, holding the grasp, continuous with
the step before, how near a limit). A task's motion asks this at every step of every way of
taking a control (``motion._swivel_choices``), so it is one call, not five numpy passes.

The judgements are those of the numpy path that remains their reference, and that
``tests/core/test_swivel_steps.py`` pins this equal to on random postures: the swivel family
of ``candidates.swivel_postures``, the grasp held as ``kinematics.forward_many`` has it, the
jump from the step before, and the limit severity of ``checks.joint_limit_severity`` (the
bands of ``checks.joint_limit_bands`` and the upper arm's limit behind the body,
``arm.humerus_back_margin``). Right-arm shoulder frame, radians inside, the bands in degrees
as ``checks`` has them.
"""

from __future__ import annotations

import math

import numpy as np

from workbench.core.arm_kernels import _CACHE, njit
from workbench.core.kinematics import mirror_rotation
from workbench.core.swivel import forward_batch, swivel_postures_batch
from workbench.core.transforms import MIRROR_X

#: ``swivel_steps_batch``'s ``severity`` where a posture is no candidate.
NOT_A_CANDIDATE = -1


@njit(cache=_CACHE)
def _limit_severity(q, lower_deg, upper_deg, bands):
    """``checks.joint_limit_severity`` of one posture q (7,) radians; ``bands``: the near
    and at fractions of the range, the humerus' tilt and limit (``arm``), and its margins
    at and near the limit (``checks``)."""
    worst = 0
    for j in range(7):
        a = math.degrees(q[j])
        lo, hi = lower_deg[j], upper_deg[j]
        span = hi - lo
        gap = min(a - lo, hi - a)
        if a < lo - 0.05 or a > hi + 0.05 or gap <= max(bands[1] * span, 0.05):
            return 2
        if gap < bands[0] * span:
            worst = 1
    c1 = math.cos(q[1])
    margin = math.sin(q[0]) * c1 + bands[2] * math.cos(q[0]) * c1 + bands[3]
    if margin <= bands[4]:
        return 2
    if margin < bands[5]:
        return 1
    return worst


@njit(cache=_CACHE)
def swivel_steps_batch(arm, position, grasp_rot, swivels, previous, jump_rad, reach_m,
                       reach_rad, lower_deg, upper_deg, bands, q_out, severity):
    """The postures holding the grasp frame (``position``, ``grasp_rot``) at each of
    ``swivels`` (radians) into ``q_out`` (K, 7), and into ``severity`` (K,) each one's limit
    severity (0, 1, 2), or :data:`NOT_A_CANDIDATE` where it is outside the joint ranges,
    misses the grasp by more than ``reach_m`` or ``reach_rad``, or (``previous`` (7,) not
    NaN) moves some joint more than ``jump_rad`` from ``previous``."""
    k = swivels.shape[0]
    inside = np.zeros(k, dtype=np.bool_)
    swivel_postures_batch(arm, position, grasp_rot, swivels, q_out, inside)
    elbow, wrist, grasp = np.empty((k, 3)), np.empty((k, 3)), np.empty((k, 4, 4))
    forward_batch(arm, q_out, elbow, wrist, grasp)
    continuous = not math.isnan(previous[0])
    for i in range(k):
        severity[i] = NOT_A_CANDIDATE
        if not inside[i]:
            continue
        d2 = 0.0
        trace = 0.0
        for r in range(3):
            d = grasp[i, r, 3] - position[r]
            d2 += d * d
            for c in range(3):
                trace += grasp[i, r, c] * grasp_rot[r, c]
        if math.sqrt(d2) > reach_m or math.acos(
                max(-1.0, min(1.0, 0.5 * (trace - 1.0)))) > reach_rad:
            continue
        if continuous:
            moved = 0.0
            for j in range(7):
                step = (q_out[i, j] - previous[j] + math.pi) % (2.0 * math.pi) - math.pi
                moved = max(moved, abs(step))
            if moved > jump_rad:
                continue
        severity[i] = _limit_severity(q_out[i], lower_deg, upper_deg, bands)


def swivel_steps(arm, grasp: np.ndarray, swivels_deg: np.ndarray, previous_deg, jump_deg: float,
                 reach_m: float, reach_deg: float, bands: np.ndarray
                 ) -> tuple[np.ndarray, np.ndarray]:
    """:func:`swivel_steps_batch` for ``arm`` (an :class:`~workbench.core.arm.Arm`) and the
    grasp frame ``grasp`` (4, 4) in its own shoulder frame, degrees: ``previous_deg`` (7,)
    or None (no continuity asked). Returns ``q_deg`` (K, 7) and ``severity`` (K,)."""
    pos, rot = grasp[:3, 3].copy(), np.ascontiguousarray(grasp[:3, :3])
    if arm.side == "left":
        pos, rot = MIRROR_X @ pos, mirror_rotation(rot)
    swivels = np.radians(np.asarray(swivels_deg, dtype=float))
    previous = np.full(7, np.nan) if previous_deg is None else np.radians(
        np.asarray(previous_deg, dtype=float))
    q = np.empty((len(swivels), 7))
    severity = np.empty(len(swivels), dtype=np.int64)
    swivel_steps_batch(arm.kernel, pos, rot, swivels, previous, math.radians(jump_deg),
                       reach_m, math.radians(reach_deg), arm.lower_deg, arm.upper_deg,
                       bands, q, severity)
    return np.degrees(q), severity
