"""Clearance between the arm and the product: python-fcl distance queries on BVH meshes.

The arm is three volumes: the upper arm and the forearm as capsules (radii from the flexed
biceps, flexed forearm and wrist circumferences of ANSUR II, as cylinders of equal girth),
and the palm as a box (hand breadth by palm thickness by the wrist-to-knuckles length; the
fingers wrap the control and are not checked). Product parts are fcl ``BVHModel`` meshes in
the product frame.
The grasped part is not an obstacle for the hand (the contact zone of the grasp); in a
two-handed task, neither hand's part is (:meth:`InteractionPoint.held_parts`).

fcl reports a distance of -1 for intersecting objects and its penetration depths between a
primitive and a mesh surface are unreliable; the depth of a capsule's intrusion is therefore
measured as its radius minus the distance from its axis (a capsule of negligible radius) to
the part, which is exact while the axis itself stays outside.
"""

from __future__ import annotations

import copy
import math
from dataclasses import dataclass, field

import fcl
import numpy as np

from workbench.core.grasps import MIDDLE_MCP_HL, PALM_THICKNESS_HB
from workbench.core.transforms import check_transform

__all__ = ["ArmVolumes", "Clearance", "CollisionWorld", "SegmentHit", "held_parts"]

_AXIS_RADIUS = 1e-5
_DIST_REQUEST = dict(enable_nearest_points=False, gjk_solver_type=fcl.GJKSolverType.GST_INDEP)

#: An upper arm or forearm near a part lies on it, and may rest there, where the part is
#: under it: the line from the part's nearest point to the segment's axis within this of
#: the vertical (a desk, a palm rest, a console's slope; not a wall or an edge beside the
#: arm, nor a shelf above it). An ENGINEERING CHOICE (docs/sources.md): cos 45 deg.
RESTING_COS = math.cos(math.radians(45.0))


@dataclass(frozen=True)
class ArmVolumes:
    """Sizes of the arm's collision volumes (metres)."""

    upper_arm_radius: float
    forearm_radius: float
    hand_breadth: float
    hand_thickness: float
    palm_length: float

    @classmethod
    def from_anthropometry(cls, a) -> ArmVolumes:
        # A cylinder of the segment's girth; the forearm's average of its flexed-muscle and
        # wrist girths, since it tapers. The palm is the hand's rigid part, from the wrist
        # crease to the knuckles (the MCP joint centres, Buchholz 1992): what lies beyond
        # them (the proximal phalanges' bases, to ANSUR's palm length of 0.60 HL) bends with
        # the fingers, which wrap the control and are not checked. A box to 0.60 HL would
        # stick 30 mm straight past the knuckles of a pinching hand and put it into the
        # panel behind every short knob pinched with the fingers towards the panel.
        return cls(
            upper_arm_radius=a.upper_arm_circumference_m / (2.0 * math.pi),
            forearm_radius=0.5 * (a.forearm_circumference_m + a.wrist_circumference_m)
            / (2.0 * math.pi),
            hand_breadth=a.hand_breadth_m,
            hand_thickness=PALM_THICKNESS_HB * a.hand_breadth_m,
            palm_length=MIDDLE_MCP_HL * a.hand_length_m,
        )


@dataclass(frozen=True)
class SegmentHit:
    segment: str
    part: str
    depth_m: float  # how far the segment's volume intrudes into the part (approximate)
    through: bool = False  # the part reaches the segment's axis or core: at least depth_m


@dataclass(frozen=True)
class Resting:
    """An arm segment lying on a part under it, clear of it by ``gap_m``: where it may rest
    (a forearm on a desk), no hazard to keep it from."""

    segment: str
    part: str
    gap_m: float


@dataclass(frozen=True)
class Clearance:
    """The arm's clearance to the product: the least distance, where, and what it hits.
    The parts an upper arm or forearm lies on (:class:`Resting`) are not in the least
    distance: only going into them counts."""

    min_clearance_m: float  # negative: the deepest intrusion
    nearest_part: str | None
    segment: str | None
    hits: tuple[SegmentHit, ...] = field(default=())
    resting: tuple[Resting, ...] = field(default=())

    @property
    def collides(self) -> bool:
        return bool(self.hits)

    @property
    def parts_hit(self) -> tuple[str, ...]:
        return tuple(dict.fromkeys(h.part for h in self.hits))

    def to_dict(self) -> dict:
        return {
            "min_clearance_mm": round(self.min_clearance_m * 1000.0, 1),
            "nearest_part": self.nearest_part, "segment": self.segment,
            "parts_hit": list(self.parts_hit),
            # An unknown depth (the palm box: fcl gives none) is null, not NaN: valid JSON.
            "hits": [{"segment": h.segment, "part": h.part,
                      "depth_mm": None if math.isnan(h.depth_m)
                      else round(h.depth_m * 1000.0, 1),
                      **({"at_least": True} if h.through else {})} for h in self.hits],
            **({"resting": [{"segment": r.segment, "part": r.part,
                             "gap_mm": round(r.gap_m * 1000.0, 1)} for r in self.resting]}
               if self.resting else {}),
        }


def held_parts(grasped) -> tuple[str, ...]:
    """The parts a hand holds, its contact zone: ``None``, one part id or several (a
    two-handed task's object: the cap and the bottle it is screwed on)."""
    if grasped is None:
        return ()
    return (grasped,) if isinstance(grasped, str) else tuple(grasped)


def _capsule(p0, p1, radius) -> fcl.CollisionObject:
    """An fcl capsule from p0 to p1 (fcl's capsules lie along their local z, centred)."""
    d = p1 - p0
    length = math.sqrt(float(d @ d))
    if length < 1e-9:
        return fcl.CollisionObject(fcl.Capsule(radius, 1e-9), fcl.Transform(0.5 * (p0 + p1)))
    z = d / length
    # The quaternion (w, x, y, z) of the shortest rotation taking +z onto z.
    w = 1.0 + z[2]
    if w < 1e-9:  # pointing straight down: half a turn about x
        quat = np.array([0.0, 1.0, 0.0, 0.0])
    else:
        quat = np.array([w, -z[1], z[0], 0.0])
        quat /= math.sqrt(float(quat @ quat))
    return fcl.CollisionObject(fcl.Capsule(radius, length), fcl.Transform(quat, 0.5 * (p0 + p1)))


def _on_segment(q, p0, p1) -> np.ndarray:
    """The point of the segment p0-p1 nearest q."""
    d = p1 - p0
    dd = float(d @ d)
    t = 0.0 if dd < 1e-18 else min(max(float((q - p0) @ d) / dd, 0.0), 1.0)
    return p0 + t * d


def _palm_box(wrist, hand_rotation, volumes: ArmVolumes) -> tuple[np.ndarray, tuple]:
    """The palm's box: its centre (half a palm length distal of the wrist, along the hand's
    z) and its size (breadth, thickness, length) in the hand frame."""
    centre = wrist + hand_rotation[:, 2] * (0.5 * volumes.palm_length)
    return centre, (volumes.hand_breadth, volumes.hand_thickness, volumes.palm_length)


def _bvh(vertices, faces):
    """An fcl BVH collision object of a triangle mesh at the identity, and its vertices;
    ``None`` for a mesh without faces (nothing to collide with)."""
    v = np.ascontiguousarray(vertices, dtype=np.float64)
    f = np.ascontiguousarray(faces, dtype=np.int32)
    if len(f) == 0:
        return None
    if v.ndim != 2 or v.shape[1] != 3 or f.ndim != 2 or f.shape[1] != 3:
        raise ValueError(f"part mesh: expected vertices (n, 3) and faces (m, 3), got "
                         f"{v.shape} and {f.shape}")
    model = fcl.BVHModel()
    model.beginModel(len(v), len(f))
    model.addSubModel(v, f)
    model.endModel()
    return fcl.CollisionObject(model, fcl.Transform()), v


class CollisionWorld:
    """The product's parts as fcl BVH meshes, and the arm's clearance to them.

    Parameters
    ----------
    parts : dict
        ``part id -> (vertices (n, 3) metres, faces (m, 3))`` in the product frame (use a
        decimated copy for large meshes: the clearance is only as exact as the mesh).
    """

    def __init__(self, parts: dict):
        self._objects = {}
        self._boxes = {}  # part id -> (lo, hi) of the vertices as built (untransformed)
        self._vertices = {}  # part id -> the vertices as built (for a rotated part's box)
        self._transforms = {}  # part id -> the 4x4 rigid transform set by move_part
        ids, los, his = [], [], []
        for pid, (vertices, faces) in parts.items():
            built = _bvh(vertices, faces)
            if built is None:
                continue
            obj, v = built
            self._objects[pid] = obj
            self._boxes[pid] = (v.min(0), v.max(0))
            self._vertices[pid] = v
            ids.append(pid)
            los.append(v.min(0))
            his.append(v.max(0))
        self._ids = tuple(ids)
        self._lo = np.array(los).reshape(-1, 3)
        self._hi = np.array(his).reshape(-1, 3)

    @property
    def part_ids(self) -> tuple[str, ...]:
        return tuple(self._objects)

    def part_transform(self, part_id: str) -> np.ndarray:
        """The 4x4 rigid transform :meth:`move_part` last set on a part (identity if none),
        relative to the vertices the part was built with."""
        if part_id not in self._objects:
            raise KeyError(f"no part with id {part_id!r} in the collision world")
        t = self._transforms.get(part_id)
        return np.eye(4) if t is None else t.copy()

    def part_box(self, part_id: str) -> tuple[np.ndarray, np.ndarray]:
        """The part's axis-aligned bounding box ``(lo, hi)`` where it is now (metres)."""
        i = self._ids.index(part_id)
        return self._lo[i].copy(), self._hi[i].copy()

    def move_part(self, part_id: str, transform) -> None:
        """Place a part by a rigid transform of the vertices it was built with.

        What a dragged control needs: its collisions follow it without rebuilding the BVH
        (fcl queries take the object's transform; the mesh's bounding-volume tree is
        unchanged). Not cumulative: ``transform`` replaces the previous one, so the identity
        puts the part back where it was built.

        Parameters
        ----------
        part_id : str
        transform : (4, 4) float
            Rigid (proper rotation, last row 0 0 0 1), metres, product frame.

        Notes
        -----
        The culling box follows exactly: for a pure translation the built box is shifted
        (``min(v + t) == min(v) + t`` in floating point, so it equals the box of translated
        vertices), otherwise it is the box of the transformed vertices, not of the rotated
        box's corners, which would be larger and change the order in which parts are
        queried (and so the order of the reported hits) against a world built from moved
        vertices.
        """
        if part_id not in self._objects:
            raise KeyError(f"no part with id {part_id!r} in the collision world")
        t = check_transform(transform, "transform")
        rot, shift = t[:3, :3], t[:3, 3]
        self._objects[part_id].setTransform(fcl.Transform(rot, shift))
        lo, hi = self._boxes[part_id]
        if np.array_equal(rot, np.eye(3)):
            lo, hi = lo + shift, hi + shift
        else:
            v = self._vertices[part_id] @ rot.T + shift
            lo, hi = v.min(0), v.max(0)
        i = self._ids.index(part_id)
        self._lo[i], self._hi[i] = lo, hi
        self._transforms[part_id] = t

    def add_or_replace_part(self, part_id: str, vertices, faces) -> None:
        """Add a part, or rebuild one in place (its BVH built anew from these vertices, its
        transform reset to the identity); a part without faces is removed.

        For an edit that changes a part's shape; a part that only moves wants
        :meth:`move_part`, which keeps its BVH.
        """
        built = _bvh(vertices, faces)
        if part_id in self._objects:
            i = self._ids.index(part_id)
            keep = np.arange(len(self._ids)) != i
            self._ids = tuple(p for p in self._ids if p != part_id)
            self._lo, self._hi = self._lo[keep], self._hi[keep]
            for d in (self._objects, self._boxes, self._vertices, self._transforms):
                d.pop(part_id, None)
        if built is None:
            return
        obj, v = built
        self._objects[part_id] = obj
        self._boxes[part_id] = (v.min(0), v.max(0))
        self._vertices[part_id] = v
        self._ids = (*self._ids, part_id)
        self._lo = np.vstack([self._lo, v.min(0)])
        self._hi = np.vstack([self._hi, v.max(0)])

    def _collide(self, obj, pid) -> bool:
        return fcl.collide(obj, self._objects[pid], fcl.CollisionRequest(),
                           fcl.CollisionResult()) > 0

    def _distance(self, obj, pid) -> float:
        return fcl.distance(obj, self._objects[pid], fcl.DistanceRequest(**_DIST_REQUEST),
                            fcl.DistanceResult())

    def _near_parts(self, lo, hi, within: float):
        """Part ids whose bounding boxes come within ``within`` of the box [lo, hi], nearest
        first (one vectorised test instead of a query per part), among :attr:`_among`."""
        gap = np.maximum(np.maximum(self._lo - hi, lo - self._hi), 0.0)
        dist = np.sqrt(np.sum(gap * gap, axis=1))
        order = np.argsort(dist, kind="stable")
        among = self._among
        return [(self._ids[i], float(dist[i])) for i in order
                if dist[i] <= within and (among is None or self._ids[i] in among)]

    def _touching(self, lo, hi) -> list[str]:
        """Part ids whose bounding boxes touch or overlap the box [lo, hi], in the parts'
        order, among :attr:`_among`: :meth:`_near_parts` within 0, without the distances
        (the culling of the collision-only tests)."""
        touch = np.flatnonzero(((self._lo <= hi) & (lo <= self._hi)).all(axis=1))
        among, ids = self._among, self._ids
        return [ids[i] for i in touch if among is None or ids[i] in among]

    _among: frozenset[str] | None = None

    #: Parts that are the person's own body (:meth:`joined`): obstacles for the arm's
    #: capsules (they are shrunk by what soft tissue gives), never for the palm, and no
    #: clearance warning near them (an arm rests on the trunk).
    _own: frozenset[str] = frozenset()

    #: Parts with a control on them (an interaction point's part, :meth:`with_controls`):
    #: an arm over one may move it, so it is never a rest for the arm. None: not known, and
    #: no part is a rest.
    _controls: frozenset[str] | None = None

    def with_controls(self, part_ids) -> CollisionWorld:
        """A view of this world (the same BVHs) that knows which parts have controls on
        them: an upper arm or forearm may rest on any other part under it (a desk, a palm
        rest) with no clearance warning, never on a control."""
        view = copy.copy(self)
        view._controls = frozenset(part_ids)
        return view

    @property
    def own_parts(self) -> frozenset[str]:
        """The parts that are the person's own body (:meth:`joined`)."""
        return self._own

    def joined(self, body: CollisionWorld) -> CollisionWorld:
        """A view of this world with the parts of ``body`` added as the person's own body
        (``core.placement.own_body``): the same BVHs, no copy, so a manikin's body world is
        built once and joined to the product's for each of her postures."""
        view = copy.copy(self)
        for name in ("_objects", "_boxes", "_vertices", "_transforms"):
            setattr(view, name, {**getattr(self, name), **getattr(body, name)})
        view._ids = (*self._ids, *body._ids)
        view._lo = np.vstack([self._lo, body._lo])
        view._hi = np.vstack([self._hi, body._hi])
        if self._among is not None:
            view._among = self._among | frozenset(body._ids)
        view._own = self._own | frozenset(body._ids)
        return view

    def only(self, part_ids) -> CollisionWorld:
        """A view of this world that holds only ``part_ids`` (the same BVHs, no copy): the
        arm checked against some parts, as against one that moves with a task's control."""
        view = copy.copy(self)
        view._among = frozenset(part_ids)
        return view

    def without(self, part_ids) -> CollisionWorld:
        """A view of this world without ``part_ids`` (see :meth:`only`)."""
        return self.only(set(self._ids if self._among is None else self._among)
                         - set(part_ids))

    def _gap_over(self, obj, pid, p0, p1) -> tuple[float, bool]:
        """The segment's distance to part ``pid`` (as :meth:`_distance`) and whether it lies
        on it, the part under it (:data:`RESTING_COS`): one query for both."""
        res = fcl.DistanceResult()
        d = fcl.distance(obj, self._objects[pid], fcl.DistanceRequest(
            enable_nearest_points=True, gjk_solver_type=fcl.GJKSolverType.GST_INDEP), res)
        # fcl gives the two nearest points in either order (a shape against a mesh swaps
        # them): the part's is the one further from the segment's axis.
        ends = [np.asarray(q, dtype=float) for q in res.nearest_points]
        axis = [_on_segment(q, p0, p1) for q in ends]
        far = int(np.linalg.norm(ends[1] - axis[1]) > np.linalg.norm(ends[0] - axis[0]))
        up = axis[far] - ends[far]  # from the part to the segment's axis
        n = float(np.linalg.norm(up))
        return float(d), bool(n > 1e-9 and up[2] >= RESTING_COS * n)

    def _capsule_clearance(self, name, p0, p1, radius, exclude, best, hits, contact=(),
                           resting=None):
        """``contact``: parts the segment may come near without a warning (the control the
        hand operates): only an intrusion into them counts. ``resting``: a list, for an
        arm segment that may rest on what is under it (:meth:`_gap_over`): such parts are
        appended to it, not counted in the clearance."""
        lo = np.minimum(p0, p1) - radius
        hi = np.maximum(p0, p1) + radius
        obj = None
        for pid, gap in self._near_parts(lo, hi, best[0]):
            if pid in exclude:
                continue
            if pid in contact:
                if self._collide(_capsule(p0, p1, radius), pid):
                    axis_d = self._distance(_capsule(p0, p1, _AXIS_RADIUS), pid)
                    depth = radius - axis_d if axis_d >= 0 else radius
                    hits.append(SegmentHit(name, pid, depth, through=axis_d < 0))
                    if -depth < best[0]:
                        best[:] = [-depth, pid, name]
                continue
            if gap > best[0]:
                break  # every remaining part is farther than the best clearance so far
            if obj is None:
                obj = _capsule(p0, p1, radius)
                # The capsule grown by the current bound: a part it does not touch is
                # farther than the bound, with no distance query (collide() is an order of
                # magnitude cheaper than distance() on a BVH mesh).
                reach = _capsule(p0, p1, radius + best[0])
            if self._collide(obj, pid):
                d = -1.0
            elif not self._collide(reach, pid):
                continue
            elif resting is not None and self._controls is not None and \
                    pid not in self._controls:
                d, under = self._gap_over(obj, pid, p0, p1)
                if under:
                    resting.append(Resting(name, pid, d))
                    continue
            else:
                d = self._distance(obj, pid)
            if d < 0:  # intersecting: measure the intrusion from the axis
                axis_d = self._distance(_capsule(p0, p1, _AXIS_RADIUS), pid)
                depth = radius - axis_d if axis_d >= 0 else radius
                hits.append(SegmentHit(name, pid, depth, through=axis_d < 0))
                d = -depth
            if d < best[0]:
                best[:] = [d, pid, name]

    def _box_clearance(self, name, centre, rotation, size, exclude, best, hits):
        half = np.abs(rotation) @ (0.5 * np.asarray(size))
        lo, hi = centre - half, centre + half
        obj = None
        for pid, gap in self._near_parts(lo, hi, best[0]):
            if pid in exclude:
                continue
            if gap > best[0]:
                break
            if obj is None:
                obj = fcl.CollisionObject(fcl.Box(*size), fcl.Transform(rotation, centre))
                grown = np.asarray(size) + 2.0 * best[0]  # as for the capsules: a cheap bound
                reach = fcl.CollisionObject(fcl.Box(*grown), fcl.Transform(rotation, centre))
            if self._collide(obj, pid):
                d = -1.0
            elif not self._collide(reach, pid):
                continue
            else:
                d = self._distance(obj, pid)
            if d < 0:
                hits.append(SegmentHit(name, pid, float("nan")))
                d = 0.0
            if d < best[0]:
                best[:] = [d, pid, name]

    def arm_hit(self, shoulder, elbow, wrist, hand_rotation, volumes: ArmVolumes,
                grasped_part: str | tuple[str, ...] | None = None, palm: bool = True
                ) -> tuple[str, str] | None:
        """The first arm volume found intersecting a part, as (segment, part id), or None
        (collision queries only: the fast test for searching many candidate postures).
        ``palm=False`` leaves out the palm, for a caller that has tested it
        (:meth:`hand_hit`)."""
        shoulder, elbow, wrist = (np.asarray(p, dtype=float) for p in (shoulder, elbow, wrist))
        hand_rotation = np.asarray(hand_rotation, dtype=float)
        volumes_ = [
            ("upper arm", np.minimum(shoulder, elbow) - volumes.upper_arm_radius,
             np.maximum(shoulder, elbow) + volumes.upper_arm_radius,
             lambda: _capsule(shoulder, elbow, volumes.upper_arm_radius)),
            ("forearm", np.minimum(elbow, wrist) - volumes.forearm_radius,
             np.maximum(elbow, wrist) + volumes.forearm_radius,
             lambda: _capsule(elbow, wrist, volumes.forearm_radius)),
        ]
        for segment, lo, hi, make in volumes_:
            obj = None
            for pid in self._touching(lo, hi):
                obj = obj or make()
                if self._collide(obj, pid):
                    return segment, pid
        if palm and (pid := self.hand_hit(wrist, hand_rotation, volumes,
                                          grasped_part)) is not None:
            return "hand", pid
        return None

    def arm_collides(self, shoulder, elbow, wrist, hand_rotation, volumes: ArmVolumes,
                     grasped_part: str | tuple[str, ...] | None = None) -> bool:
        """Whether any arm volume intersects a part (:meth:`arm_hit`)."""
        return self.arm_hit(shoulder, elbow, wrist, hand_rotation, volumes,
                            grasped_part) is not None

    def hand_hit(self, wrist, hand_rotation, volumes: ArmVolumes,
                 grasped_part: str | tuple[str, ...] | None = None) -> str | None:
        """The first part found intersecting the palm alone (its id), or None: fixed by the
        grasp, it tells a search along the elbow swivel (which moves only the arm) not to
        start."""
        wrist = np.asarray(wrist, dtype=float)
        hand_rotation = np.asarray(hand_rotation, dtype=float)
        centre, size = _palm_box(wrist, hand_rotation, volumes)
        half = np.abs(hand_rotation) @ (0.5 * np.asarray(size))
        held = (*held_parts(grasped_part), *self._own)
        obj = None
        for pid in self._touching(centre - half, centre + half):
            if pid in held:
                continue
            obj = obj or fcl.CollisionObject(fcl.Box(*size),
                                             fcl.Transform(hand_rotation, centre))
            if self._collide(obj, pid):
                return pid
        return None

    def hand_collides(self, wrist, hand_rotation, volumes: ArmVolumes,
                      grasped_part: str | tuple[str, ...] | None = None) -> bool:
        """Whether the palm alone intersects a part (:meth:`hand_hit`)."""
        return self.hand_hit(wrist, hand_rotation, volumes, grasped_part) is not None

    def arm_clearance(self, shoulder, elbow, wrist, hand_rotation, volumes: ArmVolumes,
                      grasped_part: str | tuple[str, ...] | None = None,
                      far_m: float = 0.1) -> Clearance:
        """Clearance of one arm posture, all positions in the product frame (metres).

        ``hand_rotation`` is the hand frame's rotation (x radial, y dorsal or palmar, z
        distal). Clearances beyond ``far_m`` are not measured: reported as ``far_m`` with no
        nearest part ("clear by more than far_m").
        """
        best = [far_m, None, None]
        hits: list[SegmentHit] = []
        shoulder, elbow, wrist = (np.asarray(p, dtype=float) for p in (shoulder, elbow, wrist))
        # The operated control's own surfaces: an arm through them is a collision, an arm
        # near them is what operating it means (a forearm along the lever it holds, the
        # wrist at the console a button is on), not a clearance warning.
        # An upper arm or forearm over a desk may rest on it: no warning (only going into it
        # counts); the hand keeps its clearance to everything but the control.
        contact = (*held_parts(grasped_part), *self._own)
        resting: list[Resting] = []
        self._capsule_clearance("upper arm", shoulder, elbow, volumes.upper_arm_radius, (),
                                best, hits, contact, resting)
        self._capsule_clearance("forearm", elbow, wrist, volumes.forearm_radius, (), best, hits,
                                contact, resting)
        hand_rotation = np.asarray(hand_rotation, dtype=float)
        centre, size = _palm_box(wrist, hand_rotation, volumes)
        self._box_clearance("hand", centre, hand_rotation, size, contact, best, hits)
        near = {}
        for r in resting:  # each part an arm segment lies on, at its smallest gap
            if r.gap_m < best[0] and (r.part not in near or r.gap_m < near[r.part].gap_m):
                near[r.part] = r
        return Clearance(best[0], best[1], best[2], tuple(hits),
                         tuple(sorted(near.values(), key=lambda r: r.gap_m)))

    def capsules_clearance(self, capsules, exclude=(), far_m: float = 0.02) -> Clearance:
        """Clearance of some capsules ``(name, p0, p1, radius)`` (product frame, metres) to
        the parts but ``exclude``: a pressing finger (``workbench.core.fingers``)."""
        best = [far_m, None, None]
        hits: list[SegmentHit] = []
        for name, p0, p1, radius in capsules:
            self._capsule_clearance(name, np.asarray(p0, dtype=float),
                                    np.asarray(p1, dtype=float), float(radius),
                                    tuple(exclude), best, hits)
        return Clearance(best[0], best[1], best[2], tuple(hits))

    def body_clearance(self, segments, far_m: float = 0.1) -> Clearance:
        """Clearance of a body (:class:`workbench.core.body.BodySegment` swept spheres in the
        product frame) to the product: every segment's intrusion into every part, and the
        least clearance.

        A swept sphere's distance is its core box's distance less its radius, exact; so is
        an intrusion's depth while the core stays outside the part. A part that reaches the
        core is at least the radius deep: reported as the radius. Clearances beyond
        ``far_m`` are not measured (as :meth:`arm_clearance`).
        """
        best = [far_m, None, None]
        hits: list[SegmentHit] = []
        for seg in segments:
            extent = seg.extent
            core = None
            for pid, gap in self._near_parts(seg.centre - extent, seg.centre + extent,
                                             max(best[0], 0.0)):
                if gap > max(best[0], 0.0):
                    break
                if core is None:
                    size = np.maximum(2.0 * np.asarray(seg.half_core), 2.0 * _AXIS_RADIUS)
                    core = fcl.CollisionObject(fcl.Box(*size),
                                               fcl.Transform(seg.rotation, seg.centre))
                d_core = self._distance(core, pid)
                d = -seg.radius if d_core < 0 else d_core - seg.radius
                if d < 0:
                    hits.append(SegmentHit(seg.name, pid, -d, through=d_core < 0))
                if d < best[0]:
                    best[:] = [d, pid, seg.name]
        return Clearance(best[0], best[1], best[2], tuple(hits))

