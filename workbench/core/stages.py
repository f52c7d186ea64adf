"""The seed paper's four stages of one cell, for showing how its posture came about."""

from __future__ import annotations

from workbench.core.cell import candidates, hand_sides, judge, solve_one, to_world
from workbench.core.checks import DEFAULT_SETTINGS, Settings, joint_limit_findings
from workbench.core.collision import ArmVolumes, CollisionWorld
from workbench.core.placement import with_own_body
from workbench.core.posture import ORIENTATION_TOL_DEG, POSITION_TOL_M
from workbench.core.results import named_joints, to_mm
from workbench.core.scene import Layout, ManikinPlacement, default_manikins

__all__ = [
    "stage_postures",
]

_STAGE_TITLES = (
    "1. Sensorimotor estimate (Soechting and Flanders, Eqs. 1-2): the arm from the wrist's "
    "distance, azimuth and elevation about the shoulder, the wrist in its functional position",
    "2. Humeral rotation check: the elbow on the exact swivel circle of the target's wrist, "
    "moved to the nearest swivel where the arm's joints are within their limits",
    "3. Wrist alignment: the hand turned onto the grasp, the elbow swivel moved only where "
    "the wrist's limits demand it",
    "4. Final adjustment (Eqs. 3-4): the minimum-norm joint steps within the limits",
)


def stage_postures(layout: Layout, point_id: str, manikin_id: str, side: str | None = None,
                   *, settings: Settings = DEFAULT_SETTINGS,
                   manikins: tuple[ManikinPlacement, ...] | None = None,
                   geometry: dict | None = None,
                   world: CollisionWorld | None = None) -> list[dict]:
    """The four stages of the seed paper's algorithm for one hand of one cell, for drawing.

    The hand is solved exactly as :func:`analyze` solves it (the same candidates, both ends
    of a handle, chosen by the same key, and stage 4 run only where stages 1-3 did not reach
    the target), so the last stage is the posture the results report for that hand.

    Parameters
    ----------
    layout, point_id, manikin_id
        The cell. ``manikins`` as :func:`analyze` takes them.
    side : {"right", "left"}, optional
        The hand; may be left out when the point names one hand.
    geometry, world
        Optional, as for :func:`analyze`: with them the posture is also judged for
        collisions, to say whether the results' collision-free alternative differs from the
        natural posture drawn here.

    Returns
    -------
    list of dict
        Four dicts, in the order of ``posture.STAGE_NAMES``, each with the keys a results
        hand dict uses for drawing (``"hand"``, ``"shoulder_mm"``, ``"elbow_mm"``,
        ``"wrist_mm"``, ``"grasp_mm"``, ``"q_deg"`` by joint name; product frame,
        millimetres and degrees) and ``"stage"`` (the name), ``"title"`` (a sentence for
        people), ``"note"``, ``"swivel_deg"``, ``"position_error_mm"``, ``"joint_findings"``
        (the stage's joints judged against the limits, as a result's findings),
        ``"orientation_error_deg"`` (of that stage's grasp frame to the target),
        ``"reached"`` (within 0.1 mm / 0.1 deg; on the last stage the results'
        ``converged``, which also asks for the joint limits) and ``"resolved_differs"`` (True on
        the last stage when the analysis found the natural posture colliding and reports a
        collision-free one instead).

    Raises
    ------
    KeyError
        Unknown point or manikin.
    ValueError
        A side the point does not use, or a grasp that does not fit its primitive (the cell
        is "not evaluated").
    """
    from workbench.core.posture import STAGE_NAMES, stage_errors

    manikins = tuple(manikins) if manikins is not None else (
        layout.manikins or default_manikins())
    ids = [m.id for m in manikins]
    if manikin_id not in ids:
        raise KeyError(f"no manikin with id {manikin_id!r}")
    mi = ids.index(manikin_id)
    m = manikins[mi]
    p = layout.point(point_id)
    sides = hand_sides(p)
    if side is None:
        if len(sides) != 1:
            raise ValueError(f"side: point {point_id!r} is for {p.hand} hands; give the side")
        side = sides[0]
    if side not in sides:
        raise ValueError(f"side: point {point_id!r} does not use the {side!r} hand")
    arms: dict = {}
    key, targets = candidates(p, m, mi, side, arms)
    arm, sol, target = solve_one(arms[key], targets, settings)
    if world is None and geometry:
        world = CollisionWorld(geometry)
    if world is not None:  # as the analysis has it: an arm may rest on a desk
        world = world.with_controls(layout.control_part_ids)
    world = with_own_body(world, m, manikins)  # as the analysis judges her arms
    resolved = None
    if world is not None:
        hand = judge(p, m, side, arm, sol, target, world,
                      ArmVolumes.from_anthropometry(m.anthropometry), settings)
        resolved = hand.resolved if hand.resolved is not None and hand.resolved.found \
            else None
    pos_err, ori_err = stage_errors(arm, target, sol)
    s2w = m.shoulder2world(side)
    out = []
    for k, (stage, name) in enumerate(zip(sol.stages, STAGE_NAMES, strict=True)):
        title = _STAGE_TITLES[k]
        if k == 3:
            if not sol.iterations and sol.converged:
                title = ("4. Final adjustment (Eqs. 3-4): not needed, stages 1-3 reached the "
                         "target within 0.1 mm and 0.1 deg")
            elif sol.converged:
                title += f", {sol.iterations} iterations to 0.1 mm and 0.1 deg"
            else:
                title += (f": the best posture within the limits, "
                          f"{sol.shortfall_m * 1000:.0f} mm short of the target")
            if resolved is not None:
                how = resolved.reason.removeprefix("a posture clear of it exists with ")
                title += (". This natural posture collides (with the product or the "
                          "person's own body); the analysis "
                          f"reports a collision-free one nearby ({how})")
        out.append({
            "stage": name, "title": title, "note": stage.note,
            "hand": side,
            "q_deg": named_joints(stage.q),
            "shoulder_mm": to_mm(s2w[:3, 3]),
            "elbow_mm": to_mm(to_world(s2w, stage.elbow)),
            "wrist_mm": to_mm(to_world(s2w, stage.wrist)),
            "grasp_mm": to_mm(to_world(s2w, stage.grasp_position)),
            "swivel_deg": round(float(stage.swivel_deg), 1),
            "position_error_mm": round(float(pos_err[k]) * 1000.0, 3),
            "orientation_error_deg": round(float(ori_err[k]), 3),
            "reached": bool(sol.converged) if k == 3 else bool(
                pos_err[k] <= POSITION_TOL_M and ori_err[k] <= ORIENTATION_TOL_DEG),
            "resolved_differs": bool(k == 3 and resolved is not None),
            # Each stage's joints judged against the limits as a result's are (an
            # intermediate stage may be beyond them: stage 1 is only an estimate).
            "joint_findings": [f.to_dict() for f in joint_limit_findings(stage.q, arm,
                                                                         settings)],
        })
    return out
