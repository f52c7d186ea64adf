"""The hand's freedom at a grasp, and the most natural posture within it (stage 3).

A real hand does not need one exact frame to operate a control: a fingertip presses a button
from anywhere within a cone about its normal and may roll about the finger; a power grip
holds a bar thumb left or thumb right, anywhere along it, from any side; a pinch takes a
knob from any side around its axis. A :class:`Freedom` describes that admissible set about a
target's nominal grasp frame ``N``::

    R(theta) = N_flip Rz(around) Rcone(tilt) Rx(spin),     p(theta) = p + slide * u

``N_flip`` is ``N`` or, where the grasp may be taken either way round, ``N Rz(pi)`` (the
x-axis reversed: a handle held thumb towards either end) or ``N Rx(pi)`` (the z-axis
reversed: a knob approached from either end of its axis, whichever way its axis points);
``Rz(around)`` turns the grasp about the nominal z-axis (a knob's axis for a pinch);
``Rcone`` tilts the x-axis by up to ``cone`` in any direction (the rotation
``exp([0, tilt_y, tilt_z]x)``); ``Rx(spin)`` turns the hand about its grasp x-axis; the grasp
point may slide along ``u`` (a handle's axis) by up to ``slide`` either way; and the fingers
may curl more or less than the grasp mode's modelled posture (``flex``: the grasp frame turned
about the hand's radial axis through the index's knuckle, the pivot, in the hand frame).

The seed paper's stage 3 turns the hand "from the functional position ... to align the grasp
frame", the elbow swivel invoked where the wrist needs it. With freedom that becomes: the
posture in the admissible set, and on its elbow swivel circle, that minimises the paper's
preference as a cost (``docs/posture-engine.md``)::

    J = (swivel - estimate)^2 / s_sw^2 + sum_wrist (q_j - functional_j)^2 / s_j^2
        + sum_all joints B(q_j) + w_tilt (|tilt| / cone)^2 + w_slide (slide / L)^2

with ``B`` a penalty rising from zero over the last ``LIMIT_ZONE`` of a joint's range to
``LIMIT_PENALTY`` at the limit (away from the limits, then the wrist nearest functional).
Every posture evaluated is the exact closed-form posture of ``swivel`` (the grasp frame on the
target, all seven joints from the swivel family): only the free parameters and the swivel
are searched, by damped Gauss-Newton (Levenberg-Marquardt) from the paper's own start (the
functional wrist's grasp frame projected onto the admissible set: the paper's x'' for a
pinch), plus the other way round and the other side, so the chosen posture moves smoothly with
the target and jumps only where two postures are equally natural or a limit ends one: then the
runner-up's cost says so (``alt_cost``).

Right-arm shoulder frame, metres and radians; compiled with numba (the helpers of ``swivel``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import NamedTuple

import numpy as np

from workbench.core import swivel
from workbench.core.arm import ArmKernel
from workbench.core.swivel import (
    _ALL_MASK,
    _CACHE,
    _estimate,
    _family,
    _grasp_rotation,
    _hand_family,
    _inside_either,
    _mm,
    _mmt,
    _mv,
    _rot_x,
    _rot_z,
    _solve_pose,
    _solve_position,
    _wrap,
    njit,
)
from workbench.core.transforms import MIRROR_X, check_unit_vector

__all__ = [
    "AMBIGUOUS_COST",
    "FULL_TURN",
    "LIMIT_PENALTY",
    "LIMIT_ZONE",
    "SCALE_SWIVEL",
    "SCALE_WRIST",
    "Freedom",
    "FreedomTarget",
    "FreedomTargets",
    "candidates_batch",
    "grasp_frames_batch",
    "solve_free_batch",
]

#: A full turn: a free rotation (periodic).
FULL_TURN = (-math.pi, math.pi)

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

# Parameter slots of theta.
AROUND, TILT_Y, TILT_Z, SPIN, SLIDE, FLEX = 0, 1, 2, 3, 4, 5
N_PARAMS = 6
FIXED, BOUNDED, PERIODIC = 0, 1, 2
#: What a grasp taken "the other way round" reverses (flip codes 0, 1, 2 for the kernel).
FLIPS = (None, "axis", "approach")


def _range(value, name: str):
    if value is None:
        return None
    lo, hi = (float(v) for v in value)
    if not (np.isfinite(lo) and np.isfinite(hi)) or lo > hi:
        raise ValueError(f"{name}: expected a (low, high) range in radians, got {value!r}")
    if hi - lo > 2.0 * math.pi + 1e-9:
        raise ValueError(f"{name}: a range wider than a full turn, got {value!r}")
    return (lo, hi)


@dataclass(frozen=True)
class Freedom:
    """How the hand may turn and slide about a target's nominal grasp frame (radians, metres).

    Attributes
    ----------
    around : (low, high) or None
        Rotation about the nominal z-axis (a pinched knob taken from any side: ``FULL_TURN``).
    cone : float
        How far the grasp x-axis may tilt from its nominal direction, in any direction.
    spin : (low, high) or None
        Rotation about the grasp x-axis (``FULL_TURN``: free, as a handle in a power grip).
    flip : {None, "axis", "approach"}
        The grasp may also be taken the other way round: ``"axis"`` reverses the grasp
        x-axis (a handle held thumb towards either end), ``"approach"`` the z-axis (a knob
        pinched from either end of its axis).
    slide : float
        How far the grasp point may move either way along ``slide_axis``.
    slide_axis : (3,) float or None
        Unit vector, the target's frame; needed when ``slide > 0``.
    flex : (low, high) or None
        How much more (+) or less (-) the fingers may curl than the mode's posture.
    flex_pivot : (3,) float or None
        The knuckle the grasp frame turns about with ``flex``, in the (right) hand frame (m).
    """

    around: tuple[float, float] | None = None
    cone: float = 0.0
    spin: tuple[float, float] | None = None
    flip: str | None = None
    slide: float = 0.0
    slide_axis: np.ndarray | None = None
    flex: tuple[float, float] | None = None
    flex_pivot: np.ndarray | None = None

    def __post_init__(self):
        object.__setattr__(self, "around", _range(self.around, "around"))
        object.__setattr__(self, "spin", _range(self.spin, "spin"))
        object.__setattr__(self, "flex", _range(self.flex, "flex"))
        if self.flex is not None:
            if self.flex_pivot is None:
                raise ValueError("flex_pivot: needed with flex (the knuckle, hand frame, m)")
            pivot = np.asarray(self.flex_pivot, dtype=float).reshape(-1)
            if pivot.shape != (3,) or not np.all(np.isfinite(pivot)) \
                    or np.linalg.norm(pivot) > 0.3:
                raise ValueError(f"flex_pivot: expected a point of the hand (3 numbers, "
                                 f"metres), got {self.flex_pivot!r}")
            object.__setattr__(self, "flex_pivot", pivot)
        for name, hi in (("cone", math.pi / 2), ("slide", 1.0)):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int | float | np.floating) \
                    or not np.isfinite(v) or not 0.0 <= v <= hi:
                raise ValueError(f"{name}: must be between 0 and {hi:g}, got {v!r}")
            object.__setattr__(self, name, float(v))
        if self.flip not in FLIPS:
            raise ValueError(f"flip: must be one of {FLIPS}, got {self.flip!r}")
        if self.slide > 0.0:
            if self.slide_axis is None:
                raise ValueError("slide_axis: needed when slide > 0")
            object.__setattr__(self, "slide_axis", check_unit_vector(self.slide_axis,
                                                                     "slide_axis"))
        elif self.slide_axis is not None:
            object.__setattr__(self, "slide_axis", check_unit_vector(self.slide_axis,
                                                                     "slide_axis"))

    @property
    def is_fixed(self) -> bool:
        return (self.around is None and self.cone == 0.0 and self.spin is None
                and self.flip is None and self.slide == 0.0 and self.flex is None)

    def describe(self) -> str:
        """The freedom in words, for people (degrees, millimetres): what a search over it
        covered. ``""`` when the hand has none."""
        def turn(r):
            return r is not None and r[1] - r[0] >= 2.0 * math.pi - 1e-9

        def span(r):
            lo, hi = math.degrees(r[0]), math.degrees(r[1])
            if abs(lo + hi) < 0.5:
                return f"up to {hi:.0f} deg either way"
            return f"{lo:+.0f} to {hi:+.0f} deg"

        parts = []
        if self.around is not None:
            parts.append("from any side" if turn(self.around) else
                         f"turned {span(self.around)} around the target")
        if self.flip == "axis":
            parts.append("either way round")
        elif self.flip == "approach":
            parts.append("from either end")
        if self.spin is not None:
            parts.append("any roll" if turn(self.spin) else f"rolled {span(self.spin)}")
        if self.cone > 0.0:
            parts.append(f"tilted up to {math.degrees(self.cone):.0f} deg")
        if self.slide > 0.0:
            parts.append(f"up to {self.slide * 1000.0:.0f} mm along it")
        if self.flex is not None:
            lo, hi = (math.degrees(v) for v in self.flex)
            parts.append(f"the fingers {-lo:.0f} deg straighter to {hi:.0f} deg more curled")
        return ", ".join(parts)

    def rotated(self, rotation: np.ndarray) -> Freedom:
        """The same freedom in another frame (only the slide axis is a vector)."""
        if self.slide_axis is None:
            return self
        return replace(self, slide_axis=np.asarray(rotation, float) @ self.slide_axis)

    def mirrored(self) -> Freedom:
        """The same freedom for the other arm (docs/kinematics.md: a left target is solved on
        its mirror image, rotations ``M R D``): conjugation by ``D`` reverses the rotations
        about the grasp x- and z-axes, and mirrors the slide axis."""
        def neg(r):
            return None if r is None else (-r[1], -r[0])

        return replace(self, around=neg(self.around), spin=neg(self.spin),
                       slide_axis=None if self.slide_axis is None
                       else MIRROR_X @ self.slide_axis)

    def spec(self) -> tuple[np.ndarray, float, float, bool, np.ndarray]:
        """``(slots (6, 3) [kind, low, high], cone, slide, flip code, slide_axis, pivot)``
        for the kernel (flip code: 0 none, 1 the x-axis, 2 the z-axis)."""
        slots = np.zeros((N_PARAMS, 3))
        for slot, r in ((AROUND, self.around), (SPIN, self.spin)):
            if r is not None:
                periodic = r[1] - r[0] >= 2.0 * math.pi - 1e-9
                slots[slot] = (PERIODIC if periodic else BOUNDED, r[0], r[1])
        if self.cone > 0.0:
            slots[TILT_Y] = slots[TILT_Z] = (BOUNDED, -self.cone, self.cone)
        if self.slide > 0.0:
            slots[SLIDE] = (BOUNDED, -self.slide, self.slide)
        if self.flex is not None:
            slots[FLEX] = (BOUNDED, self.flex[0], self.flex[1])
        axis = np.zeros(3) if self.slide_axis is None else self.slide_axis
        pivot = np.zeros(3) if self.flex_pivot is None else self.flex_pivot
        return slots, self.cone, self.slide, FLIPS.index(self.flip), axis, pivot


class FreedomTargets(NamedTuple):
    """Targets with freedom as the compiled search takes them, one a row (``posture`` builds
    them from :meth:`Freedom.spec`): the nominal grasp frame and what the hand may do about
    it. One argument read by field name, where the loose arrays (seven of them, four of the
    same shape) could be passed in a wrong order unnoticed."""

    position: np.ndarray  # (n, 3) the nominal grasp point
    nominal: np.ndarray  # (n, 3, 3) the nominal grasp frame N
    slots: np.ndarray  # (n, N_PARAMS, 3): per parameter slot (kind, low, high)
    cone: np.ndarray  # (n,) radians
    slide: np.ndarray  # (n,) metres either way
    flip: np.ndarray  # (n,) int: the flip code the grasp allows (0: one way round only)
    slide_axis: np.ndarray  # (n, 3) unit, the target's frame
    flex_pivot: np.ndarray  # (n, 3) the knuckle the fingers curl about, hand frame (m)


class FreedomTarget(NamedTuple):
    """One row of :class:`FreedomTargets` (``_target_at``), the fields singular."""

    position: np.ndarray
    nominal: np.ndarray
    slots: np.ndarray
    cone: float
    slide: float
    flip: int
    slide_axis: np.ndarray
    flex_pivot: np.ndarray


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


@njit(cache=_CACHE)
def _rodrigues(ax, ay, az, angle):
    """Rotation by ``angle`` about the unit axis (ax, ay, az)."""
    c, s = math.cos(angle), math.sin(angle)
    t = 1.0 - c
    out = np.empty((3, 3))
    out[0, 0] = c + ax * ax * t
    out[0, 1] = ax * ay * t - az * s
    out[0, 2] = ax * az * t + ay * s
    out[1, 0] = ay * ax * t + az * s
    out[1, 1] = c + ay * ay * t
    out[1, 2] = ay * az * t - ax * s
    out[2, 0] = az * ax * t - ay * s
    out[2, 1] = az * ay * t + ax * s
    out[2, 2] = c + az * az * t
    return out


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
    """R(theta) (returned) and p(theta) (into pos_out) of the module docstring, the grasp
    taken the way round ``flip`` (0, or the target's flip code)."""
    position, slide_axis = target.position, target.slide_axis
    r = _flipped(target.nominal, flip)
    if theta[AROUND] != 0.0:
        r = _mm(r, _rot_z(theta[AROUND]))
    tilt = math.hypot(theta[TILT_Y], theta[TILT_Z])
    if tilt > 1e-12:
        r = _mm(r, _rodrigues(0.0, theta[TILT_Y] / tilt, theta[TILT_Z] / tilt, tilt))
    if theta[SPIN] != 0.0:
        r = _mm(r, _rot_x(theta[SPIN]))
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
    wrist = pos - _mv(hand_rot, ht)
    q_est = np.empty(7)
    elbow_est = _estimate(wrist, arm.upper_arm_m, arm.functional_wrist, q_est)
    g_fore = np.array([0.0, 0.0, -arm.forearm_m])
    ok, q3, _, phi_ref, ca, cb, cc = _family(arm, wrist, g_fore, q_est[3], elbow_est)
    return ok, phi_ref, _hand_family(q3, ca, cb, cc, hand_rot)


@njit(cache=_CACHE)
def _posture(arm, target, theta, delta, flip, q_out):
    """The exact posture holding grasp frame R(theta) at p(theta) with the elbow ``delta``
    from the estimate's swivel: (reachable, inside the limits, the estimate's swivel)."""
    ok, phi_ref, family = _frame_family(arm, target, theta, flip)
    swivel._angles_at(family, delta, q_out)
    inside = ok and _inside_either(q_out, arm.lower, arm.upper, _ALL_MASK)
    return ok, inside, phi_ref


@njit(cache=_CACHE, inline="always")
def _residuals(arm, target, q, delta, theta, theta_ref, r):
    """The cost's residuals of posture q (swivel offset ``delta``, grasp parameters
    ``theta``) into r; returns the cost, their sum of squares (module docstring)."""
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
#: The search stops when a step gains less than this fraction of the cost (plus one).
_CONVERGED = 1e-9
_STEP = 1e-5


@njit(cache=_CACHE)
def _optimise(arm, target, theta0, theta_ref, delta0, flip, free, n_free, theta_out, q_out):
    """Levenberg-Marquardt over the free slots (``free[:n_free]``) and the swivel offset from
    a start (theta0, delta0); returns (cost, inside the limits, the estimate's swivel) of the
    best posture, written to theta_out and q_out. A start inside the limits never leaves
    them."""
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
    ok, inside, phi = _posture(arm, target, theta, delta, flip, q)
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
            okk, ink, phik = _posture(arm, target, thk, dk, flip, qk)
            if okk and (ink or not inside):
                ck = _residuals(arm, target, qk, dk, thk, theta_ref, rk)
                if ck < cost:
                    gain = cost - ck
                    for k in range(nv):
                        x[k] = xk[k]
                    for i in range(_N_RESIDUALS):
                        r[i] = rk[i]
                    q[:] = qk
                    theta[:] = thk
                    delta = dk
                    cost, inside, phi = ck, ink, phik
                    lam = max(lam / 3.0, 1e-9)
                    improved = gain > _CONVERGED * (1.0 + cost)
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


@njit(cache=_CACHE)
def _distinct(qa, qb):
    """Whether two postures differ by more than 10 deg in some joint."""
    for j in range(7):
        if abs(_wrap(qa[j] - qb[j])) > math.radians(10.0):
            return True
    return False


@njit(cache=_CACHE)
def _solve_free(arm, g_fore_functional, target, stage_q, stage_sw, theta_out):
    """Stages 1-3 for one target with freedom (a ``FreedomTarget``); returns (feasible,
    flipped, cost, alt_cost)."""
    # The functional wrist's posture at the grasp point (position only): its grasp frame is
    # where the paper's stage 3 starts turning the hand from.
    sq = np.empty((3, 7))
    ss = np.empty(3)
    centre = target.position.copy()
    _solve_position(arm, arm.functional_wrist, g_fore_functional, centre, sq, ss)
    g_f = _grasp_rotation(sq[2], arm.hand2grasp_rotation)
    slots, flip_ok = target.slots, target.flip
    free = np.empty(N_PARAMS, dtype=np.int64)
    n_free = 0
    for s in range(N_PARAMS):
        if slots[s, 0] != FIXED:
            free[n_free] = s
            n_free += 1
    best_cost, alt_cost = 1e301, 1e301
    best_q = np.zeros(7)
    best_theta = np.zeros(N_PARAMS)
    best_flip, best_inside = 0, False
    best_swivel = 0.0
    theta0 = np.empty(N_PARAMS)
    theta = np.empty(N_PARAMS)
    q = np.empty(7)
    found = np.zeros((32, 7))
    costs = np.full(32, 1e301)
    n_found = 0
    # Starts per way round: the paper's (the functional hand's frame projected onto the
    # set) and the best of a coarse sweep of the freedom (the basin of a way of holding far
    # from it: overhand, underhand...); where no search ends inside the limits, a fine sweep.
    th = np.empty(N_PARAMS)
    pos = np.empty(3)
    for fine in (False, True):
        if fine and best_inside:
            break
        for f in range(2 if flip_ok != 0 else 1):
            flip = f * flip_ok
            _start(target, flip, g_f, theta0)
            for from_sweep in (False, True):
                if fine and not from_sweep:
                    continue
                if from_sweep:
                    _, ok0, d0 = _sweep(arm, target, flip, theta0, fine, th)
                    if not ok0:
                        continue
                else:  # the swivel nearest the estimate inside the limits (stages 2-3)
                    th[:] = theta0
                    rot = _grasp_frame(target, th, flip, pos)
                    feasible0, d0 = _solve_pose(_hand_arm(arm, target, th), pos, rot, sq, ss,
                                                False)
                    if not feasible0:
                        d0 = 0.0
                cost, inside, phi, delta = _optimise(arm, target, th, theta0, d0, flip, free,
                                                     n_free, theta, q)
                if not inside:
                    continue
                if n_found < 32:
                    found[n_found] = q
                    costs[n_found] = cost
                    n_found += 1
                if cost < best_cost:
                    best_cost = cost
                    best_q[:] = q
                    best_theta[:] = theta
                    best_flip, best_inside = flip, inside
                    best_swivel = phi + delta
    for i in range(n_found):
        if costs[i] < alt_cost and costs[i] >= best_cost and _distinct(found[i], best_q):
            alt_cost = costs[i]
    # The stages: 1-2 of the chosen grasp frame as for any full pose, 3 the chosen posture.
    pos = np.empty(3)
    rot = _grasp_frame(target, best_theta, best_flip, pos)
    _solve_pose(_hand_arm(arm, target, best_theta), pos, rot, stage_q, stage_sw, True)
    if best_inside:
        stage_q[2] = best_q
        stage_sw[2] = best_swivel
    theta_out[:] = best_theta
    return best_inside, best_flip, best_cost, alt_cost


@njit(cache=_CACHE)
def solve_free_batch(arm, g_fore_functional, targets, stage_q, stage_sw, feasible, flipped,
                     theta, cost, alt_cost):
    """Targets with freedom (``FreedomTargets``, n of them) of ``arm`` (an ``ArmKernel``;
    ``g_fore_functional``: its grasp point from the elbow in the forearm frame with the
    wrist functional) -> stage_q (3, n, 7), stage_sw (3, n), feasible, flipped (the way
    round chosen: 0 or the target's flip code), theta (n, N_PARAMS), cost and the
    runner-up's cost (n,)."""
    sq = np.empty((3, 7))
    ss = np.empty(3)
    th = np.empty(N_PARAMS)
    for i in range(targets.position.shape[0]):
        ok, fl, c, ac = _solve_free(arm, g_fore_functional, _target_at(targets, i), sq, ss, th)
        feasible[i] = ok
        flipped[i] = fl
        cost[i] = c
        alt_cost[i] = ac
        theta[i] = th
        for k in range(3):
            stage_q[k, i] = sq[k]
            stage_sw[k, i] = ss[k]


@njit(cache=_CACHE)
def grasp_frames_batch(targets, flips, theta, rot_out, pos_out):
    """The grasp frames R(theta), p(theta) of solved targets (``FreedomTargets``; ``flips``:
    the way round each was taken), for errors and reports."""
    pos = np.empty(3)
    for i in range(targets.position.shape[0]):
        rot_out[i] = _grasp_frame(_target_at(targets, i), theta[i], flips[i], pos)
        pos_out[i] = pos


@njit(cache=_CACHE)
def candidates_batch(arm, targets, theta_ref, thetas, flips, deltas, q_out, cost_out,
                     inside_out):
    """Postures over a grid of the freedom (thetas (K, 6), flips (K,): the way round; one
    row of ``targets`` for each, the target they vary) and of swivel offsets from each
    frame's estimate (deltas (D,)): q_out (K, D, 7), their naturalness costs and whether
    each is inside the limits (K, D): the candidates a collision-free search tries, most
    natural first."""
    r = np.empty(_N_RESIDUALS)
    lower, upper = arm.lower, arm.upper
    for k in range(thetas.shape[0]):
        target = _target_at(targets, k)
        ok, _, family = _frame_family(arm, target, thetas[k], flips[k])
        for d in range(deltas.shape[0]):
            q = q_out[k, d]
            swivel._angles_at(family, deltas[d], q)
            inside = ok and _inside_either(q, lower, upper, _ALL_MASK)
            inside_out[k, d] = inside
            cost_out[k, d] = _residuals(arm, target, q, deltas[d], thetas[k], theta_ref,
                                        r) if ok else 1e301
