"""The whole person at the product: a body sized from the manikin's own anthropometry.

The arm model (:mod:`workbench.core.arm`) needs only the arm and the shoulders; this module
gives the rest of the body, standing or seated, so that it can be drawn and checked against
the product: head, neck, shoulders, chest, abdomen, pelvis, thighs, knees, lower legs and
feet, and the seat a seated manikin sits on. Each is a *swept sphere*: a ball of ``radius``
swept over a core box of half extents ``half_core`` (all zero: a ball; one non-zero: a
capsule; two or three: a rounded box), the shape robotics collision checkers use for
bodies, because the distance to it is the distance to its core less the radius: exact, and
cheap (:meth:`workbench.core.collision.CollisionWorld.body_clearance`).

Sizes are ANSUR II's (``workbench/data/anthropometry.json``, ``body``; docs/sources.md, Body):
for a preset the percentile of each dimension, for any other manikin its stature times the
sex's mean ratio. Where the body's shape needs a figure ANSUR II does not measure (how far a
joint lies inside a landmark, the head's height), the figure is an estimate, named as such
here and in docs/sources.md.

The body frame is that of :func:`workbench.core.anthropometry.shoulder_centres_m`: x to
the person's right, y forward, z up; the origin at the midline in the shoulders' coronal
plane, on the floor when standing, on the seat surface when seated. Metres throughout.
Pure: numpy and the standard library.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from functools import lru_cache

import numpy as np

from workbench.core import anthropometry as anthro

__all__ = [
    "BodyDimensions",
    "BodySegment",
    "Seat",
    "body_dimensions",
    "body_segments",
    "floor_height",
    "seat",
    "unit_sphere",
]

#: ESTIMATE (docs/sources.md, Body): the head's height from chin to vertex as a multiple of
#: ANSUR's tragion-to-top-of-head (the ear lies a little above the middle of the head).
HEAD_HEIGHT_PER_TRAGION_TOP = 1.8
#: ESTIMATE: the head's centre lies this fraction of its length in front of the shoulders'
#: coronal plane (the ear is about above the shoulder joints, sitting or standing erect).
HEAD_FORWARD_PER_LENGTH = 0.1
#: ESTIMATE: the hip joints lie this fraction of the hip breadth either side of the midline
#: (about 90 mm for a hip breadth of 360 mm; the legs, and the feet, stand under them).
HIP_JOINT_PER_HIP_BREADTH = 0.25
#: ESTIMATE: how far the abdomen reaches down into the pelvis and up into the chest (m): the
#: rounded ends of the chest and the pelvis would leave a notch at the waist.
ABDOMEN_OVERLAP_M = (0.05, 0.10)
#: ESTIMATE: the ankle lies this fraction of the foot's length in front of the heel.
ANKLE_PER_FOOT_LENGTH = 0.25


@dataclass(frozen=True)
class BodyDimensions:
    """The whole body's dimensions, in metres (ANSUR II measurements, docs/sources.md)."""

    chest_depth_m: float
    chest_breadth_m: float
    waist_depth_m: float
    waist_breadth_m: float
    tenth_rib_height_m: float
    abdominal_depth_sitting_m: float
    hip_breadth_m: float
    hip_breadth_sitting_m: float
    buttock_depth_m: float
    buttock_knee_length_m: float
    buttock_popliteal_length_m: float
    knee_height_sitting_m: float
    popliteal_height_m: float
    thigh_clearance_m: float
    thigh_circumference_m: float
    lower_thigh_circumference_m: float
    calf_circumference_m: float
    ankle_circumference_m: float
    foot_length_m: float
    foot_breadth_m: float
    lateral_malleolus_height_m: float
    knee_joint_height_m: float
    hip_joint_height_m: float
    crotch_height_m: float
    iliac_crest_height_m: float
    cervicale_height_m: float
    neck_circumference_m: float
    head_breadth_m: float
    head_length_m: float
    tragion_top_of_head_m: float

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            if not (isinstance(value, float) and math.isfinite(value) and value > 0.0):
                raise ValueError(f"{f.name} must be a positive number of metres, got {value!r}")


def body_dimensions(a: anthro.Anthropometry) -> BodyDimensions:
    """The body of manikin ``a``: a preset's percentiles, else its stature times the ratios.

    A preset is recognised by being equal to the preset of its name, so a manikin read back
    from a file is the same body; any other (custom, or a full set given in a layout) is
    scaled from its stature by its sex's mean ratios, as :func:`anthropometry.custom` does.
    """
    table = anthro.body_table()
    letter = {"female": "F", "male": "M"}[a.sex]
    name = a.name.strip().upper()
    if name in anthro.PRESET_NAMES and name.endswith(letter) and anthro.preset(name) == a:
        row = table["percentiles"][a.sex][name[:-1]]
        return BodyDimensions(**{k.removesuffix("_mm") + "_m": v / 1000.0
                                 for k, v in row.items()})
    ratios = table["ratios_to_stature"][a.sex]
    return BodyDimensions(**{f"{k}_m": r * a.stature_m for k, r in ratios.items()})


@dataclass(frozen=True, eq=False)
class BodySegment:
    """A part of the body: a ball of ``radius`` swept over a core box.

    Attributes
    ----------
    name : str
        What a person calls it: ``"chest"``, ``"right knee"``...
    centre : (3,) float
        The core's centre.
    rotation : (3, 3) float
        The core's axes as columns.
    half_core : (3,) float
        Half extents of the core along those axes (zeros where it is flat).
    radius : float
    """

    name: str
    centre: np.ndarray
    rotation: np.ndarray
    half_core: np.ndarray
    radius: float

    def transformed(self, t: np.ndarray) -> BodySegment:
        """The segment moved by the rigid 4x4 ``t`` (body frame to product frame)."""
        return BodySegment(self.name, t[:3, :3] @ self.centre + t[:3, 3],
                           t[:3, :3] @ self.rotation, self.half_core, self.radius)

    @property
    def extent(self) -> np.ndarray:
        """(3,) half size of its axis-aligned bounding box."""
        return np.abs(self.rotation) @ self.half_core + self.radius

    def mesh(self, shrink_m: float = 0.0, around: int = 48, down: int = 24
             ) -> tuple[np.ndarray, np.ndarray]:
        """The segment's surface as a triangle mesh ``(vertices (n, 3), faces (m, 3))``,
        its radius less ``shrink_m`` (what is drawn, and the arm's obstacle: see
        ``core.placement.own_body``). A unit sphere's points (``around`` x ``down``, see
        :func:`unit_sphere`) pushed out by the core's half extent on their side: the flat
        faces stay flat, the rounded ones lie within ``radius * (1 - cos(pi / around))``
        inside the true surface."""
        v, f = unit_sphere(around, down)
        local = (self.radius - shrink_m) * v + np.sign(np.round(v, 12)) * self.half_core
        return local @ self.rotation.T + self.centre, f

    def signed_distance(self, points) -> np.ndarray:
        """(n,) distance of each point from the surface, negative inside (the analytic
        swept-sphere distance: the box's distance less the radius)."""
        local = (np.atleast_2d(np.asarray(points, dtype=float)) - self.centre) @ self.rotation
        q = np.abs(local) - self.half_core
        outside = np.linalg.norm(np.maximum(q, 0.0), axis=1)
        inside = np.minimum(q.max(axis=1), 0.0)
        return outside + inside - self.radius


@lru_cache(maxsize=4)
def unit_sphere(around: int = 48, down: int = 24) -> tuple[np.ndarray, np.ndarray]:
    """A UV sphere with rings on the three coordinate planes (so that a swept box's flat
    faces are flat): ``around`` and ``down`` multiples of 4 and 2. Read-only arrays."""
    phi = np.linspace(0.0, np.pi, down + 1)[1:-1]
    theta = np.linspace(0.0, 2.0 * np.pi, around, endpoint=False)
    ring = np.stack([np.outer(np.sin(phi), np.cos(theta)), np.outer(np.sin(phi),
                     np.sin(theta)), np.repeat(np.cos(phi)[:, None], around, 1)], axis=-1)
    v = np.vstack([[0.0, 0.0, 1.0], ring.reshape(-1, 3), [0.0, 0.0, -1.0]])
    k = np.arange(around)
    kn = (k + 1) % around
    faces = [np.column_stack([np.zeros(around, int), 1 + k, 1 + kn])]
    for i in range(len(phi) - 1):
        a, b = 1 + i * around, 1 + (i + 1) * around
        faces.append(np.column_stack([a + k, b + k, b + kn]))
        faces.append(np.column_stack([a + k, b + kn, a + kn]))
    last, bottom = 1 + (len(phi) - 1) * around, len(v) - 1
    faces.append(np.column_stack([last + k, np.full(around, bottom), last + kn]))
    f = np.concatenate(faces)
    for arr in (v, f):
        arr.setflags(write=False)
    return v, f


def _capsule(name: str, p0, p1, radius: float) -> BodySegment:
    p0, p1 = np.asarray(p0, dtype=float), np.asarray(p1, dtype=float)
    axis = p1 - p0
    length = float(np.linalg.norm(axis))
    z = axis / length if length > 1e-12 else np.array([0.0, 0.0, 1.0])
    helper = np.array([1.0, 0.0, 0.0]) if abs(z[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    x = np.cross(helper, z)
    x /= np.linalg.norm(x)
    return BodySegment(name, 0.5 * (p0 + p1), np.column_stack([x, np.cross(z, x), z]),
                       np.array([0.0, 0.0, 0.5 * length]), float(radius))


def _rounded_box(name: str, centre, size) -> BodySegment:
    """A rounded box of overall ``size`` (x, y, z) in the body's axes, rounded by half its
    smallest dimension: a stadium across, like a torso's section."""
    size = np.asarray(size, dtype=float)
    radius = 0.5 * float(size.min())
    return BodySegment(name, np.asarray(centre, dtype=float), np.eye(3),
                       0.5 * size - radius, radius)


def _radius(circumference_m: float) -> float:
    """The radius of a circle of this girth: a limb as a cylinder of equal girth."""
    return circumference_m / (2.0 * math.pi)


def _trunk_and_head(a: anthro.Anthropometry, b: BodyDimensions, seated: bool
                    ) -> list[BodySegment]:
    """Head, neck, chest, abdomen and pelvis: heights above the floor standing, above the
    seat seated (a landmark's sitting height is its standing height less the difference
    between stature and sitting height, the trunk's length being the same). The chest runs
    from the tenth rib up to the acromions, the abdomen from the iliac crests to the tenth
    rib, its back in line with the chest's (the belly is what stands out)."""
    top = a.sitting_height_m if seated else a.stature_m
    drop = a.stature_m - top  # how much lower every trunk landmark lies seated
    head_h = HEAD_HEIGHT_PER_TRAGION_TOP * b.tragion_top_of_head_m
    head_y = HEAD_FORWARD_PER_LENGTH * b.head_length_m
    head = _rounded_box("head", (0.0, head_y, top - 0.5 * head_h),
                        (b.head_breadth_m, b.head_length_m, head_h))
    neck_r = _radius(b.neck_circumference_m)
    neck = _capsule("neck", (0.0, 0.0, b.cervicale_height_m - drop - neck_r),
                    (0.0, 0.5 * head_y, top - head_h + neck_r), neck_r)
    crest = b.iliac_crest_height_m - drop
    rib = b.tenth_rib_height_m - drop
    shoulder_top = (a.acromion_height_sitting_m if seated else a.acromion_height_m)
    chest = _rounded_box("chest", (0.0, 0.0, 0.5 * (rib + shoulder_top)),
                         (b.chest_breadth_m, b.chest_depth_m, shoulder_top - rib))
    # The shoulders (the deltoids) from one shoulder joint to the other, of the upper
    # arm's girth: their ends make ANSUR's bideltoid breadth to a centimetre or two.
    joints = anthro.shoulder_centres_m(a, "seated" if seated else "standing")
    shoulders = _capsule("shoulder girdle", joints[1], joints[0],
                         _radius(a.upper_arm_circumference_m))
    depth = b.abdominal_depth_sitting_m if seated else b.waist_depth_m
    # Up into the chest as far as the chest's rounding reaches (a notch at the tenth rib
    # otherwise), of the waist's own depth: the chest's would make a belly of it.
    low = crest - ABDOMEN_OVERLAP_M[0]
    high = rib + max(ABDOMEN_OVERLAP_M[1], 0.5 * b.chest_depth_m)
    abdomen = _rounded_box("abdomen", (0.0, 0.5 * (depth - b.chest_depth_m), 0.5 * (low + high)),
                           (b.waist_breadth_m, depth, high - low))
    bottom = 0.0 if seated else b.crotch_height_m
    breadth = b.hip_breadth_sitting_m if seated else b.hip_breadth_m
    pelvis = _rounded_box("pelvis", (0.0, 0.0, 0.5 * (bottom + crest)),
                          (breadth, b.buttock_depth_m, crest - bottom))
    return [head, neck, shoulders, chest, abdomen, pelvis]


def _legs(b: BodyDimensions, seated: bool, floor_below_seat_m: float | None,
          shank_tilt_rad: float) -> list[BodySegment]:
    """Thighs, knees, lower legs and feet. Standing: straight legs under the hip joints,
    the feet centred on the origin. Seated: thighs from the seat to the knees (their fronts
    at the buttock-knee length, their tops at the sitting knee height), lower legs down to
    the floor, tilted by ``shank_tilt_rad`` (positive: the feet forward). Where the floor is
    higher than the lower leg's reach (a seat lower than the popliteal height) the knee
    rises; where it is lower, the feet hang short of it."""
    # Standing, a thigh of its mean girth; seated, of its girth above the knee, its top at
    # ANSUR's thigh clearance over the seat at the hip and at the knee height at the knee.
    thigh_r = _radius(b.lower_thigh_circumference_m if seated else
                      0.5 * (b.thigh_circumference_m + b.lower_thigh_circumference_m))
    calf_r = _radius(0.5 * (b.calf_circumference_m + b.ankle_circumference_m))
    foot_h = b.lateral_malleolus_height_m
    out = []
    for side, sign in (("right", 1.0), ("left", -1.0)):
        x = sign * HIP_JOINT_PER_HIP_BREADTH * (b.hip_breadth_sitting_m if seated
                                                else b.hip_breadth_m)
        if seated:
            rear = -0.5 * b.buttock_depth_m
            hip = np.array([x, 0.0, b.thigh_clearance_m - thigh_r])
            knee = np.array([x, rear + b.buttock_knee_length_m - thigh_r,
                             b.knee_height_sitting_m - b.popliteal_height_m - thigh_r])
            floor = -(b.popliteal_height_m if floor_below_seat_m is None
                      else floor_below_seat_m)
            shank = b.popliteal_height_m + knee[2] - foot_h  # knee joint to ankle, ANSUR's
            down = np.array([0.0, math.sin(shank_tilt_rad), -math.cos(shank_tilt_rad)])
            rise = shank * math.cos(shank_tilt_rad) - (knee[2] - floor - foot_h)
            if rise > 0.0:
                knee[2] += rise
            ankle = knee + shank * down
        else:
            ankle = np.array([x, -(0.5 - ANKLE_PER_FOOT_LENGTH) * b.foot_length_m, foot_h])
            knee = np.array([x, ankle[1], b.knee_joint_height_m])
            hip = np.array([x, ankle[1], b.hip_joint_height_m])
        heel_to_ankle = ANKLE_PER_FOOT_LENGTH * b.foot_length_m
        foot_centre = ankle + np.array([0.0, 0.5 * b.foot_length_m - heel_to_ankle,
                                        -0.5 * foot_h])
        out += [
            _capsule(f"{side} thigh", hip, knee, thigh_r),
            BodySegment(f"{side} knee", knee, np.eye(3), np.zeros(3), thigh_r),
            # From below the knee's ball (which is the knee), so that a desk on the knee
            # is not a lower leg's to avoid.
            _capsule(f"{side} lower leg", knee + (thigh_r - calf_r) * (ankle - knee)
                     / np.linalg.norm(ankle - knee), ankle, calf_r),
            _rounded_box(f"{side} foot", foot_centre,
                         (b.foot_breadth_m, b.foot_length_m, foot_h)),
        ]
    return out


def body_segments(a: anthro.Anthropometry, posture: str = "standing",
                  floor_below_seat_m: float | None = None,
                  shank_tilt_deg: float = 0.0) -> tuple[BodySegment, ...]:
    """The body of manikin ``a`` in its body frame, standing or seated.

    Parameters
    ----------
    floor_below_seat_m
        Seated only: how far the floor lies below the seat (``None``: the popliteal height,
        the feet flat with the lower legs upright, as ANSUR measures sitting).
    shank_tilt_deg
        Seated only: the lower legs' tilt from upright, positive with the feet forward,
        negative tucked back under the seat.

    Raises
    ------
    ValueError
        For an unknown posture.
    """
    if posture not in anthro.POSTURES:
        raise ValueError(f"posture must be one of {', '.join(anthro.POSTURES)}, "
                         f"got {posture!r}")
    b = body_dimensions(a)
    seated = posture == "seated"
    return tuple(_trunk_and_head(a, b, seated)
                 + _legs(b, seated, floor_below_seat_m, math.radians(shank_tilt_deg)))


@dataclass(frozen=True)
class Seat:
    """The seat a seated manikin sits on, drawn (not checked: it is the person's): a pan
    whose top is the seat surface, a backrest, a column to the floor. Boxes as
    ``(centre (3,), size (3,))`` in the body frame."""

    pan: tuple[np.ndarray, np.ndarray]
    backrest: tuple[np.ndarray, np.ndarray]
    column: tuple[np.ndarray, np.ndarray]


#: ESTIMATES (drawing only): the pan's thickness, and how far it stops short of the back of
#: the knee (a seat that reaches the knee presses into the calves).
_PAN_THICKNESS_M = 0.05
_PAN_SHORT_OF_KNEE_FRACTION = 0.1


def seat(a: anthro.Anthropometry, floor_below_seat_m: float | None = None) -> Seat:
    """The seat under manikin ``a`` seated (see :class:`Seat`)."""
    b = body_dimensions(a)
    rear = -0.5 * b.buttock_depth_m
    depth = (1.0 - _PAN_SHORT_OF_KNEE_FRACTION) * b.buttock_popliteal_length_m
    width = b.hip_breadth_sitting_m + 0.06
    pan = (np.array([0.0, rear + 0.5 * depth, -0.5 * _PAN_THICKNESS_M]),
           np.array([width, depth, _PAN_THICKNESS_M]))
    back_h = 0.5 * (a.acromion_height_sitting_m - 0.1)
    backrest = (np.array([0.0, rear - 0.02, 0.1 + 0.5 * back_h]),
                np.array([width, 0.03, back_h]))
    floor = b.popliteal_height_m if floor_below_seat_m is None else floor_below_seat_m
    height = max(floor - _PAN_THICKNESS_M, 0.0)
    column = (np.array([0.0, rear + 0.5 * depth, -_PAN_THICKNESS_M - 0.5 * height]),
              np.array([0.05, 0.05, height]))
    return Seat(pan, backrest, column)


#: ESTIMATE: a seat lower than this above the floor is no chair (a stool is about 0.45 m):
#: a seated manikin whose seat is lower above z = 0 brings the floor down to this below it.
_LOWEST_SEAT_M = 0.25


def floor_height(manikins) -> float:
    """The floor's height in the product frame: z = 0 (where product CAD puts it), or
    lower where a manikin stands lower or sits lower than a chair on it could
    (``_LOWEST_SEAT_M``). ``manikins``: :class:`~workbench.core.scene.ManikinPlacement`."""
    floor = 0.0
    for m in manikins:
        z = float(m.position[2])
        floor = min(floor, z if m.posture == "standing" else z - _LOWEST_SEAT_M)
    return floor
