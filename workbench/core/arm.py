"""The 7-DOF human arm: segment lengths, joint order and joint limits.

The joint order, axes and signs are those of ``docs/kinematics.md``; the limits and their
sources are in ``docs/sources.md`` (Joint ranges). Range of motion barely correlates with
body size (Brolin), so every manikin gets the same limits.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from functools import cached_property
from typing import NamedTuple

import numpy as np

from workbench.core.transforms import check_transform

__all__ = [
    "FUNCTIONAL_WRIST_DEG",
    "HUMERUS_BACK_LIMIT",
    "HUMERUS_BACK_TILT",
    "JOINT_LABELS",
    "JOINT_NAMES",
    "JOINT_SHORT",
    "LIMIT_NAMES",
    "LOWER_LIMITS_DEG",
    "SECOND_BRANCH_FLEXION",
    "SIDES",
    "SOLVABLE_RANGES_DEG",
    "UPPER_LIMITS_DEG",
    "Arm",
    "ArmKernel",
    "humerus_back_margin",
    "other_shoulder_branch",
    "shoulder_chart_ok",
]

#: Joint order of every joint-angle vector in the workbench.
JOINT_NAMES: tuple[str, ...] = (
    "shoulder_flexion",
    "shoulder_abduction",
    "humeral_rotation",
    "elbow_flexion",
    "forearm_pronation",
    "wrist_flexion",
    "wrist_abduction",
)

#: What a person reads: the positive direction of each joint first.
JOINT_LABELS: tuple[str, ...] = (
    "Shoulder flexion (+) / extension (-)",
    "Shoulder abduction (+) / adduction (-)",
    "Humeral rotation, internal (+) / external (-)",
    "Elbow flexion",
    "Forearm pronation (+) / supination (-)",
    "Wrist flexion (+) / extension (-)",
    "Wrist radial (+) / ulnar (-) deviation",
)

#: Short names for sentences, and what each joint's lower and upper limits are called.
JOINT_SHORT: tuple[str, ...] = (
    "shoulder flexion", "shoulder abduction", "humeral rotation", "elbow flexion",
    "forearm rotation", "wrist flexion", "wrist deviation",
)
LIMIT_NAMES: tuple[tuple[str, str], ...] = (
    ("extension", "flexion"), ("adduction", "abduction"),
    ("external rotation", "internal rotation"), ("extension", "flexion"),
    ("supination", "pronation"), ("extension", "flexion"),
    ("ulnar deviation", "radial deviation"),
)

# AAOS column of Norkin & White Table A.1 [ROM], abduction to its anatomical 180 deg (the
# engine solves both shoulder branches); adduction 45 deg past the sagittal plane, an
# estimate (docs/sources.md, Joint ranges).
LOWER_LIMITS_DEG = np.array([-60.0, -45.0, -90.0, 0.0, -80.0, -70.0, -30.0])
UPPER_LIMITS_DEG = np.array([180.0, 180.0, 70.0, 150.0, 80.0, 80.0, 20.0])
LOWER_LIMITS_DEG.setflags(write=False)
UPPER_LIMITS_DEG.setflags(write=False)

#: How far behind the body the upper arm may point: one limit on its direction u (unit,
#: shoulder to elbow) that no single joint range expresses, since the X-Y'-Z'' angles of an
#: arm pointing straight back (flexion 90, abduction 180) are each inside their ranges:
#: ``u_y - HUMERUS_BACK_TILT u_z >= -HUMERUS_BACK_LIMIT``. With 0.5 and 0.7 it allows the
#: AAOS horizontal extension of 45 deg behind the frontal plane with the arm at shoulder
#: height (docs/sources.md, Joint ranges) and the 60 deg of extension of the hanging arm,
#: and forbids the arm behind the shoulders at or above their height: an ESTIMATE fitted to
#: those two figures.
HUMERUS_BACK_TILT = 0.5
HUMERUS_BACK_LIMIT = 0.7


def humerus_back_margin(q) -> np.ndarray:
    """``u_y - HUMERUS_BACK_TILT u_z + HUMERUS_BACK_LIMIT`` of postures ``q`` (radians,
    ``(..., 7)``): negative where the upper arm points further behind the body than an arm
    can. ``u = (sin q1, sin q0 cos q1, -cos q0 cos q1)`` (docs/kinematics.md)."""
    q = np.asarray(q, dtype=float)
    c1 = np.cos(q[..., 1])
    return (np.sin(q[..., 0]) * c1 + HUMERUS_BACK_TILT * np.cos(q[..., 0]) * c1
            + HUMERUS_BACK_LIMIT)


#: An abduction beyond 90 deg is read only with the flexion within this (radians).
SECOND_BRANCH_FLEXION = np.radians(45.0)


def shoulder_chart_ok(q) -> np.ndarray:
    """Whether the shoulder angles of postures ``q`` (radians, ``(..., 7)``) are read on the
    chart their limits are meant for. An abduction beyond 90 deg (the shoulder's second
    branch, docs/kinematics.md) is the arm raised out to the side above the horizontal, the
    motion the 180 deg of abduction is measured on, and is read so only with the flexion
    within 45 deg of the frontal plane: further round, the X-Y'-Z'' angles near their
    singularity (the arm out sideways) read a humerus turned half round on itself as inside
    its rotation range, and the first branch, where it is outside, is the one that holds."""
    q = np.asarray(q, dtype=float)
    return (np.abs(q[..., 1]) <= np.pi / 2 + 1e-12) \
        | (np.abs(q[..., 0]) <= SECOND_BRANCH_FLEXION + 1e-12)


def other_shoulder_branch(q) -> np.ndarray:
    """The other X-Y'-Z'' reading of the same shoulder frame: (q0 + pi, pi - q1, q2 + pi),
    wrapped into (-pi, pi] (docs/kinematics.md; the elbow and wrist angles unchanged)."""
    out = np.array(q, dtype=float, copy=True)

    def wrap(a):
        return (a + np.pi) % (2.0 * np.pi) - np.pi

    out[..., 0] = wrap(out[..., 0] + np.pi)
    out[..., 1] = wrap(np.pi - out[..., 1])
    out[..., 2] = wrap(out[..., 2] + np.pi)
    return out


#: The functional wrist position (the seed paper, section 3.3): forearm neutral,
#: 20 deg extension, 10 deg adduction (ulnar deviation).
FUNCTIONAL_WRIST_DEG = np.array([0.0, -20.0, -10.0])
FUNCTIONAL_WRIST_DEG.setflags(write=False)

SIDES = ("right", "left")

#: The joint ranges the engine can honour (degrees): each joint is read from the arm's
#: rotations as an atan2 (a full turn), shoulder abduction as an asin on either of the
#: shoulder's two branches (a full turn too), wrist flexion as an asin on one branch only
#: (+-90 deg: a wrist flexed further is the same hand reached with the forearm turned a half
#: turn), and the elbow from the law of cosines (0-180 deg; a hyperextension of up to
#: 30 deg is allowed for).
SOLVABLE_RANGES_DEG = np.array([[-180.0, 180.0], [-180.0, 180.0], [-180.0, 180.0],
                                [-30.0, 180.0], [-180.0, 180.0], [-90.0, 90.0],
                                [-180.0, 180.0]])
SOLVABLE_RANGES_DEG.setflags(write=False)


def _readonly(a) -> np.ndarray:
    arr = np.array(a, dtype=float)
    arr.setflags(write=False)
    return arr


_IDENTITY = _readonly(np.eye(3))
_ORIGIN = _readonly(np.zeros(3))


class ArmKernel(NamedTuple):
    """An arm as the compiled posture kernels (``swivel``, ``freedom``) take it: one argument
    whose fields they read by name, where a list of loose lengths and arrays let two of the
    same type swap silently. Built once per arm (:attr:`Arm.kernel`): floats and read-only
    C-contiguous arrays, the one field typing numba compiles the kernels for (another, a
    writable array say, compiles them again).

    numba compiles code that reads these fields by position, and its cache knows the class by
    name and the fields by type: fields renamed or reordered without changing their types
    would load stale machine code. So a change here must drop the cached kernels, and
    ``_kernel_cache`` stamps this module's source for that reason.
    """

    upper_arm_m: float
    forearm_m: float
    lower: np.ndarray  # (7,) joint limits, radians
    upper: np.ndarray  # (7,)
    functional_wrist: np.ndarray  # (3,) radians, inside the limits
    hand2grasp_rotation: np.ndarray  # (3, 3): the grasp frame's axes in the hand frame
    hand2grasp_offset: np.ndarray  # (3,): the grasp point in the hand frame (m)

    def bare_hand(self) -> ArmKernel:
        """The same arm with the grasp frame on the hand frame: forward kinematics of the hand
        itself, for postures that each hold their own grasp (fingers curled by a freedom)."""
        return self._replace(hand2grasp_rotation=_IDENTITY, hand2grasp_offset=_ORIGIN)


@dataclass(frozen=True, eq=False)
class Arm:
    """One arm of a manikin: what forward and inverse kinematics need.

    Parameters
    ----------
    upper_arm_m, forearm_m
        Shoulder-to-elbow and elbow-to-wrist joint-centre distances (metres).
    hand2grasp
        4x4 transform from the hand frame (origin at the wrist) to the grasp frame.
    side
        ``"right"`` or ``"left"``; the left arm is the mirror image (docs/kinematics.md).
    lower, upper
        Joint limits in radians, ``(7,)``, in ``JOINT_NAMES`` order.
    hand_length_m, hand_breadth_m
        Hand anthropometry, from which grasp modes compute ``hand2grasp``.
    name
        The manikin the arm belongs to (``"50M"`` ...), for messages and reports.
    """

    upper_arm_m: float
    forearm_m: float
    hand2grasp: np.ndarray = field(default_factory=lambda: np.eye(4))
    side: str = "right"
    lower: np.ndarray = field(default_factory=lambda: np.radians(LOWER_LIMITS_DEG))
    upper: np.ndarray = field(default_factory=lambda: np.radians(UPPER_LIMITS_DEG))
    hand_length_m: float = 0.19
    hand_breadth_m: float = 0.089
    name: str = "custom"

    joint_names = JOINT_NAMES

    def __post_init__(self):
        for attr in ("upper_arm_m", "forearm_m", "hand_length_m", "hand_breadth_m"):
            value = getattr(self, attr)
            if not (isinstance(value, int | float) and np.isfinite(value) and value > 0):
                raise ValueError(f"{attr}: must be a positive length in metres, got {value!r}")
            if value > 1.5:
                raise ValueError(f"{attr}: {value} m is not a human segment (metres expected)")
        if self.side not in SIDES:
            raise ValueError(f"side: must be 'right' or 'left', got {self.side!r}")
        object.__setattr__(self, "hand2grasp", _readonly(check_transform(self.hand2grasp,
                                                                          "hand2grasp")))
        lower = _readonly(self.lower)
        upper = _readonly(self.upper)
        if lower.shape != (7,) or upper.shape != (7,):
            raise ValueError("joint limits: expected 7 lower and 7 upper limits")
        if not (np.all(np.isfinite(lower)) and np.all(np.isfinite(upper))):
            raise ValueError("joint limits: must be finite (radians)")
        if not np.all(lower < upper):
            bad = [JOINT_NAMES[i] for i in np.flatnonzero(lower >= upper)]
            raise ValueError(f"joint limits: lower must be below upper for {', '.join(bad)}")
        solvable = np.radians(SOLVABLE_RANGES_DEG)
        for j in np.flatnonzero((lower < solvable[:, 0] - 1e-9) | (upper > solvable[:, 1] + 1e-9)):
            lo, hi = SOLVABLE_RANGES_DEG[j]
            raise ValueError(
                f"joint limits: {JOINT_NAMES[j]} [{np.degrees(lower[j]):.1f}, "
                f"{np.degrees(upper[j]):.1f}] deg is beyond what the engine can solve for "
                f"({lo:.0f} to {hi:.0f} deg; limits are in radians)")
        object.__setattr__(self, "lower", lower)
        object.__setattr__(self, "upper", upper)

    # -- construction -------------------------------------------------------------------
    @classmethod
    def from_anthropometry(cls, anthropometry, side: str = "right",
                           grasp_mode: str = "cylindrical", grasp_size_m: float = 0.015) -> Arm:
        """The arm of a manikin, holding the given grasp (default: a 30 mm handle)."""
        from workbench.core.grasps import hand2grasp

        a = anthropometry
        return cls(
            upper_arm_m=a.upper_arm_m,
            forearm_m=a.forearm_m,
            hand2grasp=hand2grasp(grasp_mode, grasp_size_m, a.hand_length_m, a.hand_breadth_m),
            side=side,
            hand_length_m=a.hand_length_m,
            hand_breadth_m=a.hand_breadth_m,
            name=a.name,
        )

    @classmethod
    def preset(cls, name: str, side: str = "right", grasp_mode: str = "cylindrical",
               grasp_size_m: float = 0.015) -> Arm:
        """A preset manikin's arm: ``"5F"``, ``"50M"``, ``"95M"`` (see anthropometry)."""
        from workbench.core.anthropometry import preset

        return cls.from_anthropometry(preset(name), side, grasp_mode, grasp_size_m)

    @classmethod
    def from_lengths(cls, upper_arm_m: float, forearm_m: float, hand2grasp=None,
                     side: str = "right", **kwargs) -> Arm:
        """An arm from bare segment lengths (the grasp frame at the wrist by default)."""
        return cls(upper_arm_m=float(upper_arm_m), forearm_m=float(forearm_m),
                   hand2grasp=np.eye(4) if hand2grasp is None else hand2grasp, side=side,
                   **kwargs)

    def with_grasp(self, hand2grasp) -> Arm:
        """The same arm holding another grasp."""
        return replace(self, hand2grasp=hand2grasp)

    def with_side(self, side: str) -> Arm:
        """The same manikin's other (or same) arm."""
        return replace(self, side=side)

    # -- views for people ---------------------------------------------------------------
    @property
    def lower_deg(self) -> np.ndarray:
        return np.degrees(self.lower)

    @property
    def upper_deg(self) -> np.ndarray:
        return np.degrees(self.upper)

    @property
    def reach_m(self) -> float:
        """Shoulder-to-wrist distance with the elbow at its least flexion."""
        lu, lf, q3 = self.upper_arm_m, self.forearm_m, self.lower[3]
        return float(np.sqrt(lu * lu + lf * lf + 2.0 * lu * lf * np.cos(q3)))

    @property
    def functional_wrist(self) -> np.ndarray:
        """The functional wrist position (radians), clipped into this arm's limits."""
        return np.clip(np.radians(FUNCTIONAL_WRIST_DEG), self.lower[4:], self.upper[4:])

    @cached_property
    def kernel(self) -> ArmKernel:
        """What the compiled posture kernels take of this arm, built once."""
        return ArmKernel(
            upper_arm_m=float(self.upper_arm_m), forearm_m=float(self.forearm_m),
            lower=self.lower, upper=self.upper,
            functional_wrist=_readonly(self.functional_wrist),
            hand2grasp_rotation=_readonly(np.ascontiguousarray(self.hand2grasp[:3, :3])),
            hand2grasp_offset=_readonly(np.ascontiguousarray(self.hand2grasp[:3, 3])))

    def within_limits(self, q, tol: float = 1e-9) -> np.ndarray:
        """Whether joint angles ``q`` (radians, ``(..., 7)``) are inside the limits: the
        joint ranges on either reading of the shoulder's angles (:func:`shoulder_chart_ok`:
        the same arm, :func:`other_shoulder_branch`), and the upper arm no further behind
        the body than it can point (:func:`humerus_back_margin`)."""
        q = np.asarray(q, dtype=float)

        def ranges_ok(a):
            return np.all((a >= self.lower - tol) & (a <= self.upper + tol), axis=-1) \
                & shoulder_chart_ok(a)

        return (ranges_ok(q) | ranges_ok(other_shoulder_branch(q))) \
            & (humerus_back_margin(q) >= -tol)

    def __repr__(self) -> str:
        return (f"Arm({self.name!r}, side={self.side!r}, upper_arm_m={self.upper_arm_m:.4f}, "
                f"forearm_m={self.forearm_m:.4f})")
