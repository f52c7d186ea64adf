"""The search for a collision-free posture's candidates (``cell._resolve``): collision
queries over the candidates of ``candidates.candidate_postures``, most natural first, within a
budget, and the chosen one refined between the grid's points (:meth:`ClearSearch.refine`).
Product frame for the queries, the arm's shoulder frame for the postures; degrees as the
candidates hold them.
"""

from __future__ import annotations

import math
from collections import Counter

import numpy as np

from workbench.core._posture_frames import arm_frames
from workbench.core.arm import Arm
from workbench.core.candidates import Candidates
from workbench.core.checks import Settings, joint_limit_findings
from workbench.core.hand_freedom import AROUND, BOUNDED, FLEX, PERIODIC, SLIDE, SPIN

__all__ = ["MAX_CHECKS", "REFINE_QUERIES", "ROOMIER_COST", "ClearSearch"]

#: How many collision queries the search for a clear posture makes per hand in an analysis
#: (candidates whose palm is already known to hit cost none).
MAX_CHECKS = 200
#: How much less natural (naturalness cost, ``workbench.core.freedom``) a clear posture may
#: be than the most natural clear one, to keep every joint off its limit and the arm out of
#: the clearance-warning band: a person keeps a little room where that costs little (an
#: ENGINEERING CHOICE: 1 = 15 deg of elbow swivel, or 45 deg of forearm rotation).
ROOMIER_COST = 1.0
#: How many collision queries the clear posture's refinement between the grid's points may
#: make (:meth:`ClearSearch.refine`): four halvings of a pattern search over up to five
#: parameters (an ENGINEERING CHOICE: a few dozen queries, a few ms).
REFINE_QUERIES = 24
#: The elbow's swivel, as a parameter of the refinement (the hand's are ``freedom``'s slots).
_SWIVEL_SLOT = -1


class ClearSearch:
    """Collision queries over candidate postures, most natural first: the palm depends on
    the grasp frame alone, so a frame whose palm is inside a part is skipped at no cost for
    every swivel; only queries count against the budget."""

    def __init__(self, cand: Candidates, world, volumes, part: str, s2w: np.ndarray,
                 arm: Arm, settings: Settings):
        self.cand, self.world, self.volumes, self.part = cand, world, volumes, part
        self.s2w, self.arm, self.settings = s2w, arm, settings
        self.body = world.only(world.own_parts) if world.own_parts else None
        self.queries = 0
        #: The grasp frames whose palm is known to hit (by frame number).
        self.palm_hits = np.zeros(int(cand.frame.max()) + 1 if len(cand) else 0, dtype=bool)
        #: The clear candidates found: k -> (elbow, wrist, clearance, grade), the grade
        #: (a joint at its limit, inside the clearance-warning band); ``cheapest``: the cost
        #: of the most natural clear one.
        self.clear: dict[int, tuple] = {}
        self.cheapest = math.inf
        self.done = False  # a clear posture with room at the joints and around
        self.visited = np.zeros(len(cand), dtype=bool)  # queried, or skipped for its palm
        #: What stopped the postures queried: (segment, part id) -> how many.
        self.blocked: Counter[tuple[str, str]] = Counter()

    def open(self, ks: np.ndarray) -> np.ndarray:
        """The candidates among ``ks`` whose palm is not known to hit."""
        return ks[~self.palm_hits[self.cand.frame[ks]]]

    def palm_skipped(self, ks: np.ndarray) -> np.ndarray:
        """The candidates among ``ks`` whose palm is known to hit."""
        return ks[self.palm_hits[self.cand.frame[ks]]]

    def best(self):
        """The preferred clear candidate, ``(k, elbow, wrist, clearance)``, or None: within
        the margin of the most natural clear one, the best grade, then the most natural."""
        near = [k for k in self.clear if self.cand.cost[k] <= self.cheapest + ROOMIER_COST]
        if not near:
            return None
        k = min(near, key=lambda k: (self.clear[k][3], self.cand.cost[k]))
        return (k, *self.clear[k][:3])

    def run(self, ks: np.ndarray, budget: int, in_order: bool = True,
            batch: int = 32) -> None:
        """Check ``ks`` until ``budget`` queries are spent, or, past the margin of the most
        natural clear one, no better one can follow. ``in_order``: ``ks`` are every
        candidate not yet visited up to where the run stops, in order of cost, so that a
        clear one with room is the answer (the search is done)."""
        cand = self.cand
        i = 0
        while i < len(ks) and self.queries < budget and not self.done:
            self.visited[self.palm_skipped(ks[i:i + batch])] = True
            chunk = self.open(ks[i:i + batch])
            i += batch
            if len(chunk) == 0:
                continue
            elbows, wrists, hands = arm_frames(self.arm, np.radians(cand.q_deg[chunk]))
            rot, at = self.s2w[:3, :3], self.s2w[:3, 3]
            elbows, wrists = elbows @ rot.T + at, wrists @ rot.T + at
            hands = rot @ hands[:, :3, :3]
            for j, k in enumerate(chunk.tolist()):
                if self.queries >= budget:
                    return
                if cand.cost[k] > self.cheapest + ROOMIER_COST:
                    return  # past the margin: no better one further along ``ks``
                frame = int(cand.frame[k])
                self.visited[k] = True
                if self.palm_hits[frame]:  # found within this chunk
                    continue
                c, palm = self._query(elbows[j], wrists[j], hands[j])
                if palm:
                    self.palm_hits[frame] = True
                if c is None:
                    continue
                self.cheapest = min(self.cheapest, float(cand.cost[k]))
                grade = self._grade(cand.q_deg[k], c)
                self.clear[k] = (elbows[j], wrists[j], c, grade)
                if in_order and not any(grade):  # with room at the joints and around
                    self.done = True
                    return

    def _query(self, elbow, wrist, hand_rot, far_m: float = 0.1):
        """One collision query (product frame): the posture's clearance (measured up to
        ``far_m``), or None where it hits (counted in ``blocked``); and whether it was the
        palm that hit."""
        self.queries += 1
        at = self.s2w[:3, 3]
        palm = self.world.hand_hit(wrist, hand_rot, self.volumes, self.part)
        if palm is not None:
            self.blocked["hand", palm] += 1
            return None, True
        hit = self.world.arm_hit(at, elbow, wrist, hand_rot, self.volumes, self.part,
                                 palm=False)  # the palm is clear: just tested
        if hit is not None:
            self.blocked[hit] += 1
            return None, False
        c = self.world.arm_clearance(at, elbow, wrist, hand_rot, self.volumes, self.part,
                                     far_m=far_m)
        if c.collides:
            self.blocked[c.hits[0].segment, c.hits[0].part] += 1
            return None, False
        return c, False

    def _body_room(self, elbow, wrist, far_m: float) -> float:
        """How far the upper arm and the forearm keep from the person's own body (m, the
        obstacle it is: her trunk, head and thighs shrunk by the soft tissue's give;
        ``far_m`` where further), ``far_m`` where she is not in the world."""
        if self.body is None:
            return far_m
        v = self.volumes
        return self.body.capsules_clearance(
            (("upper arm", self.s2w[:3, 3], elbow, v.upper_arm_radius),
             ("forearm", elbow, wrist, v.forearm_radius)), far_m=far_m).min_clearance_m

    def _grade(self, q_deg, c) -> tuple[bool, bool, bool]:
        """(a joint at its limit, the arm inside the clearance-warning band, a joint near its
        limit): all False is a posture with room."""
        severities = {f.severity for f in joint_limit_findings(q_deg, self.arm, self.settings)}
        return ("problem" in severities,
                c.min_clearance_m * 1000.0 < self.settings.clearance_warning_mm,
                "warning" in severities)

    def refine(self, k: int, budget: int) -> tuple[Candidates, int]:
        """The clear candidate ``k`` moved between the grid's points towards the natural
        posture: a pattern search over the hand's free turns, its fingers' curl, its slide
        and the elbow's swivel, from half the grid's spacing down to a sixteenth of it,
        taking each step that costs less and stays clear, outside the clearance-warning band
        and off the joint limits as ``k`` is (at most ``budget`` queries; a ``k`` inside the
        band is left as it is). The grid alone puts the posture on its nearest point, so a
        control moved a few millimetres could take the hand 30 deg round at once; the
        posture that keeps clear at least cost moves with the control. Returns the
        candidates (one more, where it moved) and the refined one's index."""
        cand, grid = self.cand, self.cand.grid
        if grid is None or self.clear[k][3][1]:
            return cand, k  # a pick inside the clearance band is not moved nearer the parts
        steps = _refine_steps(grid.slots, self.settings.collision_search_step_deg)
        theta, delta = cand.theta[k].copy(), float(cand.delta[k])
        flip, cost, grade = int(cand.flip[k]), float(cand.cost[k]), self.clear[k][3]
        rot, at = self.s2w[:3, :3], self.s2w[:3, 3]
        # The person's own body is soft (touching it is no collision): the refinement keeps
        # the arm as far from it as the clearance band, or as the pick does where nearer.
        band = self.settings.clearance_warning_mm / 1000.0
        body_room = self._body_room(*self.clear[k][:2], far_m=band)
        best, spent = None, 0
        for _ in range(4):
            improved = True
            while improved and spent < budget:
                improved = False
                for slot, size in steps:
                    for sign in (1.0, -1.0):
                        trial_theta, trial_delta = _stepped(theta, delta, grid.slots, slot,
                                                            sign * size)
                        q, c_trial, inside = cand.posture_at(trial_theta, flip, trial_delta)
                        if not inside or c_trial >= cost - 1e-9 or spent >= budget:
                            continue
                        spent += 1
                        elbow, wrist, hand = arm_frames(self.arm, np.radians(q[None]))
                        elbow, wrist = elbow[0] @ rot.T + at, wrist[0] @ rot.T + at
                        hand_rot = rot @ hand[0, :3, :3]
                        c, _ = self._query(elbow, wrist, hand_rot, far_m=band)
                        now = None if c is None else self._grade(q, c)
                        if now is None or now > grade or \
                                self._body_room(elbow, wrist, far_m=band) < body_room:
                            continue
                        theta, delta, cost = trial_theta, trial_delta, c_trial
                        best = (q, elbow, wrist, hand_rot, now)
                        improved = True
                        break
                    if improved:
                        break
            steps = [(slot, size / 2.0) for slot, size in steps]
        if best is None:
            return cand, k
        q, elbow, wrist, hand_rot, now = best
        # Its clearance measured in full (the steps' only up to the band), as the grid's are.
        c = self.world.arm_clearance(at, elbow, wrist, hand_rot, self.volumes, self.part)
        moved = cand.with_posture(theta, flip, delta, q, cost)
        self.cand = moved
        self.clear[len(moved) - 1] = (elbow, wrist, c, now)
        return moved, len(moved) - 1


def _refine_steps(slots: np.ndarray, swivel_step_deg: float) -> list[tuple[int, float]]:
    """The pattern search's first steps (:meth:`ClearSearch.refine`): half the grid's
    spacing in each free slot of the hand's freedom (its turns, the fingers' curl, the
    slide; not the cone's tilts, which the grid holds at the chosen and the centre) and in
    the elbow's swivel (``_SWIVEL_SLOT``)."""
    spacing = {AROUND: 12, SPIN: 4, SLIDE: 2, FLEX: 2}  # candidate_postures' grid
    steps = []
    for slot, divisions in spacing.items():
        kind, lo, hi = slots[slot]
        if kind == PERIODIC:
            steps.append((slot, math.pi / divisions))
        elif kind == BOUNDED and hi > lo:
            steps.append((slot, 0.5 * (hi - lo) / divisions))
    return [*steps, (_SWIVEL_SLOT, 0.5 * math.radians(swivel_step_deg))]


def _stepped(theta: np.ndarray, delta: float, slots: np.ndarray, slot: int, by: float):
    """``theta`` and ``delta`` with one slot moved ``by`` (rad or m): a turn wrapped, a
    bounded slot held within its range."""
    if slot == _SWIVEL_SLOT:
        return theta, delta + by
    out = theta.copy()
    kind, lo, hi = slots[slot]
    out[slot] = ((out[slot] + by + math.pi) % (2.0 * math.pi) - math.pi if kind == PERIODIC
                 else min(max(out[slot] + by, lo), hi))
    return out, delta
