"""A task as a motion, judged: the hand's posture followed along the point's task
(:mod:`workbench.core.motion`) and every step checked as a static posture is, for reach,
joint limits, RULA and collisions, with the control's own part moving with it; the
``task`` finding names the worst step and where along the path it is.

Called by :func:`workbench.core.cell.judge` for a hand whose point has a task.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from workbench.core._posture_frames import arm_frames
from workbench.core.arm import JOINT_NAMES, Arm
from workbench.core.checks import (
    SEVERITIES,
    Finding,
    Settings,
    joint_limit_findings,
    part_names,
    rula_score,
)
from workbench.core.kinematics import forward_many
from workbench.core.motion import Motion, follow, moved_target, stroke_start, turn_starts
from workbench.core.posture import Solution, Target, solve_many
from workbench.core.task_path import TaskPath, task_path
from workbench.core.transforms import MIRROR_X

__all__ = ["judge_motion"]

#: The share of a task's steps over which a RULA score must hold to count for the task
#: (an ENGINEERING CHOICE, docs/sources.md: RULA scores held or repeated postures).
_RULA_HELD_FRACTION = 0.25


def judge_motion(point, manikin, side, arm: Arm, sol: Solution, target: Target, world,
                 volumes, settings: Settings,
                 take_afresh: Callable[[Target, Callable | None], Solution], names=None
                 ) -> tuple[Motion | None, Finding | None]:
    """The hand's posture along the point's task from ``sol`` (step 0), and the finding that
    judges it: its worst step, and where along the path it is.

    ``take_afresh(target, clear)``: the posture taking the control afresh at ``target``
    (the cell's own choice, collision-free where it can be; ``clear(q_deg)`` says whether a
    posture is clear of the product as it then is, or is None without a product).
    ``names``: part id -> the name a person gave it, for the reasons."""
    try:
        path = task_path(point)
    except ValueError as exc:
        return None, Finding("task", "warning", f"the {point.task.kind} was not followed: "
                             f"{exc}", {})
    if path is None or not sol.converged:  # a control out of reach is not operated either
        return None, None
    w2s, s2w = manikin.world2shoulder(side), manikin.shoulder2world(side)

    moving = None if world is None else _MovingControl(world, volumes, point.part, path, arm,
                                                        s2w, point.held_parts(side))

    taken: list[Solution | None] = []

    def regrasp(i: int) -> Solution | None:
        """The control taken afresh as it is at step ``i``: as a static posture is chosen,
        the collision-free one where the natural one collides. A round control turned about
        its own axis looks the same at every step, and so does its fresh grasp."""
        if path.round and taken:
            return taken[0]
        taken[:] = [_fresh_grasp(i)]
        return taken[0]

    def _fresh_grasp(i: int) -> Solution | None:
        moved = moved_target(target, w2s @ path.motions[i] @ s2w)
        return take_afresh(moved, None if moving is None else lambda q: moving.clear(q, i))
    def judged(way=None) -> tuple[Motion, Finding, tuple[int, int]]:
        motion = follow(arm, path, sol, w2s, settings,
                        regrasp=regrasp if path.kind == "turn" else None, obstacles=moving,
                        target=target, taken=way)
        return (motion, *_motion_finding(manikin, side, arm, motion, moving, settings, names))

    if path.kind == "turn" and path.round:
        # A person takes a knob so that the turn goes well: of the ways of taking it, the
        # first whose motion is fine, else the one judged least bad (the likeliest first).
        best = None
        for way in turn_starts(arm, path, sol, w2s, settings, moving, target):
            now = judged(way)
            if best is None or now[2] < best[2]:
                best = now
            if now[1].severity == "ok":
                break
    else:
        best = judged()
        last = len(path) - 1
        if moving is not None and best[0].collides[1:].any():
            # A person takes a control to push or pull it so that the stroke ends clear (a
            # hand that rests hugging the next lever would run into it): the hand taken
            # afresh, clear, where the path ends, and carried back to its start.
            end = take_afresh(moved_target(target, w2s @ path.motions[last] @ s2w),
                              lambda q: moving.clear(q, last))
            if end is not None and end.converged and moving.clear(end.q, last):
                now = judged(stroke_start(arm, path, end, sol, w2s, settings))
                if now[2] < best[2]:
                    best = now
    return best[0].with_world(arm, s2w), best[1]


class _MovingControl:
    """The product during a task: the control's own part (``point.part``) moves with it, as
    a knob turns or a throttle slides (the layouts give every control its own part), the
    rest stands still. The arm at step ``i`` is checked against the rest as it is and
    against the control's part carried back by the step's motion ``M_i^-1``, where the part
    is at rest: the same relative position. ``contact``: the parts the hand touches as it
    operates the control (``InteractionPoint.held_parts``), no obstacle for it, as for the
    static posture: in a two-handed task, the bottle the other hand holds."""

    def __init__(self, world, volumes, part: str | None, path: TaskPath, arm: Arm,
                 s2w: np.ndarray, contact: tuple[str, ...] = ()):
        self.volumes, self.path, self.arm = volumes, path, arm
        self.contact = tuple(dict.fromkeys((*(() if part is None else (part,)), *contact)))
        self.rot, self.at = s2w[:3, :3], s2w[:3, 3]
        self.rest = world if part is None else world.without((part,))
        self.control = None if part is None else world.only((part,))

    def _arms(self, q_deg: np.ndarray):
        """Each posture of ``q_deg`` ((k, 7)) as the collision queries take it: shoulder,
        elbow, wrist and hand rotation in the product frame (one forward pass for all)."""
        elbows, wrists, hands = arm_frames(self.arm, np.radians(np.asarray(q_deg, dtype=float)))
        rot, at = self.rot, self.at
        elbows, wrists = elbows @ rot.T + at, wrists @ rot.T + at
        hands = rot @ hands[:, :3, :3]
        return [(at, e, w, h) for e, w, h in zip(elbows, wrists, hands, strict=True)]

    def _carried_back(self, points_and_hand, i: int):
        back = np.linalg.inv(self.path.motions[i])
        r, t = back[:3, :3], back[:3, 3]
        *points, hand = points_and_hand
        return (*(r @ p + t for p in points), r @ hand)

    def first_clear(self, q_deg: np.ndarray, i: int) -> int | None:
        """``motion.Obstacles``: the first of the postures clear of the product at step
        ``i``, or None."""
        for k, pose in enumerate(self._arms(q_deg)):
            if self.rest.arm_collides(*pose, self.volumes, self.contact):
                continue
            if self.control is None or not self.control.arm_collides(
                    *self._carried_back(pose, i), self.volumes, self.contact):
                return k
        return None

    def clear(self, q_deg: np.ndarray, i: int) -> bool:
        return self.first_clear(np.asarray(q_deg)[None], i) == 0

    def clearance(self, q_deg: np.ndarray, i: int):
        """The clearance of the posture at step ``i``: to the rest, or, where the arm is
        clear of the rest, to the moving control."""
        (pose,) = self._arms(np.asarray(q_deg)[None])
        c = self.rest.arm_clearance(*pose, self.volumes, self.contact)
        if c.collides or self.control is None:
            return c
        mine = self.control.arm_clearance(*self._carried_back(pose, i), self.volumes,
                                          self.contact)
        return mine if mine.collides else c


def _first(mask: np.ndarray) -> int | None:
    hits = np.flatnonzero(mask)
    return int(hits[0]) if len(hits) else None


def _motion_finding(manikin, side, arm: Arm, motion: Motion, moving: _MovingControl | None,
                    settings: Settings, names=None) -> tuple[Finding, tuple[int, int]]:
    """Reach, joint limits, RULA and collisions at every step; the finding names the worst
    and the step where it first happens ("the wrist at its flexion limit 210 deg into the
    turn"), and the re-grasps the motion needed. With it, how bad the motion is: its numbers
    of problems and of warnings."""
    path: TaskPath = motion.path
    frames = forward_many(arm, np.radians(motion.q_deg))
    mirror = MIRROR_X if side == "left" else np.eye(3)
    midline = abs(float(manikin.world_to_shoulder(side, manikin.position)[0]))
    rula = np.array([rula_score(q, mirror @ e, mirror @ w, arm, midline, settings)
                     .arm_wrist_score for q, e, w in zip(motion.q_deg, frames.elbow,
                                                         frames.wrist, strict=True)])
    # Step 0 is the static posture, judged by the hand's other findings: the motion's are
    # what the task adds (a joint or a collision already a problem there is not repeated).
    # A hand that took the control wound up starts in a posture of its own, judged here.
    static = motion.wound_deg == 0.0
    moved = (np.arange(len(path)) > 0) | (not static)
    problems, warnings = [], []
    if (i := _first(moved & ~motion.reached)) is not None:
        # As for a static posture: out of reach only if the grasp point itself is; else it
        # is the hand's turn that the joints cannot follow.
        point_reachable = solve_many(arm, [Target(motion.target[i][:3, 3])],
                                     adjust=False).converged[0]
        short_mm = motion.shortfall_m[i] * 1000.0
        problems.append((i, f"out of reach by {short_mm:.0f} mm {path.at(i)}"
                         if short_mm >= 1.0 and not point_reachable
                         else f"the hand cannot follow the control within the joint ranges "
                              f"{path.at(i)}"))
    for level, bucket in ((2, problems), (1, warnings)):
        if static and motion.limit_severity[0] >= level:
            continue
        if (i := _first(moved & (motion.limit_severity == level))) is not None:
            worst_limit = next(f for f in joint_limit_findings(motion.q_deg[i], arm, settings)
                               if f.severity == SEVERITIES[level])
            bucket.append((i, f"{worst_limit.reason} {path.at(i)}"))
    # RULA scores postures held or repeated, so a step's score counts only where the motion
    # holds it: over at least a quarter of the task (and three steps), not one step that
    # tips a band's edge.
    held = max(3, math.ceil(_RULA_HELD_FRACTION * (len(path) - 1)))
    for bucket, score in ((problems, settings.rula_problem_score),
                          (warnings, settings.rula_warning_score)):
        over = moved & (rula >= score)
        if (not static or rula[0] < score) and over.sum() >= held:
            i = _first(over)
            bucket.append((i, f"RULA arm and wrist score {rula[i]} from {path.at(i)}, "
                              f"over {over.sum()} of its {len(path) - 1} steps"))
            break
    if moving is not None and not (static and motion.collides[0]) and (
            i := _first(moved & motion.collides)) is not None:
        c = moving.clearance(motion.q_deg[i], i)
        if c.collides:
            hit = max(c.hits, key=lambda h: -1 if math.isnan(h.depth_m) else h.depth_m)
            depth = "" if math.isnan(hit.depth_m) else f" ({hit.depth_m * 1000:.0f} mm deep)"
            problems.append((i, f"the {hit.segment} hits {part_names(c.parts_hit, names)}{depth} "
                                f"{path.at(i)}"))
    if motion.regrasps:
        where = ", ".join(path.at(i).split(" into")[0] for i in motion.regrasps)
        count = len(motion.regrasps)
        warnings.append((motion.regrasps[0], f"{count} re-grasp{'s' if count > 1 else ''} "
                                             f"(at {where})"))
    lo_hi = motion.joint_ranges_deg()
    figures = {
        "travel": round(path.shown(len(path) - 1), 1),
        "unit": path.unit,
        "steps": len(path),
        "regrasps_at": [round(path.shown(i), 1) for i in motion.regrasps],
        "joint_ranges_deg": {n: [round(float(a), 1), round(float(b), 1)]
                             for n, (a, b) in zip(JOINT_NAMES, lo_hi, strict=True)},
        "worst_rula": int(rula.max()),
        "wound_deg": round(motion.wound_deg, 1),
        "rolled_deg": round(motion.rolled_deg, 1),
    }
    # How the hand took the control, where not as the static posture holds it, and how it
    # rolled on its pinch as it turned.
    wound = "" if static else (
        f"; the hand takes it {motion.wound_deg:.0f} deg round from its static grasp to start, "
        + ("for the range the turn needs" if path.kind == "turn" else
           f"so that the {path.kind} ends clear of the product"))
    if motion.rolled_deg >= 0.5:
        wound += f"; the hand rolls up to {motion.rolled_deg:.0f} deg on its pinch as it turns"
    if problems or warnings:
        severity, items = ("problem", problems) if problems else ("warning", warnings)
        items.sort()
        figures["worst_at"] = round(path.shown(items[0][0]), 1)
        return Finding("task", severity, f"{path.travel}: "
                       + "; ".join(text for _, text in items) + wound,
                       figures), (len(problems), len(warnings))
    return Finding("task", "ok", f"{path.travel}: within reach and the joint ranges "
                                 f"throughout{wound}", figures), (0, 0)
