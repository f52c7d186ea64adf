"""The arm(s) of a cell drawn in the 3D view: the posture the results have, the hands of a
stage, the faint body sketch, and the camera that shows them. A part of
:class:`~workbench.render.scene_view.SceneView` (a mixin: it reads the view's renderer,
layout, results and actor groups)."""

from __future__ import annotations

import logging
from functools import lru_cache

import numpy as np
from vtkmodules.vtkRenderingCore import (
    vtkProp,
)

from workbench.core import grasps
from workbench.core.arm import Arm
from workbench.core.hand_pose import HandPose
from workbench.core.kinematics import forward, mirror_rotation
from workbench.core.primitives import Box, Cylinder, PushPoint, Rod, Sphere
from workbench.core.scene import (
    InteractionPoint,
    ManikinPlacement,
)
from workbench.render import actors, body_actors, cameras, colours


@lru_cache(maxsize=64)
def _arm_for(anthropometry, side: str, mode: str, size_m: float) -> Arm:
    """The arm a posture is drawn with (its hand frame), made once per manikin and grasp:
    a drag redraws the posture at every mouse move."""
    return Arm.from_anthropometry(anthropometry, side, mode, size_m)


def marker_anchor(primitive) -> tuple[np.ndarray, float]:
    """Where a control's status marker stands: ``(base point, height above it)``.

    The marker is a pin standing up (+z) from the top of the control, so that it neither
    hides the control in a front or side view nor disappears inside the part: its base is
    the primitive's centre (a push point's contact) and its height the primitive's extent
    above that centre.
    """
    if isinstance(primitive, PushPoint):
        return np.asarray(primitive.position, dtype=float), 0.0
    if isinstance(primitive, Sphere):
        return np.asarray(primitive.centre, dtype=float), float(primitive.radius)
    if isinstance(primitive, Cylinder | Rod):
        a = np.asarray(primitive.axis, dtype=float)
        # the top of a cylinder: half its length along the axis' z, its radius across
        up = 0.5 * primitive.length * abs(a[2]) + primitive.radius * np.sqrt(max(0.0, 1 - a[2]
                                                                                 ** 2))
        return np.asarray(primitive.centre, dtype=float), float(up)
    if isinstance(primitive, Box):
        r = np.asarray(primitive.rotation, dtype=float)
        up = 0.5 * float(np.sum(np.abs(r[2, :]) * np.asarray(primitive.size)))
        return np.asarray(primitive.centre, dtype=float), up
    raise ValueError(f"primitive: unknown type {type(primitive).__name__}")


log = logging.getLogger(__name__)



#: The arm's collision segments as the clearance names them, and its actors' keys.
_SEGMENT_ACTORS = {"upper arm": "upper_arm", "forearm": "forearm", "hand": "hand"}


def _curl_of(hand_frame: np.ndarray, arm: Arm, grasp_axes) -> tuple[np.ndarray, float]:
    """The grasp's axes as the results have them, and how much more the posture curled the
    fingers than the grasp mode (degrees): the results' grasp is the hand's turned about the
    knuckles' axis (the hand's x) by the curl, whichever search chose it (the natural
    posture's freedom, or a collision-free candidate's), and may be the grasp taken the
    other way round (a half turn of the grasp frame: a knob pinched from its other end
    looks the same to the hand). A left hand's frames are read as the engine has them, in
    their right-arm mirror image (``kinematics.mirror_rotation``): its hand-to-grasp turn is
    the mirror of the engine's. Axes that are no such turn (foreign or stale results) are
    taken as they are, uncurled."""
    axes = np.asarray(grasp_axes, dtype=float)
    h2g = arm.hand2grasp[:3, :3]  # the engine's, in the right arm's frames
    hand, held = hand_frame[:3, :3], axes
    if arm.side == "left":
        hand, held = mirror_rotation(hand), mirror_rotation(held)
    turn = hand.T @ held @ h2g.T
    for flip in _HALF_TURNS:
        curl = turn @ (h2g @ flip @ h2g.T).T
        if abs(curl[0, 0] - 1.0) <= 1e-3:
            return axes, float(np.degrees(np.arctan2(curl[2, 1], curl[1, 1])))
    return axes, 0.0


#: The grasp frame as taken, or turned half round about one of its axes.
_HALF_TURNS = (np.eye(3), np.diag([1.0, -1.0, -1.0]), np.diag([-1.0, 1.0, -1.0]),
               np.diag([-1.0, -1.0, 1.0]))

class ScenePostures:
    """The postures drawn, mixed into ``SceneView`` (see the module)."""

    # -- postures ---------------------------------------------------------------------------
    def clear_posture(self) -> None:
        """Take the shown posture away (the person at rest comes back, if drawn)."""
        self._posture = None
        self._posture_points = None
        self._posture_meta = {}
        self._remove_group(("posture",))
        self._see_through(())
        self._build_people()

    #: How opaque a part the shown arm goes into is drawn: enough to see the part, clear
    #: enough to see the arm inside it (a contact behind a wall is shown through it).
    SEE_THROUGH_OPACITY = 0.35

    def _see_through(self, part_ids) -> None:
        """Draw these parts see-through (the others as they were)."""
        shown = self._seen_through
        for pid, opacity in list(shown.items()):
            if pid not in part_ids:
                for actor in self._groups.get(("part", pid), ()):
                    actor.GetProperty().SetOpacity(opacity)
                del shown[pid]
        for pid in part_ids:
            if pid in shown:
                continue
            for actor in self._groups.get(("part", pid), ()):
                shown.setdefault(pid, actor.GetProperty().GetOpacity())
                actor.GetProperty().SetOpacity(self.SEE_THROUGH_OPACITY)

    def _build_people(self) -> None:
        """The person at the product while no posture is shown (``SceneView``'s ``people``):
        the manikin the colours follow, else the first, both arms hanging; rebuilt only
        when who it is, or the placement check's account of them, changed."""
        mid = self.results.colour_manikin
        ids = self.results.manikin_ids
        if mid not in ids:
            mid = ids[0] if ids else None
        if not self._people or self._posture is not None or mid is None:
            self._people_key = None
            self._remove_group(("people",))
            return
        try:
            manikin = self.results.manikin(mid)
        except KeyError:
            return
        placement = ((self.results.results or {}).get("placements") or {}).get(mid)
        key = (manikin, repr(placement), self.layout.manikins)
        if key == self._people_key and ("people",) in self._groups:
            return
        body_props, floor = self._body_sketch(manikin, set(), placement)
        self._set_group(("people",), [*body_props, floor])
        self._people_key = key

    def _body_sketch(self, manikin: ManikinPlacement, used: set[str], placement: dict | None
                     ) -> tuple[list[vtkProp], vtkProp]:
        """The manikin's body drawn around the arms ``used`` (``body_actors.body_props``),
        built once per manikin, arms, placement and floor: a drag shows the person at rest
        and her posture in turn at every mouse move, and building a body's actors costs
        more than solving the posture."""
        key = (manikin, frozenset(used), repr(placement), self.layout.manikins)
        drawn = self._body_cache.get(key)
        if drawn is None:
            if len(self._body_cache) >= 8:
                self._body_cache.clear()
            drawn = self._body_cache[key] = body_actors.body_props(
                manikin, used, placement, self.layout.manikins)
        return drawn

    def show_posture(self, point_id: str, manikin_id: str, side: str | None = None) -> None:
        """Draw the manikin's arm(s) as the results have them at the point.

        The arm(s) the cell used (``side`` to pick one of a two-handed cell), the hand closed
        as its grasp mode holds, a small triad at the grasp frame, a faint sketch of the
        body for orientation, and, when the control is out of reach, a line in the status
        colour from the hand's grasp point to the control. Replaces any posture shown.

        Raises
        ------
        KeyError
            If the layout has no such point or manikin, or the results no such cell.
        """
        hands = self.results.poses(point_id, manikin_id, side)
        if hands is None:
            raise KeyError(f"no (current) results for point {point_id!r} and manikin "
                           f"{manikin_id!r}: call set_results first")
        self.show_hands(point_id, manikin_id, hands, self.results.status(point_id,
                                                                         manikin_id))
        self._posture = (point_id, manikin_id, side)

    def show_hands(self, point_id: str, manikin_id: str, hands: list[HandPose],
                   status: str | None) -> None:
        """Draw arms (``core.hand_pose.HandPose``): a cell's posture, a live posture during
        a drag, one step of a task's motion or one stage of the algorithm
        (``HandPose.of_dict`` of ``core.stages.stage_postures``' hands). Replaces any posture
        shown; the colour of an out-of-reach line follows ``status``."""
        point = self.layout.point(point_id)
        manikin = self.results.manikin(manikin_id)  # the layout's, or the default family
        self._posture = (point_id, manikin_id, None)
        self._build_people()  # the posture's own body takes the person's place
        props: list[vtkProp] = []
        pts = []
        for h in hands:
            arm_props, arm_pts = self._arm_props(point, manikin, h, status)
            props += arm_props
            pts += arm_pts
        used = {h.hand for h in hands}
        placement = ((self.results.results or {}).get("placements") or {}).get(manikin_id)
        body_props, floor = self._body_sketch(manikin, used, placement)
        props += [*body_props, floor]
        pts.append(manikin.shoulder2world("right")[:3, 3])
        pts.append(manikin.shoulder2world("left")[:3, 3])
        self._set_group(("posture",), props)
        self._see_through({p for h in hands for p in h.parts_hit})
        self._posture_points = np.array(pts) if pts else None
        body = manikin.body2world()
        self._posture_meta = {
            "forward": body[:3, 1], "point": point_id, "manikin": manikin_id,
            "arms": [(h.hand, h.shoulder, h.elbow, h.wrist, h.grasp) for h in hands],
            "lateral": {s: body[:3, 0] * (1.0 if s == "right" else -1.0)
                        for s in ("right", "left")},
            "body_polys": [p.GetMapper().GetInput() for p in body_props],
            # the head and the shoulders are framed too: a person, not a floating arm; and
            # where her body is inside the product, so that it shows
            "context": self._upper_body_points(manikin) + body_actors.hit_points(
                manikin, placement, self.layout.manikins),
        }

    def _arm_props(self, point: InteractionPoint, manikin: ManikinPlacement,
                   hand: HandPose, status: str | None):
        side = hand.hand
        s, e, w, g = hand.shoulder, hand.elbow, hand.wrist, hand.grasp
        a = manikin.anthropometry
        try:
            hg = point.grasp(side)
            mode = hg.grasp_mode
            arm = _arm_for(a, side, mode, grasps.grasp_size_m(hg.primitive, mode))
            if hand.q_rad is None:
                raise KeyError("the results give no joint angles")
            frames = forward(arm, hand.q_rad)
            s2w = manikin.shoulder2world(side)
            hand_frame = s2w @ frames.hand
            grasp_frame = s2w @ frames.grasp
        except (ValueError, KeyError) as exc:  # stale or foreign results: guess the hand
            log.info("hand orientation of %s/%s not computed: %s", point.id, manikin.id,
                     str(exc))
            mode, hand_frame = None, None
            grasp_frame = np.eye(4)
            if hand.grasp_axes is not None:
                grasp_frame[:3, :3] = hand.grasp_axes
        # Positions are the results' (authoritative); the frames give the orientations.
        grasp_frame = np.array(grasp_frame)
        grasp_frame[:3, 3] = g
        curl = 0.0
        if hand_frame is not None:
            hand_frame = np.array(hand_frame)
            hand_frame[:3, 3] = w
            if mode is not None and hand.grasp_axes is not None:
                grasp_frame[:3, :3], curl = _curl_of(hand_frame, arm, hand.grasp_axes)
        scale = a.stature_m / 1.755  # the default radii are a 50th-percentile man's
        radii = tuple(r * scale for r in actors.ARM_RADII_M)
        parts = actors.arm_actors(e, w, grasp_frame, s, radii, hand_frame=hand_frame,
                                  side=side, hand_length_m=a.hand_length_m,
                                  hand_breadth_m=a.hand_breadth_m, grasp_mode=mode,
                                  finger_curl_deg=curl if mode is not None else 0.0)
        for segment in hand.segments_hit:  # a collision shows where it is
            if segment in _SEGMENT_ACTORS:
                parts[_SEGMENT_ACTORS[segment]].GetProperty().SetColor(
                    *colours.SEVERITY_RGB["problem"])
        props: list[vtkProp] = list(parts.values())
        if hand.shortfall_m > 0.002:
            base, _ = marker_anchor(point.grasp(side).primitive if point.hand != "both"
                                    or side == "right" or point.left is None
                                    else point.left.primitive)
            props.append(actors.capsule_actor(g, base, 0.003, colours.status_rgb(status)))
        return props, [s, e, w, g]

    @staticmethod
    def _upper_body_points(manikin: ManikinPlacement) -> list[np.ndarray]:
        """The shoulders and the chin: framed with the arm so that the picture shows a
        person's shoulders, not a floating arm (the top of the head may be cut)."""
        body = manikin.body2world()
        rs = manikin.shoulder2world("right")[:3, 3]
        ls = manikin.shoulder2world("left")[:3, 3]
        return [rs, ls, 0.5 * (rs + ls) + 0.12 * body[:3, 2]]

    def _occluders(self) -> cameras.Occluders:
        """What can hide the shown posture from a camera: the parts but the control's own,
        and the body drawn; built once for the posture's pictures (the whole view and the
        close-up), and again only when the parts or the body drawn change."""
        point = self.layout.point(self._posture_meta["point"])
        polys = [self._cache.polydata(p) for p in self.layout.parts
                 if p.id != point.part and p.id not in self.errors]
        polys += self._posture_meta["body_polys"]
        key = tuple((id(p), p.GetMTime()) for p in polys)  # polys kept with it: ids stay
        if self._occluders_built is None or self._occluders_built[0] != key:
            self._occluders_built = (key, cameras.Occluders(polys), polys)
        return self._occluders_built[1]

    def _posture_camera(self) -> None:
        meta = self._posture_meta
        arms = meta["arms"]
        point = self.layout.point(meta["point"])
        focus = [p for arm in arms for p in arm[1:]]
        prims = [point.primitive] + ([point.left.primitive] if point.left is not None else [])
        for prim in prims:
            base, _ = marker_anchor(prim)
            focus.append(base)
        focus.append(self.marker_position(point.id) + np.array([0.0, 0.0,
                                                                 self.marker_radius_m]))
        focus += meta["context"]
        pts = np.array(focus)
        margin = 0.06
        bounds = np.stack([pts.min(axis=0) - margin, pts.max(axis=0) + margin])
        if arms:
            side, s, e, w, g = arms[0]
            lateral = meta["lateral"][side]
        else:
            s = e = w = g = pts.mean(axis=0)
            lateral = np.array([1.0, 0.0, 0.0])
        direction = cameras.choose_posture_direction(
            s, e, w, g, forward=meta["forward"], lateral=lateral, occluders=self._occluders())
        cameras.fit_camera(self.renderer, direction, (0.0, 0.0, 1.0), bounds)
