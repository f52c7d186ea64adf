"""The hand's freedom at a grasp, and the most natural posture within it (stage 3).

A real hand does not need one exact frame to operate a control: a fingertip presses a button
from anywhere within a cone about its normal and may roll about the finger; a power grip
holds a bar thumb left or thumb right, anywhere along it, from any side; a pinch takes a
knob from any side around its axis. A :class:`Freedom` describes that admissible set about a
target's nominal grasp frame ``N``::

    R(theta) = N_flip Rz(around) Rcone(tilt) Rx(spin),     p(theta) = p + slide * u

``N_flip`` is ``N`` or, where the grasp may be taken either way round, ``N Rz(pi)`` (the
x-axis reversed: a handle held thumb towards either end) or ``N Rx(pi)`` (the z-axis
reversed: a knob approached from either end of its axis, whichever way its axis points);
``Rz(around)`` turns the grasp about the nominal z-axis (a knob's axis for a pinch);
``Rcone`` tilts the x-axis by up to ``cone`` in any direction (the rotation
``exp([0, tilt_y, tilt_z]x)``); ``Rx(spin)`` turns the hand about its grasp x-axis; the grasp
point may slide along ``u`` (a handle's axis) by up to ``slide`` either way; and the fingers
may curl more or less than the grasp mode's modelled posture (``flex``: the grasp frame turned
about the hand's radial axis through the index's knuckle, the pivot, in the hand frame).

The seed paper's stage 3 turns the hand "from the functional position ... to align the grasp
frame", the elbow swivel invoked where the wrist needs it. With freedom that becomes: the
posture in the admissible set, and on its elbow swivel circle, that minimises the paper's
preference as a cost (``docs/posture-engine.md``)::

    J = (swivel - estimate)^2 / s_sw^2 + sum_wrist (q_j - functional_j)^2 / s_j^2
        + sum_all joints B(q_j) + w_tilt (|tilt| / cone)^2 + w_slide (slide / L)^2

with ``B`` a penalty rising from zero over the last ``LIMIT_ZONE`` of a joint's range to
``LIMIT_PENALTY`` at the limit (away from the limits, then the wrist nearest functional).
Every posture evaluated is the exact closed-form posture of ``swivel`` (the grasp frame on the
target, all seven joints from the swivel family): only the free parameters and the swivel
are searched, by damped Gauss-Newton (Levenberg-Marquardt) from the paper's own start (the
functional wrist's grasp frame projected onto the admissible set: the paper's x'' for a
pinch), plus the other way round and the other side, so the chosen posture moves smoothly with
the target and jumps only where two postures are equally natural or a limit ends one: then the
runner-up's cost says so (``alt_cost``).

Right-arm shoulder frame, metres and radians; compiled with numba (the helpers of
``arm_kernels`` and ``swivel``). The admissible set is ``hand_freedom``'s (:class:`Freedom`);
the grasp frames, the cost and the search are ``freedom_search``'s; this module runs the
search for each target (``solve_free_batch``) and over a grid of candidates
(``candidates_batch``).
"""

from __future__ import annotations

import math

import numpy as np

from workbench.core import swivel
from workbench.core.arm_kernels import _CACHE, _grasp_rotation, _inside_either, _wrap, njit

# The ``name as name`` imports are re-exports: what this module held before the admissible
# set (``hand_freedom``) and the search (``freedom_search``) had modules of their own.
from workbench.core.freedom_search import (
    _N_RESIDUALS,
    AMBIGUOUS_COST,
    LIMIT_PENALTY,
    LIMIT_ZONE,
    SCALE_SWIVEL,
    SCALE_WRIST,
    _frame_best,
    _frame_family,
    _grasp_frame,
    _hand_arm,
    _optimise,
    _residuals,
    _start,
    _sweep,
    _target_at,
)
from workbench.core.freedom_search import FLEX_SCALE as FLEX_SCALE
from workbench.core.freedom_search import SLIDE_WEIGHT as SLIDE_WEIGHT
from workbench.core.freedom_search import TILT_WEIGHT as TILT_WEIGHT
from workbench.core.freedom_search import TURN_WEIGHT as TURN_WEIGHT
from workbench.core.hand_freedom import AROUND as AROUND
from workbench.core.hand_freedom import BOUNDED as BOUNDED
from workbench.core.hand_freedom import (
    FIXED,
    FULL_TURN,
    N_PARAMS,
    Freedom,
    FreedomTarget,
    FreedomTargets,
)
from workbench.core.hand_freedom import FLEX as FLEX
from workbench.core.hand_freedom import FLIPS as FLIPS
from workbench.core.hand_freedom import PERIODIC as PERIODIC
from workbench.core.hand_freedom import SLIDE as SLIDE
from workbench.core.hand_freedom import SPIN as SPIN
from workbench.core.hand_freedom import TILT_Y as TILT_Y
from workbench.core.hand_freedom import TILT_Z as TILT_Z
from workbench.core.swivel import _ALL_MASK, _solve_pose, _solve_position

__all__ = [
    "AMBIGUOUS_COST",
    "FULL_TURN",
    "LIMIT_PENALTY",
    "LIMIT_ZONE",
    "SCALE_SWIVEL",
    "SCALE_WRIST",
    "Freedom",
    "FreedomTarget",
    "FreedomTargets",
    "candidates_batch",
    "grasp_frames_batch",
    "solve_free_batch",
]


@njit(cache=_CACHE)
def _distinct(qa, qb):
    """Whether two postures differ by more than 10 deg in some joint."""
    for j in range(7):
        if abs(_wrap(qa[j] - qb[j])) > math.radians(10.0):
            return True
    return False


#: A round control's other sides, searched again from (``_other_sides``): ``SIDES`` round
#: it (every 30 deg), at most ``SIDE_SEARCHES`` of them, none within ``SIDE_NEAR`` of a side
#: a search already ended at. ENGINEERING CHOICES, measured on knobs pinched along lines of
#: 2 mm steps (docs/validation.md): 14 jumps of a joint by more than 10 deg between
#: neighbours before, 2 after.
SIDES = 12
#: The fingers' tilts (``spin``) tried on each side, evenly over their range.
SIDE_TILTS = 5
SIDE_SEARCHES = 6
SIDE_NEAR = math.radians(25.0)


@njit(cache=_CACHE)
def _other_sides(arm, target, theta0, flip, free, n_free, base, theta_out, q_out):
    """The best posture of searches from ``base`` (a posture's freedom parameters) taken
    round a round control (its ``around``) to every other side, each at the most natural of
    the fingers' tilts there, the most natural starts first: (cost, inside, swivel), the
    posture in theta_out and q_out (cost 1e301: none inside the limits).

    The sweeps' grid can miss a basin near the joint limits, where the most natural grasp
    of a knob often lies, and a start on the ridge between two basins falls into either as
    the target moves by a millimetre: the chosen grasp, and the verdict, flickered."""
    slots = target.slots
    n = SIDES - 1
    step = 2.0 * math.pi / SIDES
    starts = np.empty((n, N_PARAMS))
    start_cost = np.full(n, 1e301)
    start_d = np.zeros(n)
    th = np.empty(N_PARAMS)
    for k in range(n):
        th[:] = base
        th[AROUND] = _wrap(base[AROUND] + step * (k + 1))
        c, d = _frame_best(arm, target, th, theta0, flip)
        spin = th[SPIN]
        if slots[SPIN, 0] == BOUNDED:  # another side, another tilt of the fingers
            for j in range(SIDE_TILTS):
                th[SPIN] = slots[SPIN, 1] + (slots[SPIN, 2] - slots[SPIN, 1]) * j / (
                    SIDE_TILTS - 1)
                cj, dj = _frame_best(arm, target, th, theta0, flip)
                if cj < c:
                    c, d, spin = cj, dj, th[SPIN]
        th[SPIN] = spin
        starts[k] = th
        start_cost[k], start_d[k] = c, d
    ended = np.empty(SIDE_SEARCHES + 1)
    ended[0] = base[AROUND]
    n_ended = 1
    best_cost, best_swivel = 1e301, 0.0
    theta = np.empty(N_PARAMS)
    q = np.empty(7)
    for k in np.argsort(start_cost):
        if start_cost[k] > 1e300 or n_ended > SIDE_SEARCHES:
            break
        known = False
        for j in range(n_ended):
            known |= abs(_wrap(starts[k, AROUND] - ended[j])) < SIDE_NEAR
        if known:
            continue
        th[:] = starts[k]
        cost, inside, phi, delta = _optimise(arm, target, th, theta0, start_d[k], flip, free,
                                             n_free, theta, q)
        ended[n_ended] = theta[AROUND]
        n_ended += 1
        if inside and cost < best_cost:
            best_cost, best_swivel = cost, phi + delta
            theta_out[:] = theta
            q_out[:] = q
    return best_cost, best_cost < 1e300, best_swivel


@njit(cache=_CACHE)
def _kept(found, costs, n_found, q, cost):
    """Keep a posture a search ended at (up to ``len(costs)``), for the runner-up's cost:
    the count kept."""
    if n_found < costs.shape[0]:
        found[n_found] = q
        costs[n_found] = cost
        return n_found + 1
    return n_found


@njit(cache=_CACHE)
def _solve_free(arm, g_fore_functional, target, stage_q, stage_sw, theta_out):
    """Stages 1-3 for one target with freedom (a ``FreedomTarget``); returns (feasible,
    flipped, cost, alt_cost)."""
    # The functional wrist's posture at the grasp point (position only): its grasp frame is
    # where the paper's stage 3 starts turning the hand from.
    sq = np.empty((3, 7))
    ss = np.empty(3)
    centre = target.position.copy()
    _solve_position(arm, arm.functional_wrist, g_fore_functional, centre, sq, ss)
    g_f = _grasp_rotation(sq[2], arm.hand2grasp_rotation)
    slots, flip_ok = target.slots, target.flip
    free = np.empty(N_PARAMS, dtype=np.int64)
    n_free = 0
    for s in range(N_PARAMS):
        if slots[s, 0] != FIXED:
            free[n_free] = s
            n_free += 1
    best_cost, alt_cost = 1e301, 1e301
    best_q = np.zeros(7)
    best_theta = np.zeros(N_PARAMS)
    best_flip, best_inside = 0, False
    best_swivel = 0.0
    theta0 = np.empty(N_PARAMS)
    theta = np.empty(N_PARAMS)
    q = np.empty(7)
    found = np.zeros((32, 7))
    costs = np.full(32, 1e301)
    n_found = 0
    # Starts per way round: the paper's (the functional hand's frame projected onto the
    # set) and the best of a coarse sweep of the freedom (the basin of a way of holding far
    # from it: overhand, underhand...); where no search ends inside the limits, or the best
    # ends in a joint's limit zone (the coarse starts all in a poor basin: the upper arm
    # raised 130 deg to pinch a knob at shoulder height), a fine sweep.
    th = np.empty(N_PARAMS)
    pos = np.empty(3)
    for fine in (False, True):
        if fine and best_inside and best_cost < LIMIT_PENALTY:
            break
        for f in range(2 if flip_ok != 0 else 1):
            flip = f * flip_ok
            _start(target, flip, g_f, theta0)
            for from_sweep in (False, True):
                if fine and not from_sweep:
                    continue
                if from_sweep:
                    _, ok0, d0 = _sweep(arm, target, flip, theta0, fine, th)
                    if not ok0:
                        continue
                else:  # the swivel nearest the estimate inside the limits (stages 2-3)
                    th[:] = theta0
                    rot = _grasp_frame(target, th, flip, pos)
                    feasible0, d0 = _solve_pose(_hand_arm(arm, target, th), pos, rot, sq, ss,
                                                False)
                    if not feasible0:
                        d0 = 0.0
                cost, inside, phi, delta = _optimise(arm, target, th, theta0, d0, flip, free,
                                                     n_free, theta, q)
                if not inside:
                    continue
                n_found = _kept(found, costs, n_found, q, cost)
                if cost < best_cost:
                    best_cost = cost
                    best_q[:] = q
                    best_theta[:] = theta
                    best_flip, best_inside = flip, inside
                    best_swivel = phi + delta
    if best_inside and slots[AROUND, 0] == PERIODIC:  # a round control: its other sides
        _start(target, best_flip, g_f, theta0)  # the cost's reference for that way round
        cost, inside, swivel_k = _other_sides(arm, target, theta0, best_flip, free, n_free,
                                              best_theta.copy(), theta, q)
        if inside:
            n_found = _kept(found, costs, n_found, q, cost)
            if cost < best_cost:
                best_cost = cost
                best_q[:] = q
                best_theta[:] = theta
                best_swivel = swivel_k
    for i in range(n_found):
        if costs[i] < alt_cost and costs[i] >= best_cost and _distinct(found[i], best_q):
            alt_cost = costs[i]
    # The stages: 1-2 of the chosen grasp frame as for any full pose, 3 the chosen posture.
    pos = np.empty(3)
    rot = _grasp_frame(target, best_theta, best_flip, pos)
    _solve_pose(_hand_arm(arm, target, best_theta), pos, rot, stage_q, stage_sw, True)
    if best_inside:
        stage_q[2] = best_q
        stage_sw[2] = best_swivel
    theta_out[:] = best_theta
    return best_inside, best_flip, best_cost, alt_cost


@njit(cache=_CACHE)
def solve_free_batch(arm, g_fore_functional, targets, stage_q, stage_sw, feasible, flipped,
                     theta, cost, alt_cost):
    """Targets with freedom (``FreedomTargets``, n of them) of ``arm`` (an ``ArmKernel``;
    ``g_fore_functional``: its grasp point from the elbow in the forearm frame with the
    wrist functional) -> stage_q (3, n, 7), stage_sw (3, n), feasible, flipped (the way
    round chosen: 0 or the target's flip code), theta (n, N_PARAMS), cost and the
    runner-up's cost (n,)."""
    sq = np.empty((3, 7))
    ss = np.empty(3)
    th = np.empty(N_PARAMS)
    for i in range(targets.position.shape[0]):
        ok, fl, c, ac = _solve_free(arm, g_fore_functional, _target_at(targets, i), sq, ss, th)
        feasible[i] = ok
        flipped[i] = fl
        cost[i] = c
        alt_cost[i] = ac
        theta[i] = th
        for k in range(3):
            stage_q[k, i] = sq[k]
            stage_sw[k, i] = ss[k]


@njit(cache=_CACHE)
def grasp_frames_batch(targets, flips, theta, rot_out, pos_out):
    """The grasp frames R(theta), p(theta) of solved targets (``FreedomTargets``; ``flips``:
    the way round each was taken), for errors and reports."""
    pos = np.empty(3)
    for i in range(targets.position.shape[0]):
        rot_out[i] = _grasp_frame(_target_at(targets, i), theta[i], flips[i], pos)
        pos_out[i] = pos


@njit(cache=_CACHE)
def candidates_batch(arm, targets, theta_ref, thetas, flips, deltas, q_out, cost_out,
                     inside_out):
    """Postures over a grid of the freedom (thetas (K, 6), flips (K,): the way round; one
    row of ``targets`` for each, the target they vary) and of swivel offsets from each
    frame's estimate (deltas (D,)): q_out (K, D, 7), their naturalness costs and whether
    each is inside the limits (K, D): the candidates a collision-free search tries, most
    natural first."""
    r = np.empty(_N_RESIDUALS)
    lower, upper = arm.lower, arm.upper
    for k in range(thetas.shape[0]):
        target = _target_at(targets, k)
        ok, _, family = _frame_family(arm, target, thetas[k], flips[k])
        for d in range(deltas.shape[0]):
            q = q_out[k, d]
            swivel._angles_at(family, deltas[d], q)
            inside = ok and _inside_either(q, lower, upper, _ALL_MASK)
            inside_out[k, d] = inside
            cost_out[k, d] = _residuals(arm, target, q, deltas[d], thetas[k], theta_ref,
                                        r) if ok else 1e301
