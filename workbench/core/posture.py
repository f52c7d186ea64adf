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
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from workbench.core import freedom as _freedom
from workbench.core import swivel
from workbench.core.arm import JOINT_NAMES, Arm
from workbench.core.freedom import Freedom
from workbench.core.kinematics import (
    FOREARM2HAND,
    _forward_right,
    mirror_rotation,
    wrist_rotation,
)
from workbench.core.transforms import (
    MIRROR_X,
    check_finite,
    check_rotation,
    check_unit_vector,
    rot_x,
    rotation_angle,
)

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

STAGE_NAMES = (
    "sensorimotor estimate",
    "humeral rotation check",
    "wrist alignment",
    "final adjustment",
)

#: A joint within this of a limit is reported as at its limit.
AT_LIMIT_TOL_RAD = np.radians(0.05)



# ---------------------------------------------------------------------------------------
# Targets and solutions
#: How far from the shoulder a target may be (m, each coordinate). An arm reaches under
#: 1 m; a kilometre is still solved (as out of reach) in ordinary floating point, while
#: 1e300 m overflows the squares of the reach test.
MAX_TARGET_DISTANCE_M = 1000.0


# ---------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Target:
    """Where the grasp frame must go, in the arm's shoulder frame (metres).

    ``axis``: the grasp x-axis must equal it (cylindrical grip: the cylinder axis, spin about
    it free). ``perpendicular_to``: the grasp x-axis must be perpendicular to it (pad-to-pad
    prehension of a rod). ``rotation``: the grasp frame's full orientation (3x3), and with
    ``freedom`` the nominal frame of a grasp the hand may turn and slide about
    (:class:`~workbench.core.freedom.Freedom`: the admissible frames a grasp mode allows).
    At most one of axis, perpendicular_to and rotation; none = position only (the wrist
    stays functional where it can).
    """

    position: np.ndarray
    axis: np.ndarray | None = None
    perpendicular_to: np.ndarray | None = None
    rotation: np.ndarray | None = None
    freedom: Freedom | None = None

    def __post_init__(self):
        position = check_finite(self.position, "position", (3,))
        if np.abs(position).max() > MAX_TARGET_DISTANCE_M:
            raise ValueError(
                f"position: {np.abs(position).max():.3g} m from the shoulder; a target must lie "
                f"within {MAX_TARGET_DISTANCE_M:g} m of it (an arm reaches under 1 m)")
        object.__setattr__(self, "position", position)
        given = [n for n in ("axis", "perpendicular_to", "rotation")
                 if getattr(self, n) is not None]
        if len(given) > 1:
            raise ValueError(f"target: give at most one of axis, perpendicular_to, rotation; "
                             f"got {', '.join(given)}")
        if self.freedom is not None:
            if not isinstance(self.freedom, Freedom):
                raise ValueError(f"freedom: expected a Freedom, got "
                                 f"{type(self.freedom).__name__}")
            if self.rotation is None:
                raise ValueError("freedom: needs the nominal grasp frame (rotation)")
            if self.freedom.is_fixed:
                object.__setattr__(self, "freedom", None)
        if self.axis is not None:
            object.__setattr__(self, "axis", check_unit_vector(self.axis, "axis"))
        if self.perpendicular_to is not None:
            object.__setattr__(self, "perpendicular_to",
                               check_unit_vector(self.perpendicular_to, "perpendicular_to"))
        if self.rotation is not None:
            object.__setattr__(self, "rotation", check_rotation(self.rotation, "rotation"))

    @property
    def kind(self) -> str:
        """``"pose"``, ``"grasp"`` (a nominal frame and freedom), ``"axis"``,
        ``"perpendicular"`` or ``"position"``."""
        if self.freedom is not None:
            return "grasp"
        if self.rotation is not None:
            return "pose"
        if self.axis is not None:
            return "axis"
        if self.perpendicular_to is not None:
            return "perpendicular"
        return "position"

    @property
    def hand_freedom(self) -> Freedom | None:
        """What the target leaves the hand, as a :class:`Freedom` about its nominal frame:
        the grasp's own, an axis target's free spin, a perpendicular one's turn about the rod
        and spin; ``None`` for a pose or a position."""
        return {"grasp": self.freedom, "axis": _AXIS_FREEDOM,
                "perpendicular": _PERPENDICULAR_FREEDOM}.get(self.kind)

    @property
    def constrained_dof(self) -> int:
        """How many task coordinates the target fixes (3 to 6; a grasp with freedom fixes 6
        less its free rotations and slide)."""
        if self.kind == "grasp":
            f = self.freedom
            return 6 - sum((f.around is not None, f.spin is not None, 2 * (f.cone > 0),
                            f.slide > 0))
        return {"pose": 6, "axis": 5, "perpendicular": 4, "position": 3}[self.kind]

    @classmethod
    def from_grasp(cls, grasp4x4) -> Target:
        """A full-pose target from a 4x4 grasp frame."""
        t = np.asarray(grasp4x4, dtype=float)
        return cls(position=t[:3, 3], rotation=t[:3, :3])

    def mirrored(self) -> Target:
        """The same target for the other arm (docs/kinematics.md: mirror x)."""
        return Target(
            position=MIRROR_X @ self.position,
            axis=None if self.axis is None else MIRROR_X @ self.axis,
            perpendicular_to=None if self.perpendicular_to is None
            else MIRROR_X @ self.perpendicular_to,
            rotation=None if self.rotation is None else mirror_rotation(self.rotation),
            freedom=None if self.freedom is None else self.freedom.mirrored(),
        )


@dataclass(frozen=True)
class StagePosture:
    """The posture one stage of the algorithm arrived at, for inspection (degrees, metres)."""

    name: str
    q: np.ndarray
    elbow: np.ndarray
    wrist: np.ndarray
    grasp_position: np.ndarray
    swivel_deg: float
    note: str = ""


@dataclass(frozen=True)
class Solution:
    """The natural posture for one target.

    ``q`` holds the 7 joint angles in **degrees** (``JOINT_NAMES`` order); positions are in
    the arm's shoulder frame, metres. An unreachable target is a result: ``converged`` is
    False, ``shortfall_m`` says how far the best posture within the limits stays from the
    target and ``joints_at_limit`` which joints stop it.

    Where the target leaves the hand free (an axis, a rod, a grasp with freedom),
    ``grasp_choice`` says what the engine chose (``around_deg``, ``tilt_deg``, ``spin_deg``,
    ``slide_mm``, ``flipped``), ``cost`` is the naturalness cost of the chosen posture
    (``workbench.core.freedom``) and ``alternative_cost`` that of the most natural distinct
    posture after it (inf when none); ``note`` says when the two are so close that a small
    move of the target may switch between them.
    """

    q: np.ndarray
    converged: bool
    position_error_m: float
    orientation_error_deg: float
    elbow: np.ndarray
    wrist: np.ndarray
    grasp: np.ndarray
    swivel_deg: float
    joints_at_limit: tuple[str, ...]
    shortfall_m: float
    stages: tuple[StagePosture, ...] = field(default=())
    iterations: int = 0
    message: str = ""
    cost: float = float("nan")
    alternative_cost: float = float("nan")
    grasp_choice: dict = field(default_factory=dict)
    note: str = ""
    freedom_theta: np.ndarray | None = None  # the engine's own (right-arm frame) parameters
    flip_code: int = 0
    hand2grasp: np.ndarray | None = None  # the hand's own, fingers as the freedom chose

    @property
    def q_rad(self) -> np.ndarray:
        return np.radians(self.q)

    @property
    def q_deg(self) -> np.ndarray:
        return self.q

    def stage(self, name: str) -> StagePosture:
        for s in self.stages:
            if s.name == name:
                return s
        raise KeyError(f"no stage {name!r}; stages are {[s.name for s in self.stages]}")


@dataclass(frozen=True)
class SolutionBatch(Sequence):
    """Many solutions as arrays (``solve_many``); indexing gives a :class:`Solution`."""

    q: np.ndarray  # (n, 7) degrees
    converged: np.ndarray  # (n,) bool
    position_error_m: np.ndarray
    orientation_error_deg: np.ndarray
    elbow: np.ndarray  # (n, 3)
    wrist: np.ndarray  # (n, 3)
    grasp: np.ndarray  # (n, 4, 4)
    swivel_deg: np.ndarray
    at_limit: np.ndarray  # (n, 7) bool
    shortfall_m: np.ndarray
    stage_q: np.ndarray  # (4, n, 7) degrees
    stage_elbow: np.ndarray  # (4, n, 3)
    stage_wrist: np.ndarray  # (4, n, 3)
    stage_grasp_position: np.ndarray  # (4, n, 3)
    stage_swivel_deg: np.ndarray  # (4, n)
    iterations: np.ndarray
    messages: tuple[str, ...]
    cost: np.ndarray = None  # (n,) NaN where the target leaves nothing free
    alternative_cost: np.ndarray = None
    flipped: np.ndarray = None  # (n,) int: 0, or the flip code of the reversed grasp
    freedom_theta: np.ndarray = None  # (n, 5): around, tilt y, tilt z, spin (rad), slide
    #                                   (m), in the right-arm frame the engine works in
    side: str = "right"
    hand2grasp: np.ndarray = None  # (n, 4, 4): each posture's hand (fingers as chosen)

    @property
    def q_deg(self) -> np.ndarray:
        return self.q

    def grasp_choice(self, i: int) -> dict:
        """What the hand's freedom chose for target i (empty where it had none)."""
        th = self.freedom_theta[i] if self.freedom_theta is not None else None
        if th is None or np.isnan(th[0]):
            return {}
        if self.side == "left":  # the target's own sense of rotation (M R D reverses it)
            th = th * [-1.0, 1.0, -1.0, -1.0, 1.0, 1.0]
        return {"around_deg": round(float(np.degrees(th[_freedom.AROUND])), 2),
                "tilt_deg": round(float(np.degrees(np.hypot(th[_freedom.TILT_Y],
                                                            th[_freedom.TILT_Z]))), 2),
                "spin_deg": round(float(np.degrees(th[_freedom.SPIN])), 2),
                "slide_mm": round(float(th[_freedom.SLIDE]) * 1000.0, 1),
                "finger_curl_deg": round(float(np.degrees(th[_freedom.FLEX])), 2),
                "flipped": bool(self.flipped[i] != 0)}

    def note(self, i: int) -> str:
        """Where two distinct postures are about as natural (``freedom.AMBIGUOUS_COST``):
        a small move of the target may switch between them."""
        if self.cost is None or not np.isfinite(self.cost[i]) \
                or not np.isfinite(self.alternative_cost[i]) \
                or self.alternative_cost[i] >= 1e300 or not self.converged[i]:
            return ""
        gap = self.alternative_cost[i] - self.cost[i]
        if gap >= _freedom.AMBIGUOUS_COST:
            return ""
        return ("another posture is about as natural here (naturalness cost "
                f"{self.alternative_cost[i]:.2f} against {self.cost[i]:.2f}): a small move "
                "of the control may switch between them")

    def __len__(self) -> int:
        return len(self.converged)

    def __getitem__(self, i):
        if isinstance(i, slice):
            return [self[j] for j in range(*i.indices(len(self)))]
        i = range(len(self))[i]
        stages = tuple(
            StagePosture(name, self.stage_q[k, i], self.stage_elbow[k, i], self.stage_wrist[k, i],
                         self.stage_grasp_position[k, i], float(self.stage_swivel_deg[k, i]))
            for k, name in enumerate(STAGE_NAMES)
        )
        return Solution(
            q=self.q[i], converged=bool(self.converged[i]),
            position_error_m=float(self.position_error_m[i]),
            orientation_error_deg=float(self.orientation_error_deg[i]),
            elbow=self.elbow[i], wrist=self.wrist[i], grasp=self.grasp[i],
            swivel_deg=float(self.swivel_deg[i]),
            joints_at_limit=tuple(n for n, m in zip(JOINT_NAMES, self.at_limit[i], strict=True)
                                  if m),
            shortfall_m=float(self.shortfall_m[i]), stages=stages,
            iterations=int(self.iterations[i]), message=self.messages[i],
            cost=float(self.cost[i]) if self.cost is not None else float("nan"),
            alternative_cost=float(self.alternative_cost[i])
            if self.alternative_cost is not None else float("nan"),
            grasp_choice=self.grasp_choice(i), note=self.note(i),
            freedom_theta=None if self.freedom_theta is None or np.isnan(
                self.freedom_theta[i, 0]) else self.freedom_theta[i].copy(),
            flip_code=0 if self.flipped is None else int(self.flipped[i]),
            hand2grasp=None if self.hand2grasp is None else self.hand2grasp[i],
        )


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


def _axis_nominal(axis: np.ndarray) -> np.ndarray:
    """(n, 3, 3) nominal frames whose x columns are ``axis`` (n, 3), z as vertical as x
    allows (the spin about x is free anyway)."""
    x = axis / np.linalg.norm(axis, axis=-1, keepdims=True)
    up = np.broadcast_to([0.0, 0.0, 1.0], x.shape).copy()
    near = np.abs(x[:, 2]) > 0.999
    up[near] = (0.0, 1.0, 0.0)
    z = up - np.sum(up * x, -1, keepdims=True) * x
    z /= np.linalg.norm(z, axis=-1, keepdims=True)
    return np.stack([x, np.cross(z, x), z], axis=-1)


def _perpendicular_nominal(normal: np.ndarray) -> np.ndarray:
    """(n, 3, 3) nominal frames whose z columns are ``normal``: x anywhere across it."""
    z = normal / np.linalg.norm(normal, axis=-1, keepdims=True)
    frame = _axis_nominal(z)  # x = z here; rotate the columns so that z is the normal
    return np.stack([frame[..., 1], frame[..., 2], frame[..., 0]], axis=-1)


_AXIS_FREEDOM = Freedom(spin=_freedom.FULL_TURN)
_PERPENDICULAR_FREEDOM = Freedom(around=_freedom.FULL_TURN, spin=_freedom.FULL_TURN)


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


def _flexed_hand2grasp(arm: Arm, theta: np.ndarray, pivot: np.ndarray) -> np.ndarray:
    """(m, 4, 4) hand-to-grasp transforms with the fingers curled by ``theta[:, FLEX]``
    (``freedom._hand_grasp``): the arm's own where a target leaves them as modelled."""
    m = len(theta)
    out = np.broadcast_to(arm.hand2grasp, (m, 4, 4)).copy()
    flex = np.nan_to_num(theta[:, _freedom.FLEX]) if m else np.zeros(0)
    bent = np.flatnonzero(flex != 0.0)
    if len(bent):
        rx = rot_x(flex[bent])  # (k, 3, 3)
        out[bent, :3, :3] = rx @ arm.hand2grasp[:3, :3]
        lever = arm.hand2grasp[:3, 3] - pivot[bent]
        out[bent, :3, 3] = np.einsum("kij,kj->ki", rx, lever) + pivot[bent]
    return out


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
_KINDS = ("pose", "axis", "perpendicular", "position", "grasp")
_POSE, _AXIS, _PERPENDICULAR, _POSITION, _GRASP = range(5)


@dataclass
class _TargetArrays:
    """Targets as arrays in the right-arm frame: kind codes index ``_KINDS``. Axis,
    perpendicular and grasp targets also carry their nominal frame and freedom
    (``Freedom.spec``) for ``freedom.solve_free_batch``."""

    kind: np.ndarray  # (n,) int
    position: np.ndarray  # (n, 3)
    rotation: np.ndarray  # (n, 3, 3), identity where not a pose or grasp
    vector: np.ndarray  # (n, 3): the axis or the perpendicular_to, zero otherwise
    nominal: np.ndarray = None  # (n, 3, 3)
    slots: np.ndarray = None  # (n, N_PARAMS, 3)
    cone: np.ndarray = None  # (n,)
    slide: np.ndarray = None  # (n,)
    flip: np.ndarray = None  # (n,) int: Freedom.spec's flip code
    slide_axis: np.ndarray = None  # (n, 3)
    flex_pivot: np.ndarray = None  # (n, 3): the knuckle the fingers curl about (hand frame)
    freedoms: list = None  # (n,) Freedom or None, as given (target frame)

    def __post_init__(self):
        n = len(self.kind)
        if self.nominal is None:
            self.nominal = self.rotation.copy()
            self.slots = np.zeros((n, _freedom.N_PARAMS, 3))
            self.cone, self.slide = np.zeros(n), np.zeros(n)
            self.flip = np.zeros(n, dtype=np.int64)
            self.slide_axis, self.flex_pivot = np.zeros((n, 3)), np.zeros((n, 3))
            self.freedoms = [None] * n

    def target(self, i: int) -> Target:
        kind = _KINDS[self.kind[i]]
        return Target(
            position=self.position[i],
            rotation=self.rotation[i] if kind in ("pose", "grasp") else None,
            axis=self.vector[i] if kind == "axis" else None,
            perpendicular_to=self.vector[i] if kind == "perpendicular" else None,
            freedom=self.freedoms[i] if kind == "grasp" else None,
        )

    def set_freedom(self, i: int, freedom: Freedom) -> None:
        self.freedoms[i] = freedom
        (self.slots[i], self.cone[i], self.slide[i], self.flip[i], self.slide_axis[i],
         self.flex_pivot[i]) = freedom.spec()

    def freedom_targets(self, idx: np.ndarray) -> _freedom.FreedomTargets:
        """Targets ``idx`` (an integer array: rows may repeat) as the compiled freedom
        search takes them: each field indexed, hence a C-contiguous copy."""
        idx = np.asarray(idx, dtype=np.intp)
        return _freedom.FreedomTargets(
            position=self.position[idx], nominal=self.nominal[idx], slots=self.slots[idx],
            cone=self.cone[idx], slide=self.slide[idx], flip=self.flip[idx],
            slide_axis=self.slide_axis[idx], flex_pivot=self.flex_pivot[idx])


def _as_arrays(targets, side: str) -> _TargetArrays:
    if isinstance(targets, np.ndarray) and targets.ndim == 3 and targets.shape[1:] == (4, 4):
        frames = check_finite(targets, "targets")
        n = len(frames)
        arrays = _TargetArrays(np.zeros(n, int), frames[:, :3, 3].copy(),
                               frames[:, :3, :3].copy(), np.zeros((n, 3)))
        for i in np.flatnonzero(~np.all(np.isclose(
                arrays.rotation @ np.swapaxes(arrays.rotation, 1, 2), np.eye(3), atol=1e-6),
                axis=(1, 2))):
            raise ValueError(f"targets[{i}]: rotation must be orthonormal")
    elif isinstance(targets, np.ndarray) and targets.ndim == 2 and targets.shape[1] == 3:
        pos = check_finite(targets, "targets")
        n = len(pos)
        arrays = _TargetArrays(np.full(n, _POSITION), pos.copy(), np.broadcast_to(
            np.eye(3), (n, 3, 3)).copy(), np.zeros((n, 3)))
    else:
        items = list(targets)
        n = len(items)
        arrays = _TargetArrays(np.zeros(n, int), np.zeros((n, 3)),
                               np.broadcast_to(np.eye(3), (n, 3, 3)).copy(), np.zeros((n, 3)))
        for i, t in enumerate(items):
            if not isinstance(t, Target):
                try:
                    t = Target(position=t)
                except ValueError as exc:
                    raise ValueError(f"targets[{i}]: {exc}") from None
            code = _KINDS.index(t.kind)
            arrays.kind[i] = code
            arrays.position[i] = t.position
            if t.rotation is not None:
                arrays.rotation[i] = t.rotation
            elif t.axis is not None:
                arrays.vector[i] = t.axis
            elif t.perpendicular_to is not None:
                arrays.vector[i] = t.perpendicular_to
            if t.freedom is not None:
                arrays.set_freedom(i, t.freedom)
    if side == "left":
        arrays.position = arrays.position @ MIRROR_X
        arrays.vector = arrays.vector @ MIRROR_X
        arrays.rotation = mirror_rotation(arrays.rotation)
        for i in np.flatnonzero(arrays.kind == _GRASP):
            arrays.set_freedom(i, arrays.freedoms[i].mirrored())
    # The nominal frames and freedoms of the kinds the freedom search solves.
    arrays.nominal = arrays.rotation.copy()
    for code, nominal, freedom in ((_AXIS, _axis_nominal, _AXIS_FREEDOM),
                                   (_PERPENDICULAR, _perpendicular_nominal,
                                    _PERPENDICULAR_FREEDOM)):
        idx = np.flatnonzero(arrays.kind == code)
        if len(idx):
            arrays.nominal[idx] = nominal(arrays.vector[idx])
            for i in idx:
                arrays.slots[i], arrays.cone[i], arrays.slide[i], arrays.flip[i], _, _ = \
                    freedom.spec()
    return arrays


def _swivel_deg(elbow: np.ndarray, point: np.ndarray) -> np.ndarray:
    out = np.empty(len(elbow))
    swivel.swivel_angle_batch(np.ascontiguousarray(elbow), np.ascontiguousarray(point), out)
    return np.degrees(out)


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
    q = stage_q[2].copy()
    pos_err, ori_err, _ = _check(arm, q, e, h2g)
    converged = feasible & (pos_err <= POSITION_TOL_M) & (ori_err <= ORIENTATION_TOL_DEG)
    iterations = np.zeros(n, int)
    for i in np.flatnonzero(~converged) if adjust else ():  # stage 4 where stages 1-3 fail
        arm_i = arm if np.array_equal(h2g[i], arm.hand2grasp) else arm.with_grasp(h2g[i])
        q[i], iterations[i], converged[i] = final_adjustment(arm_i, q[i], e.target(i))
    all_q = np.concatenate([stage_q, q[None]], 0)
    elbows, wrists, grasps = _forward_points(arm, all_q.reshape(-1, 7),
                                             np.concatenate([h2g] * 4, 0))
    elbows, wrists, grasps = (elbows.reshape(4, n, 3), wrists.reshape(4, n, 3),
                              grasps.reshape(4, n, 4, 4))
    grasp = grasps[3]
    pos_err = np.empty(n)
    ori_err = np.empty(n)
    swivel.task_errors_batch(e.kind, e.position, e.rotation, e.vector, grasp, pos_err, ori_err)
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
    grasp_points = grasps[..., :3, 3]
    if arm.side == "left":
        elbows, wrists, grasp_points = (elbows @ MIRROR_X, wrists @ MIRROR_X,
                                        grasp_points @ MIRROR_X)
        grasp = grasp.copy()
        grasp[:, :3, :3] = mirror_rotation(grasp[:, :3, :3])
        grasp[:, :3, 3] = grasp[:, :3, 3] @ MIRROR_X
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


def _forward_points(arm: Arm, q: np.ndarray, hand2grasp: np.ndarray | None = None):
    """Elbow, wrist and grasp frame of right-frame postures ``(m, 7)`` (compiled); with
    ``hand2grasp`` (m, 4, 4) each posture's own (fingers curled by a grasp's freedom)."""
    m = len(q)
    elbow, wrist, grasp = np.empty((m, 3)), np.empty((m, 3)), np.empty((m, 4, 4))
    if hand2grasp is None:
        swivel.forward_batch(arm.kernel, np.ascontiguousarray(q), elbow, wrist, grasp)
        return elbow, wrist, grasp
    swivel.forward_batch(arm.kernel.bare_hand(), np.ascontiguousarray(q), elbow, wrist,
                         grasp)  # the hand frames
    return elbow, wrist, grasp @ hand2grasp


def _check(arm: Arm, q: np.ndarray, t: _TargetArrays, hand2grasp: np.ndarray | None = None):
    """Position (m) and orientation (deg) errors of right-frame postures for their targets."""
    _, _, grasp = _forward_points(arm, q, hand2grasp)
    n = len(q)
    pos_err, ori_err = np.empty(n), np.empty(n)
    swivel.task_errors_batch(t.kind, t.position, t.rotation, t.vector, grasp, pos_err, ori_err)
    return pos_err, np.degrees(ori_err), grasp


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
    pivot: np.ndarray = None  # the knuckle the curl turns about (hand frame)

    def hand2grasp(self, k: int) -> np.ndarray:
        """Candidate k's hand-to-grasp transform (its fingers as it has them)."""
        theta = np.zeros((1, _freedom.N_PARAMS))
        theta[0, _freedom.FLEX] = self.flex[k]
        return _flexed_hand2grasp(self.arm, theta, self.pivot[None])[0]

    def __len__(self) -> int:
        return len(self.cost)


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
    q_sel = q[ki, di]
    rot = np.empty((k, 3, 3))
    gpos = np.empty((k, 3))
    _freedom.grasp_frames_batch(per_frame, flip_of, thetas, rot, gpos)
    turn = np.degrees(rotation_angle(rot[ki], chosen_rot[None]))
    elbows, wrists, _ = _forward_points(arm, q_sel)
    sw = _swivel_deg(elbows, wrists)
    chosen_sw = solution.swivel_deg
    return Candidates(
        q_deg=np.degrees(q_sel), cost=cost[ki, di],
        swivel_change_deg=(sw - chosen_sw + 180.0) % 360.0 - 180.0,
        turn_deg=turn, slide_mm=(thetas[ki, _freedom.SLIDE] - chosen[_freedom.SLIDE]) * 1000,
        flipped=flip_of[ki] != chosen_flip, flex=thetas[ki, _freedom.FLEX], arm=arm,
        pivot=t.flex_pivot[0].copy(), frame=ki)


def solution_at(arm: Arm, base: Solution, q_deg, hand2grasp=None) -> Solution:
    """The solution of another in-limit posture ``q_deg`` of the same target (a collision-free
    one from :func:`candidate_postures`, exact on an admissible grasp frame, its hand
    ``hand2grasp``: the candidate's): its frames by the forward kinematics, ``base``'s
    stages (how the algorithm got to the natural one)."""
    q = np.radians(np.asarray(q_deg, dtype=float))
    h2g = arm.hand2grasp if hand2grasp is None else np.asarray(hand2grasp, dtype=float)
    elbow, wrist, grasp = _forward_points(arm, q[None], h2g[None])
    swivel_deg = float(_swivel_deg(elbow, wrist)[0])
    at_limit = (np.abs(q - arm.lower) < AT_LIMIT_TOL_RAD) | (np.abs(q - arm.upper)
                                                             < AT_LIMIT_TOL_RAD)
    if arm.side == "left":
        elbow, wrist = elbow @ MIRROR_X, wrist @ MIRROR_X
        grasp = grasp.copy()
        grasp[:, :3, :3] = mirror_rotation(grasp[:, :3, :3])
        grasp[:, :3, 3] = grasp[:, :3, 3] @ MIRROR_X
    return dataclasses.replace(
        base, q=np.degrees(q), elbow=elbow[0], wrist=wrist[0], grasp=grasp[0],
        swivel_deg=swivel_deg,
        joints_at_limit=tuple(n for n, m in zip(JOINT_NAMES, at_limit, strict=True) if m),
        note="", hand2grasp=h2g)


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
    swivel_postures(arm, solve(arm, Target(p)).grasp, [0.0, 30.0])
