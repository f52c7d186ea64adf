"""The arm, compiled: its chain and its joint limits as numba kernels, and the helpers every
posture kernel is built from.

The numba ``njit`` the kernels are all made with; small 3-vector and 3x3 helpers and the
elementary rotations; the joint angles of a rotation; the chain of docs/kinematics.md (the
segment rotations, the grasp point, ``forward_batch``, and ``_chain`` with its Jacobian:
``kinematics`` is their numpy reference); and whether a posture is inside the joint limits
(``arm.py``'s, the upper arm's back limit and the second shoulder branch included). The
swivel arcs (``swivel``), the final adjustment (``adjustment``) and the freedom search
(``freedom_search``) call them. Right-arm shoulder frame, metres and radians throughout.
"""

from __future__ import annotations

import math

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


__all__ = ["forward_batch", "njit"]

_CACHE = True
_LIMIT_TOL = 1e-12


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


# The elementary rotations as 9-tuples (row-major), and as arrays.
@njit(cache=_CACHE, inline="always")
def _rot_x9(t):
    c, s = math.cos(t), math.sin(t)
    return (1.0, 0.0, 0.0, 0.0, c, -s, 0.0, s, c)


@njit(cache=_CACHE, inline="always")
def _rot_y9(t):
    c, s = math.cos(t), math.sin(t)
    return (c, 0.0, s, 0.0, 1.0, 0.0, -s, 0.0, c)


@njit(cache=_CACHE, inline="always")
def _rot_z9(t):
    c, s = math.cos(t), math.sin(t)
    return (c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0)


@njit(cache=_CACHE, inline="always")
def _array9(m):
    """A row-major 9-tuple as a 3x3 array."""
    out = np.empty((3, 3))
    for i in range(3):
        for j in range(3):
            out[i, j] = m[3 * i + j]
    return out


@njit(cache=_CACHE, inline="always")
def _times9(r, m):
    """r <- r m for a 3x3 array r and a row-major 9-tuple m, summed as :func:`_mm` sums it
    (its zero terms kept: the same floating-point results, without the two arrays)."""
    for i in range(3):
        a0, a1, a2 = r[i, 0], r[i, 1], r[i, 2]
        r[i, 0] = a0 * m[0] + a1 * m[3] + a2 * m[6]
        r[i, 1] = a0 * m[1] + a1 * m[4] + a2 * m[7]
        r[i, 2] = a0 * m[2] + a1 * m[5] + a2 * m[8]


@njit(cache=_CACHE)
def _rot_x(t):
    return _array9(_rot_x9(t))


@njit(cache=_CACHE)
def _rot_y(t):
    return _array9(_rot_y9(t))


@njit(cache=_CACHE)
def _rot_z(t):
    return _array9(_rot_z9(t))


@njit(cache=_CACHE)
def _clip1(x):
    return -1.0 if x < -1.0 else (1.0 if x > 1.0 else x)


@njit(cache=_CACHE)
def _wrap(a):
    return (a + math.pi) % (2.0 * math.pi) - math.pi


# The same helpers on 3-tuples of floats: no array is allocated (numba keeps a tuple in
# registers, where each small array costs a heap allocation), for the innermost kernels.
# The array helpers above and below are these, copied into arrays.
@njit(cache=_CACHE, inline="always")
def _cross3(a, b):
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


@njit(cache=_CACHE, inline="always")
def _unit3(v):
    n = math.sqrt(_dot(v, v))
    return (v[0] / n, v[1] / n, v[2] / n) if n > 1e-300 else (v[0], v[1], v[2])


@njit(cache=_CACHE, inline="always")
def _along3(v, s, n):
    """v - s n (3-tuples)."""
    return (v[0] - s * n[0], v[1] - s * n[1], v[2] - s * n[2])


@njit(cache=_CACHE)
def _frame2_3(primary, secondary):
    """The columns of :func:`_frame2` as 3-tuples."""
    u1 = _unit3(primary)
    u2 = _unit3(_along3(secondary, _dot(secondary, u1), u1))
    return u1, u2, _cross3(u1, u2)


@njit(cache=_CACHE)
def _frame2(primary, secondary):
    """Columns: primary, secondary made orthogonal to it, their cross product."""
    u1, u2, u3 = _frame2_3(primary, secondary)
    out = np.empty((3, 3))
    for i in range(3):
        out[i, 0] = u1[i]
        out[i, 1] = u2[i]
        out[i, 2] = u3[i]
    return out


@njit(cache=_CACHE)
def _perpendicular_towards3(n, dx, dy, dz):
    """Unit vector perpendicular to n towards (dx, dy, dz); backwards (-y) if parallel."""
    d = (dx, dy, dz)
    a = _along3(d, _dot(d, n), n)
    if math.sqrt(_dot(a, a)) > 1e-6:
        return _unit3(a)
    back = (0.0, -1.0, 0.0)
    return _unit3(_along3(back, _dot(back, n), n))


@njit(cache=_CACHE)
def _perpendicular_towards(n, dx, dy, dz):
    """:func:`_perpendicular_towards3` as an array."""
    return np.array(_perpendicular_towards3(n, dx, dy, dz))


@njit(cache=_CACHE)
def _swivel_basis3(n):
    """(a, b): a towards the elbow's lowest point (phi 0), b = a x n (phi +90 deg, lateral)."""
    a = _perpendicular_towards3(n, 0.0, 0.0, -1.0)
    return a, _cross3(a, n)


@njit(cache=_CACHE)
def _swivel_basis(n):
    """:func:`_swivel_basis3` as arrays."""
    a, b = _swivel_basis3(n)
    return np.array(a), np.array(b)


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


@njit(cache=_CACHE, inline="always")
def _forearm2hand9():
    """``kinematics.FOREARM2HAND`` (docs/kinematics.md) as a row-major 9-tuple."""
    return (0.0, 1.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, -1.0)


@njit(cache=_CACHE)
def _forearm2hand():
    return _array9(_forearm2hand9())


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


# -- the joint limits ----------------------------------------------------------------------
@njit(cache=_CACHE, inline="always")
def _back_margin2(q0, q1):
    """arm.humerus_back_margin of shoulder flexion q0 and abduction q1 (>= 0: the upper arm
    not too far back)."""
    c1 = math.cos(q1)
    return math.sin(q0) * c1 + HUMERUS_BACK_TILT * math.cos(q0) * c1 + HUMERUS_BACK_LIMIT


@njit(cache=_CACHE)
def _back_margin(q):
    """arm.humerus_back_margin for one posture."""
    return _back_margin2(q[0], q[1])


@njit(cache=_CACHE, inline="always")
def _inside3(q0, q1, q2, q, lower, upper, mask):
    """``_inside`` of the posture with shoulder angles (q0, q1, q2) and q's others."""
    shoulder = (q0, q1, q2)
    for j in range(3):
        if mask[j] and (shoulder[j] < lower[j] - _LIMIT_TOL
                        or shoulder[j] > upper[j] + _LIMIT_TOL):
            return False
    for j in range(3, 7):
        if mask[j] and (q[j] < lower[j] - _LIMIT_TOL or q[j] > upper[j] + _LIMIT_TOL):
            return False
    if mask[0] and _back_margin2(q0, q1) < -_LIMIT_TOL:  # the upper arm too far back
        return False
    return True


@njit(cache=_CACHE)
def _inside(q, lower, upper, mask):
    return _inside3(q[0], q[1], q[2], q, lower, upper, mask)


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
    # The second branch is the chart of the arm raised out to the side above the
    # horizontal only (arm.shoulder_chart_ok): flexion within +-45 deg there.
    a0 = _wrap(q[0] + math.pi)
    if abs(a0) > SECOND_BRANCH_FLEXION:
        return False
    a1, a2 = _wrap(math.pi - q[1]), _wrap(q[2] + math.pi)
    if _inside3(a0, a1, a2, q, lower, upper, mask):
        q[0], q[1], q[2] = a0, a1, a2
        return True
    return False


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


# -- the chain's Jacobian (for stage 4) ----------------------------------------------------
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
