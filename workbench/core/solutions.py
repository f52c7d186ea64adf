"""What the posture engine answers: the natural posture for one target (:class:`Solution`,
with the posture each of the paper's four stages arrived at, :class:`StagePosture`) and many
of them as arrays (:class:`SolutionBatch`, from ``solve_many``; indexing gives a
``Solution``). Joint angles in degrees, positions in the arm's shoulder frame, metres.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from workbench.core import freedom as _freedom
from workbench.core.arm import JOINT_NAMES

__all__ = ["AT_LIMIT_TOL_RAD", "STAGE_NAMES", "Solution", "SolutionBatch", "StagePosture",
           "grasp_choice_of"]

STAGE_NAMES = (
    "sensorimotor estimate",
    "humeral rotation check",
    "wrist alignment",
    "final adjustment",
)

#: A joint within this of a limit is reported as at its limit.
AT_LIMIT_TOL_RAD = np.radians(0.05)


@dataclass(frozen=True)
class StagePosture:
    """The posture one stage of the algorithm arrived at, for inspection (degrees, metres)."""

    name: str
    q: np.ndarray
    elbow: np.ndarray
    wrist: np.ndarray
    grasp_position: np.ndarray
    swivel_deg: float
    note: str = ""


@dataclass(frozen=True)
class Solution:
    """The natural posture for one target.

    ``q`` holds the 7 joint angles in **degrees** (``JOINT_NAMES`` order); positions are in
    the arm's shoulder frame, metres. An unreachable target is a result: ``converged`` is
    False, ``shortfall_m`` says how far the best posture within the limits stays from the
    target and ``joints_at_limit`` which joints stop it.

    Where the target leaves the hand free (an axis, a rod, a grasp with freedom),
    ``grasp_choice`` says what the engine chose (``around_deg``, ``tilt_deg``, ``spin_deg``,
    ``slide_mm``, ``flipped``), ``cost`` is the naturalness cost of the chosen posture
    (``workbench.core.freedom``) and ``alternative_cost`` that of the most natural distinct
    posture after it (inf when none); ``note`` says when the two are so close that a small
    move of the target may switch between them.
    """

    q: np.ndarray
    converged: bool
    position_error_m: float
    orientation_error_deg: float
    elbow: np.ndarray
    wrist: np.ndarray
    grasp: np.ndarray
    swivel_deg: float
    joints_at_limit: tuple[str, ...]
    shortfall_m: float
    stages: tuple[StagePosture, ...] = field(default=())
    iterations: int = 0
    message: str = ""
    cost: float = float("nan")
    alternative_cost: float = float("nan")
    grasp_choice: dict = field(default_factory=dict)
    note: str = ""
    freedom_theta: np.ndarray | None = None  # the engine's own (right-arm frame) parameters
    flip_code: int = 0
    hand2grasp: np.ndarray | None = None  # the hand's own, fingers as the freedom chose

    @property
    def q_rad(self) -> np.ndarray:
        return np.radians(self.q)

    @property
    def q_deg(self) -> np.ndarray:
        return self.q

    def stage(self, name: str) -> StagePosture:
        for s in self.stages:
            if s.name == name:
                return s
        raise KeyError(f"no stage {name!r}; stages are {[s.name for s in self.stages]}")


def grasp_choice_of(theta: np.ndarray, flip: int, side: str) -> dict:
    """What the hand's freedom chose, for people (degrees, millimetres): ``theta`` the
    engine's parameters (right-arm frame, ``freedom``'s slots), ``flip`` its flip code."""
    th = np.asarray(theta, dtype=float)
    if side == "left":  # the target's own sense of rotation (M R D reverses it)
        th = th * [-1.0, 1.0, -1.0, -1.0, 1.0, 1.0]
    return {"around_deg": round(float(np.degrees(th[_freedom.AROUND])), 2),
            "tilt_deg": round(float(np.degrees(np.hypot(th[_freedom.TILT_Y],
                                                        th[_freedom.TILT_Z]))), 2),
            "spin_deg": round(float(np.degrees(th[_freedom.SPIN])), 2),
            "slide_mm": round(float(th[_freedom.SLIDE]) * 1000.0, 1),
            "finger_curl_deg": round(float(np.degrees(th[_freedom.FLEX])), 2),
            "flipped": bool(flip != 0)}


@dataclass(frozen=True)
class SolutionBatch(Sequence):
    """Many solutions as arrays (``solve_many``); indexing gives a :class:`Solution`."""

    q: np.ndarray  # (n, 7) degrees
    converged: np.ndarray  # (n,) bool
    position_error_m: np.ndarray
    orientation_error_deg: np.ndarray
    elbow: np.ndarray  # (n, 3)
    wrist: np.ndarray  # (n, 3)
    grasp: np.ndarray  # (n, 4, 4)
    swivel_deg: np.ndarray
    at_limit: np.ndarray  # (n, 7) bool
    shortfall_m: np.ndarray
    stage_q: np.ndarray  # (4, n, 7) degrees
    stage_elbow: np.ndarray  # (4, n, 3)
    stage_wrist: np.ndarray  # (4, n, 3)
    stage_grasp_position: np.ndarray  # (4, n, 3)
    stage_swivel_deg: np.ndarray  # (4, n)
    iterations: np.ndarray
    messages: tuple[str, ...]
    cost: np.ndarray = None  # (n,) NaN where the target leaves nothing free
    alternative_cost: np.ndarray = None
    flipped: np.ndarray = None  # (n,) int: 0, or the flip code of the reversed grasp
    freedom_theta: np.ndarray = None  # (n, 5): around, tilt y, tilt z, spin (rad), slide
    #                                   (m), in the right-arm frame the engine works in
    side: str = "right"
    hand2grasp: np.ndarray = None  # (n, 4, 4): each posture's hand (fingers as chosen)

    @property
    def q_deg(self) -> np.ndarray:
        return self.q

    def grasp_choice(self, i: int) -> dict:
        """What the hand's freedom chose for target i (empty where it had none)."""
        th = self.freedom_theta[i] if self.freedom_theta is not None else None
        if th is None or np.isnan(th[0]):
            return {}
        return grasp_choice_of(th, int(self.flipped[i]), self.side)

    def note(self, i: int) -> str:
        """Where two distinct postures are about as natural (``freedom.AMBIGUOUS_COST``):
        a small move of the target may switch between them."""
        if self.cost is None or not np.isfinite(self.cost[i]) \
                or not np.isfinite(self.alternative_cost[i]) \
                or self.alternative_cost[i] >= 1e300 or not self.converged[i]:
            return ""
        gap = self.alternative_cost[i] - self.cost[i]
        if gap >= _freedom.AMBIGUOUS_COST:
            return ""
        return ("another posture is about as natural here (naturalness cost "
                f"{self.alternative_cost[i]:.2f} against {self.cost[i]:.2f}): a small move "
                "of the control may switch between them")

    def __len__(self) -> int:
        return len(self.converged)

    def __getitem__(self, i):
        if isinstance(i, slice):
            return [self[j] for j in range(*i.indices(len(self)))]
        i = range(len(self))[i]
        stages = tuple(
            StagePosture(name, self.stage_q[k, i], self.stage_elbow[k, i], self.stage_wrist[k, i],
                         self.stage_grasp_position[k, i], float(self.stage_swivel_deg[k, i]))
            for k, name in enumerate(STAGE_NAMES)
        )
        return Solution(
            q=self.q[i], converged=bool(self.converged[i]),
            position_error_m=float(self.position_error_m[i]),
            orientation_error_deg=float(self.orientation_error_deg[i]),
            elbow=self.elbow[i], wrist=self.wrist[i], grasp=self.grasp[i],
            swivel_deg=float(self.swivel_deg[i]),
            joints_at_limit=tuple(n for n, m in zip(JOINT_NAMES, self.at_limit[i], strict=True)
                                  if m),
            shortfall_m=float(self.shortfall_m[i]), stages=stages,
            iterations=int(self.iterations[i]), message=self.messages[i],
            cost=float(self.cost[i]) if self.cost is not None else float("nan"),
            alternative_cost=float(self.alternative_cost[i])
            if self.alternative_cost is not None else float("nan"),
            grasp_choice=self.grasp_choice(i), note=self.note(i),
            freedom_theta=None if self.freedom_theta is None or np.isnan(
                self.freedom_theta[i, 0]) else self.freedom_theta[i].copy(),
            flip_code=0 if self.flipped is None else int(self.flipped[i]),
            hand2grasp=None if self.hand2grasp is None else self.hand2grasp[i],
        )
