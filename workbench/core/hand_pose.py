"""What draws one hand's posture: where its arm is and how its hand holds the control, in
metres and radians (the product frame).

A view draws a posture from a :class:`HandPose`, whichever way it came: from the engine's
typed result (:meth:`HandPose.of_result`: a live drag, never rounded) or from a hand of the
results file (:meth:`HandPose.of_dict`: an analysis read back, one step of a task's motion,
one stage of the seed paper's algorithm; millimetres and degrees, rounded, as
``docs/results-format.md`` has them).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from workbench.core.arm import JOINT_NAMES
from workbench.core.results import HandResult, step_hands

__all__ = ["HandPose", "cell_poses", "step_poses"]


@dataclass(frozen=True)
class HandPose:
    """One arm's posture as it is drawn."""

    hand: str  # "right" or "left"
    shoulder: np.ndarray  # (3,) m
    elbow: np.ndarray  # (3,) m
    wrist: np.ndarray  # (3,) m
    grasp: np.ndarray  # (3,) m: the grasp point
    #: (3, 3): the grasp frame's axes as held (the fingers are drawn from them); None where
    #: the results do not say.
    grasp_axes: np.ndarray | None = None
    #: (7,) joint angles (rad, ``arm.JOINT_NAMES``' order), which orient the hand; None where
    #: the results do not have them all.
    q_rad: np.ndarray | None = None
    shortfall_m: float = 0.0  # how far the grasp falls short of the control
    parts_hit: tuple[str, ...] = ()  # the parts the arm goes into (drawn see-through)
    segments_hit: tuple[str, ...] = ()  # "upper arm", "forearm", "hand": drawn red

    @classmethod
    def of_result(cls, hand: HandResult) -> HandPose:
        """The posture a hand's result reports (the collision-free one where the natural
        one collides), exactly as the engine gave it."""
        clearance = hand.clearance
        return cls(hand.hand, hand.shoulder, hand.elbow, hand.wrist, hand.grasp[:3, 3],
                   hand.grasp[:3, :3], np.radians(hand.solution.q),
                   float(hand.solution.shortfall_m),
                   () if clearance is None else clearance.parts_hit,
                   () if clearance is None else tuple(dict.fromkeys(
                       h.segment for h in clearance.hits)))

    @classmethod
    def of_dict(cls, hand: dict) -> HandPose:
        """A hand of the results file (``shoulder_mm``, ``elbow_mm``, ``wrist_mm``,
        ``grasp_mm``; ``q_deg``, ``grasp_axes``, ``shortfall_mm`` and ``clearance`` where it
        has them).

        Raises
        ------
        KeyError
            If a position is missing (a hand that was not solved has none).
        ValueError
            If a position is not three numbers.
        """
        def metres(key: str) -> np.ndarray:
            p = np.asarray(hand[key], dtype=float) / 1000.0
            if p.shape != (3,):
                raise ValueError(f"{key}: expected 3 numbers, got {hand[key]!r}")
            return p

        q = hand.get("q_deg")
        q_rad = (np.radians([float(q[n]) for n in JOINT_NAMES])
                 if isinstance(q, dict) and all(n in q for n in JOINT_NAMES) else None)
        axes = hand.get("grasp_axes")
        clearance = hand.get("clearance") or {}
        hits = [h for h in clearance.get("hits") or () if isinstance(h, dict)]
        return cls(hand["hand"], metres("shoulder_mm"), metres("elbow_mm"),
                   metres("wrist_mm"), metres("grasp_mm"),
                   None if axes is None else np.asarray(axes, dtype=float), q_rad,
                   float(hand.get("shortfall_mm") or 0.0) / 1000.0,
                   tuple(clearance.get("parts_hit") or ()),
                   tuple(dict.fromkeys(str(h.get("segment")) for h in hits)))


def cell_poses(cell: dict, side: str | None = None) -> list[HandPose]:
    """The postures of a results file's cell: each hand that has one (a hand not solved
    has none), or only ``side``'s."""
    return [HandPose.of_dict(h) for h in cell.get("hands", [])
            if "elbow_mm" in h and (side is None or h.get("hand") == side)]


def step_poses(cell: dict) -> list[list[HandPose]]:
    """The postures to draw at each step of a results file's cell's motion
    (``core.results.step_hands``).

    Raises
    ------
    MotionError
        If no hand of the cell follows a task.
    """
    return [[HandPose.of_dict(h) for h in hands] for hands in step_hands(cell)]
