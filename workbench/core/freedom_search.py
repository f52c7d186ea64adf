"""The search for the most natural posture within a grasp's freedom, compiled.

The admissible grasp frames ``R(theta)``, ``p(theta)`` with the fingers' curl
(``_grasp_frame``, ``_hand_grasp``); the exact posture that holds one with the elbow at a
swivel offset (``_posture``, on the swivel family of ``swivel``); the naturalness cost ``J``
and its weights (``_residuals``); and the damped Gauss-Newton over the free parameters and
the swivel (``_optimise``), from the paper's start (``_start``) or the best of a sweep over
the freedom (``_sweep``). The model and the cost are written out in ``freedom``'s
docstring; ``freedom`` runs this search for each target. Right-arm shoulder frame, metres and
radians.
"""

from __future__ import annotations

import math

import numpy as np

from workbench.core import swivel
from workbench.core.arm import ArmKernel
from workbench.core.arm_kernels import (
    _CACHE,
    _array9,
    _inside_either,
    _mm,
    _mmt,
    _mv,
    _rot_x,
    _rot_x9,
    _rot_z,
    _rot_z9,
    _times9,
    _wrap,
    njit,
)
from workbench.core.hand_freedom import (
    AROUND,
    BOUNDED,
    FIXED,
    FLEX,
    N_PARAMS,
    PERIODIC,
    SLIDE,
    SPIN,
    TILT_Y,
    TILT_Z,
    FreedomTarget,
)
from workbench.core.swivel import _ALL_MASK, _estimate, _family, _hand_family, _wrist_of

__all__ = ["AMBIGUOUS_COST", "LIMIT_PENALTY", "LIMIT_ZONE", "SCALE_SWIVEL", "SCALE_WRIST"]

# The paper's preference as a cost (docs/posture-engine.md): ENGINEERING CHOICES that encode
# its ordering (the wrist does the work from the functional position, the elbow swivel only
# where the wrist needs it, away from the limits), not measured values.
SCALE_SWIVEL = math.radians(15.0)
#: Forearm rotation, wrist flexion, wrist deviation.
SCALE_WRIST = np.radians([45.0, 30.0, 10.0])
SCALE_WRIST.setflags(write=False)
#: The last fraction of a joint's range where the penalty rises, and the penalty at the limit
#: (in squared scales: 9 = 45 deg of swivel).
LIMIT_ZONE = 0.15
LIMIT_PENALTY = 9.0
#: Weights of using the whole tilt cone and the whole slide: a push at the edge of its cone
#: costs as much as 45 deg of forearm rotation; a hand at the end of a handle a quarter of that.
TILT_WEIGHT = 1.0
SLIDE_WEIGHT = 0.5
#: The weight of turning the hand away from the functional hand's frame (per radian squared:
#: a half turn costs 0.1, a tie-break, not a preference).
TURN_WEIGHT = 0.01
#: The weight of curling or straightening the fingers from the grasp mode's modelled
#: posture: 45 deg of it costs as much as 45 deg of forearm rotation (1 squared scale).
FLEX_SCALE = math.radians(45.0)
#: Two postures whose costs differ by less than this are "about as natural": a small move of
#: the target may switch between them, and the solution says so.
AMBIGUOUS_COST = 0.25


# ---------------------------------------------------------------------------------------
# Compiled: the admissible grasp frames, the cost, the search
# ---------------------------------------------------------------------------------------
@njit(cache=_CACHE, inline="always")
def _target_at(targets, i):
    """Row ``i`` of ``targets`` (views of its arrays, no copy)."""
    return FreedomTarget(position=targets.position[i], nominal=targets.nominal[i],
                         slots=targets.slots[i], cone=targets.cone[i], slide=targets.slide[i],
                         flip=targets.flip[i], slide_axis=targets.slide_axis[i],
                         flex_pivot=targets.flex_pivot[i])


@njit(cache=_CACHE, inline="always")
def _rodrigues9(ax, ay, az, angle):
    """Rotation by ``angle`` about the unit axis (ax, ay, az), a row-major 9-tuple."""
    c, s = math.cos(angle), math.sin(angle)
    t = 1.0 - c
    return (c + ax * ax * t, ax * ay * t - az * s, ax * az * t + ay * s,
            ay * ax * t + az * s, c + ay * ay * t, ay * az * t - ax * s,
            az * ax * t - ay * s, az * ay * t + ax * s, c + az * az * t)


@njit(cache=_CACHE)
def _rodrigues(ax, ay, az, angle):
    """Rotation by ``angle`` about the unit axis (ax, ay, az)."""
    return _array9(_rodrigues9(ax, ay, az, angle))


@njit(cache=_CACHE)
def _flipped(nominal, flip):
    """N, N Rz(pi) (flip 1: x and y reversed) or N Rx(pi) (flip 2: y and z reversed)."""
    r = nominal.copy()
    if flip != 0:
        a, b = (0, 1) if flip == 1 else (1, 2)
        for i in range(3):
            r[i, a] = -r[i, a]
            r[i, b] = -r[i, b]
    return r


@njit(cache=_CACHE, inline="always")
def _grasp_frame(target, theta, flip, pos_out):
    """R(theta) (returned) and p(theta) (into pos_out) of ``freedom``'s docstring, the grasp
    taken the way round ``flip`` (0, or the target's flip code)."""
    position, slide_axis = target.position, target.slide_axis
    r = _flipped(target.nominal, flip)
    if theta[AROUND] != 0.0:
        _times9(r, _rot_z9(theta[AROUND]))
    tilt = math.hypot(theta[TILT_Y], theta[TILT_Z])
    if tilt > 1e-12:
        _times9(r, _rodrigues9(0.0, theta[TILT_Y] / tilt, theta[TILT_Z] / tilt, tilt))
    if theta[SPIN] != 0.0:
        _times9(r, _rot_x9(theta[SPIN]))
    for i in range(3):
        pos_out[i] = position[i] + theta[SLIDE] * slide_axis[i]
    return r


@njit(cache=_CACHE, inline="always")
def _hand_grasp(arm, target, theta):
    """The arm's hand-to-grasp rotation and offset with the fingers curled by theta[FLEX]
    more than the grasp mode's posture: turned about the hand's radial (x) axis through the
    knuckle ``target.flex_pivot``."""
    if theta[FLEX] == 0.0:
        return arm.hand2grasp_rotation, arm.hand2grasp_offset
    rx = _rot_x(theta[FLEX])
    pivot = target.flex_pivot
    return _mm(rx, arm.hand2grasp_rotation), _mv(rx, arm.hand2grasp_offset - pivot) + pivot


@njit(cache=_CACHE)
def _hand_arm(arm, target, theta):
    """``arm`` holding the grasp with its fingers as ``theta`` curls them (``_hand_grasp``),
    for the kernels that take a whole arm."""
    rot, t = _hand_grasp(arm, target, theta)
    return ArmKernel(upper_arm_m=arm.upper_arm_m, forearm_m=arm.forearm_m, lower=arm.lower,
                     upper=arm.upper, functional_wrist=arm.functional_wrist,
                     hand2grasp_rotation=rot, hand2grasp_offset=t)


@njit(cache=_CACHE)
def _barrier(q, lo, hi):
    """sqrt of the limit penalty: 0 outside the zone, sqrt(LIMIT_PENALTY) at the limit, and
    steeply more beyond it (to lead a start outside the limits back in)."""
    zone = LIMIT_ZONE * (hi - lo)
    gap = min(q - lo, hi - q)
    if gap >= zone:
        return 0.0
    root = math.sqrt(LIMIT_PENALTY)
    if gap >= 0.0:
        return root * (zone - gap) / zone
    return root * (1.0 + 10.0 * (-gap) / zone)


_N_RESIDUALS = 16


@njit(cache=_CACHE)
def _frame_family(arm, target, theta, flip):
    """The swivel family of the postures holding grasp frame R(theta) at p(theta): (reachable,
    the estimate's swivel, the ``swivel.SwivelFamily``)."""
    pos = np.empty(3)
    rot = _grasp_frame(target, theta, flip, pos)
    hr, ht = _hand_grasp(arm, target, theta)
    hand_rot = _mmt(rot, hr)
    wrist = _wrist_of(pos, hand_rot, ht)
    q_est = np.empty(7)
    elbow_est = _estimate(wrist, arm.upper_arm_m, arm.functional_wrist, q_est)
    g_fore = (0.0, 0.0, -arm.forearm_m)
    ok, q3, _, phi_ref, ca, cb, cc = _family(arm, wrist, g_fore, q_est[3], elbow_est)
    return ok, phi_ref, _hand_family(q3, ca, cb, cc, hand_rot)


@njit(cache=_CACHE, inline="always")
def _on_family(arm, family, ok, delta, q_out):
    """The posture of a frame's swivel family (``ok``: reachable) with the elbow ``delta``
    from the estimate's swivel, into q_out: whether it is inside the limits."""
    swivel._angles_at(family, delta, q_out)
    return ok and _inside_either(q_out, arm.lower, arm.upper, _ALL_MASK)


@njit(cache=_CACHE)
def _posture(arm, target, theta, delta, flip, q_out):
    """The exact posture holding grasp frame R(theta) at p(theta) with the elbow ``delta``
    from the estimate's swivel: (reachable, inside the limits, the estimate's swivel)."""
    ok, phi_ref, family = _frame_family(arm, target, theta, flip)
    return ok, _on_family(arm, family, ok, delta, q_out), phi_ref


@njit(cache=_CACHE, inline="always")
def _residuals(arm, target, q, delta, theta, theta_ref, r):
    """The cost's residuals of posture q (swivel offset ``delta``, grasp parameters
    ``theta``) into r; returns the cost, their sum of squares (``freedom``'s docstring)."""
    functional, lower, upper = arm.functional_wrist, arm.lower, arm.upper
    cone, slide = target.cone, target.slide
    r[0] = delta / SCALE_SWIVEL
    for j in range(3):
        r[1 + j] = (q[4 + j] - functional[j]) / SCALE_WRIST[j]
    for j in range(7):
        r[4 + j] = _barrier(q[j], lower[j], upper[j])
    r[11] = math.sqrt(TILT_WEIGHT) * math.hypot(theta[TILT_Y], theta[TILT_Z]) / cone \
        if cone > 0.0 else 0.0
    r[12] = math.sqrt(SLIDE_WEIGHT) * theta[SLIDE] / slide if slide > 0.0 else 0.0
    # The paper's "turned as little as needed": a faint pull towards the functional hand's
    # own frame (theta_ref), which also makes the choice unique where the rest is flat.
    r[13] = math.sqrt(TURN_WEIGHT) * _wrap(theta[AROUND] - theta_ref[AROUND])
    r[14] = math.sqrt(TURN_WEIGHT) * _wrap(theta[SPIN] - theta_ref[SPIN])
    r[15] = theta[FLEX] / FLEX_SCALE
    total = 0.0
    for i in range(_N_RESIDUALS):
        total += r[i] * r[i]
    return total


@njit(cache=_CACHE)
def _project(x, free, slots, cone, n_free):
    """Keep the search variables admissible: periodic wrapped, bounded clipped, the tilt in
    its cone (x holds the free slots in order, then the swivel offset)."""
    ty_at, tz_at = -1, -1
    for k in range(n_free):
        s = free[k]
        kind = slots[s, 0]
        if kind == PERIODIC:
            x[k] = _wrap(x[k])
        elif s == TILT_Y:
            ty_at = k
        elif s == TILT_Z:
            tz_at = k
        else:
            x[k] = min(max(x[k], slots[s, 1]), slots[s, 2])
    if ty_at >= 0 and tz_at >= 0:
        t = math.hypot(x[ty_at], x[tz_at])
        if t > cone:
            x[ty_at] *= cone / t
            x[tz_at] *= cone / t
    x[n_free] = _wrap(x[n_free])


@njit(cache=_CACHE)
def _unpack(x, free, n_free, theta0, theta):
    for s in range(N_PARAMS):
        theta[s] = theta0[s]
    for k in range(n_free):
        theta[free[k]] = x[k]
    return x[n_free]


@njit(cache=_CACHE)
def _solve_small(a, b, n):
    """Solve a (n, n) x = b by Gaussian elimination with partial pivoting (n <= 6)."""
    m = a[:n, :n].copy()
    v = b[:n].copy()
    for c in range(n):
        p = c
        for r in range(c + 1, n):
            if abs(m[r, c]) > abs(m[p, c]):
                p = r
        if abs(m[p, c]) < 1e-300:
            return v * 0.0
        if p != c:
            for k in range(n):
                m[c, k], m[p, k] = m[p, k], m[c, k]
            v[c], v[p] = v[p], v[c]
        for r in range(c + 1, n):
            f = m[r, c] / m[c, c]
            for k in range(c, n):
                m[r, k] -= f * m[c, k]
            v[r] -= f * v[c]
    out = np.empty(n)
    for c in range(n - 1, -1, -1):
        acc = v[c]
        for k in range(c + 1, n):
            acc -= m[c, k] * out[k]
        out[c] = acc / m[c, c]
    return out


@njit(cache=_CACHE)
def _hold_bounds(x, dx, free, n_free, slots, cone, a, g):
    """Active set of a bounded search: a variable at its bound whose step points out is held
    there (its row and column of the damped system made the identity, its gradient 0), so
    the step goes on in the others instead of being clipped to nothing. Returns whether any
    was held (the caller solves again). The tilt's rim is handled by ``_slide_on_rim``."""
    held = False
    for k in range(n_free):
        s = free[k]
        if slots[s, 0] != BOUNDED or s == TILT_Y or s == TILT_Z:
            continue
        lo, hi = slots[s, 1], slots[s, 2]
        eps = 1e-9 * (1.0 + abs(hi - lo))
        if (x[k] <= lo + eps and dx[k] < 0.0) or (x[k] >= hi - eps and dx[k] > 0.0):
            for j in range(a.shape[0]):
                a[k, j] = 0.0
                a[j, k] = 0.0
            a[k, k] = 1.0
            g[k] = 0.0
            held = True
    return held


@njit(cache=_CACHE)
def _slide_on_rim(x, dx, free, n_free, cone):
    """With the tilt on its cone's rim, the step's outward part is dropped: it moves round
    the rim."""
    ty, tz = -1, -1
    for k in range(n_free):
        if free[k] == TILT_Y:
            ty = k
        elif free[k] == TILT_Z:
            tz = k
    if ty < 0 or tz < 0 or cone <= 0.0:
        return
    t = math.hypot(x[ty], x[tz])
    if t < cone * (1.0 - 1e-9):
        return
    uy, uz = x[ty] / t, x[tz] / t
    out = dx[ty] * uy + dx[tz] * uz
    if out > 0.0:
        dx[ty] -= out * uy
        dx[tz] -= out * uz


_MAX_ITER = 40
#: After a step that gains, it is taken again, doubled each time, up to this many times
#: while it keeps gaining: a long, flat valley (the hand's place round a knob against the
#: forearm's rotation) is crossed in a few iterations instead of crawled.
_EXTRAPOLATE = 4
#: The search stops when a step gains less than this fraction of the cost (plus one).
_CONVERGED = 1e-9
_STEP = 1e-5


@njit(cache=_CACHE)
def _optimise(arm, target, theta0, theta_ref, delta0, flip, free, n_free, theta_out, q_out):
    """Levenberg-Marquardt over the free slots (``free[:n_free]``) and the swivel offset from
    a start (theta0, delta0); returns (cost, inside the limits, the estimate's swivel, the
    swivel offset) of the best posture, written to theta_out and q_out. A start inside the
    limits never leaves them."""
    slots, cone = target.slots, target.cone
    nv = n_free + 1
    x = np.empty(nv)
    for k in range(n_free):
        x[k] = theta0[free[k]]
    x[n_free] = delta0
    _project(x, free, slots, cone, n_free)
    theta = np.empty(N_PARAMS)
    q = np.empty(7)
    r = np.empty(_N_RESIDUALS)
    delta = _unpack(x, free, n_free, theta0, theta)
    ok, phi, family = _frame_family(arm, target, theta, flip)  # the current frame's
    inside = _on_family(arm, family, ok, delta, q)
    cost = _residuals(arm, target, q, delta, theta, theta_ref, r) if ok else 1e300
    jac = np.empty((_N_RESIDUALS, nv))
    rk = np.empty(_N_RESIDUALS)
    xk = np.empty(nv)
    qk = np.empty(7)
    thk = np.empty(N_PARAMS)
    lam = 1e-3
    for _ in range(_MAX_ITER):
        if not ok:
            break
        for k in range(nv):
            for i in range(nv):
                xk[i] = x[i]
            xk[k] += _STEP
            dk = _unpack(xk, free, n_free, theta0, thk)
            if k == n_free:  # the swivel offset alone: the same frame, the same family
                okk = True
                _on_family(arm, family, ok, dk, qk)
            else:
                okk, _, _ = _posture(arm, target, thk, dk, flip, qk)
            if not okk:
                xk[k] -= 2.0 * _STEP
                dk = _unpack(xk, free, n_free, theta0, thk)
                _posture(arm, target, thk, dk, flip, qk)
                _residuals(arm, target, qk, dk, thk, theta_ref, rk)
                for i in range(_N_RESIDUALS):
                    jac[i, k] = (r[i] - rk[i]) / _STEP
            else:
                _residuals(arm, target, qk, dk, thk, theta_ref, rk)
                for i in range(_N_RESIDUALS):
                    jac[i, k] = (rk[i] - r[i]) / _STEP
        jtj = jac.T @ jac
        g = jac.T @ r
        improved = False
        for _attempt in range(8):
            a = jtj.copy()
            for k in range(nv):
                a[k, k] += lam * (jtj[k, k] + 1e-6)
            dx = _solve_small(a, -g, nv)
            if _hold_bounds(x, dx, free, n_free, slots, cone, a, g):
                dx = _solve_small(a, -g, nv)
                _slide_on_rim(x, dx, free, n_free, cone)
            for k in range(nv):
                xk[k] = x[k] + dx[k]
            _project(xk, free, slots, cone, n_free)
            dk = _unpack(xk, free, n_free, theta0, thk)
            okk, phik, family_k = _frame_family(arm, target, thk, flip)
            ink = _on_family(arm, family_k, okk, dk, qk)
            if okk and (ink or not inside):
                ck = _residuals(arm, target, qk, dk, thk, theta_ref, rk)
                if ck < cost:
                    before = cost
                    for ext in range(_EXTRAPOLATE + 1):
                        if ext > 0:  # the step again, doubled, while it gains: a valley
                            for k in range(nv):
                                xk[k] = x[k] + dx[k] * 2.0 ** (ext - 1)
                            _project(xk, free, slots, cone, n_free)
                            dk = _unpack(xk, free, n_free, theta0, thk)
                            okk, phik, family_k = _frame_family(arm, target, thk, flip)
                            ink = _on_family(arm, family_k, okk, dk, qk)
                            if not (okk and (ink or not inside)):
                                break
                            ck = _residuals(arm, target, qk, dk, thk, theta_ref, rk)
                            if ck >= cost:
                                break
                        for k in range(nv):
                            x[k] = xk[k]
                        for i in range(_N_RESIDUALS):
                            r[i] = rk[i]
                        q[:] = qk
                        theta[:] = thk
                        delta = dk
                        family = family_k
                        cost, inside, phi = ck, ink, phik
                    lam = max(lam / 3.0, 1e-9)
                    improved = before - cost > _CONVERGED * (1.0 + cost)
                    break
            lam *= 4.0
        if not improved:
            break
    theta_out[:] = theta
    q_out[:] = q
    return cost, inside and ok, phi, delta


@njit(cache=_CACHE)
def _start(target, flip, g_f, theta):
    """The paper's start: the grasp frame of the functional wrist, ``g_f``, projected onto
    the admissible set in the order R = N Rz(around) Rcone(tilt) Rx(spin) (for a pinch, the
    paper's x'': the functional x-axis projected onto the plane across the knob)."""
    slots, cone = target.slots, target.cone
    n = _flipped(target.nominal, flip)
    m = np.empty((3, 3))
    for i in range(3):
        for j in range(3):
            m[i, j] = n[0, i] * g_f[0, j] + n[1, i] * g_f[1, j] + n[2, i] * g_f[2, j]
    for s in range(N_PARAMS):
        theta[s] = 0.0
    if slots[AROUND, 0] != FIXED:
        a = math.atan2(m[1, 0], m[0, 0])
        if slots[AROUND, 0] == BOUNDED:
            a = min(max(a, slots[AROUND, 1]), slots[AROUND, 2])
        theta[AROUND] = a
        m = _mm(_rot_z(-a), m)
    if cone > 0.0:
        b, c = m[1, 0], m[2, 0]
        s = math.hypot(b, c)
        if s > 1e-12:
            ang = min(math.atan2(s, m[0, 0]), cone)
            theta[TILT_Y] = ang * (-c) / s
            theta[TILT_Z] = ang * b / s
            m = _mm(_rodrigues(0.0, -c / s, b / s, -ang), m)
    if slots[SPIN, 0] != FIXED:
        sp = math.atan2(m[2, 1], m[1, 1])
        if slots[SPIN, 0] == BOUNDED:
            sp = min(max(sp, slots[SPIN, 1]), slots[SPIN, 2])
        theta[SPIN] = sp


@njit(cache=_CACHE)
def _grid(kind, lo, hi, periodic_steps, bounded_steps, out):
    """Values of one slot for the sweep: 0 alone if fixed (or if one bounded step)."""
    if kind == FIXED or (kind == BOUNDED and bounded_steps == 1):
        out[0] = 0.0
        return 1
    if kind == PERIODIC:
        for k in range(periodic_steps):
            out[k] = -math.pi + 2.0 * math.pi * k / periodic_steps
        return periodic_steps
    for k in range(bounded_steps):
        out[k] = lo + (hi - lo) * k / (bounded_steps - 1)
    return bounded_steps


@njit(cache=_CACHE)
def _frame_best(arm, target, theta, theta_ref, flip):
    """The most natural in-limit swivel of one grasp frame among the estimate's, the nearest
    in-limit one to it and every 30 deg round: (cost, swivel offset); cost 1e301 if none."""
    ok, _, family = _frame_family(arm, target, theta, flip)
    if not ok:
        return 1e301, 0.0
    lower, upper = arm.lower, arm.upper
    q = np.empty(7)
    r = np.empty(_N_RESIDUALS)
    best, best_d = 1e301, 0.0
    d_near, feasible = swivel._nearest_feasible(family, arm, _ALL_MASK, q)
    if feasible:
        best = _residuals(arm, target, q, d_near, theta, theta_ref, r)
        best_d = d_near
    for k in range(12):
        d = -math.pi + k * math.pi / 6.0
        swivel._angles_at(family, d, q)
        if not _inside_either(q, lower, upper, _ALL_MASK):
            continue
        c = _residuals(arm, target, q, d, theta, theta_ref, r)
        if c < best:
            best, best_d = c, d
    return best, best_d


@njit(cache=_CACHE)
def _sweep(arm, target, flip, theta_ref, fine, theta_out):
    """The most natural in-limit posture on a grid over the freedom (the elbow at the
    nearest in-limit swivel of each grasp frame): (cost, found, swivel offset), its slots in
    theta_out. ``fine``: every 15 deg, the cone's rim and the handle's ends too; else every
    30 deg about the free axes only (a start for the search)."""
    slots, cone = target.slots, target.cone
    arounds, spins, slides = np.empty(24), np.empty(24), np.empty(5)
    na = _grid(slots[AROUND, 0], slots[AROUND, 1], slots[AROUND, 2], 12 if fine else 6,
               5 if fine else 1, arounds)
    ns = _grid(slots[SPIN, 0], slots[SPIN, 1], slots[SPIN, 2], 24 if fine else 12,
               5 if fine else 3, spins)
    nl = _grid(slots[SLIDE, 0], slots[SLIDE, 1], slots[SLIDE, 2], 1, 3, slides) if fine else 1
    flexes = np.empty(3)
    nf = _grid(slots[FLEX, 0], slots[FLEX, 1], slots[FLEX, 2], 1, 3, flexes)
    if not fine:
        slides[0] = 0.0
    n_tilt = 7 if cone > 0.0 and fine else 1
    th = np.zeros(N_PARAMS)
    best, found, best_d = 1e301, False, 0.0
    for ia in range(na):
        for it in range(n_tilt):
            for isp in range(ns):
                for il in range(nl * nf):
                    th[AROUND], th[SPIN] = arounds[ia], spins[isp]
                    th[SLIDE], th[FLEX] = slides[il // nf], flexes[il % nf]
                    if it == 0:
                        th[TILT_Y], th[TILT_Z] = 0.0, 0.0
                    else:
                        ang = 2.0 * math.pi * (it - 1) / 6.0
                        th[TILT_Y], th[TILT_Z] = cone * math.cos(ang), cone * math.sin(ang)
                    c, d = _frame_best(arm, target, th, theta_ref, flip)
                    if c < best:
                        best, found, best_d = c, True, d
                        theta_out[:] = th
    return best, found, best_d
