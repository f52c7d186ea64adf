"""Grasp modes: where the grasp frame sits in the hand, and what a task constrains.

The seed paper (Kondo, section 3.1) gives the grasp posture to the inverse kinematics as "a
relative coordinate transformation between the hand frame and a grasp frame", whose x-axis is
related to the primitive's orientation vector, and which "changes depending on the size of the
primitive ... computed beforehand by considering kinematics of fingers and palm". This module
computes that transform, :func:`hand2grasp`, for six grasp modes from two hand dimensions
(hand length and hand breadth) and the primitive's size, and states what the task constrains,
:func:`grasp_constraint`, in the form the engine's ``Target`` takes.

Frames (``docs/kinematics.md``). The **hand frame** of the right hand has its origin at the
wrist, **x radial** (thumb side), **y dorsal**, **z distal**. The origin is taken at the level
of the distal wrist crease (where hand length is measured from), on the long axis of the third
metacarpal, halfway through the hand's thickness. ``hand2grasp`` is the pose of the grasp
frame in the hand frame: its columns are the grasp axes in hand coordinates and its last
column the grasp origin, so that ``hand @ hand2grasp`` is the grasp frame (the chain of
``docs/kinematics.md``). Left hands are solved as mirrored right hands by the engine.

The finger geometry is a small planar model of each finger in its flexion plane: segment
lengths as fractions of hand length (Buchholz et al. 1992), joint positions and finger
thicknesses as fractions of hand length and breadth, in a posture chosen per mode. Every
figure and its source is listed in ``docs/sources.md`` ("Grasp offsets"); the postures are
engineering estimates and are marked so there.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from workbench.core.freedom import FULL_TURN, Freedom
from workbench.core.primitives import Box, Cylinder, Primitive, PushPoint, Rod, Sphere
from workbench.core.transforms import check_finite, check_rotation, check_unit_vector, is_number

__all__ = [
    "COMPATIBLE_MODES",
    "FINGER_FLEXION_DEG",
    "GRASP_FREEDOM",
    "GRASP_MODES",
    "GraspConstraint",
    "GraspFreedom",
    "default_mode_for",
    "grasp_constraint",
    "grasp_size_m",
    "hand2grasp",
    "suggested_mode",
]

#: Which modes make sense for each primitive kind, the default first.
COMPATIBLE_MODES: dict[str, tuple[str, ...]] = {
    "cylinder": ("cylindrical", "pad_to_pad", "hook", "lateral_pinch"),
    "rod": ("pad_to_pad", "lateral_pinch", "cylindrical", "hook"),
    "sphere": ("spherical", "pad_to_pad"),
    "box": ("lateral_pinch", "pad_to_pad", "cylindrical", "hook"),
    "push_point": ("fingertip_push",),
}

# ---------------------------------------------------------------------------------------
# Hand anthropometry as ratios (docs/sources.md, "Grasp offsets")
# ---------------------------------------------------------------------------------------
#: Grip axis (the centre of the closed hand's grip) distal of the wrist crease, / hand length.
#: ANSUR II: handlength - (forearmhandlength - forearmcenterofgriplength), mean ratio 0.321
#: (men, n = 4082) and 0.325 (women, n = 1986). Pheasant's conversion (fingertip reach = grip
#: reach + 0.6 hand length) gives 0.40: ANSUR's direct measurement is preferred.
GRIP_AXIS_HL = 0.32
#: The angle by which a power-gripped handle's axis leans from the hand's radial direction
#: towards the fingertips (thumb end distal): the grip is oblique across the palm (Napier 1956),
#: so a straight wrist holds a handle at about 100-110 deg to the forearm rather than 90, the
#: reason bent-handle tools (Tichauer's pliers, bent 19 deg) keep the wrist straight. 20 deg:
#: an ENGINEERING ESTIMATE in that range (docs/sources.md, Grasp offsets: UNVERIFIED).
POWER_GRIP_OBLIQUITY_DEG = 20.0
#: Palm length (wrist crease to the base of the middle finger) / hand length: ANSUR II mean
#: palmlength / handlength, 0.603 men, 0.601 women. The palm's centre is at half of it.
PALM_LENGTH_HL = 0.60
#: Hand thickness at the metacarpals / hand breadth: 1.2 x the proximal-phalanx thickness of
#: the middle finger (0.212 + 0.220) / 2 in Sancho-Bru's hand model (a secondary transcription,
#: UNVERIFIED against a hand-thickness survey: see docs/sources.md).
PALM_THICKNESS_HB = 0.259

#: Finger rays: MCP joint centres distal of the wrist crease (/ hand length) and radial of the
#: third metacarpal's axis (/ hand breadth), Buchholz et al. (1992).
INDEX_MCP_HL, INDEX_MCP_HB = 0.447, 0.126
MIDDLE_MCP_HL = 0.446
FINGER_RAYS_HB = (0.126, 0.0, -0.129, -0.223)  # index, middle, ring, little
#: Where four fingers close on a handle: the mean of the four rays (radial positive).
FINGERS_CENTRE_HB = float(np.mean(FINGER_RAYS_HB))

#: Kinematic segment lengths / hand length (proximal, middle, distal phalanx): Buchholz et al.
#: (1992) for the middle and distal phalanges, the proximal from An et al.'s (1979) ratio to
#: the middle phalanx (so the middle finger's chain sums to one hand length).
INDEX_PHALANGES_HL = (0.265, 0.143, 0.097)
MIDDLE_PHALANGES_HL = (0.277, 0.170, 0.108)
#: Finger thicknesses / hand breadth (Sancho-Bru's model): index middle and distal phalanx,
#: middle finger proximal and middle phalanx.
INDEX_MIDDLE_THICKNESS_HB = 0.198
INDEX_DISTAL_THICKNESS_HB = 0.1755
MIDDLE_PROXIMAL_THICKNESS_HB = 0.216
MIDDLE_MIDDLE_THICKNESS_HB = 0.1965

#: Finger postures, flexion at (MCP, PIP, DIP) in degrees: ENGINEERING ESTIMATES.
#: Pad-to-pad: the posture of turning a knob, the index flexed 65 deg in all, so that the pinch
#: direction leans dorsal (0.42) and a knob's shaft can point along the fingers at the panel;
#: the pads meet 0.76 hand lengths from the wrist (beyond Pheasant's thumb-tip pinch at full
#: reach, 0.6 HL). A tighter tip pinch (MCP 35 / PIP 55 / DIP 15, pads at 0.61 HL) made the
#: hand lie flat along a panel to pinch a knob, the forearm through the panel.
PINCH_FLEXION_DEG = (45.0, 60.0, 20.0)
#: Fingertip push: a slightly flexed index pressing with its pulp, push 44 deg palmar of distal.
PUSH_FLEXION_DEG = (30.0, 30.0, 10.0)
#: Lateral (key) pinch: index curled, the thumb pad on the radial side of its middle phalanx.
KEY_PINCH_FLEXION_DEG = (45.0, 60.0, 30.0)
#: Hook: MCP straight, PIP at a right angle: the bar lies in the crook at the middle phalanges.
HOOK_FLEXION_DEG = (0.0, 90.0)

#: The hand's shape in each grasp mode, flexion at (MCP, PIP, DIP) in degrees, as the hand is
#: drawn: the postures above where the grasp offset comes from a finger chain (the hook's DIP,
#: which its offset does not use, sketched); for the power grips, whose offsets come from the
#: grip axis, sketches that are only drawn (ENGINEERING ESTIMATES, not used by the model). Its
#: keys are the grasp modes, so that each has a shape.
FINGER_FLEXION_DEG: dict[str, tuple[float, float, float]] = {
    "cylindrical": (40.0, 85.0, 45.0),
    "pad_to_pad": PINCH_FLEXION_DEG,
    "spherical": (30.0, 45.0, 25.0),
    "hook": (*HOOK_FLEXION_DEG, 20.0),
    "lateral_pinch": KEY_PINCH_FLEXION_DEG,
    "fingertip_push": PUSH_FLEXION_DEG,
}

#: The grasp modes, after the paper's examples (cylindrical, spherical and hook grips, and
#: pad-to-pad prehension) plus the lateral (key) pinch and a fingertip push for buttons: the
#: keys of :data:`FINGER_FLEXION_DEG`, in its order.
GRASP_MODES: tuple[str, ...] = tuple(FINGER_FLEXION_DEG)

_HAND_LENGTH_RANGE_M = (0.08, 0.30)
_HAND_BREADTH_RANGE_M = (0.04, 0.15)
_MAX_PRIMITIVE_SIZE_M = 1.0


# ---------------------------------------------------------------------------------------
# What the task constrains
# ---------------------------------------------------------------------------------------
@dataclass(frozen=True)
class GraspFreedom:
    """How far a real hand may depart from a grasp mode's nominal frame on a primitive: the
    admissible set of grasp frames the engine chooses the most natural posture in
    (:class:`~workbench.core.freedom.Freedom`). Degrees, for people; ``source`` says where
    each figure comes from (docs/sources.md, Grasp freedom).

    Attributes
    ----------
    cone_deg : float
        How far the grasp x-axis may tilt from the nominal, in any direction.
    spin_deg : float or None
        Half-range of the turn about the grasp x-axis (180: free); None: fixed.
    around_deg : float or None
        Half-range of the turn about the primitive's axis (180: taken from any side).
    flip : {None, "axis", "approach"}
        What "the other way round" reverses (see ``Freedom``).
    slide : bool
        The grasp may slide along the primitive's axis as far as its length leaves the hand.
    flex_deg : (low, high) or None
        How much less (-) or more (+) the index may curl than the mode's modelled posture:
        the grasp frame turned about the index knuckle's axis (``Freedom.flex``).
    source : str
    """

    cone_deg: float = 0.0
    spin_deg: float | None = None
    around_deg: float | None = None
    flip: str | None = None
    slide: bool = False
    flex_deg: tuple[float, float] | None = None
    source: str = ""


def _half(deg):
    return None if deg is None else (FULL_TURN if deg >= 180.0 else
                                     (-math.radians(deg), math.radians(deg)))


#: The hand's freedom per (grasp mode, primitive kind): the one table of these figures.
GRASP_FREEDOM: dict[tuple[str, str], GraspFreedom] = {
    # A fingertip presses within its friction cone: the finger pulp does not slip on a
    # button cap while the push stays within atan(mu) of the normal, mu 0.5-1 for skin on
    # smooth plastic (Derler & Gerhardt 2012); 30 deg is the low end. It may roll freely
    # about the push.
    ("fingertip_push", "push_point"): GraspFreedom(
        cone_deg=30.0, spin_deg=180.0, flex_deg=(-40.0, 20.0),
        source="cone: the skin-on-plastic friction cone, atan(0.58), an ESTIMATE from "
               "Derler & Gerhardt (2012); roll free; the finger straighter or more curled "
               "than modelled by -40 to +20 deg: an ESTIMATE"),
    # A power grip holds a handle thumb towards either end, from any side, anywhere along
    # it; the handle's line across the palm varies by about +-15 deg about the modelled
    # obliquity (Napier 1956: the grip is oblique; the exact angle varies with the hand and
    # the handle).
    **{("cylindrical", kind): GraspFreedom(
        cone_deg=15.0, spin_deg=180.0, flip="axis", slide=True,
        source="either end, any side, along the handle: geometry; cone: an ESTIMATE of the "
               "obliquity's spread (Napier 1956)") for kind in ("cylinder", "rod", "box")},
    # A hook takes a bar from any side and either way round (the pull direction is not
    # known to a static posture), anywhere along it.
    **{("hook", kind): GraspFreedom(
        cone_deg=15.0, spin_deg=180.0, flip="axis", slide=True,
        source="as the power grip (an ESTIMATE)") for kind in ("cylinder", "rod", "box")},
    # A pinched knob is taken from any side around its axis, from the end its axis points
    # out of (its free face: a fitted axis points away from the part's body, towards the
    # person; the other end is on the panel), with the fingers up to 60 deg from the axis
    # (a knob is short: the fingers come at it roughly along its axis, curled more or less)
    # and the pinch line up to 15 deg off the knob's cross-section (the thumb's own
    # mobility). The index may be as straight as 35 deg of flexion in all (the pads of a
    # "coin pinch" of a knob the fingers point at). A rod is pinched at any tilt.
    ("pad_to_pad", "cylinder"): GraspFreedom(
        around_deg=180.0, spin_deg=60.0, cone_deg=15.0,
        flex_deg=(-90.0, 15.0),
        source="any side, from its free face: geometry; the fingers' tilt (60 deg), the "
               "thumb's (15 deg) and the index up to 90 deg straighter (35 deg of flexion in "
               "all: a flatter pinch of a knob the fingers point at): ESTIMATES"),
    ("lateral_pinch", "cylinder"): GraspFreedom(
        around_deg=180.0, spin_deg=60.0, cone_deg=15.0,
        flex_deg=(-30.0, 15.0),
        source="as the pad-to-pad pinch (ESTIMATES)"),
    ("pad_to_pad", "rod"): GraspFreedom(
        around_deg=180.0, spin_deg=180.0, flex_deg=(-60.0, 15.0),
        source="any side, any tilt: geometry; the index's curl as for a knob (ESTIMATE)"),
    ("lateral_pinch", "rod"): GraspFreedom(
        around_deg=180.0, spin_deg=180.0, flex_deg=(-30.0, 15.0),
        source="any side, any tilt: geometry; the index's curl (ESTIMATE)"),
    # A key or tab is pinched through its thickness with the thumb on either face, at any
    # roll in its plane, the pinch up to 20 deg off the faces' normal as the thumb's
    # opposition allows.
    **{(mode, "box"): GraspFreedom(
        spin_deg=180.0, flip="axis", cone_deg=20.0, flex_deg=(-30.0, 15.0),
        source="either face, any roll: geometry; the thumb's 20 deg and the index's curl: "
               "ESTIMATES")
       for mode in ("pad_to_pad", "lateral_pinch")},
}


@dataclass(frozen=True)
class GraspConstraint:
    """What placing the grasp frame on a primitive fixes, and what it leaves the hand.

    Attributes
    ----------
    position : (3,) float
        Where the grasp-frame origin goes (m, the primitive's frame).
    axis : (3,) float or None
        The nominal grasp x-axis (cylindrical grip: the cylinder axis, the thumb towards
        ``+axis``; a push: into the surface).
    perpendicular_to : (3,) float or None
        The grasp x-axis must be perpendicular to this unit vector (a pinch across a knob
        or rod).
    rotation : (3, 3) float or None
        The nominal grasp frame, with ``freedom``: the axis (or, for a pinch, the rod's axis
        as its z column).
    freedom : Freedom or None
        What the hand may turn and slide about ``rotation`` (:data:`GRASP_FREEDOM`).

    Neither axis nor perpendicular_to: position only, the orientation is free (a sphere:
    the paper keeps the functional wrist).
    """

    position: np.ndarray
    axis: np.ndarray | None = None
    perpendicular_to: np.ndarray | None = None
    rotation: np.ndarray | None = None
    freedom: Freedom | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "position", check_finite(self.position, "position", (3,)))
        if self.axis is not None and self.perpendicular_to is not None:
            raise ValueError("grasp constraint: give axis or perpendicular_to, not both")
        for name in ("axis", "perpendicular_to"):
            if getattr(self, name) is not None:
                object.__setattr__(self, name, check_unit_vector(getattr(self, name), name))
        if self.rotation is not None:
            object.__setattr__(self, "rotation", check_rotation(self.rotation, "rotation"))
        if self.freedom is not None and self.rotation is None:
            raise ValueError("grasp constraint: freedom needs the nominal rotation")

    def transformed(self, rotation: np.ndarray, translation: np.ndarray) -> GraspConstraint:
        """The same constraint in another frame: ``x -> rotation x + translation``."""
        r = np.asarray(rotation, dtype=float)

        def vec(v):
            return None if v is None else r @ v

        return GraspConstraint(
            r @ self.position + np.asarray(translation, dtype=float), vec(self.axis),
            vec(self.perpendicular_to), None if self.rotation is None else r @ self.rotation,
            None if self.freedom is None else self.freedom.rotated(r))


def nominal_frame(x_axis, z_hint=(0.0, 0.0, 1.0)) -> np.ndarray:
    """A rotation with the given x column and z as near ``z_hint`` as x allows (y for a
    vertical x)."""
    x = check_unit_vector(x_axis, "x_axis")
    hint = np.asarray(z_hint, dtype=float)
    if abs(float(hint @ x)) > 0.999 * np.linalg.norm(hint):
        hint = np.array([0.0, 1.0, 0.0]) if abs(x[1]) < 0.9 else np.array([1.0, 0.0, 0.0])
    z = hint - (hint @ x) * x
    z /= np.linalg.norm(z)
    return np.column_stack([x, np.cross(z, x), z])


def _across(axis) -> np.ndarray:
    """A nominal frame for a pinch across ``axis``: z along it, x across it."""
    frame = nominal_frame(axis)
    return np.column_stack([frame[:, 1], frame[:, 2], frame[:, 0]])


def _freedom(mode: str, kind: str, length: float | None, slide_axis,
             hand_breadth_m: float | None, hand_length_m: float | None) -> Freedom | None:
    spec = GRASP_FREEDOM.get((mode, kind))
    if spec is None:
        return None
    breadth = DEFAULT_HAND_BREADTH_M if hand_breadth_m is None else hand_breadth_m
    hl = DEFAULT_HAND_LENGTH_M if hand_length_m is None else hand_length_m
    slide = 0.0
    if spec.slide and length is not None:
        slide = max(0.0, 0.5 * (length - breadth))
    flex = pivot = None
    if spec.flex_deg is not None:
        flex = tuple(math.radians(v) for v in spec.flex_deg)
        pivot = np.array([INDEX_MCP_HB * breadth, 0.0, INDEX_MCP_HL * hl])  # the knuckle
    return Freedom(around=_half(spec.around_deg), cone=math.radians(spec.cone_deg),
                   spin=_half(spec.spin_deg), flip=spec.flip, slide=slide,
                   slide_axis=slide_axis if slide > 0.0 else None, flex=flex,
                   flex_pivot=pivot)


#: The hand a grasp's freedom is sized for when no manikin is given: the ANSUR II
#: 50th-percentile man's breadth (89 mm) and length (193 mm), the preset arm's defaults.
DEFAULT_HAND_BREADTH_M = 0.089
DEFAULT_HAND_LENGTH_M = 0.193


def _check_mode(mode) -> str:
    if mode not in GRASP_MODES:
        raise ValueError(f"mode: must be one of {', '.join(GRASP_MODES)}, got {mode!r}")
    return mode


def _compatible(primitive: Primitive, mode) -> str:
    if mode is None:
        return default_mode_for(primitive)
    _check_mode(mode)
    allowed = COMPATIBLE_MODES[primitive.kind]
    if mode not in allowed:
        raise ValueError(f"mode: {mode!r} does not suit a {primitive.kind}; "
                         f"use one of {', '.join(allowed)}")
    return mode


def default_mode_for(primitive: Primitive) -> str:
    """The grasp mode a designer would expect for the primitive (its ``default_grasp_mode``)."""
    if not isinstance(primitive, Cylinder | Rod | Sphere | Box | PushPoint):
        raise ValueError(f"primitive: expected a workbench primitive, got {type(primitive)!r}")
    return primitive.default_grasp_mode


#: A cylinder shorter than this (m) cannot take the four fingers of a power grip side by side:
#: the 5th-percentile woman's hand breadth is 72 mm (ANSUR II), the fingers' part of it
#: about 0.7 of that. A tagged knob shorter than this is proposed as a pinch (an
#: engineering estimate, docs/sources.md).
POWER_GRIP_MIN_LENGTH_M = 0.05


def suggested_mode(primitive: Primitive) -> str:
    """The grasp mode to propose for a freshly tagged control: the kind's default
    (:func:`default_mode_for`), except that a cylinder too short for a power grip (a knob,
    a dial: shorter than :data:`POWER_GRIP_MIN_LENGTH_M`) is pinched."""
    mode = default_mode_for(primitive)
    if isinstance(primitive, Cylinder) \
            and primitive.length < POWER_GRIP_MIN_LENGTH_M \
            and "pad_to_pad" in COMPATIBLE_MODES[primitive.kind]:
        return "pad_to_pad"
    return mode


def grasp_size_m(primitive: Primitive, mode: str | None = None) -> float:
    """The size :func:`hand2grasp` takes for this primitive and mode (m).

    The distance from the grasp-frame origin to the surface the hand closes on: the radius of
    a cylinder, rod or sphere; half the thickness of a box that is pinched; for a box gripped
    about its long axis, half the mean of its two cross-section edges (palm to axis across a
    flat face, on average); 0 for a push point.
    """
    mode = _compatible(primitive, mode)
    if isinstance(primitive, Cylinder | Rod | Sphere):
        return primitive.radius
    if isinstance(primitive, Box):
        if mode in ("cylindrical", "hook"):
            cross = np.sort(primitive.size)[:2]
            return float(np.mean(cross)) / 2.0
        return primitive.thickness / 2.0
    return 0.0


def grasp_constraint(primitive: Primitive, mode: str | None = None, *,
                     exact: bool = False, hand_breadth_m: float | None = None,
                     hand_length_m: float | None = None) -> GraspConstraint:
    """What a task on ``primitive`` with grasp ``mode`` constrains (default mode if None),
    and what it leaves the hand (:data:`GRASP_FREEDOM`; ``exact=True``: nothing).

    - cylinder or rod, cylindrical or hook grip: the centre, ``axis`` = the cylinder axis (the
      grasp x-axis along it, spin about it free); the hand may also take it the other way
      round, slide along it by what its length leaves (``hand_breadth_m``: the hand's width,
      default the 50th-percentile man's) and tilt within the grip's spread;
    - cylinder or rod, pad-to-pad or lateral pinch: the centre, ``perpendicular_to`` = the
      axis (the paper's pad-to-pad prehension of a rod), taken from any side; a knob
      (cylinder) from either end of its axis with the pads tilted at most 45 deg;
    - sphere: the centre only (the paper keeps the functional wrist);
    - box, pinched: the centre, ``axis`` = its thin axis (the pinch goes through the
      thickness), the thumb on either face; gripped or hooked: ``axis`` = its long axis;
    - push point: the point, ``axis`` = ``-normal`` (push into the surface), within the
      friction cone, the finger's roll free.
    """
    mode = _compatible(primitive, mode)
    if isinstance(primitive, Cylinder | Rod):
        if mode in ("cylindrical", "hook"):
            out = GraspConstraint(primitive.centre, axis=primitive.axis,
                                  rotation=nominal_frame(primitive.axis))
            length, slide_axis = primitive.length, primitive.axis
        else:
            out = GraspConstraint(primitive.centre, perpendicular_to=primitive.axis,
                                  rotation=_across(primitive.axis))
            length, slide_axis = None, None
    elif isinstance(primitive, Sphere):
        return GraspConstraint(primitive.centre)
    elif isinstance(primitive, Box):
        axis = primitive.long_axis if mode in ("cylindrical", "hook") else primitive.thin_axis
        out = GraspConstraint(primitive.centre, axis=axis, rotation=nominal_frame(axis))
        length = float(np.max(primitive.size)) if mode in ("cylindrical", "hook") else None
        slide_axis = primitive.long_axis
    else:
        out = GraspConstraint(primitive.position, axis=-primitive.normal,
                              rotation=nominal_frame(-primitive.normal))
        length, slide_axis = None, None
    if exact:
        return out
    return dataclasses.replace(out, freedom=_freedom(mode, primitive.kind, length, slide_axis,
                                                     hand_breadth_m, hand_length_m))


# ---------------------------------------------------------------------------------------
# The hand-to-grasp transforms
# ---------------------------------------------------------------------------------------
def _check_length(value, name: str, lo: float, hi: float) -> float:
    if not is_number(value):
        raise ValueError(f"{name}: must be a number in metres, got {value!r}")
    x = float(value)
    if not np.isfinite(x):
        raise ValueError(f"{name}: must be finite, got {value!r}")
    if not lo <= x <= hi:
        raise ValueError(f"{name}: {x!r} m is not a human hand's (expected {lo}-{hi} m; "
                         f"metres, not millimetres)")
    return x


def _check_size(value) -> float:
    if not is_number(value):
        raise ValueError(f"primitive_size_m: must be a number in metres, got {value!r}")
    x = float(value)
    if not np.isfinite(x):
        raise ValueError(f"primitive_size_m: must be finite, got {value!r}")
    if x < 0.0:
        raise ValueError(f"primitive_size_m: must be >= 0, got {value!r}")
    if x > _MAX_PRIMITIVE_SIZE_M:
        raise ValueError(f"primitive_size_m: {x!r} m is not a control's size "
                         f"(metres, not millimetres)")
    return x


def _flexion_dir(theta: float) -> np.ndarray:
    """Distal direction of a phalanx flexed by ``theta`` (radians) in the finger's y-z plane:
    flexion turns +z towards -y (palmar), a rotation about the hand's x-axis."""
    return np.array([0.0, -np.sin(theta), np.cos(theta)])


def _palmar_normal(theta: float) -> np.ndarray:
    """Outward normal of the palmar (pad) side of a phalanx flexed by ``theta``."""
    return np.array([0.0, -np.cos(theta), -np.sin(theta)])


def _chain(base: np.ndarray, lengths, flexion_deg) -> tuple[list[np.ndarray], np.ndarray]:
    """Joint positions of a planar finger and the cumulative flexion of each segment."""
    theta = np.cumsum(np.radians(flexion_deg))
    joints = [np.asarray(base, dtype=float)]
    for length, t in zip(lengths, theta, strict=False):
        joints.append(joints[-1] + length * _flexion_dir(t))
    return joints, theta


def _index_pulp(hl: float, hb: float, flexion_deg):
    """Index MCP, the centre of the pulp (a sphere of the distal phalanx's half-thickness at
    its tip), the pulp radius and the distal phalanx's cumulative flexion."""
    mcp = np.array([INDEX_MCP_HB * hb, 0.0, INDEX_MCP_HL * hl])
    lengths = np.asarray(INDEX_PHALANGES_HL) * hl
    joints, theta = _chain(mcp, lengths, flexion_deg)
    rho = 0.5 * INDEX_DISTAL_THICKNESS_HB * hb
    pulp = joints[2] + (lengths[2] - rho) * _flexion_dir(theta[2])
    return mcp, pulp, rho, float(theta[2])


def _frame(x_axis: np.ndarray, y_hint: np.ndarray, origin: np.ndarray) -> np.ndarray:
    """A rigid 4x4 with the given x-axis and y as close to ``y_hint`` as x allows."""
    x = x_axis / np.linalg.norm(x_axis)
    y = y_hint - (y_hint @ x) * x
    y /= np.linalg.norm(y)
    out = np.eye(4)
    out[:3, 0], out[:3, 1], out[:3, 2] = x, y, np.cross(x, y)
    out[:3, 3] = origin
    return out


_X = np.array([1.0, 0.0, 0.0])
_Y = np.array([0.0, 1.0, 0.0])
_Z = np.array([0.0, 0.0, 1.0])


def hand2grasp(mode: str, primitive_size_m: float, hand_length_m: float,
               hand_breadth_m: float) -> np.ndarray:
    """The transform from the hand frame (origin at the wrist) to the grasp frame, metres.

    Parameters
    ----------
    mode : str
        One of :data:`GRASP_MODES`.
    primitive_size_m : float
        The distance from the grasp origin to the gripped surface (:func:`grasp_size_m`): the
        radius of a cylinder, rod or sphere, half a box's thickness, 0 for a push (ignored).
    hand_length_m, hand_breadth_m : float
        Wrist crease to middle fingertip, and breadth across the metacarpal heads (m).

    Returns
    -------
    (4, 4) float
        Rigid transform: columns 0-2 the grasp axes and column 3 the grasp origin, in the
        (right) hand frame. The grasp x-axis, per mode:

        ``cylindrical``   along the cylinder axis = the hand's radial direction; the cylinder
                          runs across the palm at the grip axis, palmar of the palm by its
                          radius (a larger radius moves the grasp frame away: the paper).
        ``pad_to_pad``    the pinch direction, thumb pad to index pad, at the fingertips; the
                          thumb stays put and the index opens by the object's width.
        ``spherical``     the approach direction, out of the palm; the ball sits in the palm.
        ``hook``          along the bar (radial); the bar lies against the flexed middle
                          phalanges of the four fingers.
        ``lateral_pinch`` the pinch direction, thumb pad to the radial side of the index
                          (ulnar), at the index's middle phalanx.
        ``fingertip_push`` the push direction, the pulp's normal into the button, at the
                          index fingertip.
    """
    _check_mode(mode)
    hl = _check_length(hand_length_m, "hand_length_m", *_HAND_LENGTH_RANGE_M)
    hb = _check_length(hand_breadth_m, "hand_breadth_m", *_HAND_BREADTH_RANGE_M)
    r = _check_size(primitive_size_m)
    half_palm = 0.5 * PALM_THICKNESS_HB * hb

    if mode == "cylindrical":
        # Power grip: the cylinder lies across the palm at the grip axis; its surface touches
        # the palm, so its axis is a radius further palmar (-y) than the palm's surface. It
        # crosses the palm obliquely, its thumb-side end distal (Napier 1956), by
        # POWER_GRIP_OBLIQUITY_DEG.
        origin = np.array([FINGERS_CENTRE_HB * hb, -(half_palm + r), GRIP_AXIS_HL * hl])
        tilt = np.radians(POWER_GRIP_OBLIQUITY_DEG)
        return _frame(np.cos(tilt) * _X + np.sin(tilt) * _Z, _Y, origin)

    if mode == "spherical":
        # The ball sits in the palm's hollow under the palm's centre; x is the approach
        # direction (out of the palm, -y), y distal.
        origin = np.array([FINGERS_CENTRE_HB * hb, -(half_palm + r),
                           0.5 * PALM_LENGTH_HL * hl])
        return _frame(-_Y, _Z, origin)

    if mode == "pad_to_pad":
        # The index pad faces the thumb; the pinch goes from the thumb pad to the index pad,
        # against the pad's normal. The thumb is the stable post (Wing & Fraser 1983; Galea
        # et al. 2001): the index opens by the width 2r, the grasp origin sits midway.
        _, pulp, rho, theta = _index_pulp(hl, hb, PINCH_FLEXION_DEG)
        normal = _palmar_normal(theta)
        thumb_contact = pulp + rho * normal
        return _frame(-normal, _X, thumb_contact - r * normal)

    if mode == "fingertip_push":
        # The finger presses as a strut: the push runs from the MCP joint through the pulp's
        # centre, and the contact is where that line leaves the pulp, so the pulp's normal at
        # the contact is the push direction.
        mcp, pulp, rho, _ = _index_pulp(hl, hb, PUSH_FLEXION_DEG)
        push = (pulp - mcp) / np.linalg.norm(pulp - mcp)
        return _frame(push, _X, pulp + rho * push)

    if mode == "lateral_pinch":
        # Key pinch: the thumb pad presses ulnarwards on the radial side of the index's middle
        # phalanx; the key's mid-plane is half its thickness radial of that side. The index
        # is the post here: a thicker key moves the thumb (and the grasp origin) radially.
        mcp = np.array([INDEX_MCP_HB * hb, 0.0, INDEX_MCP_HL * hl])
        lengths = np.asarray(INDEX_PHALANGES_HL) * hl
        joints, theta = _chain(mcp, lengths, KEY_PINCH_FLEXION_DEG)
        middle = joints[1] + 0.5 * lengths[1] * _flexion_dir(theta[1])
        side = middle + 0.5 * INDEX_MIDDLE_THICKNESS_HB * hb * _X
        return _frame(-_X, -_Y, side + r * _X)

    # hook: MCP straight (the proximal phalanges along z), PIP at a right angle (the middle
    # phalanges pointing palmar, their pads facing proximally). The bar sits in the crook:
    # against the proximal phalanges' palmar side and the middle phalanges' pads.
    lengths = np.asarray(MIDDLE_PHALANGES_HL) * hl
    joints, _ = _chain(np.array([0.0, 0.0, MIDDLE_MCP_HL * hl]), lengths[:2], HOOK_FLEXION_DEG)
    pip = joints[1]
    rho_proximal = 0.5 * MIDDLE_PROXIMAL_THICKNESS_HB * hb
    rho_middle = 0.5 * MIDDLE_MIDDLE_THICKNESS_HB * hb
    origin = np.array([FINGERS_CENTRE_HB * hb, -(rho_proximal + r), pip[2] - (rho_middle + r)])
    return _frame(_X, _Y, origin)
