"""A pinched knob's hand rolling on its pinch as the knob turns (``core.motion.follow``):
the pads stay where they are on the knob and the hand turns about the line between them (a
pinch of two point contacts with friction holds no torque about it), within the tilt about
that line the grasp's freedom allows (``grasps.GRASP_FREEDOM``'s spin). Radians; the grasp
frame's x-axis is the pinch line.
"""

from __future__ import annotations

import math

import numpy as np

from workbench.core.hand_freedom import SPIN
from workbench.core.posture import Solution, Target
from workbench.core.transforms import rotation_about

__all__ = ["ROLL_STEPS_DEG", "pinch_spin", "roll_room", "rolled_hand"]

#: How far a pinched knob's hand may roll on its pinch from one step to the next, as tried
#: (deg): the pads stay on the knob, the hand turns about the line between them (a
#: two-finger pinch holds no torque about that line), within the grasp's freedom to tilt
#: about it (``grasps.GRASP_FREEDOM``'s spin). An ENGINEERING CHOICE: the smallest roll
#: that serves, in 10 deg steps up to the step limit of the joints.
ROLL_STEPS_DEG = (10.0, -10.0, 20.0, -20.0)


def pinch_spin(target: Target | None) -> float | None:
    """How far (rad) the grasp's freedom lets the hand turn about its grasp x-axis either
    way, where that is a pinch line it may roll about: a bounded ``spin`` (a pinched
    knob's); None for a free spin (a handle's, about its own axis, the turn's) or none."""
    spin = None if target is None or target.freedom is None else target.freedom.spin
    if spin is None or spin[1] - spin[0] >= 2.0 * math.pi - 1e-9:
        return None
    return max(abs(spin[0]), abs(spin[1]))


def roll_room(sol: Solution, spin: float | None, before: Solution
              ) -> tuple[float, float] | None:
    """How far (rad) the hand holding ``sol`` may roll on its pinch, ``(low, high)``: what
    the pinch's ``spin`` freedom (:func:`pinch_spin`) leaves either side of the posture's
    own turn about the pinch line (a roll adds to it: the freedom's ``Rx(spin)`` is the
    grasp frame's last turn). A grasp wound round the knob (``sol`` solved exactly, with no
    freedom's parameters) keeps the turn about the pinch line of the grasp it was wound
    from, ``before``. None where there is no such freedom."""
    theta = sol.freedom_theta if sol.freedom_theta is not None else before.freedom_theta
    if spin is None or theta is None:
        return None
    own = float(theta[SPIN])
    return (-spin - own, spin - own)


def rolled_hand(held: np.ndarray, hand2grasp: np.ndarray, roll: float) -> np.ndarray:
    """The hand frame ``held`` (4x4) rolled by ``roll`` (rad) about its grasp x-axis through
    the grasp point (``hand2grasp``: the hand's grasp, its fingers as they hold)."""
    turn = np.eye(4)
    turn[:3, :3] = rotation_about(np.array([1.0, 0.0, 0.0]), roll)
    return held @ hand2grasp @ turn @ np.linalg.inv(hand2grasp)
