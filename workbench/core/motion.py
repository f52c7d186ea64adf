"""A task as a motion: the path the grasp follows, and the arm solved along it as a person
moves (issue 13).

A layout's :class:`~workbench.core.scene.Task` says what the hand does once it holds the
control: a turn by ``angle_deg`` about the control's axis, a push or a pull by
``distance_m`` along a direction. :func:`~workbench.core.task_path.task_path` makes that a
path: the control's rigid motion ``M_i`` at each step (product frame). A hand that holds
the control moves with it: its hand frame at step ``i`` is ``M_i H_0`` (the fingers do not
slide on a knob as it turns).

:func:`follow` solves the arm at every step with the engine (each step a full-pose target:
the hand locked on the moving control, the elbow swivel the engine's), and keeps the motion
continuous: a step whose posture would jump from the step before (the elbow swung across,
the forearm flipped) takes instead the posture on the step's swivel family nearest the last
one. A pinched knob's hand may roll on its pinch, about the line between its pads, where
that keeps a joint off its limits (``core.pinch_roll``). Where the next step would still
put a joint at its limit, a person turning a knob lets go and takes it again, and so does
the motion (``regrasp``): the most natural grasp of the control as it is turned then, from
which the turn goes on. A push or a pull cannot be re-grasped.
A turn also starts as a person takes a knob to turn it: where the resting grasp would not
turn it clear of the joint limits, the hand takes the knob wound up against the turn, or
otherwise, whichever way its whole turn goes best (:func:`turn_starts`, judged by
``task_checks.judge_motion``).

Product frame, metres and radians inside; the hand's own grasp (fingers as the static
posture chose them) is kept along the whole motion, rolled on a pinch as said.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from workbench.core.arm import HUMERUS_BACK_LIMIT, HUMERUS_BACK_TILT, Arm
from workbench.core.checks import (
    BACK_AT_LIMIT,
    BACK_NEAR_LIMIT,
    Settings,
    joint_limit_bands,
    joint_limit_severity,
)
from workbench.core.kinematics import forward_many
from workbench.core.pinch_roll import ROLL_STEPS_DEG, pinch_spin, roll_room, rolled_hand
from workbench.core.posture import (
    Solution,
    Target,
    candidate_postures,
    solution_at,
    solve_many,
)
from workbench.core.swivel_steps import NOT_A_CANDIDATE, swivel_steps
from workbench.core.task_path import TaskPath
from workbench.core.transforms import rotation_angle

__all__ = [
    "JUMP_DEG",
    "Motion",
    "Obstacles",
    "follow",
    "moved_target",
    "turn_starts",
]

#: Continuity: between two steps no joint may change by more than this (deg); a larger
#: change is a flip of the elbow or the forearm, not a motion (an ENGINEERING CHOICE, about
#: five times the largest change a 5 deg or 5 mm step makes on the sample controls).
JUMP_DEG = 25.0
#: The swivel offsets (deg) tried about the last step's swivel, nearest first: a swivel
#: change moves the shoulder's joints about as much, so beyond JUMP_DEG none is continuous.
_SWIVEL_OFFSETS = np.concatenate([[0.0], *[[s, -s] for s in np.arange(2.5, 30.1, 2.5)]])
#: How many of a step's postures, best first, are checked for collisions before the motion
#: takes the best one as it is (colliding, and flagged): all of them.
_CLEAR_CHECKS = len(_SWIVEL_OFFSETS)
#: A step whose posture's grasp point stays further than this from the moved grasp (m), or
#: its hand turned more than this (deg), does not reach it.
_REACH_TOL_M = 1e-3
_REACH_TOL_DEG = 0.5


class Obstacles(Protocol):
    """The product as a motion meets it: which of some postures (shoulder frame, degrees)
    is the first clear of it with the control where it is at step ``i``."""

    def first_clear(self, q_deg: np.ndarray, i: int) -> int | None:
        """The index of the first of ``q_deg`` ((k, 7)) clear of the product, or None."""


@dataclass(frozen=True)
class Motion:
    """One hand's posture at every step of a task (shoulder frame of its arm, as the
    engine's ``Solution``; ``q_deg`` in degrees)."""

    path: TaskPath
    q_deg: np.ndarray  # (n, 7)
    reached: np.ndarray  # (n,) bool: the hand holds the moved control
    shortfall_m: np.ndarray  # (n,) how far a step not reached stays from it
    limit_severity: np.ndarray  # (n,) int: 0 ok, 1 near a limit, 2 at one (checks)
    collides: np.ndarray  # (n,) bool: the arm inside the product (False where not checked)
    joint_bands: np.ndarray  # (n, 7) int: each joint's band (checks.joint_limit_bands)
    regrasps: tuple[int, ...]  # the steps where the hand let go and took it again
    hand2grasp: np.ndarray  # (n, 4, 4) the hand's grasp at each step (its fingers)
    #: (n, 4, 4) the grasp frame each step must hold (shoulder frame, the arm's own grasp):
    #: the moved control's, as the hand holds it then.
    target: np.ndarray | None = None
    #: Each step's elbow, wrist and grasp frame in the product frame (metres), for drawing
    #: the motion and writing it; set by the cell that judged it (``with_world``).
    elbow: np.ndarray | None = None  # (n, 3)
    wrist: np.ndarray | None = None  # (n, 3)
    grasp: np.ndarray | None = None  # (n, 4, 4)
    #: How far the hand's grasp at the start is turned from the static posture's (deg, 0:
    #: it starts as it rests): a turn the resting grasp cannot finish starts "wound up"
    #: (:func:`follow`), and step 0 is then the motion's own.
    wound_deg: float = 0.0
    #: How far the hand rolled on its pinch during the motion, at most (deg, 0: it kept
    #: the grasp it started with): :func:`follow`.
    rolled_deg: float = 0.0

    def with_world(self, arm: Arm, shoulder2world: np.ndarray) -> Motion:
        """This motion with its joints' positions in the product frame."""
        frames = forward_many(arm, np.radians(self.q_deg))
        rot, at = shoulder2world[:3, :3], shoulder2world[:3, 3]
        return dataclasses.replace(self, elbow=frames.elbow @ rot.T + at,
                                   wrist=frames.wrist @ rot.T + at,
                                   grasp=shoulder2world @ frames.hand @ self.hand2grasp)

    def joint_ranges_deg(self) -> np.ndarray:
        """(7, 2): each joint's lowest and highest angle over the motion."""
        return np.stack([self.q_deg.min(axis=0), self.q_deg.max(axis=0)], axis=1)


def moved_target(target: Target, transform: np.ndarray) -> Target:
    """``target`` carried by the rigid motion ``transform`` (4x4, in the target's frame): the
    control's grasp as the control is at a step of its task, for a fresh grasp of it."""
    r, t = transform[:3, :3], transform[:3, 3]

    def turned(v):
        return None if v is None else r @ v

    return Target(position=r @ target.position + t, axis=turned(target.axis),
                  perpendicular_to=turned(target.perpendicular_to),
                  rotation=None if target.rotation is None else r @ target.rotation,
                  freedom=None if target.freedom is None else target.freedom.rotated(r))


def _hand_frame(sol: Solution, arm: Arm) -> np.ndarray:
    h2g = arm.hand2grasp if sol.hand2grasp is None else sol.hand2grasp
    return sol.grasp @ np.linalg.inv(h2g)


def _grasps(held: np.ndarray, motions: np.ndarray, world2shoulder: np.ndarray,
            h2g: np.ndarray) -> np.ndarray:
    """Grasp frames (shoulder frame) of a hand frame ``held`` (at progress 0, shoulder frame)
    carried by ``motions`` (product frame): w2s M_i s2w H h2g."""
    return world2shoulder @ motions @ np.linalg.inv(world2shoulder) @ held @ h2g


def follow(arm: Arm, path: TaskPath, start: Solution, world2shoulder: np.ndarray,
           settings: Settings,
           regrasp: Callable[[int], Solution | None] | None = None,
           obstacles: Obstacles | None = None, target: Target | None = None,
           taken: tuple[Solution, float] | None = None) -> Motion:
    """The arm at every step of ``path``, from the static posture ``start`` (step 0).

    At each step the hand holds the moved control; of the postures that do (the step's
    swivel family), the motion takes one continuous with the step before: no joint moves
    more than :data:`JUMP_DEG`. Of those it prefers, in order, one clear of the product
    (``obstacles``), one with no joint at a limit, then the one nearest the last swivel: a
    person keeps the arm as it is while it serves. Where every one would put a joint near
    its limit or the arm into the product, a pinched knob's hand rolls on its pinch if that
    serves better (within the pinch's freedom, ``target``'s); where every one would still put
    a joint at its limit (or none holds the control), ``regrasp`` may take the control
    afresh.

    Parameters
    ----------
    arm : Arm
        The hand's arm (its own grasp mode and size).
    path : TaskPath
        The control's motion (product frame).
    start : Solution
        The posture holding the control at step 0, in the arm's shoulder frame.
    world2shoulder : (4, 4)
        Product frame to the arm's shoulder frame.
    settings : Settings
        The limits' bands (``checks.joint_limit_severity``).
    regrasp : callable, optional
        ``regrasp(i)``: the most natural posture holding the control as it is at step ``i``
        (a fresh grasp), or None; given for a turn, where a person lets go and takes the
        knob again rather than force a joint to its limit.
    obstacles : Obstacles, optional
        The product as it is at each step (the control moved), to keep the arm clear of.
    target : Target, optional
        The static posture's target with the hand's freedom: a round control that the
        static grasp cannot turn all the way is taken otherwise to start where one serves
        (the first of :func:`turn_starts`); a pinch's freedom to tilt about its pinch line
        bounds how far the hand may roll on it.
    taken : (Solution, float), optional
        How the hand takes the control to start (one of :func:`turn_starts`: the posture
        and how far its grasp is turned from ``start``'s, deg), instead of the first.
    """
    clear = None if obstacles is None else (
        lambda q, i: obstacles.first_clear(np.asarray(q)[None], i) == 0)
    if taken is None and regrasp is not None and path.round:
        taken = next(turn_starts(arm, path, start, world2shoulder, settings, obstacles,
                                 target))
    resting = start
    start, wound_deg = (start, 0.0) if taken is None else taken
    n = len(path)
    h2g = arm.hand2grasp if start.hand2grasp is None else start.hand2grasp
    spin = pinch_spin(target) if path.round else None
    room = roll_room(start, spin, resting)
    rolled, most_rolled = 0.0, 0.0
    held = _hand_frame(start, arm)  # the hand frame at progress 0, shoulder frame
    q = np.empty((n, 7))
    reached = np.zeros(n, dtype=bool)
    shortfall = np.zeros(n)
    severity = np.zeros(n, dtype=np.int64)
    collides = np.zeros(n, dtype=bool)
    hand2grasp = np.empty((n, 4, 4))
    regrasps: list[int] = []
    q[0], reached[0], shortfall[0] = start.q, start.converged, start.shortfall_m
    severity[0] = joint_limit_severity(start.q[None], arm, settings)[0]
    collides[0] = clear is not None and not clear(start.q, 0)
    hand2grasp[0] = h2g
    target = np.empty((n, 4, 4))
    target[0] = _hand_frame(start, arm) @ arm.hand2grasp
    swivel = float(start.swivel_deg)
    lost = False  # a step not reached: the rest are solved in closed form only
    tried = 0  # the step of the last attempt to take the control afresh
    for i in range(1, n):
        grasp = target[i] = _grasps(held, path.motions[i:i + 1], world2shoulder,
                                    arm.hand2grasp)[0]
        # Where the last step collided, the motion does not look for a clear posture
        # again at every step (the static posture's finding says why): the best is checked.
        step = _continuous_step(arm, grasp, q[i - 1], swivel, settings, obstacles, i,
                                checks=1 if collides[i - 1] else _CLEAR_CHECKS)
        if room is not None and (step is None or _badness(step[1], step[3])
                                 > _badness(int(severity[i - 1]), bool(collides[i - 1]))):
            # A person turning a pinched knob rolls the hand on the pinch before a joint
            # runs out of range: the pads stay where they are on the knob.
            rolls = _rolled_step(arm, path, i, held, h2g, q[i - 1], swivel, settings,
                                 obstacles, collides[i - 1], rolled, room, world2shoulder)
            if rolls is not None and (step is None or _badness(rolls[0][1], rolls[0][3])
                                      < _badness(step[1], step[3])):
                step, held, rolled, grasp = rolls
                target[i] = grasp
                most_rolled = max(most_rolled, abs(rolled))
        stuck = step is None or step[1] == 2 or (step[3] and not collides[i - 1])
        if stuck and regrasp is not None and (
                abs(math.degrees(path.progress[i] - path.progress[tried])) >= REGRASP_MIN_DEG
                or tried == 0):
            tried = i  # a fresh grasp that does not help now will not a step later
            fresh = taken_afresh = regrasp(i)
            if fresh is not None and fresh.converged and path.round:
                fresh = _wound(arm, path, i, fresh, world2shoulder, settings, obstacles)
            if fresh is not None and fresh.converged:
                fresh_severity = int(joint_limit_severity(fresh.q[None], arm, settings)[0])
                fresh_hits = clear is not None and not clear(fresh.q, i)
                fresh_held = (world2shoulder @ np.linalg.inv(path.motions[i])
                              @ np.linalg.inv(world2shoulder) @ _hand_frame(fresh, arm))
                if (step is None or _badness(fresh_severity, fresh_hits)
                        < _badness(step[1], step[3])) and \
                        _lasts(arm, path, i, fresh, fresh_held, world2shoulder, settings,
                               obstacles):
                    regrasps.append(i)
                    h2g = arm.hand2grasp if fresh.hand2grasp is None else fresh.hand2grasp
                    held = fresh_held
                    room, rolled = roll_room(fresh, spin, taken_afresh), 0.0
                    target[i] = _grasps(held, path.motions[i:i + 1], world2shoulder,
                                        arm.hand2grasp)[0]
                    step = (fresh.q, fresh_severity, float(fresh.swivel_deg), fresh_hits)
        if step is None:  # no posture holds it: the engine's nearest, flagged
            sol = solve_many(arm, [Target.from_grasp(grasp)], adjust=not lost)[0]
            lost = True
            q[i], reached[i], shortfall[i] = sol.q, False, sol.shortfall_m
            severity[i] = joint_limit_severity(sol.q[None], arm, settings)[0]
            collides[i] = clear is not None and not clear(sol.q, i)
            swivel = float(sol.swivel_deg)
        else:
            q[i], severity[i], swivel, collides[i] = step
            reached[i] = True
        hand2grasp[i] = h2g
    return Motion(path, q, reached, shortfall, severity, collides,
                  joint_limit_bands(q, arm, settings), tuple(regrasps), hand2grasp,
                  target=target, wound_deg=wound_deg, rolled_deg=math.degrees(most_rolled))


def _rolled_step(arm: Arm, path: TaskPath, i: int, held: np.ndarray, h2g: np.ndarray,
                 previous: np.ndarray, swivel_deg: float, settings: Settings,
                 obstacles: Obstacles | None, collided: bool, rolled: float,
                 room: tuple[float, float], world2shoulder: np.ndarray):
    """Step ``i`` with the hand rolled on its pinch (about its grasp x-axis, through the
    grasp point) by the smallest of ``pinch_roll.ROLL_STEPS_DEG`` that takes the step off
    the joints' near-limit bands and out of the product, the whole roll from the start
    (``rolled`` already, rad) within ``room``: ``(step, the rolled hand frame at progress
    0, rolled, the step's grasp frame)``, or None (the least bad if none is clear)."""
    best = None
    for r in np.radians(ROLL_STEPS_DEG):
        if not room[0] <= rolled + r <= room[1]:
            continue
        held_r = rolled_hand(held, h2g, float(r))
        grasp = _grasps(held_r, path.motions[i:i + 1], world2shoulder, arm.hand2grasp)[0]
        step = _continuous_step(arm, grasp, previous, swivel_deg, settings, obstacles, i,
                                checks=1 if collided else _CLEAR_CHECKS)
        if step is None:
            continue
        if step[1] == 0 and not step[3]:
            return step, held_r, rolled + float(r), grasp
        if best is None or _badness(step[1], step[3]) < _badness(best[0][1], best[0][3]):
            best = (step, held_r, rolled + float(r), grasp)
    return best


#: A re-grasp must let the turn go on at least this far (deg) before a joint reaches its
#: limit again, or it is no way to operate the control: the limit is the finding (an
#: ENGINEERING CHOICE: a quarter of the forearm's range).
REGRASP_MIN_DEG = 30.0


def _lasts(arm: Arm, path: TaskPath, i: int, fresh: Solution, held: np.ndarray,
           world2shoulder: np.ndarray, settings: Settings, obstacles) -> bool:
    """Whether a fresh grasp at step ``i`` carries the turn :data:`REGRASP_MIN_DEG` further
    (or to its end) with no joint at a limit."""
    q, swivel = fresh.q, float(fresh.swivel_deg)
    start = path.progress[i]
    for j in range(i + 1, len(path)):
        if abs(math.degrees(path.progress[j] - start)) > REGRASP_MIN_DEG + 1e-6:
            return True
        grasp = _grasps(held, path.motions[j:j + 1], world2shoulder, arm.hand2grasp)[0]
        step = _continuous_step(arm, grasp, q, swivel, settings, obstacles, j)
        if step is None or step[1] == 2:
            return False
        q, swivel = step[0], step[2]
    return True


#: How far back against the turn a hand takes a round control again (deg, largest first):
#: a person turning a knob far lets go and grasps it "wound up", the forearm turned the
#: other way, so that the next stretch of the turn has the forearm's whole range.
_WIND_BACK_DEG = (90.0, 75.0, 60.0, 45.0, 30.0, 15.0)


def _turn_sign(path: TaskPath) -> float:
    return 1.0 if path.progress[-1] >= path.progress[0] else -1.0


def _wound_postures(arm: Arm, path: TaskPath, held: Solution, world2shoulder: np.ndarray,
                    backs_rad, then: np.ndarray | None = None) -> list[Solution]:
    """The most natural postures holding ``held``'s grasp of a round control turned back
    against the turn by each of ``backs_rad`` about the control's axis (the hand takes it
    further round), carried by ``then`` (a step's motion, product frame) if given."""
    s2w = np.linalg.inv(world2shoulder)
    hand = s2w @ _hand_frame(held, arm)
    then = np.eye(4) if then is None else then
    sign = _turn_sign(path)
    grasps = [world2shoulder @ then @ path.turned(-sign * b) @ hand @ arm.hand2grasp
              for b in backs_rad]
    return solve_many(arm, [Target.from_grasp(g) for g in grasps], adjust=False)


def _with_fingers(sol: Solution, arm: Arm, like: Solution) -> Solution:
    """``sol``, solved for the arm's own grasp frame on a wound hand, with ``like``'s
    fingers (its hand-to-grasp transform)."""
    h2g = arm.hand2grasp if like.hand2grasp is None else like.hand2grasp
    hand = sol.grasp @ np.linalg.inv(arm.hand2grasp)
    return dataclasses.replace(sol, grasp=hand @ h2g, hand2grasp=h2g)


def _wound(arm: Arm, path: TaskPath, i: int, fresh: Solution, world2shoulder: np.ndarray,
           settings: Settings, obstacles) -> Solution:
    """The fresh grasp ``fresh`` of a round control at step ``i`` turned back about the
    control's axis as far as :data:`_WIND_BACK_DEG` allows with no joint at a limit and clear
    of the product (no further than the turn has left to go); ``fresh`` itself if none."""
    left = abs(path.progress[-1] - path.progress[i])
    backs = [math.radians(b) for b in _WIND_BACK_DEG if math.radians(b) <= left + 1e-9]
    if not backs:
        return fresh
    batch = _wound_postures(arm, path, fresh, world2shoulder, backs)
    severity = joint_limit_severity(np.array([s.q for s in batch]), arm, settings)
    fit = [k for k, sol in enumerate(batch) if sol.converged and severity[k] < 2]
    if not fit:
        return fresh
    first = 0 if obstacles is None else obstacles.first_clear(
        np.array([batch[k].q for k in fit]), i)
    if first is None:
        return fresh
    return _with_fingers(batch[fit[first]], arm, fresh)


def turn_starts(arm: Arm, path: TaskPath, start: Solution, world2shoulder: np.ndarray,
                settings: Settings, obstacles: Obstacles | None = None,
                target: Target | None = None) -> Iterator[tuple[Solution, float]]:
    """The ways a person may take a round control to turn it, the likeliest to serve first
    ("end-state comfort": people take a control awkwardly at first so as to finish
    comfortably, Rosenbaum et al. 1990), each as its start and how far its grasp is turned
    from ``start``'s (deg). A judge follows them in turn and keeps the first whose motion is
    fine (:func:`workbench.core.task_checks.judge_motion`); later ones are solved only then.

    The ways: as the static posture ``start`` holds it; wound, taken further round against
    the turn by one of :data:`_WIND_BACK_DEG`; and, with the ``target`` (the hand's
    freedom), another way of holding it (:func:`_grasp_for_turn`). A way serves where its
    start and the turn's end are within the joint ranges, both clear of the product; those
    whose start and end are clear of the limits' bands come first (the resting grasp, then
    the least wind), then the other grasp, then those near a limit. Each wound start is
    tried as the engine's natural posture has it and with the elbow moved where the joints
    have more room (:func:`_best_swivels`), the natural first. Where none
    serves (a turn longer than the forearm's range), the furthest wind whose start is within
    the ranges, clear of their bands where one is: the turn goes as far as it can before a
    re-grasp (last of all where some serve); else the static posture."""
    turn = abs(path.progress[-1] - path.progress[0])
    backs = [0.0, *sorted(math.radians(b) for b in _WIND_BACK_DEG
                          if math.radians(b) <= turn + 1e-9)]
    if len(backs) == 1:
        yield start, 0.0
        return
    k, last = len(backs), len(path) - 1
    ends = _wound_postures(arm, path, start, world2shoulder, backs, then=path.motions[-1])
    end_severity = joint_limit_severity(np.array([e.q for e in ends]), arm, settings)

    def end_fits(j: int) -> bool:
        return (ends[j].converged and end_severity[j] < 2
                and _clear_at(obstacles, ends[j].q, last))

    start_severity = int(joint_limit_severity(start.q[None], arm, settings)[0])
    usual = end_fits(0) and max(start_severity, int(end_severity[0])) == 0
    if usual:
        yield start, 0.0  # the usual case: no wound start is solved unless it is not fine
    # Each wind's start as its target's natural posture has it, and with the elbow moved
    # where the joints have more room: (the wind's index, the start, its limit severity,
    # whether the elbow was moved).
    natural = list(_wound_postures(arm, path, start, world2shoulder, backs[1:]))
    severity = joint_limit_severity(np.array([s.q for s in natural]), arm, settings)
    roomier, roomier_severity = _best_swivels(arm, natural, settings)
    starts = [(0, start, start_severity, False)]
    for j in range(1, k):
        starts.append((j, natural[j - 1], int(severity[j - 1]), False))
        if roomier[j - 1] is not natural[j - 1]:
            starts.append((j, roomier[j - 1], roomier_severity[j - 1], True))

    def usable(j: int, sol: Solution, sev: int) -> bool:
        return j == 0 or (sol.converged and sev < 2 and _clear_at(obstacles, sol.q, 0))

    def way(n: int) -> tuple[Solution, float]:
        j, sol = starts[n][:2]
        return (start, 0.0) if j == 0 else (_with_fingers(sol, arm, start),
                                            math.degrees(backs[j]))

    # The ways that serve: (how near a limit the start or the end comes, 0 clear of the
    # bands, 1 near one; the wind; the start's index), the likeliest first.
    ways = sorted((max(sev, int(end_severity[j])), j, n)
                  for n, (j, sol, sev, _) in enumerate(starts)
                  if end_fits(j) and usable(j, sol, sev))
    for near, j, n in ways:
        if near == 0 and not (j == 0 and usual):
            yield way(n)
    other = None if target is None else _grasp_for_turn(arm, path, start, target,
                                                        world2shoulder, settings, obstacles)
    if other is not None:
        turned = rotation_angle(other[0].grasp[:3, :3][None], start.grasp[:3, :3][None])[0]
        other_way = (other[0], float(np.degrees(turned)))
    if other is not None and other[1] == 0:
        yield other_way
    for near, _, n in ways:
        if near > 0:
            yield way(n)
    if other is not None and other[1] > 0:
        yield other_way
    # Last (where none serves, a turn longer than the forearm's range, the only ones): the
    # furthest wind whose start is clear of the bands, else near one, so that the turn goes
    # as far as it can before a re-grasp; of the natural starts, then of the moved ones.
    served = {n for *_, n in ways}
    furthest = [min(((sev, -j, n) for n, (j, sol, sev, moved) in enumerate(starts)
                     if j > 0 and moved == roomy and usable(j, sol, sev)), default=None)
                for roomy in (False, True)]
    for pick in furthest:
        if pick is not None and pick[2] not in served:
            yield way(pick[2])
    if not served and other is None and furthest == [None, None]:
        yield start, 0.0


def stroke_start(arm: Arm, path: TaskPath, end: Solution, start: Solution,
                 world2shoulder: np.ndarray, settings: Settings) -> tuple[Solution, float]:
    """How a person takes a control to push or pull it so that the stroke ends clear: the
    hand on the control as ``end`` holds it at the path's last step, carried back to step 0
    (the control translates, so the hand's hold on it is the same), its fingers
    ``end``'s, the elbow where ``end`` has it or the nearest swivel with more room at the
    joints (:func:`_swivel_choices`); and how far that grasp is turned from ``start``'s
    (deg), as :func:`follow`'s ``taken`` has it."""
    s2w = np.linalg.inv(world2shoulder)
    hand = world2shoulder @ np.linalg.inv(path.motions[-1]) @ s2w @ _hand_frame(end, arm)
    own = hand @ arm.hand2grasp
    (sol,) = solve_many(arm, [Target.from_grasp(own)], adjust=False)
    q, _, _ = _swivel_choices(arm, own, float(end.swivel_deg), settings)
    if len(q):
        sol = solution_at(arm, sol, q[0])
    sol = _with_fingers(sol, arm, end)
    turned = float(np.degrees(rotation_angle(sol.grasp[:3, :3][None],
                                             start.grasp[:3, :3][None])[0]))
    return sol, turned


def _best_swivels(arm: Arm, sols, settings: Settings) -> tuple[list[Solution], list[int]]:
    """Each of ``sols`` with its elbow moved along its swivel family (within
    :data:`_SWIVEL_OFFSETS`) to the nearest posture with the fewest joints near a limit, as a
    person takes a control to turn it with the elbow where the wrist and the forearm have
    room (the steps of :func:`follow` move it so too); and each one's limit severity."""
    natural = joint_limit_severity(np.array([s.q for s in sols]), arm, settings)
    out, severity = [], []
    for sol, worst in zip(sols, natural.tolist(), strict=True):
        own = _hand_frame(sol, arm) @ arm.hand2grasp  # the family is the arm's own grasp's
        q, ranked, _ = (_swivel_choices(arm, own, sol.swivel_deg, settings)
                        if sol.converged and worst > 0 else ((), (), ()))
        if len(q) and ranked[0] < worst:
            sol, worst = solution_at(arm, sol, q[0], sol.hand2grasp), int(ranked[0])
        out.append(sol)
        severity.append(worst)
    return out, severity


def _clear_at(obstacles: Obstacles | None, q_deg: np.ndarray, i: int) -> bool:
    return obstacles is None or obstacles.first_clear(np.asarray(q_deg)[None], i) == 0


#: How many of the hand's grasps of a round control (over its freedom, most natural first)
#: are tried for one with the range for the whole turn: each costs two full-pose solves.
_TURN_GRASPS = 120


def _grasp_for_turn(arm: Arm, path: TaskPath, start: Solution, target: Target,
                    world2shoulder: np.ndarray, settings: Settings, obstacles
                    ) -> tuple[Solution, int] | None:
    """Another way of holding a round control to turn it, for where no wind of the static
    grasp serves well: of the :data:`_TURN_GRASPS` most natural grasps over the hand's whole
    freedom (every side, tilt, roll and curl: ``candidate_postures``), those from which the
    turn's middle and end are within the joint ranges and the start clear of the product,
    the one clearest of the limits' bands, then the most natural; its start taken with the
    elbow where the joints have the most room (:func:`_best_swivels`). Returns it and how
    near a limit its start, middle or end comes (the severity), or None if none serves."""
    cand = candidate_postures(arm, target, start, max_swivel_deg=30.0, step_deg=15.0)
    if len(cand) == 0:
        return None
    _, first = np.unique(cand.frame, return_index=True)
    ks = np.sort(first)[:_TURN_GRASPS]  # each frame's most natural swivel, in cost order
    # Each grasp's hand carried to the turn's middle and end: (k, 2) poses.
    grasp, h2g = cand.grasps(ks)
    steps = path.motions[[len(path) // 2, len(path) - 1]]
    held = grasp @ np.linalg.inv(h2g)  # as _hand_frame has a solution's
    grasps = _grasps(held[:, None], steps[None], world2shoulder, arm.hand2grasp)
    later = solve_many(arm, grasps.reshape(-1, 4, 4), adjust=False)
    later_worst = np.where(later.converged, joint_limit_severity(later.q, arm, settings),
                           2).reshape(-1, 2).max(axis=1)
    worst = np.maximum(later_worst, joint_limit_severity(cand.q_deg[ks], arm, settings))
    fine = worst < 2
    for j in np.flatnonzero(fine):  # the end clear of the product too
        fine[j] = _clear_at(obstacles, later[2 * j + 1].q, len(path) - 1)
    fit = np.flatnonzero(fine)
    fit = fit[np.argsort(worst[fit], kind="stable")]  # clear of the bands first
    pick = None if len(fit) == 0 else (
        0 if obstacles is None else obstacles.first_clear(cand.q_deg[ks[fit]], 0))
    if pick is None:
        return None
    j = fit[pick]
    taken = cand.solution(ks[j], start)
    (roomier,), (start_worst,) = _best_swivels(arm, [taken], settings)
    if roomier is not taken and not _clear_at(obstacles, roomier.q, 0):
        roomier, start_worst = taken, int(worst[j])
    return roomier, max(start_worst, int(later_worst[j]))


def _badness(severity: int, collides: bool) -> tuple:
    """How bad a step is, for choosing between holding on and taking the control afresh:
    a problem (a joint at its limit, the arm in the product) first, then the limits."""
    return (severity == 2 or collides, severity, collides)


def _swivel_choices(arm: Arm, grasp: np.ndarray, swivel_deg: float, settings: Settings,
                    previous: np.ndarray | None = None):
    """The postures holding ``grasp`` on its swivel family within :data:`_SWIVEL_OFFSETS` of
    ``swivel_deg``, inside the ranges and holding it (within :data:`_REACH_TOL_M` and
    :data:`_REACH_TOL_DEG`; and no joint more than :data:`JUMP_DEG` from ``previous``, if
    given), ordered as a person moves the elbow: no joint near a limit first, then the
    nearest swivel. Returns ``(q_deg (k, 7), severity (k,), swivel_deg (k,))``; k is 0 where
    none holds it. One compiled call (``swivel_steps``)."""
    swivels = swivel_deg + _SWIVEL_OFFSETS
    q, severity = swivel_steps(arm, grasp, swivels, previous, JUMP_DEG, _REACH_TOL_M,
                               _REACH_TOL_DEG, _bands(settings))
    ok = np.flatnonzero(severity != NOT_A_CANDIDATE)
    order = ok[np.argsort(severity[ok], kind="stable")]
    return q[order], severity[order], swivels[order]


def _bands(settings: Settings) -> np.ndarray:
    """The limit severity's figures as ``swivel_steps`` takes them: the near and at
    fractions of a joint's range (``settings``), the upper arm's limit behind the body
    (``arm.humerus_back_margin``'s tilt and limit) and its margins at and near it."""
    return np.array([settings.near_limit_fraction, settings.at_limit_fraction,
                     HUMERUS_BACK_TILT, HUMERUS_BACK_LIMIT, BACK_AT_LIMIT, BACK_NEAR_LIMIT])


def _continuous_step(arm: Arm, grasp: np.ndarray, previous: np.ndarray, swivel_deg: float,
                     settings: Settings, obstacles: Obstacles | None, i: int,
                     checks: int = _CLEAR_CHECKS):
    """The posture of the next step (see :func:`follow`): ``(q_deg, limit severity, swivel,
    collides)``, or None if no posture continuous with ``previous`` holds ``grasp``."""
    q, severity, swivels = _swivel_choices(arm, grasp, swivel_deg, settings, previous)
    if len(q) == 0:
        return None
    if obstacles is not None:
        first = obstacles.first_clear(q[:checks], i)
        if first is not None:
            return q[first], int(severity[first]), float(swivels[first]), False
    return q[0], int(severity[0]), float(swivels[0]), obstacles is not None
