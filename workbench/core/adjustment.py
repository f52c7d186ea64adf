"""Stage 4 of the posture engine, compiled: the final adjustment (Eqs. 3-4), and the task
errors it and every solve's convergence test measure.

``final_adjustment`` iterates ``e = J(q) qdot`` with the minimum-norm ``qdot`` inside the
joint limits (``_min_norm_step``, Eq. 4) on the rows of the task's error and Jacobian that
the kind of target fixes (``_task_error``: 3 to 6); ``task_errors_batch`` is the position
and orientation error of many postures, each for its target. ``posture.final_adjustment``
calls it. Right-arm shoulder frame, metres and radians throughout.
"""

from __future__ import annotations

import math

import numpy as np

from workbench.core.arm_kernels import _CACHE, _back_margin, _chain, _cross, _dot, _mmt, _unit, njit

__all__ = ["final_adjustment", "task_errors_batch"]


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


# -- stage 4: the final adjustment (Eqs. 3-4), compiled ------------------------------------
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
