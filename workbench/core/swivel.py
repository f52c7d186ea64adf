"""Closed-form swivel arcs: the compiled kernel of stages 1-3 (see ``posture``).

With the wrist centre ``W`` fixed (or, for a position-only target with the wrist fixed, the
grasp point), every posture that keeps it is the shoulder rotation ``Rot(-n, delta) R_ref``
with ``n`` the shoulder-to-``W`` axis: the elbow swivels about ``n``. Every entry of that
rotation, and of the wrist rotation a full-pose target then demands, is
``a cos(delta) + b sin(delta) + c``, and every joint angle an ``asin`` or ``atan2`` of such
entries (docs/kinematics.md). A joint meets a limit where one of these affine terms has a root,
in closed form, so the swivel offsets where all joints are inside their limits form arcs whose
ends are those roots; the nearest in-limit swivel to the sensorimotor estimate is 0 or just
inside one of them. This is the paper's "invoke the elbow rotation" (sections 3.2-3.3) made
exact, without search, and an empty set is an exact "unreachable within the limits".

The kernels are scalar code compiled by numba: one implementation serves a single solve and
a batch loop (numpy's per-call overhead on 3x3 arrays would dominate either).
Right-arm shoulder frame, metres and radians throughout. The helpers, the forward kinematics
and the joint limits are ``arm_kernels``'s, stage 4 ``adjustment``'s.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

# The ``name as name`` imports are re-exports: tests/core/test_kinematics.py and the kernels'
# GIL test (tests/ui/test_main_window.py) reach them as ``swivel.name``.
from workbench.core.adjustment import final_adjustment as final_adjustment
from workbench.core.adjustment import task_errors_batch
from workbench.core.arm import HUMERUS_BACK_LIMIT, HUMERUS_BACK_TILT, SECOND_BRANCH_FLEXION
from workbench.core.arm_kernels import (
    _CACHE,
    _along3,
    _clip1,
    _cross3,
    _dot,
    _forearm2hand9,
    _frame2_3,
    _grasp_point,
    _inside_either,
    _mmt,
    _mv,
    _perpendicular_towards3,
    _rot_x9,
    _shoulder_angles,
    _swivel_basis,
    _swivel_basis3,
    _unit,
    _unit3,
    _wrap,
    forward_batch,
    njit,
)
from workbench.core.arm_kernels import _chain as _chain
from workbench.core.arm_kernels import _grasp_rotation as _grasp_rotation
from workbench.core.arm_kernels import _segment_rotations as _segment_rotations

__all__ = [
    "FixedWrists",
    "SwivelFamily",
    "solve_pose_batch",
    "solve_position_batch",
    "swivel_angle_batch",
]

_ARC_INSET = 1e-6  # the arcs' ends are approached to within this from inside (rad)


class SwivelFamily(NamedTuple):
    """The postures that keep one target, as functions of the swivel offset ``delta``
    (module docstring): the upper arm's rotation ``R_sh(delta) = cos(delta) arm_cos +
    sin(delta) arm_sin + arm_const`` with the elbow at ``elbow_flexion``, and where the
    hand's rotation is given the wrist's ``R_w(delta)`` likewise; where it is not (a
    position-only target), the wrist stays at ``wrist_fixed``, ``None`` otherwise. Built in
    the kernels (``_hand_family``, ``_solve_position``); read by ``_angles_at`` and
    ``_nearest_feasible``.

    The two are told apart by the type of ``wrist_fixed`` (None or an array), not by a
    flag: numba compiles each kernel that reads a family once for either, without the other's
    branch and as small as the positional code it replaces (a flag read at run time kept
    both branches, too big for the compiler to inline the angles into the swivel scan).
    """

    elbow_flexion: float
    arm_cos: np.ndarray  # (3, 3)
    arm_sin: np.ndarray
    arm_const: np.ndarray
    wrist_cos: np.ndarray  # (3, 3); unread where the wrist is fixed
    wrist_sin: np.ndarray
    wrist_const: np.ndarray
    wrist_fixed: np.ndarray | None  # (3,) radians, or None: the hand's rotation is given


class FixedWrists(NamedTuple):
    """Wrist postures a target without an orientation is solved with (``_solve_position``),
    one a row, nearest the functional one first: their angles (radians) and, for each, the
    grasp point from the elbow in the forearm frame (``_family``'s ``g_fore``)."""

    angles: np.ndarray  # (K, 3)
    grasp_from_elbow: np.ndarray  # (K, 3), metres


# -- stage 1: the sensorimotor estimate (Eqs. 1-2) -----------------------------------------
#: Eq. 2 (Soechting and Flanders 1989, as Kondo writes it): the upper arm's elevation
#: ``theta`` and yaw ``eta`` and the forearm's ``beta`` and ``alpha`` (deg), each
#: ``c0 + cR R + cchi chi + cpsi psi`` of the wrist's distance R (cm), azimuth chi and
#: elevation psi (deg, Eq. 1). Rows theta, beta, eta, alpha; columns c0, cR, cchi, cpsi.
#: The one table of the equation: this kernel and ``posture.sensorimotor_estimate`` (the
#: numpy reference) read it.
EQ2_COEFFICIENTS = np.array([
    [-4.0, 1.10, 0.00, 0.90],
    [39.4, 0.54, 0.00, -1.06],
    [13.2, 0.00, 0.86, 0.11],
    [-10.0, 0.00, 1.08, -0.35],
])
EQ2_COEFFICIENTS.flags.writeable = False

@njit(cache=_CACHE)
def _estimate(wrist, lu, functional, q_out):
    """Eq. 2 for a wrist centre: joint angles (functional wrist) into q_out; the elbow."""
    x, y, z = wrist[0], wrist[1], wrist[2]
    r = 100.0 * math.sqrt(x * x + y * y + z * z)
    chi = math.degrees(math.atan2(x, y))
    psi = math.degrees(math.atan2(z, math.sqrt(x * x + y * y)))
    c = EQ2_COEFFICIENTS
    theta = math.radians(c[0, 0] + c[0, 1] * r + c[0, 2] * chi + c[0, 3] * psi)
    beta = math.radians(c[1, 0] + c[1, 1] * r + c[1, 2] * chi + c[1, 3] * psi)
    eta = math.radians(c[2, 0] + c[2, 1] * r + c[2, 2] * chi + c[2, 3] * psi)
    alpha = math.radians(c[3, 0] + c[3, 1] * r + c[3, 2] * chi + c[3, 3] * psi)
    up = (math.sin(theta) * math.sin(eta), math.sin(theta) * math.cos(eta), -math.cos(theta))
    fo = (math.sin(beta) * math.sin(alpha), math.sin(beta) * math.cos(alpha), math.cos(beta))
    zc = (-up[0], -up[1], -up[2])
    yc = _along3(fo, _dot(fo, zc), zc)
    if math.sqrt(_dot(yc, yc)) > 1e-9:
        yc = _unit3(yc)
    else:
        yc = _perpendicular_towards3(zc, 0.0, 0.0, -1.0)
    xc = _cross3(yc, zc)
    rot = np.empty((3, 3))
    for i in range(3):
        rot[i, 0] = xc[i]
        rot[i, 1] = yc[i]
        rot[i, 2] = zc[i]
    _shoulder_angles(rot, q_out)
    q_out[3] = math.acos(_clip1(_dot(up, fo)))
    q_out[4] = functional[0]
    q_out[5] = functional[1]
    q_out[6] = functional[2]
    return (lu * up[0], lu * up[1], lu * up[2])


# -- the swivel family ---------------------------------------------------------------------
@njit(cache=_CACHE)
def _elbow_for_distance(lu, g_fore, dist, lo, hi, prefer):
    """Elbow flexion putting G (elbow-relative, forearm frame) at ``dist`` from the shoulder:
    |G|^2 = lu^2 + |g|^2 - 2 lu (g_y sin q3 + g_z cos q3). Returns (q3, ok)."""
    gy, gz = g_fore[1], g_fore[2]
    kappa = (lu * lu + _dot(g_fore, g_fore) - dist * dist) / (2.0 * lu)
    rho = math.hypot(gy, gz)
    ratio = kappa / rho
    base = math.atan2(gy, gz)
    if ratio > 1.0 or ratio < -1.0:
        # Out of the distance range: the nearer extreme, flagged.
        best, bestc = lo, 1e300
        for c in (lo, hi):
            g = gy * math.sin(c) + gz * math.cos(c)
            if abs(g - kappa) < bestc:
                best, bestc = c, abs(g - kappa)
        return best, False
    spread = math.acos(ratio)
    best, bestc = 0.0, 1e300
    found = False
    for cand in (_wrap(base - spread), _wrap(base + spread)):
        if lo - 1e-12 <= cand <= hi + 1e-12 and abs(cand - prefer) < bestc:
            best, bestc, found = cand, abs(cand - prefer), True
    if not found:
        c1, c2 = _wrap(base - spread), _wrap(base + spread)
        best = min(max(c1, lo), hi)
        alt = min(max(c2, lo), hi)
        if abs(alt - c2) < abs(best - c1):
            best = alt
    return best, found


@njit(cache=_CACHE)
def _family(arm, point, g_fore, q3_pref, elbow_est):
    """The swivel family of point G: (ok, q3, n, phi_ref, A, B, C) with
    R_sh(delta) = cos(delta) A + sin(delta) B + C, delta = 0 at the estimate's swivel."""
    lu = arm.upper_arm_m
    dist = math.sqrt(_dot(point, point))
    q3, ok = _elbow_for_distance(lu, g_fore, dist, arm.lower[3], arm.upper[3], q3_pref)
    # G in the upper-arm frame: the elbow's E = (0, 0, -lu) plus Rx(q3) g_fore (_rot_x's
    # product written out, its zero terms kept: the same floating-point sums).
    c3, s3 = math.cos(q3), math.sin(q3)
    e_ua = (0.0, 0.0, -lu)
    g_ua = (0.0 + (1.0 * g_fore[0] + 0.0 * g_fore[1] + 0.0 * g_fore[2]),
            0.0 + (0.0 * g_fore[0] + c3 * g_fore[1] + -s3 * g_fore[2]),
            -lu + (0.0 * g_fore[0] + s3 * g_fore[1] + c3 * g_fore[2]))
    scale = max(dist, 1e-12)
    n = (point[0] / scale, point[1] / scale, point[2] / scale)
    a, b = _swivel_basis3(n)
    cos_s = _clip1(_dot(e_ua, g_ua) / (lu * max(math.sqrt(_dot(g_ua, g_ua)), 1e-12)))
    sin_s = math.sqrt(1.0 - cos_s * cos_s)
    phi_ref = math.atan2(_dot(elbow_est, b), _dot(elbow_est, a))
    cp, sp = math.cos(phi_ref), math.sin(phi_ref)
    radial = (cp * a[0] + sp * b[0], cp * a[1] + sp * b[1], cp * a[2] + sp * b[2])
    elbow_ref = (lu * (cos_s * n[0] + sin_s * radial[0]), lu * (cos_s * n[1] + sin_s * radial[1]),
                 lu * (cos_s * n[2] + sin_s * radial[2]))
    f1 = _frame2_3(point, elbow_ref)
    f2 = _frame2_3(g_ua, e_ua)
    r_ref = np.empty((3, 3))  # _frame2(point, elbow_ref) _frame2(g_ua, e_ua)^T
    for i in range(3):
        for j in range(3):
            r_ref[i, j] = f1[0][i] * f2[0][j] + f1[1][i] * f2[1][j] + f1[2][i] * f2[2][j]
    # Rot(-n, d) = cos d I - sin d [n]x + (1 - cos d) n n^T: C = n n^T R_ref, A = R_ref - C,
    # B = -[n]x R_ref.
    coef_a, coef_b, coef_c = np.empty((3, 3)), np.empty((3, 3)), np.empty((3, 3))
    for i in range(3):
        for j in range(3):
            coef_c[i, j] = (n[i] * n[0] * r_ref[0, j] + n[i] * n[1] * r_ref[1, j]
                            + n[i] * n[2] * r_ref[2, j])
            coef_a[i, j] = r_ref[i, j] - coef_c[i, j]
    for j in range(3):
        coef_b[0, j] = -(0.0 * r_ref[0, j] + -n[2] * r_ref[1, j] + n[1] * r_ref[2, j])
        coef_b[1, j] = -(n[2] * r_ref[0, j] + 0.0 * r_ref[1, j] + -n[0] * r_ref[2, j])
        coef_b[2, j] = -(-n[1] * r_ref[0, j] + n[0] * r_ref[1, j] + 0.0 * r_ref[2, j])
    return ok, q3, np.array(n), phi_ref, coef_a, coef_b, coef_c


@njit(cache=_CACHE, inline="always")
def _left_mtm(left, a, b, out):
    """out = left (a^T b), as _mm(left, _mtm(a, b)) sums it, without the product between."""
    for j in range(3):
        t0 = a[0, 0] * b[0, j] + a[1, 0] * b[1, j] + a[2, 0] * b[2, j]
        t1 = a[0, 1] * b[0, j] + a[1, 1] * b[1, j] + a[2, 1] * b[2, j]
        t2 = a[0, 2] * b[0, j] + a[1, 2] * b[1, j] + a[2, 2] * b[2, j]
        for i in range(3):
            out[i, j] = left[i, 0] * t0 + left[i, 1] * t1 + left[i, 2] * t2


@njit(cache=_CACHE)
def _hand_family(q3, coef_a, coef_b, coef_c, hand_rot):
    """The family of a target whose hand rotation ``hand_rot`` is given: the wrist follows
    the swivel, R_w(delta) = C^T Rx(q3)^T R_sh(delta)^T R_hand as cos/sin/constant
    matrices."""
    c, rx = _forearm2hand9(), _rot_x9(-q3)
    left = np.empty((3, 3))  # _mtm(_forearm2hand(), _rot_x(-q3)), summed as it sums
    for i in range(3):
        for j in range(3):
            left[i, j] = c[i] * rx[j] + c[3 + i] * rx[3 + j] + c[6 + i] * rx[6 + j]
    wa, wb, wc = np.empty((3, 3)), np.empty((3, 3)), np.empty((3, 3))
    _left_mtm(left, coef_a, hand_rot, wa)
    _left_mtm(left, coef_b, hand_rot, wb)
    _left_mtm(left, coef_c, hand_rot, wc)
    return SwivelFamily(elbow_flexion=q3, arm_cos=coef_a, arm_sin=coef_b, arm_const=coef_c,
                        wrist_cos=wa, wrist_sin=wb, wrist_const=wc, wrist_fixed=None)


@njit(cache=_CACHE)
def _entry(ca, cb, cc, i, j, c, s):
    return c * ca[i, j] + s * cb[i, j] + cc[i, j]


@njit(cache=_CACHE)
def _angles_at(family, delta, out):
    """Joint angles of the family at swivel offset ``delta`` into ``out``."""
    _family_angles(family, delta, out, family.wrist_fixed)


@njit(cache=_CACHE)
def _family_angles(family, delta, out, wrist_fixed):
    """The body of ``_angles_at`` (only the entries read), ``wrist_fixed`` being
    ``family.wrist_fixed`` passed on its own: numba drops a branch that an argument's type
    rules out (``is None``) before compiling, which it does not do for a field."""
    ca, cb, cc = family.arm_cos, family.arm_sin, family.arm_const
    c, s = math.cos(delta), math.sin(delta)
    out[0] = math.atan2(-_entry(ca, cb, cc, 1, 2, c, s), _entry(ca, cb, cc, 2, 2, c, s))
    out[1] = -math.asin(_clip1(_entry(ca, cb, cc, 0, 2, c, s)))
    out[2] = math.atan2(-_entry(ca, cb, cc, 0, 1, c, s), _entry(ca, cb, cc, 0, 0, c, s))
    out[3] = family.elbow_flexion
    if wrist_fixed is None:
        wa, wb, wc = family.wrist_cos, family.wrist_sin, family.wrist_const
        out[4] = math.atan2(_entry(wa, wb, wc, 0, 1, c, s), _entry(wa, wb, wc, 1, 1, c, s))
        out[5] = math.asin(_clip1(_entry(wa, wb, wc, 2, 1, c, s)))
        out[6] = math.atan2(-_entry(wa, wb, wc, 2, 0, c, s), _entry(wa, wb, wc, 2, 2, c, s))
    else:
        out[4] = wrist_fixed[0]
        out[5] = wrist_fixed[1]
        out[6] = wrist_fixed[2]


@njit(cache=_CACHE)
def _push_roots(a, b, c, roots, k):
    """Append the roots of a cos d + b sin d + c = 0 to roots[k:]; return the new count."""
    rho = math.hypot(a, b)
    if rho < 1e-15:
        return k
    ratio = -c / rho
    if ratio > 1.0 or ratio < -1.0:
        return k
    base = math.atan2(b, a)
    spread = math.acos(ratio)
    roots[k] = _wrap(base - spread)
    roots[k + 1] = _wrap(base + spread)
    return k + 2


@njit(cache=_CACHE)
def _entry_roots(m_a, m_b, m_c, spec, lo, hi, roots, k):
    """Roots where the joint read from the matrices by ``spec`` meets ``lo`` or ``hi``.

    spec = (kind, r1, c1, s1, r2, c2, s2): kind 0 = asin(s1 M[r1, c1]); kind 1 =
    atan2(s1 M[r1, c1], s2 M[r2, c2])."""
    kind, r1, c1, s1, r2, c2, s2 = spec
    na, nb, nc = s1 * m_a[r1, c1], s1 * m_b[r1, c1], s1 * m_c[r1, c1]
    if kind == 0:
        for bound in (math.sin(max(lo, -math.pi / 2)), math.sin(min(hi, math.pi / 2))):
            k = _push_roots(na, nb, nc - bound, roots, k)
        # A limit beyond 90 deg is met on the second shoulder branch (pi - q): where
        # sin(q) = sin(limit). (atan2 joints need nothing more: the root equation of a
        # limit and of the limit - pi is the same.)
        for bound in (lo, hi):
            if abs(bound) > math.pi / 2:
                k = _push_roots(na, nb, nc - math.sin(bound), roots, k)
        return k
    da, db, dc = s2 * m_a[r2, c2], s2 * m_b[r2, c2], s2 * m_c[r2, c2]
    for lam in (lo, hi):
        cl, sl = math.cos(lam), math.sin(lam)
        k = _push_roots(na * cl - da * sl, nb * cl - db * sl, nc * cl - dc * sl, roots, k)
    return k


# (kind, row, col, sign, row, col, sign) per joint, docs/kinematics.md
_SPEC_Q0 = (1, 1, 2, -1.0, 2, 2, 1.0)  # atan2(-R12, R22)
_SPEC_Q1 = (0, 0, 2, -1.0, 0, 0, 0.0)  # -asin(R02)
_SPEC_Q2 = (1, 0, 1, -1.0, 0, 0, 1.0)  # atan2(-R01, R00)
_SPEC_Q4 = (1, 0, 1, 1.0, 1, 1, 1.0)  # atan2(Rw01, Rw11)
_SPEC_Q5 = (0, 2, 1, 1.0, 0, 0, 0.0)  # asin(Rw21)
_SPEC_Q6 = (1, 2, 0, -1.0, 2, 2, 1.0)  # atan2(-Rw20, Rw22)


@njit(cache=_CACHE)
def _nearest_feasible(family, arm, mask, q_out):
    """The swivel offset nearest 0 with every masked joint inside the arm's limits.

    Returns (delta, feasible) and writes the joint angles there into q_out; when no offset
    is feasible, delta = 0 and q_out holds the (out-of-limit) posture at the estimate.
    """
    lower, upper = arm.lower, arm.upper
    _angles_at(family, 0.0, q_out)
    if _inside_either(q_out, lower, upper, mask):
        return 0.0, True
    ca, cb, cc = family.arm_cos, family.arm_sin, family.arm_const
    roots = np.empty(64)
    k = 0
    # q1 = -asin(R02) = asin(-R02): the spec's sign -1 reads -R02, so the bounds are q1's own
    if mask[0]:
        k = _entry_roots(ca, cb, cc, _SPEC_Q0, lower[0], upper[0], roots, k)
        if upper[1] > math.pi / 2 or lower[1] < -math.pi / 2:  # the second branch's chart
            k = _entry_roots(ca, cb, cc, _SPEC_Q0, -SECOND_BRANCH_FLEXION,
                             SECOND_BRANCH_FLEXION, roots, k)
    if mask[1]:
        k = _entry_roots(ca, cb, cc, _SPEC_Q1, lower[1], upper[1], roots, k)
    if mask[2]:
        k = _entry_roots(ca, cb, cc, _SPEC_Q2, lower[2], upper[2], roots, k)
    if mask[0]:
        # u = -R[:, 2]: the back limit u_y - t u_z + l = 0 is affine in cos and sin too.
        k = _push_roots(-ca[1, 2] + HUMERUS_BACK_TILT * ca[2, 2],
                        -cb[1, 2] + HUMERUS_BACK_TILT * cb[2, 2],
                        -cc[1, 2] + HUMERUS_BACK_TILT * cc[2, 2] + HUMERUS_BACK_LIMIT,
                        roots, k)
    if family.wrist_fixed is None:  # the wrist follows the swivel: its limits are arcs too
        wa, wb, wc = family.wrist_cos, family.wrist_sin, family.wrist_const
        if mask[4]:
            k = _entry_roots(wa, wb, wc, _SPEC_Q4, lower[4], upper[4], roots, k)
        if mask[5]:
            k = _entry_roots(wa, wb, wc, _SPEC_Q5, lower[5], upper[5], roots, k)
        if mask[6]:
            k = _entry_roots(wa, wb, wc, _SPEC_Q6, lower[6], upper[6], roots, k)
    # Candidates just either side of every root, tried nearest first (a stable sort: of
    # two as near, the first found).
    cands = np.empty(2 * k)
    for i in range(k):
        cands[2 * i] = roots[i] - _ARC_INSET
        cands[2 * i + 1] = roots[i] + _ARC_INSET
    trial = np.empty(7)
    for i in np.argsort(np.abs(cands), kind="mergesort"):
        delta = cands[i]
        if not abs(delta) < 1e300:  # NaN last
            break
        _angles_at(family, delta, trial)
        if _inside_either(trial, lower, upper, mask):
            q_out[:] = trial
            return delta, True
    return 0.0, False


#: The joints each stage keeps inside their limits: stage 2 the arm's four (the wrist
#: unmoved), stage 3 all seven.
_ARM_MASK = np.array([True, True, True, True, False, False, False])
_ALL_MASK = np.ones(7, dtype=np.bool_)


@njit(cache=_CACHE, inline="always")
def _wrist_of(position, hand_rot, offset):
    """The wrist centre of a grasp at ``position`` (position - hand_rot offset), a 3-tuple."""
    return (position[0] - (hand_rot[0, 0] * offset[0] + hand_rot[0, 1] * offset[1]
                           + hand_rot[0, 2] * offset[2]),
            position[1] - (hand_rot[1, 0] * offset[0] + hand_rot[1, 1] * offset[1]
                           + hand_rot[1, 2] * offset[2]),
            position[2] - (hand_rot[2, 0] * offset[0] + hand_rot[2, 1] * offset[1]
                           + hand_rot[2, 2] * offset[2]))


@njit(cache=_CACHE)
def _solve_pose(arm, position, grasp_rot, stage_q, stage_sw, record=True):
    """Stages 1-3 for one full-pose target of ``arm`` (an ``arm.ArmKernel``). stage_q (3, 7)
    and stage_sw (3,) receive the estimate, the humeral-rotation check (the arm's joints
    only) and the wrist alignment (all seven; stage 2 only when ``record``); returns
    (feasible, delta)."""
    functional = arm.functional_wrist
    hand_rot = _mmt(grasp_rot, arm.hand2grasp_rotation)
    wrist = _wrist_of(position, hand_rot, arm.hand2grasp_offset)
    elbow_est = _estimate(wrist, arm.upper_arm_m, functional, stage_q[0])
    g_fore = (0.0, 0.0, -arm.forearm_m)
    ok, q3, n, phi_ref, ca, cb, cc = _family(arm, wrist, g_fore, stage_q[0, 3], elbow_est)
    family = _hand_family(q3, ca, cb, cc, hand_rot)
    a, b = _swivel_basis3(n)
    stage_sw[0] = math.atan2(_dot(elbow_est, b), _dot(elbow_est, a))
    if record:
        d2, _ = _nearest_feasible(family, arm, _ARM_MASK, stage_q[1])
        stage_q[1, 4:] = functional
        stage_sw[1] = phi_ref + d2
    d3, feasible = _nearest_feasible(family, arm, _ALL_MASK, stage_q[2])
    stage_sw[2] = phi_ref + d3
    return feasible and ok, d3


@njit(cache=_CACHE)
def solve_pose_batch(arm, positions, rotations, stage_q, stage_sw, feasible):
    """Full-pose targets (n, 3), (n, 3, 3) -> stage_q (3, n, 7), stage_sw (3, n), feasible."""
    sq = np.empty((3, 7))
    ss = np.empty(3)
    for i in range(positions.shape[0]):
        ok, _ = _solve_pose(arm, positions[i], rotations[i], sq, ss)
        feasible[i] = ok
        for k in range(3):
            stage_q[k, i] = sq[k]
            stage_sw[k, i] = ss[k]


@njit(cache=_CACHE)
def pose_report(arm, stage_q, position, rotation, elbow, wrist, grasp, errors):
    """What a solution reports of its stages (stage_q (4, 7), the last the final posture):
    the forward kinematics of each into elbow, wrist (4, 3) and grasp (4, 4, 4), and into
    ``errors`` (3,) the final posture's position error (m), orientation error (rad) for the
    full-pose target ``position``, ``rotation``, and its swivel about the wrist (rad)."""
    forward_batch(arm, stage_q, elbow, wrist, grasp)
    kind = np.zeros(1, np.int64)
    pos_err, ori_err = np.empty(1), np.empty(1)
    task_errors_batch(kind, position.reshape(1, 3), rotation.reshape(1, 3, 3),
                      np.zeros((1, 3)), grasp[3:], pos_err, ori_err)
    errors[0], errors[1] = pos_err[0], ori_err[0]
    a, b = _swivel_basis3(_unit3(wrist[3]))
    errors[2] = math.atan2(_dot(elbow[3], b), _dot(elbow[3], a))


@njit(cache=_CACHE)
def solve_pose_one(arm, position, rotation, stage_q, stage_sw, elbow, wrist, grasp, errors):
    """One full-pose target in one call (``posture.solve``): stages 1-3 into stage_q (4, 7)
    and stage_sw (4,), the third copied as the final posture, and :func:`pose_report` of
    them; returns feasible (stage 4 is the caller's where it is not enough)."""
    feasible, _ = _solve_pose(arm, position, rotation, stage_q[:3], stage_sw[:3])
    stage_q[3] = stage_q[2]
    pose_report(arm, stage_q, position, rotation, elbow, wrist, grasp, errors)
    stage_sw[3] = errors[2]
    return feasible


@njit(cache=_CACHE)
def _solve_position(arm, wrist_q, g_fore, p, stage_q, stage_sw):
    """One position-only target with the wrist fixed at ``wrist_q`` (``g_fore``: its grasp
    point from the elbow, ``FixedWrists``); returns feasible.

    Eq. 2 sees the wrist centre, estimated by one fixed-point step from the grasp point."""
    lu = arm.upper_arm_m
    q_first = np.empty(7)
    _estimate(p, lu, wrist_q, q_first)
    g1, w1 = _grasp_point(q_first, arm)
    wrist = p - (g1 - w1)
    elbow_est = _estimate(wrist, lu, wrist_q, stage_q[0])
    ok, q3, n, phi_ref, ca, cb, cc = _family(arm, p, g_fore, stage_q[0, 3], elbow_est)
    a, b = _swivel_basis3(n)
    stage_sw[0] = math.atan2(_dot(elbow_est, b), _dot(elbow_est, a))
    unused = np.zeros((3, 3))
    family = SwivelFamily(elbow_flexion=q3, arm_cos=ca, arm_sin=cb, arm_const=cc,
                          wrist_cos=unused, wrist_sin=unused, wrist_const=unused,
                          wrist_fixed=wrist_q)
    d, feas = _nearest_feasible(family, arm, _ARM_MASK, stage_q[1])
    stage_q[2] = stage_q[1]
    stage_sw[1] = phi_ref + d
    stage_sw[2] = phi_ref + d
    return feas and ok


@njit(cache=_CACHE)
def solve_position_batch(arm, wrists, positions, stage_q, stage_sw, feasible):
    """Position-only targets: the swivel family of the grasp point with the wrist fixed,
    trying the fixed wrists ``wrists`` (a ``FixedWrists``) in order until one admits an
    in-limit swivel. Stage 1 stays the estimate with the first wrist (the functional
    position)."""
    angles, g_fores = wrists.angles, wrists.grasp_from_elbow
    sq = np.empty((3, 7))
    ss = np.empty(3)
    for i in range(positions.shape[0]):
        p = positions[i]
        feasible[i] = False
        for k in range(angles.shape[0]):
            ok = _solve_position(arm, angles[k], g_fores[k], p, sq, ss)
            if k == 0:
                stage_q[0, i] = sq[0]
                stage_sw[0, i] = ss[0]
                stage_q[1, i] = sq[1]
                stage_q[2, i] = sq[2]
                stage_sw[1, i] = ss[1]
                stage_sw[2, i] = ss[2]
            if ok:
                stage_q[1, i] = sq[1]
                stage_q[2, i] = sq[2]
                stage_sw[1, i] = ss[1]
                stage_sw[2, i] = ss[2]
                feasible[i] = True
                break


@njit(cache=_CACHE)
def swivel_angle_batch(elbows, points, out):
    """Swivel angle (0 = lowest elbow, + lateral) of elbows about shoulder-to-point axes."""
    for i in range(elbows.shape[0]):
        a, b = _swivel_basis3(_unit3(points[i]))
        out[i] = math.atan2(_dot(elbows[i], b), _dot(elbows[i], a))


@njit(cache=_CACHE)
def swivel_postures_batch(arm, position, grasp_rot, swivels, q_out, inside):
    """Postures keeping the grasp frame (position, grasp_rot) with the elbow at each swivel
    angle of ``swivels`` (radians, 0 = lowest, + lateral): q_out (K, 7), inside (K,)."""
    hand_rot = _mmt(grasp_rot, arm.hand2grasp_rotation)
    wrist = position - _mv(hand_rot, arm.hand2grasp_offset)
    n = _unit(wrist.copy())
    a, b = _swivel_basis(n)
    g_fore = np.array([0.0, 0.0, -arm.forearm_m])
    q_est = np.empty(7)
    q3_mid = 0.5 * (arm.lower[3] + arm.upper[3])
    for k in range(swivels.shape[0]):
        elbow_dir = math.cos(swivels[k]) * a + math.sin(swivels[k]) * b
        ok, q3, _, _, ca, cb, cc = _family(arm, wrist, g_fore, q3_mid, elbow_dir)
        _angles_at(_hand_family(q3, ca, cb, cc, hand_rot), 0.0, q_est)
        inside[k] = ok and _inside_either(q_est, arm.lower, arm.upper, _ALL_MASK)
        q_out[k] = q_est
