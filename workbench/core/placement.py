"""Where a manikin is: its whole body against the product and its seat against the floor,
judged before any posture is computed.

A manikin standing inside the product, or seated with her knees through the desk, makes
every posture computed for her moot: :func:`check_placement` finds it from the body of
:mod:`workbench.core.body` and the product's collision world, and says so in the terms of
the arm's checks (a problem with its depth, a warning when near), naming the segment and the
part by the names a person gave them. A seated manikin whose seat is higher above the floor
than her legs are long gets a warning: her feet do not reach it.

Pure: numpy and the engine's collision world.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from workbench.core import body
from workbench.core.checks import DEFAULT_SETTINGS, Finding, Settings, worst
from workbench.core.collision import Clearance, CollisionWorld
from workbench.core.scene import ManikinPlacement, default_manikins

__all__ = [
    "BODY_FACETS",
    "DEFAULT_SEAT_HEIGHT_M",
    "FRONT_CLEARANCE_M",
    "POINT_OFF_PART_M",
    "PlacementCheck",
    "body_extent",
    "check_placement",
    "check_placements",
    "family_before",
    "is_unplaced",
    "new_layout_manikins",
    "own_body",
    "placed_body",
    "points_off_their_parts",
    "with_own_body",
]


#: The lower legs' tilts a seated person takes, in the order tried (deg, positive with the
#: feet forward): upright, then tucked back under the seat, then forward. A person's feet
#: go where there is room; the thighs and knees, on the seat, cannot (ESTIMATE of the range:
#: docs/sources.md, Body).
SHANK_TILTS_DEG = (0.0, -10.0, -20.0, -30.0, 10.0, 20.0)
_LEGS_BELOW_KNEE = ("lower leg", "foot")


@lru_cache(maxsize=64)
def placed_body(manikin: ManikinPlacement, floor_z: float | None = None,
                shank_tilt_deg: float = 0.0) -> tuple[body.BodySegment, ...]:
    """The manikin's body in the product frame. ``floor_z``: the floor's height (a seated
    manikin's lower legs reach down to it; ``None``: feet flat at her popliteal height);
    ``shank_tilt_deg``: a seated manikin's lower legs' tilt (``body.body_segments``).

    Made once per manikin and floor (a drag asks for every manikin's body at every mouse
    move: 2 ms each), so its segments' arrays are read-only."""
    below = None
    if manikin.posture == "seated" and floor_z is not None:
        below = float(manikin.position[2]) - floor_z
    t = manikin.body2world()
    segments = tuple(s.transformed(t) for s in body.body_segments(
        manikin.anthropometry, manikin.posture, below, shank_tilt_deg))
    for s in segments:
        for a in (s.centre, s.rotation, s.half_core):
            a.flags.writeable = False
    return segments


#: How far an arm may press into its own trunk, head or thighs before the posture is one no
#: body allows (m): an arm rests on the trunk and soft tissue gives (an ENGINEERING
#: ESTIMATE, docs/sources.md). The arm's obstacles are these segments shrunk by it.
OWN_BODY_TOLERANCE_M = 0.02
#: The segments the arm may not pass through (the shoulders and the neck are where it
#: starts; the legs below the knees are out of its way).
_ARM_OBSTACLES = ("head", "chest", "abdomen", "pelvis", "right thigh", "left thigh")
#: Facets of a body segment's mesh as the arm's obstacle, and as drawn (``BodySegment.mesh``'s
#: ``around`` and ``down``): within 1.1 mm of the shrunk surface for a 130 mm trunk's radius,
#: a quarter of the default 48 x 24's faces (each BVH is built for every analysis, and a
#: software renderer's time goes with the triangles drawn).
BODY_FACETS = (24, 12)


def own_body(manikin: ManikinPlacement, floor_z: float | None = None
             ) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """The manikin's trunk, head and thighs as obstacles for her own arms: meshes in the
    product frame, each segment's radius less :data:`OWN_BODY_TOLERANCE_M`, keyed by what
    a reason calls them ("the body's chest"). Join them to the product's collision world
    (``CollisionWorld.joined``) so that the search for a clear posture keeps the elbow out
    of the belly."""
    return {f"the body's {s.name}": s.mesh(OWN_BODY_TOLERANCE_M, *BODY_FACETS)
            for s in placed_body(manikin, floor_z) if s.name in _ARM_OBSTACLES
            and s.radius > OWN_BODY_TOLERANCE_M}


def with_own_body(world: CollisionWorld | None, manikin: ManikinPlacement,
                  manikins: Sequence[ManikinPlacement]) -> CollisionWorld | None:
    """The world a manikin's arms are judged in: the product's joined with her own body
    (:func:`own_body`, on the floor the ``manikins`` share); ``None`` stays ``None``."""
    if world is None:
        return None
    return world.joined(CollisionWorld(own_body(manikin, body.floor_height(manikins))))


def _seated_clearance(manikin, world, floor_z) -> tuple[Clearance, float]:
    """A seated body's clearance with the lower legs where they have room: the first tilt
    of :data:`SHANK_TILTS_DEG` that keeps the lower legs and feet out of the product (or,
    if none does, upright)."""
    first = None
    for tilt in SHANK_TILTS_DEG:
        c = world.body_clearance(placed_body(manikin, floor_z, tilt))
        if first is None:
            first = (c, tilt)
        if not any(h.segment.endswith(_LEGS_BELOW_KNEE) for h in c.hits):
            return c, tilt
    return first


@dataclass(frozen=True)
class PlacementCheck:
    """A manikin's placement judged: its body's clearance to the product (``None`` with no
    product geometry) and the findings (code ``body``, and ``seat`` for a seated one).

    The body finding goes into every cell of the manikin (a body inside the product makes
    each of her postures moot); the seat's stays the manikin's (where her feet are says
    nothing about reaching a control)."""

    manikin: str
    clearance: Clearance | None
    findings: tuple[Finding, ...]
    floor_z: float = 0.0  # the floor's height (m, product frame)
    shank_tilt_deg: float = 0.0  # seated: where the lower legs found room

    @property
    def status(self) -> str:
        return worst(self.findings)

    @property
    def cell_findings(self) -> tuple[Finding, ...]:
        """What each of the manikin's cells carries: the body's finding."""
        return tuple(f for f in self.findings if f.code == "body")

    def to_dict(self) -> dict:
        return {"status": self.status, "floor_z_mm": round(self.floor_z * 1000.0, 1),
                "shank_tilt_deg": self.shank_tilt_deg,
                "clearance": None if self.clearance is None else self.clearance.to_dict(),
                "findings": [f.to_dict() for f in self.findings]}


def _body_finding(c: Clearance, names: Mapping[str, str], settings: Settings) -> Finding:
    def name(pid):
        return names.get(pid, pid)

    figures = c.to_dict()
    if c.hits:
        deepest: dict[tuple[str, str], tuple[float, bool]] = {}
        for h in c.hits:
            key = (h.segment, h.part)
            deepest[key] = max(deepest.get(key, (0.0, False)), (h.depth_m, h.through))
        order = sorted(deepest.items(), key=lambda kv: -kv[1][0])
        tolerance = settings.body_contact_tolerance_mm / 1000.0
        severity = "problem" if order[0][1][0] > tolerance else "warning"
        texts = [f"the {seg} is {'at least ' if through else ''}{depth * 1000:.0f} mm inside "
                 f"{name(part)}" if depth > tolerance else
                 f"the {seg} touches {name(part)} ({depth * 1000:.0f} mm)"
                 for (seg, part), (depth, through) in order[:3]]
        more = len(order) - 3
        reason = "; ".join(texts) + (f"; and {more} more" if more > 0 else "")
        return Finding("body", severity, reason, figures)
    clear_mm = c.min_clearance_m * 1000.0
    if c.nearest_part is not None and clear_mm < settings.body_clearance_warning_mm:
        return Finding("body", "warning", f"the {c.segment} passes {clear_mm:.0f} mm from "
                                          f"{name(c.nearest_part)}", figures)
    near = (f"the {c.segment} {clear_mm:.0f} mm from {name(c.nearest_part)}"
            if c.nearest_part else f"more than {clear_mm:.0f} mm")
    return Finding("body", "ok", f"the body is clear of the product ({near})", figures)


def _seat_finding(manikin: ManikinPlacement, floor_z: float, settings: Settings) -> Finding:
    """Whether a seated manikin's feet reach the floor, shod (the seat's height against her
    popliteal height and a shoe allowance)."""
    popliteal = body.body_dimensions(manikin.anthropometry).popliteal_height_m
    seat_h = float(manikin.position[2]) - floor_z
    short = seat_h - popliteal - settings.shoe_allowance_mm / 1000.0
    figures = {"seat_height_mm": round(seat_h * 1000.0, 1),
               "popliteal_height_mm": round(popliteal * 1000.0, 1),
               "feet_short_mm": round(max(short, 0.0) * 1000.0, 1)}
    if short > 0.0:
        return Finding("seat", "warning",
                       f"the feet do not reach the floor ({short * 1000:.0f} mm short, the seat "
                       f"{seat_h * 1000:.0f} mm high): a footrest or a lower seat is needed",
                       figures)
    return Finding("seat", "ok", f"the feet reach the floor (the seat {seat_h * 1000:.0f} mm "
                                 "high)", figures)


def check_placement(manikin: ManikinPlacement, world: CollisionWorld | None,
                    settings: Settings = DEFAULT_SETTINGS, floor_z: float = 0.0,
                    names: Mapping[str, str] | None = None) -> PlacementCheck:
    """Judge where a manikin is: her body against the product (``world``; ``None`` skips
    it), and seated, whether her feet reach the floor at ``floor_z``.

    ``names``: part id -> the name a person gave it, for the reasons.
    """
    findings: list[Finding] = []
    clearance, tilt = None, 0.0
    if world is not None:
        if manikin.posture == "seated":
            clearance, tilt = _seated_clearance(manikin, world, floor_z)
        else:
            clearance = world.body_clearance(placed_body(manikin, floor_z))
        finding = _body_finding(clearance, names or {}, settings)
        if tilt:
            how = "tucked back" if tilt < 0 else "forward"
            finding = Finding(finding.code, finding.severity,
                              f"{finding.reason}; the lower legs {abs(tilt):.0f} deg {how}, "
                              "where there is room for the feet",
                              {**finding.figures, "shank_tilt_deg": tilt})
        findings.append(finding)
    if manikin.posture == "seated":
        findings.append(_seat_finding(manikin, floor_z, settings))
    return PlacementCheck(manikin.id, clearance, tuple(findings), floor_z, tilt)


def check_placements(manikins: Sequence[ManikinPlacement], world: CollisionWorld | None,
                     settings: Settings = DEFAULT_SETTINGS,
                     names: Mapping[str, str] | None = None) -> dict[str, PlacementCheck]:
    """:func:`check_placement` for each manikin, on the floor they share
    (:func:`workbench.core.body.floor_height`)."""
    floor_z = body.floor_height(manikins)
    return {m.id: check_placement(m, world, settings, floor_z, names) for m in manikins}


def body_extent(segments) -> tuple[np.ndarray, np.ndarray]:
    """The axis-aligned box ``(lo, hi)`` around some body segments (metres)."""
    lo = np.min([s.centre - s.extent for s in segments], axis=0)
    hi = np.max([s.centre + s.extent for s in segments], axis=0)
    return lo, hi


#: How far (m) a control may lie from its part's bounding box before the layout is said to
#: disagree with its mesh (an ESTIMATE: a knob's grasp lies on or just off its surface; a
#: centimetre allows for a primitive fitted a little proud).
POINT_OFF_PART_M = 0.01


def points_off_their_parts(layout, boxes: Mapping[str, tuple]) -> list[str]:
    """The controls that lie away from the part they are tagged on: what a mesh moved in
    the layout file (or replaced by a revised CAD file) leaves behind, silently otherwise.

    ``boxes``: part id -> its bounding box ``(lo (3,), hi (3,))`` in the product frame,
    metres (``CollisionWorld.part_box``). A point whose primitive's centre (a push point's
    position) lies more than :data:`POINT_OFF_PART_M` outside its part's box is named, with
    the distance and the part's name, in a sentence for a person.
    """
    out = []
    for point in layout.points:
        pairs = [(point.part, point.primitive)]
        if point.left is not None and point.left.part is not None:
            pairs.append((point.left.part, point.left.primitive))
        for pid, primitive in pairs:
            if pid is None or pid not in boxes:
                continue
            lo, hi = (np.asarray(b, dtype=float) for b in boxes[pid])
            centre = primitive.location
            off = float(np.linalg.norm(np.maximum(np.maximum(lo - centre, centre - hi), 0.0)))
            if off > POINT_OFF_PART_M:
                label = point.label or point.id
                out.append(f"point {label!r} lies {off * 1000:.0f} mm from its part "
                           f"{layout.part(pid).name or pid!r}: if the part's mesh moved, "
                           "move the point with it (or tag it again)")
    return out


#: A new layout's manikins stand (or sit) with the front of the largest one's trunk this far
#: before the product's nearest face (m): an ENGINEERING ESTIMATE of where an operator
#: stands at a panel (docs/sources.md, Body), for the user to move.
FRONT_CLEARANCE_M = 0.10
#: A new seated layout's seat height above the floor (m): an ENGINEERING ESTIMATE, an
#: office chair's middle setting (docs/sources.md, Body).
DEFAULT_SEAT_HEIGHT_M = 0.45
#: The segments whose front is the person's front, seated or standing (the knees of a
#: seated person go under a desk).
_TRUNK = ("head", "chest", "abdomen", "pelvis")


def family_before(lo, hi, posture: str = "standing") -> tuple[ManikinPlacement, ...]:
    """The design family (``scene.default_manikins``) placed before a product whose box is
    ``lo``..``hi`` (metres, product frame): facing it (+y), midway across it, the largest
    trunk :data:`FRONT_CLEARANCE_M` before its nearest face; standing on the floor (z = 0)
    or seated at :data:`DEFAULT_SEAT_HEIGHT_M`. All three share the place, as a workstation
    gives one standing line or seat to everyone."""
    lo, hi = np.asarray(lo, dtype=float), np.asarray(hi, dtype=float)
    z = DEFAULT_SEAT_HEIGHT_M if posture == "seated" else 0.0
    here = default_manikins(posture, (0.5 * (lo[0] + hi[0]), 0.0, z))
    front = max(float(body_extent([s for s in placed_body(m) if s.name in _TRUNK])[1][1])
                for m in here)
    return default_manikins(posture, (0.5 * (lo[0] + hi[0]),
                                      lo[1] - FRONT_CLEARANCE_M - front, z))


def new_layout_manikins(posture: str = "standing") -> tuple[ManikinPlacement, ...]:
    """The design family of a new layout, before it has a product: standing at the origin
    or seated at :data:`DEFAULT_SEAT_HEIGHT_M` above it. :func:`is_unplaced` knows them
    again, so that the first product imported places them before it."""
    return default_manikins(posture, (0.0, 0.0, DEFAULT_SEAT_HEIGHT_M
                                      if posture == "seated" else 0.0))


def is_unplaced(manikins: Sequence[ManikinPlacement]) -> str | None:
    """The posture of a new layout's family still where :func:`new_layout_manikins` put it
    (nobody moved, resized or removed one), else None."""
    for posture in ("standing", "seated"):
        if tuple(manikins) == new_layout_manikins(posture):
            return posture
    return None
