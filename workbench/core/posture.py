"""The seed paper's inverse kinematics (Kondo, "Inverse Kinematics of a Human Arm").

The paper's four stages are kept as the model of a *natural* posture, each made exact where
the paper is vague (``docs/posture-engine.md`` says where and why):

1. **Sensorimotor estimate** (Eqs. 1-2): the wrist's spherical coordinates about the shoulder
   give the upper-arm and forearm elevation and yaw (Soechting and Flanders), hence the arm's
   four joints and its elbow swivel ``phi``; the wrist starts in the functional position.
2. **Humeral rotation check**: the elbow is put on the exact swivel circle of the target's
   wrist at the estimate's swivel; where xi (or another arm joint: pitfall 4) is outside its
   limits, the swivel moves to the nearest ``phi`` where the arm joints are inside, the wrist
   unmoved. Every arm and wrist joint is an ``asin`` or ``atan2`` of ``a cos(phi) + b sin(phi)
   + c`` terms along the circle, so the limits become arcs of ``phi`` computed in closed form.
3. **Wrist**: from the functional position the hand is turned to align the grasp frame's
   x-axis with the primitive's orientation vector; the elbow swivel is invoked only when the
   wrist's limits demand it (the nearest ``phi`` where all seven joints are inside). Where the
   task leaves a spin free (cylindrical grip, pad-to-pad prehension), the spin is chosen as
   the paper's preference makes it: wrist near the functional position, abduction least used,
   the elbow moved least.
4. **Final adjustment** (Eqs. 3-4): ``e = J(q) qdot`` solved for the minimum-norm ``qdot``
   inside the joint limits, iterated to 0.1 mm / 0.1 deg, for what no closed form covers
   (a position-only target whose wrist must leave the functional position, targets out of
   reach or outside the limits: the best posture within the limits and its shortfall).

Everything runs in the right arm's shoulder frame, metres and radians; a left arm is solved on
its mirror image. ``solve_many`` vectorises stages 1-3 over many targets.

What the engine is asked is ``targets``'s, what it answers ``solutions``'s, the frames of
postures ``_posture_frames``'s, and the other postures of a solved target (for a clear one)
``candidates``'s; the compiled kernels are ``swivel``'s and ``freedom``'s.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from workbench.core import freedom as _freedom
from workbench.core import swivel
from workbench.core._posture_frames import _check, _flexed_hand2grasp, _forward_points, _swivel_deg
from workbench.core.arm import JOINT_NAMES, Arm
from workbench.core.candidates import Candidates, candidate_postures, solution_at, swivel_postures
from workbench.core.freedom import Freedom
from workbench.core.kinematics import (
    FOREARM2HAND,
    _forward_right,
    mirror_poses,
    mirror_rotation,
    wrist_rotation,
)
from workbench.core.solutions import (
    AT_LIMIT_TOL_RAD,
    STAGE_NAMES,
    Solution,
    SolutionBatch,
    StagePosture,
)
from workbench.core.swivel_steps import swivel_steps
from workbench.core.targets import (
    _AXIS,
    _GRASP,
    _KINDS,
    _POSE,
    _POSITION,
    MAX_TARGET_DISTANCE_M,
    Target,
    _as_arrays,
    _TargetArrays,
)
from workbench.core.transforms import MIRROR_X, rotation_angle

__all__ = [
    "MAX_TARGET_DISTANCE_M",
    "ORIENTATION_TOL_DEG",
    "POSITION_TOL_M",
    "STAGE_NAMES",
    "Candidates",
    "Freedom",
    "Solution",
    "SolutionBatch",
    "StagePosture",
    "Target",
    "candidate_postures",
    "final_adjustment",
    "sensorimotor_estimate",
    "solution_at",
    "solve",
    "solve_many",
    "stage_errors",
    "swivel_postures",
    "warm_up",
]

#: The paper's convergence criterion (section 3.4 as the project brief states it).
POSITION_TOL_M = 1e-4
ORIENTATION_TOL_DEG = 0.1


# ---------------------------------------------------------------------------------------
# Stage 1: the sensorimotor estimate (Eqs. 1 and 2)
# ---------------------------------------------------------------------------------------
def spherical_coordinates(point_m: np.ndarray):
    """Eq. 1 with atan2 (pitfall 2): ``R`` (cm), azimuth ``chi`` and elevation ``psi`` (deg)."""
    x, y, z = point_m[..., 0], point_m[..., 1], point_m[..., 2]
    r_cm = 100.0 * np.sqrt(x * x + y * y + z * z)
    chi = np.degrees(np.arctan2(x, y))
    psi = np.degrees(np.arctan2(z, np.sqrt(x * x + y * y)))
    return r_cm, chi, psi


def sensorimotor_estimate(wrist_m: np.ndarray):
    """Eq. 2 (Soechting and Flanders): upper-arm and forearm unit directions for a wrist.

    The numpy reference of the compiled ``swivel._estimate`` (stage 1 of every solve);
    both read ``swivel.EQ2_COEFFICIENTS``, and ``tests/core/test_kinematics.py`` pins
    them equal on random wrists.

    Parameters
    ----------
    wrist_m : (..., 3) float
        Wrist centre in the right-arm shoulder frame, metres.

    Returns
    -------
    upper_dir, fore_dir : (..., 3) float
        Shoulder-to-elbow and elbow-to-wrist unit vectors (conventions of docs/kinematics.md).
    angles_deg : (..., 4) float
        ``theta, beta, eta, alpha`` in degrees.
    """
    r, chi, psi = spherical_coordinates(wrist_m)
    c = swivel.EQ2_COEFFICIENTS
    theta, beta, eta, alpha = (c[k, 0] + c[k, 1] * r + c[k, 2] * chi + c[k, 3] * psi
                               for k in range(4))
    th, be, et, al = (np.radians(v) for v in (theta, beta, eta, alpha))
    upper_dir = np.stack([np.sin(th) * np.sin(et), np.sin(th) * np.cos(et), -np.cos(th)], -1)
    fore_dir = np.stack([np.sin(be) * np.sin(al), np.sin(be) * np.cos(al), np.cos(be)], -1)
    return upper_dir, fore_dir, np.stack([theta, beta, eta, alpha], -1)


# ---------------------------------------------------------------------------------------
# Stages 1-3: the closed-form kernels (workbench.core.swivel), per kind of target
# ---------------------------------------------------------------------------------------
def _stage_buffers(n: int):
    return np.empty((3, n, 7)), np.empty((3, n)), np.zeros(n, dtype=bool)


def _solve_poses(arm: Arm, positions: np.ndarray, rotations: np.ndarray):
    stage_q, stage_sw, feasible = _stage_buffers(len(positions))
    swivel.solve_pose_batch(arm.kernel, positions, rotations, stage_q, stage_sw, feasible)
    return stage_q, stage_sw, feasible


def _solve_free(arm: Arm, t: _TargetArrays, idx: np.ndarray):
    """Axis, perpendicular and grasp targets: the most natural posture the hand's freedom
    allows (``workbench.core.freedom``); an axis target is a grasp whose spin is free, a
    perpendicular one a grasp free to turn about the rod and to spin."""
    kernel = arm.kernel
    m = len(idx)
    g_fore = FOREARM2HAND @ wrist_rotation(kernel.functional_wrist) @ kernel.hand2grasp_offset
    g_fore[2] -= kernel.forearm_m
    stage_q, stage_sw, feasible = _stage_buffers(m)
    flipped = np.zeros(m, dtype=np.int64)
    theta = np.zeros((m, _freedom.N_PARAMS))
    cost, alt_cost = np.empty(m), np.empty(m)
    targets = t.freedom_targets(idx)
    _freedom.solve_free_batch(kernel, g_fore, targets, stage_q, stage_sw, feasible, flipped,
                              theta, cost, alt_cost)
    rot, pos = np.empty((m, 3, 3)), np.empty((m, 3))
    _freedom.grasp_frames_batch(targets, flipped, theta, rot, pos)
    return (stage_q, stage_sw, feasible), (flipped, theta, cost, alt_cost, rot, pos)


def _wrist_candidates(arm: Arm) -> np.ndarray:
    """Fixed wrist postures to try when the functional one cannot reach, nearest first (by
    the same preference that chooses a free spin: abduction least, the forearm most)."""
    grid = np.array(np.meshgrid(np.radians([0, 25, -25, 50, -50, 80, -80]),
                                np.radians([-20, 0, -40, 20, 45, -65, 70]),
                                np.radians([-10, 5, -25]), indexing="ij")).reshape(3, -1).T
    grid = np.clip(grid, arm.lower[4:], arm.upper[4:])
    cost = np.sum(((grid - arm.functional_wrist) / _freedom.SCALE_WRIST) ** 2, -1)
    return grid[np.argsort(cost, kind="stable")[1:]]


def _solve_positions(arm: Arm, positions: np.ndarray):
    """Position-only targets: the wrist stays functional (paper, section 3.3: no orientation
    vector) and the elbow swivel family of the grasp point is searched in closed form; where
    no swivel works, the fixed wrist nearest the functional one that lets one work."""
    kernel = arm.kernel
    wrists = np.ascontiguousarray(np.vstack([kernel.functional_wrist, _wrist_candidates(arm)]))
    g_fores = np.einsum("ij,kjl,l->ki", FOREARM2HAND, wrist_rotation(wrists),
                        kernel.hand2grasp_offset)
    g_fores[:, 2] -= kernel.forearm_m
    stage_q, stage_sw, feasible = _stage_buffers(len(positions))
    swivel.solve_position_batch(
        kernel, swivel.FixedWrists(angles=wrists, grasp_from_elbow=np.ascontiguousarray(g_fores)),
        positions, stage_q, stage_sw, feasible)
    return stage_q, stage_sw, feasible


# ---------------------------------------------------------------------------------------
# Stage 4: the final adjustment (Eqs. 3-4)
# ---------------------------------------------------------------------------------------
def _errors(frames, target: Target):
    """Position error (m) and orientation error (deg) of a posture for a target."""
    pos_err = float(np.linalg.norm(target.position - frames.grasp[..., :3, 3]))
    rot = frames.grasp[..., :3, :3]
    x = rot[..., :, 0]
    if target.rotation is not None:
        ori = float(np.degrees(rotation_angle(rot, target.rotation)))
    elif target.axis is not None:
        ori = float(np.degrees(np.arctan2(np.linalg.norm(np.cross(x, target.axis)),
                                          x @ target.axis)))
    elif target.perpendicular_to is not None:
        ori = float(np.degrees(np.arcsin(min(1.0, abs(float(x @ target.perpendicular_to))))))
    else:
        ori = 0.0
    return pos_err, ori


def final_adjustment(arm: Arm, q0, target: Target, max_iter: int = 100,
                     max_step_rad: float = 0.25):
    """Stage 4 (Eqs. 3-4) in the right-arm frame: iterate ``e = J(q) qdot`` with the
    minimum-norm ``qdot`` inside the joint limits (``qdot = qdot0 + N r``: the pseudo-inverse
    solution, and where a bound binds that joint held and the rest re-solved) until the grasp
    frame is within 0.1 mm / 0.1 deg (tightened tenfold for margin).

    For a full-pose target the paper's two passes are kept: position and x-axis first, then
    the full orientation. The 5-coordinate task uses the two rows of the angular Jacobian
    perpendicular to the x-axis, the 4-coordinate task one row. Returns
    ``(q, iterations, converged)``; where the iteration stalls (a target out of reach or
    beyond the limits) ``q`` is the closest posture it found. Compiled
    (:func:`workbench.core.swivel.final_adjustment`).
    """
    kind = _KINDS.index(target.kind)
    rotation = target.rotation if target.rotation is not None else np.eye(3)
    vector = target.axis if target.axis is not None else (
        target.perpendicular_to if target.perpendicular_to is not None else np.zeros(3))
    q = np.empty(7)
    it = swivel.final_adjustment(arm.kernel, kind,
                                 np.ascontiguousarray(target.position, dtype=float),
                                 np.ascontiguousarray(rotation, dtype=float),
                                 np.ascontiguousarray(vector, dtype=float),
                                 np.ascontiguousarray(q0, dtype=float), max_iter, max_step_rad,
                                 POSITION_TOL_M / 10.0, np.radians(ORIENTATION_TOL_DEG) / 10.0,
                                 q)
    pos_e, ori_e = _errors(_forward_right(arm, q), target)
    return q, int(it), pos_e <= POSITION_TOL_M and ori_e <= ORIENTATION_TOL_DEG


# ---------------------------------------------------------------------------------------
# Public entry points
# ---------------------------------------------------------------------------------------
def solve_many(arm: Arm, targets, adjust: bool = True) -> SolutionBatch:
    """Natural postures for many targets, vectorised; see :func:`solve`.

    ``targets``: a sequence of :class:`Target` (positions alone are taken as position-only
    targets), an ``(n, 4, 4)`` array of grasp frames (full-pose targets) or an ``(n, 3)``
    array of positions. ``adjust=False`` skips stage 4 where the closed form finds no
    in-limit posture (those come back not converged, at the estimate's swivel): for callers
    that only compare candidates and adjust the one they keep.
    """
    t = _as_arrays(targets, arm.side)
    n = len(t.kind)
    stage_q = np.empty((3, n, 7))
    stage_sw = np.zeros((3, n))
    feasible = np.zeros(n, dtype=bool)
    # What the hand's freedom chose (NaN where the target has none) and the effective
    # target: a grasp becomes the pose it chose (or, where none is reachable in closed
    # form, its grasp point and x-axis for stage 4).
    theta = np.full((n, _freedom.N_PARAMS), np.nan)
    flipped = np.zeros(n, dtype=np.int64)
    cost = np.full(n, np.nan)
    alt_cost = np.full(n, np.nan)
    e = dataclasses.replace(t, kind=t.kind.copy(), position=t.position.copy(),
                            rotation=t.rotation.copy(), vector=t.vector.copy())
    for code in sorted(set(t.kind.tolist())):
        idx = np.flatnonzero(t.kind == code) if n > 1 else np.zeros(1, int)
        pos = np.ascontiguousarray(t.position[idx])
        if code == _POSE:
            res = _solve_poses(arm, pos, np.ascontiguousarray(t.rotation[idx]))
        elif code == _POSITION:
            res = _solve_positions(arm, pos)
        else:
            res, (fl, th, c, ac, rot, gpos) = _solve_free(arm, t, idx)
            flipped[idx], theta[idx], cost[idx], alt_cost[idx] = fl, th, c, ac
            if code == _GRASP:
                ok = res[2]
                e.kind[idx] = np.where(ok, _POSE, _AXIS)
                e.position[idx], e.rotation[idx], e.vector[idx] = gpos, rot, rot[:, :, 0]
        stage_q[:, idx], stage_sw[:, idx], feasible[idx] = res
    # Each target's hand: the arm's, or with the fingers curled as the freedom chose.
    h2g = _flexed_hand2grasp(arm, theta, t.flex_pivot)
    # The frames of stages 1-3 in one pass; stage 3's errors say where stage 4 must run,
    # and only its postures are taken forward again.
    elbows, wrists, grasps = _forward_points(arm, stage_q.reshape(-1, 7),
                                             np.concatenate([h2g] * 3, 0))
    elbows, wrists, grasps = (elbows.reshape(3, n, 3), wrists.reshape(3, n, 3),
                              grasps.reshape(3, n, 4, 4))
    q = stage_q[2].copy()
    grasp = grasps[2].copy()
    pos_err, ori_err = np.empty(n), np.empty(n)
    swivel.task_errors_batch(e.kind, e.position, e.rotation, e.vector, grasp, pos_err, ori_err)
    converged = feasible & (pos_err <= POSITION_TOL_M) & (np.degrees(ori_err)
                                                         <= ORIENTATION_TOL_DEG)
    iterations = np.zeros(n, int)
    final_elbow, final_wrist = elbows[2].copy(), wrists[2].copy()
    adjusted = np.flatnonzero(~converged) if adjust else np.zeros(0, int)
    for i in adjusted:  # stage 4 where stages 1-3 fail
        arm_i = arm if np.array_equal(h2g[i], arm.hand2grasp) else arm.with_grasp(h2g[i])
        q[i], iterations[i], converged[i] = final_adjustment(arm_i, q[i], e.target(i))
    if len(adjusted):
        final_elbow[adjusted], final_wrist[adjusted], grasp[adjusted] = _forward_points(
            arm, q[adjusted], h2g[adjusted])
        swivel.task_errors_batch(e.kind, e.position, e.rotation, e.vector, grasp, pos_err,
                                 ori_err)
    all_q = np.concatenate([stage_q, q[None]], 0)
    elbows = np.concatenate([elbows, final_elbow[None]], 0)
    wrists = np.concatenate([wrists, final_wrist[None]], 0)
    ori_err = np.degrees(ori_err)
    # The swivel is about the point the family keeps: the wrist, or for position-only
    # targets the grasp point.
    pivot = np.where((t.kind == _POSITION)[:, None], grasp[:, :3, 3], wrists[3])
    swivel_final = _swivel_deg(elbows[3], pivot)
    at_limit = ((np.abs(q - arm.lower) < AT_LIMIT_TOL_RAD)
                | (np.abs(q - arm.upper) < AT_LIMIT_TOL_RAD))
    messages = [""] * n
    for i in np.flatnonzero(~converged):
        names = tuple(JOINT_NAMES[j] for j in np.flatnonzero(at_limit[i]))
        messages[i] = _not_reached(pos_err[i], ori_err[i], names)
    all_sw = np.concatenate([np.degrees(stage_sw), swivel_final[None]], 0)
    grasp_points = np.concatenate([grasps[..., :3, 3], grasp[None, :, :3, 3]], 0)
    if arm.side == "left":
        elbows, wrists, grasp_points = (elbows @ MIRROR_X, wrists @ MIRROR_X,
                                        grasp_points @ MIRROR_X)
        grasp = mirror_poses(grasp)
    return SolutionBatch(
        q=np.degrees(q), converged=converged, position_error_m=pos_err,
        orientation_error_deg=ori_err, elbow=elbows[3], wrist=wrists[3], grasp=grasp,
        swivel_deg=swivel_final, at_limit=at_limit,
        shortfall_m=np.where(converged, 0.0, pos_err),
        stage_q=np.degrees(all_q), stage_elbow=elbows, stage_wrist=wrists,
        stage_grasp_position=grasp_points, stage_swivel_deg=all_sw,
        iterations=iterations, messages=tuple(messages),
        cost=cost, alternative_cost=alt_cost, flipped=flipped, freedom_theta=theta,
        side=arm.side, hand2grasp=h2g,
    )


def solve(arm: Arm, target: Target) -> Solution:
    """The natural arm posture that puts the grasp frame on ``target``.

    Stages 1-3 of the paper in closed form (the swivel arcs), stage 4 where they do not
    reach; every stage's posture is kept in ``Solution.stages``. A target out of reach or
    outside the joint limits is a result with ``converged=False`` and its shortfall.
    """
    if not isinstance(target, Target):
        raise TypeError(f"target: expected a Target, got {type(target).__name__}")
    if target.kind == "pose":
        return _solve_one_pose(arm, target)
    return solve_many(arm, [target])[0]


def _solve_one_pose(arm: Arm, target: Target) -> Solution:
    """:func:`solve_many`'s answer for one full-pose target, without its arrays of targets:
    one compiled call (``swivel.solve_pose_one``) for stages 1-3 and what the solution
    reports of them, stage 4 only where they fail (``tests/core/test_posture.py`` pins the
    two paths equal)."""
    position, rotation = target.position, target.rotation
    if arm.side == "left":
        position, rotation = MIRROR_X @ position, mirror_rotation(rotation)
    position = np.ascontiguousarray(position)
    rotation = np.ascontiguousarray(rotation)
    kernel = arm.kernel
    stage_q, stage_sw = np.empty((4, 7)), np.empty(4)
    elbow, wrist, grasp, errors = np.empty((4, 3)), np.empty((4, 3)), np.empty((4, 4, 4)), \
        np.empty(3)
    feasible = swivel.solve_pose_one(kernel, position, rotation, stage_q, stage_sw, elbow,
                                     wrist, grasp, errors)
    converged = feasible and errors[0] <= POSITION_TOL_M \
        and np.degrees(errors[1]) <= ORIENTATION_TOL_DEG
    iterations = 0
    if not converged:  # stage 4
        stage_q[3], iterations, converged = final_adjustment(
            arm, stage_q[2], Target(position=position, rotation=rotation))
        swivel.pose_report(kernel, stage_q, position, rotation, elbow, wrist, grasp, errors)
        stage_sw[3] = errors[2]
    q = stage_q[3]
    pos_err, ori_err = float(errors[0]), float(np.degrees(errors[1]))
    at_limit = (np.abs(q - arm.lower) < AT_LIMIT_TOL_RAD) | (np.abs(q - arm.upper)
                                                               < AT_LIMIT_TOL_RAD)
    joints_at_limit = tuple(JOINT_NAMES[j] for j in np.flatnonzero(at_limit))
    message = "" if converged else _not_reached(pos_err, ori_err, joints_at_limit)
    points = grasp[:, :3, 3]
    final = grasp[3]
    if arm.side == "left":
        elbow, wrist, points = elbow @ MIRROR_X, wrist @ MIRROR_X, points @ MIRROR_X
        final = final.copy()
        final[:3, :3] = mirror_rotation(final[:3, :3])
        final[:3, 3] = final[:3, 3] @ MIRROR_X
    q_deg, sw_deg = np.degrees(stage_q), np.degrees(stage_sw)
    stages = tuple(StagePosture(name, q_deg[k], elbow[k], wrist[k], points[k],
                                float(sw_deg[k])) for k, name in enumerate(STAGE_NAMES))
    return Solution(
        q=q_deg[3], converged=bool(converged), position_error_m=pos_err,
        orientation_error_deg=ori_err, elbow=elbow[3], wrist=wrist[3], grasp=final,
        swivel_deg=float(sw_deg[3]), joints_at_limit=joints_at_limit,
        shortfall_m=0.0 if converged else pos_err, stages=stages, iterations=int(iterations),
        message=message, hand2grasp=arm.hand2grasp.copy(),
    )


def _not_reached(pos_err_m: float, ori_err_deg: float, joints_at_limit) -> str:
    """What a solution that does not converge says (``Solution.message``)."""
    return (f"not reached: the best posture within the joint limits stays "
            f"{pos_err_m * 1000:.1f} mm and {ori_err_deg:.1f} deg from the target"
            + (f"; at their limits: {', '.join(joints_at_limit)}" if joints_at_limit else ""))


def stage_errors(arm: Arm, target: Target, solution: Solution) -> tuple[np.ndarray,
                                                                         np.ndarray]:
    """Position (m) and orientation (deg) errors of every stage of ``solution`` for its
    target, ``(4,)`` each: for a grasp with freedom, to the admissible frame the engine chose
    (a hand slid along a handle is on its target), as ``solve_many`` judges them."""
    t = _as_arrays([target] * len(solution.stages), arm.side)
    if t.kind[0] == _GRASP and solution.freedom_theta is not None:
        n = len(t.kind)
        rot, pos = np.empty((n, 3, 3)), np.empty((n, 3))
        _freedom.grasp_frames_batch(
            t.freedom_targets(np.arange(n)), np.full(n, solution.flip_code, np.int64),
            np.broadcast_to(solution.freedom_theta, (n, _freedom.N_PARAMS)).copy(), rot, pos)
        t.kind[:] = _POSE
        t.rotation, t.position = rot, pos
    q = np.radians(np.array([s.q for s in solution.stages]))
    h2g = None if solution.hand2grasp is None else np.broadcast_to(
        solution.hand2grasp, (len(q), 4, 4)).copy()
    pos_err, ori_err, _ = _check(arm, q, t, h2g)
    return pos_err, ori_err


def warm_up() -> None:
    """Compile (or load from numba's cache) every kernel, so the first real solve is fast."""
    arm = Arm.from_lengths(0.3, 0.27)
    p = np.array([0.1, 0.35, -0.1])
    for target in (Target(p, rotation=np.eye(3)), Target(p, axis=[0, 0, 1.0]),
                   Target(p, perpendicular_to=[0, 1.0, 0]), Target(p)):
        solve(arm, target)
    grasp = solve(arm, Target(p)).grasp
    swivel_postures(arm, grasp, [0.0, 30.0])
    swivel_steps(arm, grasp, np.array([0.0, 30.0]), None, 25.0, 1e-3, 0.5, np.zeros(6))
