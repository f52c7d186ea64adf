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
Right-arm shoulder frame, metres and radians throughout.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit as _numba_njit

from workbench.core import _kernel_cache
from workbench.core.arm import HUMERUS_BACK_LIMIT, HUMERUS_BACK_TILT, SECOND_BRANCH_FLEXION

_kernel_cache.drop_stale_caches()  # before any kernel is loaded from numba's cache


def njit(**options):
    """numba's ``njit`` with the GIL released inside the kernels (``nogil``): they touch no
    Python object, and the GUI thread must run while an analysis is in its worker thread.

    The kernels pass structures (``arm.ArmKernel``, ``SwivelFamily``, ``freedom.
    FreedomTarget``), and a call of a compiled function takes and releases a reference to
    every array its arguments hold, read or not (an atomic operation each): the helpers of
    the innermost loops therefore take only the arrays they read (``_inside_either``: the
    limits, not the arm), and the freedom search's small ones are compiled into their
    callers (``inline="always"``), where a call would cost more than their work.
    """
    return _numba_njit(nogil=True, **options)

__all__ = [
    "FixedWrists",
    "SwivelFamily",
    "solve_pose_batch",
    "solve_position_batch",
    "swivel_angle_batch",
]

_CACHE = True
_ARC_INSET = 1e-6  # the arcs' ends are approached to within this from inside (rad)
_LIMIT_TOL = 1e-12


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


# -- small 3-vector and 3x3 helpers --------------------------------------------------------
@njit(cache=_CACHE)
def _mm(a, b):
    out = np.empty((3, 3))
    for i in range(3):
        for j in range(3):
            out[i, j] = a[i, 0] * b[0, j] + a[i, 1] * b[1, j] + a[i, 2] * b[2, j]
    return out


@njit(cache=_CACHE)
def _mtm(a, b):
    """a^T b"""
    out = np.empty((3, 3))
    for i in range(3):
        for j in range(3):
            out[i, j] = a[0, i] * b[0, j] + a[1, i] * b[1, j] + a[2, i] * b[2, j]
    return out


@njit(cache=_CACHE)
def _mmt(a, b):
    """a b^T"""
    out = np.empty((3, 3))
    for i in range(3):
        for j in range(3):
            out[i, j] = a[i, 0] * b[j, 0] + a[i, 1] * b[j, 1] + a[i, 2] * b[j, 2]
    return out


@njit(cache=_CACHE)
def _mv(a, v):
    out = np.empty(3)
    for i in range(3):
        out[i] = a[i, 0] * v[0] + a[i, 1] * v[1] + a[i, 2] * v[2]
    return out


@njit(cache=_CACHE)
def _dot(a, b):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


@njit(cache=_CACHE)
def _cross(a, b):
    out = np.empty(3)
    out[0] = a[1] * b[2] - a[2] * b[1]
    out[1] = a[2] * b[0] - a[0] * b[2]
    out[2] = a[0] * b[1] - a[1] * b[0]
    return out


@njit(cache=_CACHE)
def _unit(v):
    n = math.sqrt(_dot(v, v))
    return v / n if n > 1e-300 else v


@njit(cache=_CACHE)
def _rot_x(t):
    c, s = math.cos(t), math.sin(t)
    out = np.zeros((3, 3))
    out[0, 0] = 1.0
    out[1, 1] = c
    out[1, 2] = -s
    out[2, 1] = s
    out[2, 2] = c
    return out


@njit(cache=_CACHE)
def _rot_y(t):
    c, s = math.cos(t), math.sin(t)
    out = np.zeros((3, 3))
    out[1, 1] = 1.0
    out[0, 0] = c
    out[0, 2] = s
    out[2, 0] = -s
    out[2, 2] = c
    return out


@njit(cache=_CACHE)
def _rot_z(t):
    c, s = math.cos(t), math.sin(t)
    out = np.zeros((3, 3))
    out[2, 2] = 1.0
    out[0, 0] = c
    out[0, 1] = -s
    out[1, 0] = s
    out[1, 1] = c
    return out


@njit(cache=_CACHE)
def _clip1(x):
    return -1.0 if x < -1.0 else (1.0 if x > 1.0 else x)


@njit(cache=_CACHE)
def _wrap(a):
    return (a + math.pi) % (2.0 * math.pi) - math.pi


@njit(cache=_CACHE)
def _frame2(primary, secondary):
    """Columns: primary, secondary made orthogonal to it, their cross product."""
    u1 = _unit(primary)
    s = secondary - _dot(secondary, u1) * u1
    u2 = _unit(s)
    u3 = _cross(u1, u2)
    out = np.empty((3, 3))
    for i in range(3):
        out[i, 0] = u1[i]
        out[i, 1] = u2[i]
        out[i, 2] = u3[i]
    return out


@njit(cache=_CACHE)
def _perpendicular_towards(n, dx, dy, dz):
    """Unit vector perpendicular to n towards (dx, dy, dz); backwards (-y) if parallel."""
    d = np.array([dx, dy, dz])
    a = d - _dot(d, n) * n
    if math.sqrt(_dot(a, a)) > 1e-6:
        return _unit(a)
    back = np.array([0.0, -1.0, 0.0])
    return _unit(back - _dot(back, n) * n)


@njit(cache=_CACHE)
def _swivel_basis(n):
    """(a, b): a towards the elbow's lowest point (phi 0), b = a x n (phi +90 deg, lateral)."""
    a = _perpendicular_towards(n, 0.0, 0.0, -1.0)
    return a, _cross(a, n)


# -- joint angles from rotations ----------------------------------------------------------
@njit(cache=_CACHE)
def _shoulder_angles(r, out):
    out[0] = math.atan2(-r[1, 2], r[2, 2])
    out[1] = -math.asin(_clip1(r[0, 2]))
    out[2] = math.atan2(-r[0, 1], r[0, 0])


@njit(cache=_CACHE)
def _wrist_angles(r, out):
    out[4] = math.atan2(r[0, 1], r[1, 1])
    out[5] = math.asin(_clip1(r[2, 1]))
    out[6] = math.atan2(-r[2, 0], r[2, 2])


@njit(cache=_CACHE)
def _forearm2hand():
    c = np.zeros((3, 3))
    c[0, 1] = 1.0
    c[1, 0] = 1.0
    c[2, 2] = -1.0
    return c


@njit(cache=_CACHE)
def _wrist_rotation(q4, q5, q6):
    return _mm(_mm(_rot_z(-q4), _rot_x(q5)), _rot_y(q6))


@njit(cache=_CACHE)
def _segment_rotations(q):
    """The chain of docs/kinematics.md for posture q: the upper arm's (shoulder), the
    forearm's and the hand's rotations. ``forward_batch`` writes the same product out in
    scalars; ``kinematics.forward_many`` is the numpy reference (``tests/core/
    test_kinematics.py`` pins the three equal)."""
    sh = _mm(_mm(_rot_x(q[0]), _rot_y(-q[1])), _rot_z(q[2]))
    fore = _mm(sh, _rot_x(q[3]))
    hand = _mm(_mm(fore, _forearm2hand()), _wrist_rotation(q[4], q[5], q[6]))
    return sh, fore, hand


@njit(cache=_CACHE)
def _grasp_rotation(q, h2g_rot):
    """Grasp-frame rotation of posture q (forward kinematics, rotation only)."""
    _, _, hand = _segment_rotations(q)
    return _mm(hand, h2g_rot)


@njit(cache=_CACHE)
def _grasp_point(q, arm):
    """Grasp point and wrist centre of posture q."""
    lu, lf = arm.upper_arm_m, arm.forearm_m
    sh, fore, hand = _segment_rotations(q)
    p = np.empty(3)
    for i in range(3):
        p[i] = -lu * sh[i, 2] - lf * fore[i, 2]
    return p + _mv(hand, arm.hand2grasp_offset), p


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
    up = np.array([math.sin(theta) * math.sin(eta), math.sin(theta) * math.cos(eta),
                   -math.cos(theta)])
    fo = np.array([math.sin(beta) * math.sin(alpha), math.sin(beta) * math.cos(alpha),
                   math.cos(beta)])
    zc = -up
    yc = fo - _dot(fo, zc) * zc
    if math.sqrt(_dot(yc, yc)) > 1e-9:
        yc = _unit(yc)
    else:
        yc = _perpendicular_towards(zc, 0.0, 0.0, -1.0)
    xc = _cross(yc, zc)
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
    return lu * up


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
    e_ua = np.array([0.0, 0.0, -lu])
    g_ua = e_ua + _mv(_rot_x(q3), g_fore)
    n = point / max(dist, 1e-12)
    a, b = _swivel_basis(n)
    cos_s = _clip1(_dot(e_ua, g_ua) / (lu * max(math.sqrt(_dot(g_ua, g_ua)), 1e-12)))
    sin_s = math.sqrt(1.0 - cos_s * cos_s)
    phi_ref = math.atan2(_dot(elbow_est, b), _dot(elbow_est, a))
    radial = math.cos(phi_ref) * a + math.sin(phi_ref) * b
    elbow_ref = lu * (cos_s * n + sin_s * radial)
    r_ref = _mmt(_frame2(point, elbow_ref), _frame2(g_ua, e_ua))
    nn = np.empty((3, 3))
    cn = np.zeros((3, 3))
    for i in range(3):
        for j in range(3):
            nn[i, j] = n[i] * n[j]
    cn[0, 1], cn[0, 2] = -n[2], n[1]
    cn[1, 0], cn[1, 2] = n[2], -n[0]
    cn[2, 0], cn[2, 1] = -n[1], n[0]
    coef_c = _mm(nn, r_ref)
    coef_a = r_ref - coef_c
    coef_b = -_mm(cn, r_ref)  # Rot(-n, d) = cos d I - sin d [n]x + (1 - cos d) n n^T
    return ok, q3, n, phi_ref, coef_a, coef_b, coef_c


@njit(cache=_CACHE)
def _hand_family(q3, coef_a, coef_b, coef_c, hand_rot):
    """The family of a target whose hand rotation ``hand_rot`` is given: the wrist follows
    the swivel, R_w(delta) = C^T Rx(q3)^T R_sh(delta)^T R_hand as cos/sin/constant
    matrices."""
    left = _mtm(_forearm2hand(), _rot_x(-q3))
    wa = _mm(left, _mtm(coef_a, hand_rot))
    wb = _mm(left, _mtm(coef_b, hand_rot))
    wc = _mm(left, _mtm(coef_c, hand_rot))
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
def _back_margin(q):
    """arm.humerus_back_margin for one posture (>= 0: the upper arm not too far back)."""
    c1 = math.cos(q[1])
    return math.sin(q[0]) * c1 + HUMERUS_BACK_TILT * math.cos(q[0]) * c1 + HUMERUS_BACK_LIMIT


@njit(cache=_CACHE)
def _inside(q, lower, upper, mask):
    for j in range(7):
        if mask[j] and (q[j] < lower[j] - _LIMIT_TOL or q[j] > upper[j] + _LIMIT_TOL):
            return False
    if mask[0] and _back_margin(q) < -_LIMIT_TOL:  # the upper arm too far back (arm.py)
        return False
    return True


@njit(cache=_CACHE)
def _inside_either(q, lower, upper, mask):
    """Whether the posture is inside the masked limits on either shoulder branch; where only
    the second branch is, ``q`` is rewritten to it.

    One upper-arm frame has two X-Y'-Z'' angle triples, (q0, q1, q2) with |q1| <= 90 deg
    and (q0 + pi, pi - q1, q2 + pi) (pitfall 13): the same physical arm, so where the first
    is outside the limits (an abduction beyond 90 deg) the second may be inside."""
    if _inside(q, lower, upper, mask):
        return True
    if not (mask[0] or mask[1] or mask[2]):
        return False
    alt = q.copy()
    alt[0] = _wrap(q[0] + math.pi)
    alt[1] = _wrap(math.pi - q[1])
    alt[2] = _wrap(q[2] + math.pi)
    # The second branch is the chart of the arm raised out to the side above the
    # horizontal only (arm.shoulder_chart_ok): flexion within +-45 deg there.
    if abs(alt[0]) <= SECOND_BRANCH_FLEXION and _inside(alt, lower, upper, mask):
        q[:] = alt
        return True
    return False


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
    # Candidates just either side of every root, tried nearest first (selection by scan:
    # the first feasible one is usually among the first few).
    cands = np.empty(2 * k)
    for i in range(k):
        cands[2 * i] = roots[i] - _ARC_INSET
        cands[2 * i + 1] = roots[i] + _ARC_INSET
    trial = np.empty(7)
    for _ in range(2 * k):
        best, best_abs = -1, 1e300
        for i in range(2 * k):
            if abs(cands[i]) < best_abs:
                best, best_abs = i, abs(cands[i])
        if best < 0:
            break
        delta = cands[best]
        cands[best] = 1e300 + 1.0  # tried
        _angles_at(family, delta, trial)
        if _inside_either(trial, lower, upper, mask):
            q_out[:] = trial
            return delta, True
    return 0.0, False


#: The joints each stage keeps inside their limits: stage 2 the arm's four (the wrist
#: unmoved), stage 3 all seven.
_ARM_MASK = np.array([True, True, True, True, False, False, False])
_ALL_MASK = np.ones(7, dtype=np.bool_)


@njit(cache=_CACHE)
def _solve_pose(arm, position, grasp_rot, stage_q, stage_sw, record=True):
    """Stages 1-3 for one full-pose target of ``arm`` (an ``arm.ArmKernel``). stage_q (3, 7)
    and stage_sw (3,) receive the estimate, the humeral-rotation check (the arm's joints
    only) and the wrist alignment (all seven; stage 2 only when ``record``); returns
    (feasible, delta)."""
    functional = arm.functional_wrist
    hand_rot = _mmt(grasp_rot, arm.hand2grasp_rotation)
    wrist = position - _mv(hand_rot, arm.hand2grasp_offset)
    elbow_est = _estimate(wrist, arm.upper_arm_m, functional, stage_q[0])
    g_fore = np.array([0.0, 0.0, -arm.forearm_m])
    ok, q3, n, phi_ref, ca, cb, cc = _family(arm, wrist, g_fore, stage_q[0, 3], elbow_est)
    family = _hand_family(q3, ca, cb, cc, hand_rot)
    a, b = _swivel_basis(n)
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
    n = _unit(wrist[3].copy())
    a, b = _swivel_basis(n)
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
    a, b = _swivel_basis(n)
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
        n = _unit(points[i].copy())
        a, b = _swivel_basis(n)
        out[i] = math.atan2(_dot(elbows[i], b), _dot(elbows[i], a))


@njit(cache=_CACHE)
def forward_batch(arm, q, elbow, wrist, grasp):
    """Forward kinematics of postures q (m, 7): elbow, wrist (m, 3) and grasp (m, 4, 4).

    The chain of docs/kinematics.md written out in scalars (no temporaries: this runs for
    every stage of every target)."""
    lu, lf = arm.upper_arm_m, arm.forearm_m
    h2g_rot, h2g_t = arm.hand2grasp_rotation, arm.hand2grasp_offset
    for i in range(q.shape[0]):
        c0, s0 = math.cos(q[i, 0]), math.sin(q[i, 0])
        c1, s1 = math.cos(q[i, 1]), math.sin(-q[i, 1])
        c2, s2 = math.cos(q[i, 2]), math.sin(q[i, 2])
        # shoulder = Rx(q0) Ry(-q1) Rz(q2)
        r00, r01, r02 = c1 * c2, -c1 * s2, s1
        r10 = c0 * s2 + s0 * s1 * c2
        r11 = c0 * c2 - s0 * s1 * s2
        r12 = -s0 * c1
        r20 = s0 * s2 - c0 * s1 * c2
        r21 = s0 * c2 + c0 * s1 * s2
        r22 = c0 * c1
        c3, s3 = math.cos(q[i, 3]), math.sin(q[i, 3])
        # forearm = shoulder Rx(q3): columns x, c3 y + s3 z, -s3 y + c3 z
        f01, f02 = c3 * r01 + s3 * r02, -s3 * r01 + c3 * r02
        f11, f12 = c3 * r11 + s3 * r12, -s3 * r11 + c3 * r12
        f21, f22 = c3 * r21 + s3 * r22, -s3 * r21 + c3 * r22
        elbow[i, 0], elbow[i, 1], elbow[i, 2] = -lu * r02, -lu * r12, -lu * r22
        wrist[i, 0] = elbow[i, 0] - lf * f02
        wrist[i, 1] = elbow[i, 1] - lf * f12
        wrist[i, 2] = elbow[i, 2] - lf * f22
        # hand0 = forearm C: columns (forearm y, forearm x, -forearm z)
        h0 = ((f01, r00, -f02), (f11, r10, -f12), (f21, r20, -f22))
        w = _wrist_rotation(q[i, 4], q[i, 5], q[i, 6])
        for r in range(3):
            hr0 = h0[r][0] * w[0, 0] + h0[r][1] * w[1, 0] + h0[r][2] * w[2, 0]
            hr1 = h0[r][0] * w[0, 1] + h0[r][1] * w[1, 1] + h0[r][2] * w[2, 1]
            hr2 = h0[r][0] * w[0, 2] + h0[r][1] * w[1, 2] + h0[r][2] * w[2, 2]
            for c in range(3):
                grasp[i, r, c] = hr0 * h2g_rot[0, c] + hr1 * h2g_rot[1, c] + hr2 * h2g_rot[2, c]
            grasp[i, r, 3] = wrist[i, r] + hr0 * h2g_t[0] + hr1 * h2g_t[1] + hr2 * h2g_t[2]
            grasp[i, 3, r] = 0.0
        grasp[i, 3, 3] = 1.0


@njit(cache=_CACHE)
def task_errors_batch(kind, positions, rotations, vectors, grasp, pos_err, ori_err):
    """Position error (m) and orientation error (rad) per target kind
    (0 pose, 1 axis, 2 perpendicular, 3 position)."""
    for i in range(kind.shape[0]):
        d0 = positions[i, 0] - grasp[i, 0, 3]
        d1 = positions[i, 1] - grasp[i, 1, 3]
        d2 = positions[i, 2] - grasp[i, 2, 3]
        pos_err[i] = math.sqrt(d0 * d0 + d1 * d1 + d2 * d2)
        x = grasp[i, :3, 0]
        k = kind[i]
        if k == 0:
            # angle of R_a^T R_b from its trace and skew part (atan2: exact near zero)
            tr = 0.0
            sk = np.zeros(3)
            rel = np.empty((3, 3))
            for r in range(3):
                for c in range(3):
                    rel[r, c] = (grasp[i, 0, r] * rotations[i, 0, c]
                                 + grasp[i, 1, r] * rotations[i, 1, c]
                                 + grasp[i, 2, r] * rotations[i, 2, c])
            tr = rel[0, 0] + rel[1, 1] + rel[2, 2]
            sk[0] = rel[2, 1] - rel[1, 2]
            sk[1] = rel[0, 2] - rel[2, 0]
            sk[2] = rel[1, 0] - rel[0, 1]
            ori_err[i] = math.atan2(0.5 * math.sqrt(_dot(sk, sk)), 0.5 * (tr - 1.0))
        elif k == 1:
            cr = _cross(x, vectors[i])
            ori_err[i] = math.atan2(math.sqrt(_dot(cr, cr)), _dot(x, vectors[i]))
        elif k == 2:
            ori_err[i] = math.asin(min(1.0, abs(_dot(x, vectors[i]))))
        else:
            ori_err[i] = 0.0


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


# -- stage 4: the final adjustment (Eqs. 3-4), compiled ------------------------------------
@njit(cache=_CACHE)
def _chain(q, arm, jac):
    """Forward kinematics and the geometric Jacobian (6, 7) of the grasp frame into ``jac``;
    returns the grasp position and rotation."""
    lu, lf = arm.upper_arm_m, arm.forearm_m
    rx0 = _rot_x(q[0])
    sh = _mm(_mm(rx0, _rot_y(-q[1])), _rot_z(q[2]))
    fore = _mm(sh, _rot_x(q[3]))
    elbow = -lu * sh[:, 2]
    wrist = elbow - lf * fore[:, 2]
    hand0 = _mm(fore, _forearm2hand())
    after_pron = _mm(hand0, _rot_z(-q[4]))
    after_flex = _mm(after_pron, _rot_x(q[5]))
    hand = _mm(after_flex, _rot_y(q[6]))
    grasp_rot = _mm(hand, arm.hand2grasp_rotation)
    tip = wrist + _mv(hand, arm.hand2grasp_offset)
    axes = np.empty((7, 3))
    axes[0, 0], axes[0, 1], axes[0, 2] = 1.0, 0.0, 0.0
    axes[1] = -rx0[:, 1]
    axes[2] = sh[:, 2]
    axes[3] = sh[:, 0]
    axes[4] = fore[:, 2]
    axes[5] = after_pron[:, 0]
    axes[6] = after_flex[:, 1]
    zero = np.zeros(3)
    for j in range(7):
        origin = zero if j < 3 else (elbow if j == 3 else wrist)
        lin = _cross(axes[j], tip - origin)
        for r in range(3):
            jac[r, j] = lin[r]
            jac[3 + r, j] = axes[j, r]
    return tip, grasp_rot


@njit(cache=_CACHE)
def _task_error(kind, full, position, rotation, vector, tip, grasp_rot, jac, err, rows):
    """The task's error and Jacobian rows; returns how many rows (3 to 6)."""
    for r in range(3):
        err[r] = position[r] - tip[r]
        for j in range(7):
            rows[r, j] = jac[r, j]
    x = grasp_rot[:, 0]
    if kind == 0 and full:
        rel = _mmt(rotation, grasp_rot)
        w = np.array([rel[2, 1] - rel[1, 2], rel[0, 2] - rel[2, 0], rel[1, 0] - rel[0, 1]])
        s = math.sqrt(_dot(w, w))
        ang = math.atan2(0.5 * s, 0.5 * (rel[0, 0] + rel[1, 1] + rel[2, 2] - 1.0))
        for r in range(3):
            err[3 + r] = w[r] / s * ang if s > 1e-12 else 0.0
            for j in range(7):
                rows[3 + r, j] = jac[3 + r, j]
        return 6
    if kind == 0 or kind == 1:
        goal = rotation[:, 0] if kind == 0 else vector
        c = _cross(x, goal)
        s = math.sqrt(_dot(c, c))
        ang = math.atan2(s, _dot(x, goal))
        if s > 1e-9:
            u1 = c / s
        else:
            other = np.array([1.0, 0.0, 0.0]) if abs(x[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
            u1 = _unit(_cross(x, other))
        u2 = _cross(x, u1)
        err[3] = ang
        err[4] = 0.0
        for j in range(7):
            rows[3, j] = u1[0] * jac[3, j] + u1[1] * jac[4, j] + u1[2] * jac[5, j]
            rows[4, j] = u2[0] * jac[3, j] + u2[1] * jac[4, j] + u2[2] * jac[5, j]
        return 5
    if kind == 2:
        err[3] = -_dot(x, vector)
        c = _cross(x, vector)
        for j in range(7):
            rows[3, j] = c[0] * jac[3, j] + c[1] * jac[4, j] + c[2] * jac[5, j]
        return 4
    return 3


@njit(cache=_CACHE)
def _min_norm_step(rows, err, m, lo, hi):
    """The minimum-norm qdot with J qdot = e inside [lo, hi] (Eq. 4): the pseudo-inverse
    solution; where a bound binds the joint is held there and the rest re-solved."""
    fixed = np.zeros(7, dtype=np.bool_)
    qdot = np.zeros(7)
    for _ in range(7):
        resid = err[:m].copy()
        for j in range(7):
            if fixed[j]:
                for r in range(m):
                    resid[r] -= rows[r, j] * qdot[j]
        jj = np.zeros((m, m))
        for a in range(m):
            for b in range(m):
                acc = 0.0
                for j in range(7):
                    if not fixed[j]:
                        acc += rows[a, j] * rows[b, j]
                jj[a, b] = acc
        trace = 0.0
        for a in range(m):
            trace += jj[a, a]
        lam = 1e-6 * (1.0 + trace)
        for a in range(m):
            jj[a, a] += lam
        y = np.linalg.solve(jj, resid)
        worst, worst_j = 1e-12, -1
        for j in range(7):
            if fixed[j]:
                continue
            v = 0.0
            for r in range(m):
                v += rows[r, j] * y[r]
            qdot[j] = v
            over = max(v - hi[j], lo[j] - v, 0.0)
            if over > worst:
                worst, worst_j = over, j
        if worst_j < 0:
            return qdot
        qdot[worst_j] = min(max(qdot[worst_j], lo[worst_j]), hi[worst_j])
        fixed[worst_j] = True
    for j in range(7):
        qdot[j] = min(max(qdot[j], lo[j]), hi[j])
    return qdot


@njit(cache=_CACHE)
def final_adjustment(arm, kind, position, rotation, vector, q0, max_iter, max_step, tol_p,
                     tol_r, q_out):
    """Stage 4 for one target: returns the iterations taken; the posture goes to q_out.

    For a full pose the paper's two passes: position and x-axis, then the full orientation.
    A stall (no progress of 0.05 mm in 4 steps) ends a pass: the target is out of reach or
    beyond the limits, and the best posture seen is kept."""
    lower, upper = arm.lower, arm.upper
    q = np.empty(7)
    for j in range(7):
        q[j] = min(max(q0[j], lower[j]), upper[j])
    jac = np.empty((6, 7))
    err = np.empty(6)
    rows = np.empty((6, 7))
    it = 0
    passes = 2 if kind == 0 else 1
    for pss in range(passes):
        full = pss == 1
        best_q = q.copy()
        best_score = 1e300
        stall = 0
        while it < max_iter:
            tip, grasp_rot = _chain(q, arm, jac)
            m = _task_error(kind, full, position, rotation, vector, tip, grasp_rot, jac, err,
                            rows)
            pos_e = math.sqrt(err[0] ** 2 + err[1] ** 2 + err[2] ** 2)
            rot_e = 0.0
            for r in range(3, m):
                rot_e += err[r] ** 2
            rot_e = math.sqrt(rot_e)
            score = pos_e + 0.1 * rot_e  # 0.1 m per radian: 1 mm ~ 0.6 deg
            if score < best_score - 5e-5:
                stall = 0
            else:
                stall += 1
            if score < best_score:
                best_score = score
                best_q[:] = q
            if (pos_e < tol_p and rot_e < tol_r) or stall >= 4:
                break
            it += 1
            qdot = _min_norm_step(rows, err, m, lower - q, upper - q)
            big = 0.0
            for j in range(7):
                big = max(big, abs(qdot[j]))
            scale = max_step / big if big > max_step else 1.0
            was_behind = _back_margin(q) < 0.0
            q_prev = q.copy()
            for _half in range(6):
                for j in range(7):
                    q[j] = min(max(q_prev[j] + scale * qdot[j], lower[j]), upper[j])
                # The back limit is kept as the joint ranges are: a step that would take the
                # upper arm behind it is shortened (a start already behind may move freely).
                if was_behind or _back_margin(q) >= 0.0:
                    break
                scale *= 0.5
            else:
                q[:] = q_prev
        q[:] = best_q
    q_out[:] = q
    return it
