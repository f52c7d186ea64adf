"""One hand at one control: what is solved, the posture chosen, its judgement and the search
for a collision-free posture.

The one place that says how a cell is evaluated, for :func:`workbench.core.analysis.analyze`,
the live drag (:mod:`workbench.core.live`) and the stage pictures
(:mod:`workbench.core.stages`) alike. Where the natural posture collides, the elbow swivel
(and, where the grasp leaves it free, the spin of the hand about the grasp axis) is searched
for the collision-free posture nearest the natural one: the obstacle avoidance the paper's
conclusion names as missing.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from workbench.core import grasps
from workbench.core.arm import Arm
from workbench.core.checks import (
    SEVERITIES,
    Finding,
    Settings,
    joint_limit_findings,
    part_names,
    reach_finding,
    rula_finding,
    rula_score,
    upper_arm_finding,
)
from workbench.core.clear_search import MAX_CHECKS, REFINE_QUERIES, ROOMIER_COST, ClearSearch
from workbench.core.collision import Clearance
from workbench.core.fingers import FINGER_MODES, finger_finding
from workbench.core.hand_freedom import FLEX
from workbench.core.posture import (
    Candidates,
    Solution,
    Target,
    candidate_postures,
    solution_at,
    solve_many,
)
from workbench.core.results import CellResult, HandResult, Natural, Resolved, UnsolvedHand
from workbench.core.scene import InteractionPoint, ManikinPlacement
from workbench.core.task_checks import judge_motion
from workbench.core.task_path import moving_sides
from workbench.core.transforms import MIRROR_X

__all__ = [
    "candidates",
    "cell_result",
    "hand_sides",
    "judge",
    "posture_key",
    "solve_one",
    "to_world",
]

def hand_sides(point: InteractionPoint) -> tuple[str, ...]:
    return ("right", "left") if point.hand in ("either", "both") else (point.hand,)


def _grasp_for(point: InteractionPoint, side: str):
    """The primitive and mode a hand holds; for "both" on one primitive, each hand on its half
    (the right hand on the end towards the body's right)."""
    hg = point.grasp(side)
    prim = hg.primitive
    if point.hand == "both" and point.left is None and hasattr(prim, "axis") \
            and hasattr(prim, "length"):
        axis = np.asarray(prim.axis, dtype=float)
        if axis[0] < 0:  # the half towards +x (the body's right, for a manikin facing +y)
            axis = -axis
        shift = 0.25 * prim.length * (1.0 if side == "right" else -1.0)
        prim = dataclasses.replace(prim, centre=np.asarray(prim.centre) + shift * axis,
                                   length=0.5 * prim.length)
    return prim, hg.grasp_mode


def _target(manikin: ManikinPlacement, side: str, constraint: grasps.GraspConstraint) -> Target:
    """The engine's target in the ``side`` shoulder frame: the grasp's nominal frame and the
    hand's freedom about it, or for an exact constraint its axis or rod."""
    w2s = manikin.world2shoulder(side)
    c = constraint.transformed(w2s[:3, :3], w2s[:3, 3])
    if c.freedom is not None:
        return Target(c.position, rotation=c.rotation, freedom=c.freedom)
    return Target(c.position, axis=c.axis, perpendicular_to=c.perpendicular_to)


def to_world(s2w: np.ndarray, p) -> np.ndarray:
    return s2w[:3, :3] @ np.asarray(p, dtype=float) + s2w[:3, 3]


def _hand_rotation(arm: Arm, sol: Solution) -> np.ndarray:
    """The hand frame's rotation of a solution (its own hand: fingers as its grasp chose)."""
    h2g = arm.hand2grasp if sol.hand2grasp is None else sol.hand2grasp
    return sol.grasp[:3, :3] @ h2g[:3, :3].T


# ---------------------------------------------------------------------------------------
def judge(point, manikin, side, arm, sol: Solution, target: Target, world, volumes,
           settings: Settings, max_checks: int | None = None,
           follow_task: bool = True, names=None, tagged=()) -> HandResult:
    """Reach, joint limits, RULA and collisions of one hand's posture. ``max_checks``: the
    collision-free search's budget (``None``: :func:`_resolve`'s own, as ``analyze`` uses;
    a live drag may give less, and a search cut short says so in its reason).
    ``follow_task``: follow the point's task as a motion (as ``analyze`` does); a drag may
    leave it to the analysis that follows it. ``names``: part id -> the name a person gave
    it, for the reasons; ``tagged``: the parts the layout's points are on (the controls a
    pressing finger must keep out of).

    Where the natural posture collides and a collision-free one exists within the arm's and
    the hand's freedom, that one is the hand's posture (judged, reported and drawn: what
    the person would do); the natural one and what it hits stay as ``natural`` and a note."""
    s2w = manikin.shoulder2world(side)
    shoulder = s2w[:3, 3].copy()
    clearance = resolved = natural = None
    pressed: tuple = ()  # where no posture is clear of her own body: how the arm presses on it
    if world is not None:
        clearance = _arm_clearance(world, point, side, arm, s2w, sol, volumes)
        if clearance.collides:
            resolved = _resolve(point, manikin, side, arm, sol, target, world, volumes,
                                settings, max_checks=max_checks, names=names)
            if resolved.found:
                sol, clearance, natural = _taken(arm, s2w, sol, clearance, resolved)
            elif _own_body_in_the_way(world, clearance, resolved) and (
                    alone := _clear_of_the_product(point, manikin, side, arm, sol, target,
                                                   world, volumes, settings, max_checks,
                                                   names)) is not None:
                sol, clearance, resolved, natural, pressed = alone
    elbow, wrist = to_world(s2w, sol.elbow), to_world(s2w, sol.wrist)
    grasp = s2w @ sol.grasp
    mirror = MIRROR_X if side == "left" else np.eye(3)
    midline = abs(float(manikin.world_to_shoulder(side, manikin.position)[0]))
    rula = rula_score(sol.q, mirror @ sol.elbow, mirror @ sol.wrist, arm, midline, settings)
    position_reachable = None
    if not sol.converged and target.kind != "position":
        # The closed form alone answers whether the point is reachable with the wrist free
        # enough (stage 4's slow search is not needed for a yes/no).
        position_reachable = solve_many(arm, [Target(target.position)],
                                        adjust=False).converged[0]
    findings = [reach_finding(sol, arm, settings, bool(position_reachable)
                              if position_reachable is not None else None),
                *joint_limit_findings(sol.q, arm, settings),
                upper_arm_finding(sol.elbow, settings), rula_finding(rula, settings)]
    if clearance is not None:
        findings.append(_collision_finding(clearance, resolved, natural, settings, names,
                                           pressed))
        grip = point.grasp(side)
        if grip.grasp_mode in FINGER_MODES:
            findings.append(finger_finding(
                world, arm, s2w @ sol.grasp, point.held_parts(side), tagged, names,
                grip.grasp_mode, grasps.grasp_size_m(grip.primitive, grip.grasp_mode)))
    motion = None
    if follow_task and point.task is not None and side in moving_sides(point):
        # The motion is judged against the product alone: it follows the control without
        # searching for a clear way, so an elbow it carried into the body would be flagged
        # where a person simply moves it out (docs/results-format.md, task).
        product = None if world is None else world.without(world.own_parts)
        motion, finding = judge_motion(point, manikin, side, arm, sol, target, product,
                                       volumes, settings,
                                       _take_afresh(point, manikin, side, arm, product,
                                                    volumes, settings), names)
        if finding is not None:
            findings.append(finding)
    return HandResult(side, arm, sol, shoulder, elbow, wrist, grasp, rula, clearance, resolved,
                      tuple(findings), natural, motion)


def _arm_clearance(world, point, side, arm: Arm, s2w: np.ndarray, sol: Solution,
                   volumes) -> Clearance:
    """The clearance of ``sol``'s arm (its shoulder frame; ``s2w`` to the product's) in
    ``world``, the parts its hand holds being its contact."""
    return world.arm_clearance(s2w[:3, 3], to_world(s2w, sol.elbow), to_world(s2w, sol.wrist),
                               s2w[:3, :3] @ _hand_rotation(arm, sol), volumes,
                               point.held_parts(side))


def _taken(arm: Arm, s2w: np.ndarray, sol: Solution, clearance: Clearance,
           resolved: Resolved) -> tuple[Solution, Clearance, Natural]:
    """The collision-free posture ``resolved`` found, taken instead of the natural ``sol``:
    its solution and clearance, and the natural one with what it hits (``Natural``)."""
    natural = Natural(sol, to_world(s2w, sol.elbow), to_world(s2w, sol.wrist),
                      s2w @ sol.grasp, clearance)
    return (solution_at(arm, sol, resolved.q_deg, resolved.hand2grasp, resolved.choice),
            resolved.clearance, natural)


def _own_body_in_the_way(world, clearance: Clearance, resolved: Resolved) -> bool:
    """Whether the person's own body stopped a search that found no clear posture: the
    natural posture hits nothing else, or some posture checked hit it first. Where only the
    product stopped every posture checked, a search against the product alone checks the
    same postures in the same order and stops as this one did: it is not run."""
    own = world.own_parts
    return bool(own) and (all(h.part in own for h in clearance.hits)
                          or any(part in own for _, part, _ in resolved.blocked))


def _clear_of_the_product(point, manikin, side, arm: Arm, sol: Solution, target: Target,
                          world, volumes, settings: Settings, max_checks, names):
    """Where no posture keeps the arm clear of both the product and the person's own body
    (her trunk, head and thighs: ``placement.own_body``), the most natural one clear of the
    product alone: the natural posture if it is, else the search's against the product. Her
    own body is the person, not the layout: an arm that presses on it (a big man's upper arm
    on his flank) is not the product's problem, and without a product it is not checked at
    all. Returns ``(solution, clearance to the product, resolved or None, natural or None,
    the arm's hits on her body)``, or None where nothing is clear of the product either."""
    s2w = manikin.shoulder2world(side)
    product = world.without(world.own_parts)
    clearance = _arm_clearance(product, point, side, arm, s2w, sol, volumes)
    resolved = natural = None
    if clearance.collides:
        resolved = _resolve(point, manikin, side, arm, sol, target, product, volumes,
                            settings, max_checks=max_checks, names=names)
        if not resolved.found:
            return None
        sol, clearance, natural = _taken(arm, s2w, sol, clearance, resolved)
    own = world.own_parts
    pressed = tuple(h for h in _arm_clearance(world, point, side, arm, s2w, sol, volumes).hits
                    if h.part in own)
    if any(h.through for h in pressed):
        return None  # through her trunk: no person does that (an arm across her chest)
    return sol, clearance, resolved, natural, pressed


def _take_afresh(point, manikin, side, arm: Arm, world, volumes, settings: Settings):
    """How the hand takes a control afresh (a re-grasp in a task): as a static posture is
    chosen, the collision-free one where the natural one collides (``clear``: whether a
    posture is clear of the product as it then is)."""
    def take(target: Target, clear) -> Solution:
        fresh = solve_one(arm, [target], settings)[1]
        if clear is None or not fresh.converged or clear(fresh.q):
            return fresh
        resolved = _resolve(point, manikin, side, arm, fresh, target, world, volumes, settings)
        return solution_at(arm, fresh, resolved.q_deg, resolved.hand2grasp,
                           resolved.choice) if resolved.found else fresh

    return take


def _collision_finding(c: Clearance, resolved: Resolved | None, natural: Natural | None,
                       settings: Settings, names=None, pressed=()) -> Finding:
    """The arm against the product; parts named as the layout names them (``names``),
    the figures keeping their ids. ``pressed``: where no posture keeps the arm clear of the
    person's own body, how it presses on it (:func:`_clear_of_the_product`): a note."""
    figures = c.to_dict()
    note = ""
    if natural is not None:
        hit = natural.clearance
        deepest = max(hit.hits, key=lambda h: -1 if math.isnan(h.depth_m) else h.depth_m)
        depth = "" if math.isnan(deepest.depth_m) else f" ({deepest.depth_m * 1000:.0f} mm deep)"
        how = resolved.reason.removeprefix("a posture clear of it exists with ")
        note = (f"; the most natural posture would put the {deepest.segment} into "
                f"{part_names(hit.parts_hit, names)}{depth}, avoided with {how}")
        figures["natural_parts_hit"] = list(hit.parts_hit)
    if c.collides:
        deepest = max(c.hits, key=lambda h: -1 if math.isnan(h.depth_m) else h.depth_m)
        parts = part_names(c.parts_hit, names)
        depth = "" if math.isnan(deepest.depth_m) else f" ({deepest.depth_m * 1000:.0f} mm deep)"
        reason = f"the {deepest.segment} hits {parts}{depth}"
        if resolved is not None:
            reason += f"; {resolved.reason}"
        return Finding("collision", "problem", reason, figures)
    clear_mm = c.min_clearance_m * 1000.0
    note = _resting_words(c, settings, names) + note
    if pressed:
        figures["own_body_hits"] = [{"segment": h.segment, "part": h.part,
                                     "depth_mm": round(h.depth_m * 1000.0, 1)}
                                    for h in pressed]
        deepest = max(pressed, key=lambda h: h.depth_m)
        note = (f"; the {deepest.segment} presses on {part_names([deepest.part], names)} "
                f"({deepest.depth_m * 1000:.0f} mm beyond what soft tissue gives, as "
                f"modelled): no posture keeps it clear of the body") + note
    if clear_mm < settings.clearance_warning_mm:
        return Finding("collision", "warning",
                       f"the {c.segment} passes {clear_mm:.0f} mm from "
                       f"{part_names([c.nearest_part], names)}{note}",
                       figures)
    near = (f"{clear_mm:.0f} mm from {part_names([c.nearest_part], names)}" if c.nearest_part
            else f"more than {clear_mm:.0f} mm")
    return Finding("collision", "ok", f"clear of the product ({near}){note}", figures)


def _resting_words(c: Clearance, settings: Settings, names=None) -> str:
    """The parts the arm lies on within the clearance-warning band (no warning: it may
    rest there), for people: "; the forearm may rest on Console desk (4 mm over it)"."""
    near = [r for r in c.resting if r.gap_m * 1000.0 < settings.clearance_warning_mm]
    return "".join(f"; the {r.segment} may rest on {part_names([r.part], names)} "
                   f"({r.gap_m * 1000.0:.0f} mm over it)" for r in near)


def _describe(cand: Candidates, k: int) -> str:
    """How candidate k differs from the natural posture, for people."""
    parts = []
    dsw = float(cand.swivel_change_deg[k])
    if abs(dsw) >= 2.5:
        parts.append(f"the elbow swung {abs(dsw):.0f} deg {'out' if dsw > 0 else 'in'}")
    if cand.flipped[k]:
        parts.append("the grasp taken the other way round")
    turn = float(cand.turn_deg[k])
    if turn >= 2.5 and not cand.flipped[k]:
        parts.append(f"the hand turned {turn:.0f} deg")
    slide = float(cand.slide_mm[k])
    if abs(slide) >= 5.0:
        parts.append(f"the hand {abs(slide):.0f} mm along the handle")
    return " and ".join(parts) or "a slightly different posture"


def _searched(target: Target, reach_deg: float) -> str:
    """What the collision-free search covered, in the target's own terms."""
    freedom = target.hand_freedom
    words = "" if freedom is None else freedom.describe()
    if not words:
        return f"the elbow swivel (up to {reach_deg:.0f} deg)"
    return f"the elbow swivel (up to {reach_deg:.0f} deg) and the hand's freedom ({words})"


def _blocked_words(blocked, names=None) -> str:
    """What stopped a search's postures (``Resolved.blocked``, most often first), three at
    most: "190 put the hand into Panel, 10 the upper arm into the body's abdomen"."""
    words = [f"{n} {'put ' if i == 0 else ''}the {segment} into {part_names([part], names)}"
             for i, (segment, part, n) in enumerate(blocked[:3])]
    return ", ".join(words)


def _resolve(point, manikin, side, arm: Arm, sol: Solution, target: Target, world, volumes,
             settings: Settings, max_checks: int | None = MAX_CHECKS, names=None
             ) -> Resolved:
    """The most natural collision-free posture: over the elbow swivel and the hand's whole
    freedom (either way round, every side, along a handle, across the cone), every in-limit
    candidate ordered by the naturalness cost (``posture.candidate_postures``), checked
    until one is clear of the product.

    At most ``max_checks`` collision queries are made: half on the most natural candidates,
    half spread evenly over the rest (still in order of naturalness), so that a clear region
    far from the natural posture (the hand turned round, the other way round) is found too;
    once the spread finds a clear one, what is left of the budget goes to the candidates not
    yet checked that could be preferred to it, most natural first. Of the clear ones within
    :data:`ROOMIER_COST` of the most natural clear one, the hand takes one with no joint at
    its limit and room around it, if found. A search that ran out says so; one that found
    none says what stopped the postures it checked (parts named by ``names``), so that the
    designer sees the cause (the handle too near the panel for the fingers) and not only
    the natural posture's hit.
    """
    max_checks = MAX_CHECKS if max_checks is None else max_checks  # None: the analysis's
    reach = settings.collision_search_max_deg
    cand = candidate_postures(arm, target, sol, max_swivel_deg=reach,
                              step_deg=settings.collision_search_step_deg)
    natural = ((np.abs(cand.swivel_change_deg) < 1.0) & (cand.turn_deg < 1.0)
               & ~cand.flipped & (np.abs(cand.slide_mm) < 1.0))
    if sol.freedom_theta is not None:  # the same frame with the fingers curled otherwise
        natural &= np.abs(cand.flex - sol.freedom_theta[FLEX]) < math.radians(1.0)
    order = np.flatnonzero(~natural)  # candidate_postures orders them by cost
    search = ClearSearch(cand, world, volumes, point.held_parts(side),
                          manikin.shoulder2world(side), arm, settings)
    search.run(order, max_checks // 2)
    while not search.done and search.queries < max_checks:
        unvisited = order[~search.visited[order]]
        if search.clear:
            # Found (in the spread): the candidates not yet checked that could still be
            # preferred, no costlier than the margin allows, most natural first.
            rest = search.open(unvisited[cand.cost[unvisited]
                                         <= search.cheapest + ROOMIER_COST])
            if len(rest) == 0:
                break
            search.run(rest, max_checks)
            continue
        # The rest spread evenly, in order: the candidates neither checked nor known to hit.
        rest = search.open(unvisited)
        if len(rest) == 0:
            break
        pick = np.linspace(0, len(rest) - 1, min(len(rest), max_checks - search.queries))
        search.run(rest[np.unique(pick.round().astype(int))], max_checks, in_order=False)
    exhausted = not search.done and search.queries >= max_checks
    first = search.best()
    if first is not None:
        cand, k = search.refine(first[0], REFINE_QUERIES)
        elbow, wrist, c = search.clear[k][:3]
        q = cand.q_deg[k]
        moved = float(np.max(np.abs((q - sol.q + 180.0) % 360.0 - 180.0)))
        return Resolved(True, f"a posture clear of it exists with {_describe(cand, k)}", q,
                        elbow, wrist, float(cand.swivel_change_deg[k]),
                        float(cand.turn_deg[k]), moved, c, cand.hand2grasp(k),
                        search.queries, exhausted,
                        choice=cand.choice(k))
    blocked = tuple((segment, part, n) for (segment, part), n in search.blocked.most_common())
    stopped = (f"; of the {search.queries} postures checked, "
               f"{_blocked_words(blocked, names)}" if blocked else "")
    if exhausted:
        what = ("the live drag's search budget; the full analysis searches further"
                if max_checks < MAX_CHECKS else "the search's budget")
        return Resolved(False, f"no collision-free posture among the {search.queries} "
                               f"checked ({what}), the most natural first and then spread "
                               f"over {_searched(target, reach)}{stopped}",
                        checked=search.queries, exhausted=True, blocked=blocked)
    return Resolved(False, "no collision-free posture within the joint limits: "
                           f"{_searched(target, reach)} were searched{stopped}",
                    checked=search.queries, blocked=blocked)


def posture_key(candidate, settings: Settings) -> tuple:
    """How good a solved posture is before the collision check: reached first, then the
    fewest joints at or near their limits, then the RULA score (a lower key is better)."""
    arm, sol, _ = candidate
    limits = joint_limit_findings(sol.q, arm, settings)
    at_limit = sum(1 for f in limits if f.severity == "problem")
    rula = rula_score(sol.q, sol.elbow * [1.0 if arm.side == "right" else -1.0, 1, 1],
                      sol.wrist * [1.0 if arm.side == "right" else -1.0, 1, 1], arm, 0.2,
                      settings)
    return (not sol.converged, round(sol.shortfall_m, 3), at_limit, len(limits),
            rula.arm_wrist_score)


def _better(a: HandResult, b: HandResult) -> tuple[HandResult, str]:
    """For "either": the better hand, and why. A hand that reaches beats one that does not
    (of two that do not, the nearer); then the fewer joints at their limits and collisions;
    then comfort (RULA); then the fewer warnings; then the one nearer the shoulder."""
    def key(h):
        sol = h.solution
        problems = sum(1 for f in h.findings
                       if f.code in ("joint_limit", "collision") and f.severity == "problem")
        warnings = sum(1 for f in h.findings if f.severity == "warning")
        return (not sol.converged, round(float(sol.shortfall_m) * 1000.0), problems,
                h.rula.arm_wrist_score, warnings, float(np.linalg.norm(sol.wrist)))

    ka, kb = key(a), key(b)
    (best, kbest), (other, kother) = ((a, ka), (b, kb)) if ka <= kb else ((b, kb), (a, ka))
    if kbest[0] != kother[0]:
        why = (f"the {best.hand} hand reaches it; the {other.hand} is "
               f"{kother[1]:.0f} mm short")
    elif kbest[1] != kother[1]:
        why = (f"neither reaches it; the {best.hand} hand comes nearer ({kbest[1]:.0f} mm "
               f"short, against {kother[1]:.0f})")
    elif kbest[2] != kother[2]:
        why = (f"the {other.hand} hand has {kother[2]} joint limit or collision problem"
               f"{'s' if kother[2] > 1 else ''} ({_top(other)})")
    elif kbest[3] != kother[3]:
        why = (f"the {best.hand} arm has the lower RULA score "
               f"({kbest[3]} vs {kother[3]})")
    elif kbest[4] != kother[4]:
        why = f"the {best.hand} arm has fewer warnings"
    else:
        why = f"the {best.hand} arm reaches it closer to the shoulder"
    return best, f"either hand: {why}"


def _top(h: HandResult) -> str:
    level = SEVERITIES.index(h.status)
    return next(f.reason for f in h.findings if SEVERITIES.index(f.severity) == level)


def candidates(p: InteractionPoint, m: ManikinPlacement, mi: int, side: str,
                arms: dict) -> tuple[tuple, list[Target]]:
    """The arm key and the targets tried for one hand at one point (a ValueError if the
    grasp does not fit): the one place that says what is solved, for :func:`analyze`, the
    live drag (:mod:`workbench.core.live`) and :func:`stage_postures` alike."""
    prim, mode = _grasp_for(p, side)
    size = grasps.grasp_size_m(prim, mode)
    key = (mi, side, mode, round(size, 6))
    if key not in arms:
        arms[key] = Arm.from_anthropometry(m.anthropometry, side, mode, size)
    # The grasp's freedom (either way round, from any side, along a handle...) is the
    # engine's to choose in: one target.
    constraint = grasps.grasp_constraint(prim, mode,
                                         hand_breadth_m=m.anthropometry.hand_breadth_m,
                                         hand_length_m=m.anthropometry.hand_length_m)
    return key, [_target(m, side, constraint)]


def solve_one(arm: Arm, targets: list[Target], settings: Settings) -> tuple:
    """``(arm, solution, target)`` for one hand exactly as :func:`analyze` chooses it:
    stages 1-3 for every candidate, the best by :func:`posture_key` (the first on a tie),
    and stage 4 only for a kept candidate the closed form did not solve."""
    batch = solve_many(arm, targets, adjust=False)
    best = None
    for i, target in enumerate(targets):
        candidate = (arm, batch[i], target)
        if best is None or posture_key(candidate, settings) < posture_key(best, settings):
            best = candidate
    if not best[1].converged:
        best = (arm, solve_many(arm, [best[2]])[0], best[2])
    return best


def cell_result(p: InteractionPoint, m: ManikinPlacement, hands: list[HandResult], unsolved,
                mi, pi, placement=()):
    """The cell of point ``p`` for manikin ``m`` from its judged hands (``unsolved``: why a
    hand was not evaluated, by ``(mi, pi, side)``): for "either" the better hand and why.
    ``placement``: the manikin's findings every cell of hers carries (her body)."""
    if not hands:
        reason = "; ".join(v for (a, b, _), v in unsolved.items() if a == mi and b == pi)
        stub = UnsolvedHand(reason)
        return CellResult(p.id, m.id, (stub,), (), p.hand, f"not evaluated: {reason}",
                          placement)
    if p.hand == "either" and len(hands) == 2:
        best, why = _better(hands[0], hands[1])
        other = hands[1] if best is hands[0] else hands[0]
        return CellResult(p.id, m.id, (best,), (other,), best.hand, why, placement)
    if p.hand == "both":
        return CellResult(p.id, m.id, tuple(hands), (), "both",
                          "both hands, each on its own grasp", placement)
    return CellResult(p.id, m.id, tuple(hands), (), hands[0].hand, f"the point names the "
                      f"{hands[0].hand} hand", placement)
