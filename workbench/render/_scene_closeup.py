"""The close-up of a shown posture's hand on its control (``SceneView.view("hand")``): the
report's second picture of a cell, large enough to judge the grasp.

Framed on the control and the hand (:func:`cameras.closeup_points`, with
:data:`cameras.CLOSEUP_MARGIN_HAND_LENGTHS` of the hand's length round them) and seen from
the side that shows the palm and the fingers round the control, not hidden behind the
product, the body or the arm itself (:func:`cameras.choose_closeup_direction`), preferring
the whole view's side. It reads the view's shown posture (``_posture_meta``), its parts and
its results; it draws nothing.
"""

from __future__ import annotations

import numpy as np

from workbench.core import grasps
from workbench.core.arm import JOINT_NAMES
from workbench.core.kinematics import forward
from workbench.render import actors, cameras
from workbench.render._scene_postures import _arm_for


def closeup_camera(view, posture_direction) -> None:
    """Set ``view``'s camera to the close-up of its shown posture's hand(s) on the control;
    ``posture_direction`` is the whole view's (the side preferred, and the fallback)."""
    meta = view._posture_meta
    point = view.layout.point(meta["point"])
    controls = [point.primitive] + ([point.left.primitive] if point.left is not None else [])
    body = view.results.manikin(meta["manikin"]).anthropometry
    hand_m = float(body.hand_length_m)
    room = cameras.CLOSEUP_MARGIN_HAND_LENGTHS * hand_m
    pts = cameras.closeup_points(controls, [(a[3], a[4]) for a in meta["arms"]], hand_m)
    frames = hand_frames(view)
    direction = posture_direction
    if frames:
        scale = body.stature_m / 1.755  # as the arm is drawn (ScenePostures._arm_props)
        r_upper, r_fore = actors.ARM_RADII_M[1] * scale, actors.ARM_RADII_M[2] * scale
        segments = []
        for _, s, e, w, _ in meta["arms"]:
            back = e - w
            length = max(float(np.linalg.norm(back)), 1e-9)
            # the forearm's wrist end does not hide the hand it carries
            short = w + min(0.5 * length, 2.5 * r_fore) * back / length
            segments += [(s, e, r_upper), (e, short, r_fore)]
        direction = cameras.choose_closeup_direction(
            frames, pts, forward=meta["forward"], room_m=room, hand_length_m=hand_m,
            hand_breadth_m=float(body.hand_breadth_m), prefer=posture_direction,
            arm_segments=segments, occluders=view._occluders())
    cameras.fit_closeup(view.renderer, direction, pts, room)


def hand_frames(view) -> list[np.ndarray]:
    """The hand frames (``(4, 4)``, product frame, origin at the wrist) of the shown
    posture's arms, as they are drawn (the forward kinematics of the results' joint
    angles); empty where they cannot be had (a stage, stale results)."""
    meta = view._posture_meta
    cell = view.cell(meta["point"], meta["manikin"]) or {}
    by_side = {h["hand"]: h for h in cell.get("hands", []) if "q_deg" in h}
    point = view.layout.point(meta["point"])
    manikin = view.results.manikin(meta["manikin"])
    frames = []
    try:
        for side, _, _, w, _ in meta["arms"]:
            hand = by_side[side]
            hg = point.grasp(side)
            arm = _arm_for(manikin.anthropometry, side, hg.grasp_mode,
                           grasps.grasp_size_m(hg.primitive, hg.grasp_mode))
            q = np.radians([hand["q_deg"][n] for n in JOINT_NAMES])
            frame = manikin.shoulder2world(side) @ forward(arm, q).hand
            frame[:3, 3] = w
            frames.append(frame)
    except (KeyError, ValueError, TypeError):
        return []
    return frames
