"""What the hand may do at a grasp: the admissible grasp frames about a target's nominal one.

A :class:`Freedom` says how far the hand may turn about the nominal frame's axes, tilt its
x-axis, slide along a handle and curl its fingers, and whether it may take the grasp the
other way round: the parameters ``theta`` of ``R(theta)`` and ``p(theta)`` (``freedom``'s
docstring), checked, in words (:meth:`Freedom.describe`), for the other arm
(:meth:`Freedom.mirrored`) and as the compiled search takes them (:meth:`Freedom.spec`: the
slots of ``theta``; a row of :class:`FreedomTargets`). Plain Python: ``freedom`` finds the
most natural posture within it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import NamedTuple

import numpy as np

from workbench.core.transforms import MIRROR_X, check_unit_vector

__all__ = ["FULL_TURN", "Freedom", "FreedomTarget", "FreedomTargets"]

#: A full turn: a free rotation (periodic).
FULL_TURN = (-math.pi, math.pi)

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
    """Targets with freedom as the compiled search takes them, one a row (``targets`` builds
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
