"""What the posture engine is asked: where the grasp frame must go (:class:`Target`: a full
pose, an axis, a rod to hold across, a grasp with the hand's freedom, or a position alone),
and many targets as the arrays the engine works on (``_as_arrays``): in the right arm's
shoulder frame (a left arm's targets mirrored), each with its kind and, where the hand is
left free, the nominal frame and freedom the freedom search takes. Metres and radians.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from workbench.core import freedom as _freedom
from workbench.core.freedom import Freedom
from workbench.core.kinematics import mirror_rotation
from workbench.core.transforms import MIRROR_X, check_finite, check_rotation, check_unit_vector

__all__ = ["MAX_TARGET_DISTANCE_M", "Target"]

#: How far from the shoulder a target may be (m, each coordinate). An arm reaches under
#: 1 m; a kilometre is still solved (as out of reach) in ordinary floating point, while
#: 1e300 m overflows the squares of the reach test.
MAX_TARGET_DISTANCE_M = 1000.0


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


_AXIS_FREEDOM = Freedom(spin=_freedom.FULL_TURN)
_PERPENDICULAR_FREEDOM = Freedom(around=_freedom.FULL_TURN, spin=_freedom.FULL_TURN)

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


def _as_target(i: int, t) -> Target:
    """``targets[i]`` of a sequence: a :class:`Target`, or a position taken as one."""
    if isinstance(t, Target):
        return t
    try:
        return Target(position=t)
    except ValueError as exc:
        raise ValueError(f"targets[{i}]: {exc}") from None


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
        items = [_as_target(i, t) for i, t in enumerate(targets)]
        n = len(items)
        kind = np.array([_KINDS.index(t.kind) for t in items], dtype=int)
        arrays = _TargetArrays(kind, np.array([t.position for t in items]).reshape(n, 3),
                               np.broadcast_to(np.eye(3), (n, 3, 3)).copy(), np.zeros((n, 3)))
        for code, field, out in ((_POSE, "rotation", arrays.rotation),
                                 (_GRASP, "rotation", arrays.rotation),
                                 (_AXIS, "axis", arrays.vector),
                                 (_PERPENDICULAR, "perpendicular_to", arrays.vector)):
            idx = np.flatnonzero(kind == code)
            if len(idx):
                out[idx] = [getattr(items[i], field) for i in idx]
        for i in np.flatnonzero(kind == _GRASP):
            arrays.set_freedom(i, items[i].freedom)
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
