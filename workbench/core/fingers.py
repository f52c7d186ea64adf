"""The pressing finger against the product: a key grid's neighbour, a recess's rim.

The arm's collision volumes end at the knuckles (:mod:`workbench.core.collision`): the
fingers wrap a handle or a knob and are not checked. A finger that presses a button sticks
out of the hand, though, and on a key grid it is what fouls the next key while the palm
stays 50-70 mm above it. Here the index finger of a fingertip push is three capsules, its
phalanges as the grasp model has them (:mod:`workbench.core.grasps`: Buchholz's lengths,
Sancho-Bru's thicknesses, the push posture), checked against the other controls: the parts
other points are tagged on, and any part of a control's size (a key cap, a knob: at most
:data:`CONTROL_SIZE_M` across). A finger inside one is a warning (a press may catch it),
with the depth. The panel or desk a button sits on is not one: a pad that rests on the
surface around a short button is how such a button is pressed.

The finger is held by the grasp, so it is fixed in the grasp frame: when the posture curls
the fingers (the hand's freedom, turning the grasp about the index knuckle), the finger
turns with it about the knuckle.

Pure: numpy and the engine's collision world.
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np

from workbench.core import grasps
from workbench.core.checks import Finding
from workbench.core.hand_freedom import FLEX

__all__ = [
    "CONTROL_SIZE_M",
    "FINGER_TOLERANCE_M",
    "finger_finding",
    "other_controls",
    "pressing_finger",
]

#: A finger inside another part by no more than this is touching it, not fouling it (the
#: finger's capsules are sized to a millimetre or so, and a pad gives): an ENGINEERING
#: ESTIMATE (docs/sources.md, Analysis thresholds).
FINGER_TOLERANCE_M = 0.001
#: A part no larger than this across is a control (a key cap, a knob, a toggle) whether
#: or not a point is tagged on it: an ENGINEERING ESTIMATE (docs/sources.md).
CONTROL_SIZE_M = 0.06
_PHALANGES = ("index finger's base", "index finger's middle", "index fingertip")


def pressing_finger(hand_length_m: float, hand_breadth_m: float,
                    flex_rad: float = 0.0) -> list[tuple[str, np.ndarray, np.ndarray, float]]:
    """The pressing index finger as capsules ``(name, p0, p1, radius)`` in the hand frame
    (metres), its fingers curled ``flex_rad`` beyond the push posture.

    The chain is the grasp model's (MCP, PIP, DIP at :data:`grasps.PUSH_FLEXION_DEG`); the
    fingertip's capsule ends at the pulp's centre, so its surface meets the button where the
    push's grasp frame is (:func:`grasps.hand2grasp`, ``fingertip_push``).
    """
    hl, hb = hand_length_m, hand_breadth_m
    mcp = np.array([grasps.INDEX_MCP_HB * hb, 0.0, grasps.INDEX_MCP_HL * hl])
    lengths = np.asarray(grasps.INDEX_PHALANGES_HL) * hl
    joints, _ = grasps._chain(mcp, lengths, grasps.PUSH_FLEXION_DEG)
    _, pulp, rho, _ = grasps._index_pulp(hl, hb, grasps.PUSH_FLEXION_DEG)
    ends = [joints[0], joints[1], joints[2], pulp]
    radii = (0.5 * grasps.MIDDLE_PROXIMAL_THICKNESS_HB * hb,
             0.5 * grasps.INDEX_MIDDLE_THICKNESS_HB * hb, rho)
    c, s = math.cos(flex_rad), math.sin(flex_rad)
    curl = np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])  # about x, at the knuckle
    ends = [curl @ (p - mcp) + mcp for p in ends]
    return [(name, ends[i], ends[i + 1], float(r))
            for i, (name, r) in enumerate(zip(_PHALANGES, radii, strict=True))]


def _in_world(capsules, wrist, hand_rotation):
    return [(name, hand_rotation @ p0 + wrist, hand_rotation @ p1 + wrist, r)
            for name, p0, p1, r in capsules]


def other_controls(world, tagged, held) -> set[str]:
    """The parts a pressing finger must keep out of: those points are tagged on
    (``tagged``) and those of a control's size, but the ones the hand holds (``held``)."""
    small = {pid for pid in world.part_ids
             if float(np.max(np.subtract(*world.part_box(pid)[::-1]))) <= CONTROL_SIZE_M}
    return (small | (set(tagged) & set(world.part_ids))) - set(held)


def finger_finding(world, arm, sol, wrist, hand_rotation, held: tuple[str, ...],
                   tagged=(), names: Mapping[str, str] | None = None) -> Finding:
    """The pressing finger of a push posture against the other controls
    (:func:`other_controls`; ``tagged``: the parts points are tagged on).

    ``wrist`` and ``hand_rotation``: the posture's hand frame in the product frame;
    ``sol``: its solution (for how far its fingers curl).
    """
    flex = 0.0 if sol.freedom_theta is None else float(sol.freedom_theta[FLEX])
    capsules = _in_world(pressing_finger(arm.hand_length_m, arm.hand_breadth_m, flex),
                         np.asarray(wrist, dtype=float), np.asarray(hand_rotation, dtype=float))
    keep_out = other_controls(world, tagged, held)
    c = world.capsules_clearance(capsules, exclude=set(world.part_ids) - keep_out)
    names = names or {}
    deep = [h for h in c.hits if h.depth_m > FINGER_TOLERANCE_M]
    if deep:
        worst = max(deep, key=lambda h: h.depth_m)
        parts = ", ".join(dict.fromkeys(names.get(h.part, h.part) for h in deep))
        return Finding("finger", "warning",
                       f"the {worst.segment} goes {worst.depth_m * 1000:.0f} mm into {parts} "
                       "beside the control: a press may catch it", c.to_dict())
    return Finding("finger", "ok", "the pressing finger is clear of the other controls",
                   c.to_dict())
