"""Other postures of a solved target, for the search for a collision-free one (``cell``):
the postures along the elbow's swivel circle of a grasp frame (:func:`swivel_postures`),
every in-limit posture over the hand's freedom and the swivel, most natural first
(:func:`candidate_postures`), and the solution at one of them (:func:`solution_at`).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from workbench.core import freedom as _freedom
from workbench.core import swivel
from workbench.core._posture_frames import _flexed_hand2grasp, _forward_points, _swivel_deg
from workbench.core.arm import JOINT_NAMES, Arm
from workbench.core.kinematics import mirror_poses, mirror_rotation
from workbench.core.solutions import AT_LIMIT_TOL_RAD, Solution, grasp_choice_of
from workbench.core.targets import Target, _as_arrays
from workbench.core.transforms import MIRROR_X, check_finite, rotation_angle

__all__ = ["Candidates", "FreedomChoice", "candidate_postures", "solution_at",
           "swivel_postures"]


def swivel_postures(arm: Arm, grasp, swivel_deg) -> tuple[np.ndarray, np.ndarray]:
    """Postures that hold the grasp frame ``grasp`` (4x4, the arm's shoulder frame) with the
    elbow at each swivel angle (degrees): the family the paper's stage 2 moves along, for
    searching alternatives (a collision-free posture). Returns ``q_deg (K, 7)`` and whether
    each is inside the joint limits ``(K,)``."""
    g = check_finite(grasp, "grasp", (4, 4))
    pos, rot = g[:3, 3].copy(), g[:3, :3].copy()
    if arm.side == "left":
        pos, rot = MIRROR_X @ pos, mirror_rotation(rot)
    sw = np.radians(np.atleast_1d(np.asarray(swivel_deg, dtype=float)))
    q = np.empty((len(sw), 7))
    inside = np.zeros(len(sw), dtype=bool)
    swivel.swivel_postures_batch(arm.kernel, pos, np.ascontiguousarray(rot), sw, q, inside)
    return np.degrees(q), inside


@dataclass(frozen=True)
class FreedomChoice:
    """What a posture chose of the hand's freedom: its parameters (the engine's right-arm
    frame, ``freedom``'s slots), its flip code and its naturalness cost."""

    theta: np.ndarray
    flip: int
    cost: float


@dataclass(frozen=True)
class Candidates:
    """In-limit postures over the hand's freedom and the elbow swivel, most natural first
    (:func:`candidate_postures`). Joint angles in degrees; ``swivel_change_deg`` from the
    chosen posture's swivel, ``turn_deg`` the angle between each candidate's grasp frame and
    the chosen one, ``slide_mm`` along a handle, ``flipped`` the grasp taken the other way."""

    q_deg: np.ndarray  # (m, 7)
    cost: np.ndarray  # (m,)
    swivel_change_deg: np.ndarray
    turn_deg: np.ndarray
    slide_mm: np.ndarray
    flipped: np.ndarray
    flex: np.ndarray  # (m,): each candidate's finger curl (rad)
    frame: np.ndarray  # (m,): which grasp frame of the grid (same frame, same hand)
    arm: Arm = None
    theta: np.ndarray = None  # (m, 6): each candidate's freedom parameters (engine frame)
    flip: np.ndarray = None  # (m,): each candidate's flip code
    delta: np.ndarray = None  # (m,): each one's swivel offset from its frame's estimate (rad)
    grid: _Grid = None  # what a posture between the grid's points is solved from

    @property
    def pivot(self) -> np.ndarray:
        """The knuckle the fingers' curl turns about (hand frame, m)."""
        return self.grid.pivot

    def hand2grasp(self, k: int) -> np.ndarray:
        """Candidate k's hand-to-grasp transform (its fingers as it has them)."""
        theta = np.zeros((1, _freedom.N_PARAMS))
        theta[0, _freedom.FLEX] = self.flex[k]
        return _flexed_hand2grasp(self.arm, theta, self.pivot[None])[0]

    def grasps(self, ks: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Candidates ``ks``' grasp frames ``(k, 4, 4)`` as their solutions give them (the
        arm's own shoulder frame, :meth:`solution`), and their hand-to-grasp transforms:
        all at once."""
        theta = np.zeros((len(ks), _freedom.N_PARAMS))
        theta[:, _freedom.FLEX] = self.flex[ks]
        h2g = _flexed_hand2grasp(self.arm, theta, np.broadcast_to(self.pivot, (len(ks), 3)))
        _, _, grasp = _forward_points(self.arm, np.radians(self.q_deg[ks]), h2g)
        return _on_side(self.arm, grasp), h2g

    def __len__(self) -> int:
        return len(self.cost)

    def choice(self, k: int) -> FreedomChoice:
        """What candidate k chose of the hand's freedom."""
        return FreedomChoice(self.theta[k], int(self.flip[k]), float(self.cost[k]))

    def solution(self, k: int, base: Solution) -> Solution:
        """Candidate k as the solution of ``base``'s target (:func:`solution_at`): its
        posture, its fingers, and what it chose of the hand's freedom."""
        return solution_at(self.arm, base, self.q_deg[k], self.hand2grasp(k), self.choice(k))

    def posture_at(self, theta, flip: int, delta: float) -> tuple[np.ndarray, float, bool]:
        """The posture (deg) of the same target at the freedom parameters ``theta`` (the
        engine's frame), the way round ``flip`` and the swivel offset ``delta`` (rad) from
        its frame's estimate, between the grid's points; its naturalness cost, and whether it
        is inside the joint limits."""
        q, cost = np.empty((1, 1, 7)), np.empty((1, 1))
        inside = np.zeros((1, 1), dtype=bool)
        _freedom.candidates_batch(self.arm.kernel, self.grid.target, self.grid.theta_ref,
                                  np.ascontiguousarray(theta, dtype=float)[None],
                                  np.array([flip], dtype=np.int64), np.array([delta]), q,
                                  cost, inside)
        return np.degrees(q[0, 0]), float(cost[0, 0]), bool(inside[0, 0])

    def with_posture(self, theta, flip: int, delta: float, q_deg, cost: float) -> Candidates:
        """These candidates and one more at the end (a posture of :meth:`posture_at`), a
        grasp frame of its own."""
        row = _assemble(self.arm, self.grid, np.asarray(theta, dtype=float)[None],
                        np.array([flip], dtype=np.int64), np.array([delta]),
                        np.radians(np.asarray(q_deg, dtype=float))[None], np.array([cost]),
                        np.array([int(self.frame.max()) + 1 if len(self) else 0]))
        return dataclasses.replace(self, **{
            f.name: np.concatenate([getattr(self, f.name), getattr(row, f.name)])
            for f in dataclasses.fields(self) if isinstance(getattr(self, f.name), np.ndarray)})


@dataclass(frozen=True)
class _Grid:
    """What :func:`candidate_postures` solved its grid from: the target as one row of the
    compiled search's (``target``), the chosen posture's freedom parameters (``theta_ref``,
    the cost's reference), grasp rotation, way round and swivel (deg), the slots' kinds and
    ranges (``slots``, (N_PARAMS, 3)) and the index knuckle the fingers curl about."""

    target: _freedom.FreedomTargets
    theta_ref: np.ndarray
    chosen_rot: np.ndarray
    chosen_flip: int
    chosen_swivel_deg: float
    slots: np.ndarray
    pivot: np.ndarray


def _assemble(arm: Arm, grid: _Grid, thetas, flips, deltas, q_rad, cost, frame) -> Candidates:
    """Candidates from their freedom parameters, ways round, swivel offsets, postures
    (rad, right-arm frame) and costs: what each changes from the chosen posture."""
    k = len(thetas)
    rot, gpos = np.empty((k, 3, 3)), np.empty((k, 3))
    per_frame = _freedom.FreedomTargets(*(np.repeat(f, k, axis=0) for f in grid.target))
    _freedom.grasp_frames_batch(per_frame, flips, np.ascontiguousarray(thetas), rot, gpos)
    turn = np.degrees(rotation_angle(rot, grid.chosen_rot[None]))
    elbows, wrists, _ = _forward_points(arm, q_rad)
    sw = _swivel_deg(elbows, wrists)
    return Candidates(
        q_deg=np.degrees(q_rad), cost=cost,
        swivel_change_deg=(sw - grid.chosen_swivel_deg + 180.0) % 360.0 - 180.0,
        turn_deg=turn,
        slide_mm=(thetas[:, _freedom.SLIDE] - grid.theta_ref[_freedom.SLIDE]) * 1000,
        flipped=flips != grid.chosen_flip, flex=thetas[:, _freedom.FLEX], arm=arm,
        frame=frame, theta=thetas, flip=flips, delta=deltas, grid=grid)


def _slot_grid(kind: int, lo: float, hi: float, chosen: float, periodic_steps: int,
               bounded_steps: int) -> np.ndarray:
    if kind == _freedom.FIXED:
        return np.zeros(1)
    if kind == _freedom.PERIODIC:
        grid = chosen + np.linspace(0.0, 2.0 * np.pi, periodic_steps, endpoint=False)
        return (grid + np.pi) % (2.0 * np.pi) - np.pi
    return np.unique(np.concatenate([[chosen], np.linspace(lo, hi, bounded_steps)]))


def candidate_postures(arm: Arm, target: Target, solution: Solution,
                       max_swivel_deg: float = 120.0, step_deg: float = 10.0,
                       spin_steps: int = 12) -> Candidates:
    """Every in-limit posture on a grid over the target's freedom (both ways round, from
    every side, along a handle, across the cone) and the elbow swivel (up to
    ``max_swivel_deg`` either way of each frame's estimate, every ``step_deg``), ordered by
    the naturalness cost of ``workbench.core.freedom``: what a search for a collision-free
    posture tries, most natural first. A target that leaves the hand nothing (a full pose,
    or a position, whose hand ``solution`` keeps) varies the swivel only."""
    t = _as_arrays([target], arm.side)
    mirror = np.eye(3) if arm.side == "right" else MIRROR_X
    chosen_rot = solution.grasp[:3, :3] if arm.side == "right" else mirror_rotation(
        solution.grasp[:3, :3])
    chosen = np.zeros(_freedom.N_PARAMS)
    chosen_flip = solution.flip_code
    if solution.freedom_theta is None:  # nothing free: the solution's hand, the swivel only
        t.nominal[0] = chosen_rot
        t.position[0] = mirror @ solution.grasp[:3, 3]
        t.slots[0] = 0.0
        t.cone[0] = t.slide[0] = 0.0
        t.flip[0] = chosen_flip = 0
    else:
        chosen = solution.freedom_theta
    slots = t.slots[0]
    grids = [_slot_grid(int(slots[s, 0]), slots[s, 1], slots[s, 2], chosen[s],
                        spin_steps, n) for s, n in ((_freedom.AROUND, 5), (_freedom.SPIN, 5),
                                                    (_freedom.SLIDE, 3), (_freedom.FLEX, 3))]
    tilts = [(chosen[_freedom.TILT_Y], chosen[_freedom.TILT_Z])]
    if t.cone[0] > 0.0 and np.hypot(*tilts[0]) > 1e-9:
        tilts.append((0.0, 0.0))  # the cone's centre too (its rim rarely clears anything)
    # The chosen way round first, then the other (a flip code reverses the grasp, 0 not).
    flips = [chosen_flip]
    if t.flip[0]:
        flips.append(int(t.flip[0]) if chosen_flip == 0 else 0)
    thetas, flip_of = [], []
    for f in flips:
        for a in grids[0]:
            for ty, tz in tilts:
                for sp in grids[1]:
                    for sl in grids[2]:
                        for fx in grids[3]:
                            thetas.append((a, ty, tz, sp, sl, fx))
                            flip_of.append(f)
    thetas = np.ascontiguousarray(thetas, dtype=float)
    flip_of = np.ascontiguousarray(flip_of, dtype=np.int64)
    steps = np.arange(step_deg, max_swivel_deg + 1e-9, step_deg)
    deltas = np.radians(np.concatenate([[0.0], np.ravel(np.column_stack([steps, -steps]))]))
    k, d = len(thetas), len(deltas)
    q = np.empty((k, d, 7))
    cost = np.empty((k, d))
    inside = np.zeros((k, d), dtype=bool)
    per_frame = t.freedom_targets(np.zeros(k, dtype=int))  # the one target, a row a frame
    _freedom.candidates_batch(arm.kernel, per_frame, np.ascontiguousarray(chosen, dtype=float),
                              thetas, flip_of, deltas, q, cost, inside)
    ki, di = np.nonzero(inside)
    order = np.argsort(cost[ki, di], kind="stable")
    ki, di = ki[order], di[order]
    grid = _Grid(t.freedom_targets(np.zeros(1, dtype=int)),
                 np.ascontiguousarray(chosen, dtype=float), chosen_rot, chosen_flip,
                 float(solution.swivel_deg), slots.copy(), t.flex_pivot[0].copy())
    return _assemble(arm, grid, thetas[ki], flip_of[ki], deltas[di], q[ki, di],
                     cost[ki, di], ki)


def _on_side(arm: Arm, grasp: np.ndarray) -> np.ndarray:
    """Right-frame grasp frames ``(m, 4, 4)`` in ``arm``'s own shoulder frame (mirrored for
    a left arm)."""
    return mirror_poses(grasp) if arm.side == "left" else grasp


def solution_at(arm: Arm, base: Solution, q_deg, hand2grasp=None,
                choice: FreedomChoice | None = None) -> Solution:
    """The solution of another in-limit posture ``q_deg`` of the same target (a collision-free
    one from :func:`candidate_postures`, exact on an admissible grasp frame, its hand
    ``hand2grasp``: the candidate's): its frames by the forward kinematics, ``base``'s
    stages (how the algorithm got to the natural one). ``choice``: what of the hand's
    freedom gives that grasp frame (``Candidates.choice``); without it the solution keeps
    ``base``'s."""
    q = np.radians(np.asarray(q_deg, dtype=float))
    h2g = arm.hand2grasp if hand2grasp is None else np.asarray(hand2grasp, dtype=float)
    elbow, wrist, grasp = _forward_points(arm, q[None], h2g[None])
    swivel_deg = float(_swivel_deg(elbow, wrist)[0])
    at_limit = (np.abs(q - arm.lower) < AT_LIMIT_TOL_RAD) | (np.abs(q - arm.upper)
                                                             < AT_LIMIT_TOL_RAD)
    if arm.side == "left":
        elbow, wrist = elbow @ MIRROR_X, wrist @ MIRROR_X
    grasp = _on_side(arm, grasp)
    chosen = {}
    if choice is not None:
        chosen = {"freedom_theta": np.array(choice.theta, dtype=float),
                  "flip_code": choice.flip, "cost": choice.cost,
                  "grasp_choice": grasp_choice_of(choice.theta, choice.flip, arm.side)}
    return dataclasses.replace(
        base, q=np.degrees(q), elbow=elbow[0], wrist=wrist[0], grasp=grasp[0],
        swivel_deg=swivel_deg,
        joints_at_limit=tuple(n for n, m in zip(JOINT_NAMES, at_limit, strict=True) if m),
        note="", hand2grasp=h2g, **chosen)
