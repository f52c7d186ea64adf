"""A task's path: the control's rigid motion at each step of a turn, push, pull or free
path (issue 13), which :mod:`workbench.core.motion` follows with the arm.

:func:`task_path` makes a layout's :class:`~workbench.core.scene.Task` a path: the control's
motion ``M_i`` at each step (product frame), every :data:`STEP_DEG` of a turn and every
:data:`STEP_M` of a push or pull, ``M_0`` the identity; a hand that holds the control moves
with it (its hand frame at step ``i`` is ``M_i H_0``). :func:`polyline_path` and
:func:`elliptic_path` (the seed paper's section 4) are free paths for scripts.

Product frame, metres and radians.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from workbench.core.scene import InteractionPoint
from workbench.core.transforms import is_number, rotation_about

__all__ = [
    "STEP_DEG",
    "STEP_M",
    "TaskPath",
    "elliptic_path",
    "moving_sides",
    "polyline_path",
    "task_path",
]

#: A turn is solved every 5 deg and a push or pull every 5 mm (issue 13): fine enough that
#: no joint moves more than a few degrees between steps on the sample controls.
STEP_DEG = 5.0
STEP_M = 0.005


@dataclass(frozen=True)
class TaskPath:
    """The control's motion over a task: ``motions[i]`` (4x4, product frame) takes the
    control (and a hand holding it) from where it starts to where it is at step ``i``;
    ``progress[i]`` is how far the task has gone there (radians of a turn, metres of a push
    or pull, signed as the task's own)."""

    kind: str
    progress: np.ndarray  # (n,)
    motions: np.ndarray  # (n, 4, 4)
    #: A turn's axis line (unit direction, a point on it), product frame; None otherwise.
    axis: np.ndarray | None = None
    centre: np.ndarray | None = None
    #: Whether the control looks the same turned about ``axis`` (a knob or cap turned about
    #: its own axis): then a hand may take it again anywhere round it.
    round: bool = False
    #: A free path's first point, where the hand starts (None for a task's path).
    origin: np.ndarray | None = None

    def turned(self, angle: float) -> np.ndarray:
        """A turn's rotation by ``angle`` (rad) about its axis line (4x4, product frame)."""
        r = rotation_about(self.axis, angle)
        out = np.eye(4)
        out[:3, :3], out[:3, 3] = r, self.centre - r @ self.centre
        return out

    def __len__(self) -> int:
        return len(self.progress)

    @property
    def unit(self) -> str:
        """How a person reads the progress: ``"deg"`` of a turn, ``"mm"`` of the others."""
        return "deg" if self.kind == "turn" else "mm"

    def shown(self, i: int) -> float:
        """Step ``i``'s progress in :attr:`unit` (a float, not numpy's: figures go to JSON)."""
        p = float(self.progress[i])
        return math.degrees(p) if self.kind == "turn" else p * 1000.0

    def at(self, i: int) -> str:
        """Where step ``i`` is, for people: "210 deg into the turn", "40 mm into the pull"."""
        where = "along the path" if self.kind == "path" else f"into the {self.kind}"
        return f"{abs(self.shown(i)):.0f} {self.unit} {where}"

    @property
    def travel(self) -> str:
        """The whole task, for people: "turning 270 deg", "pulling 100 mm"."""
        verb = {"turn": "turning", "push": "pushing", "pull": "pulling",
                "path": "moving along a path"}[self.kind]
        return f"{verb} {abs(self.shown(len(self) - 1)):.0f} {self.unit}"


def _axis_of(point: InteractionPoint) -> np.ndarray:
    prim, task = point.primitive, point.task
    if task.direction is not None:
        return np.asarray(task.direction, dtype=float)
    for name in ("axis", "normal"):
        if hasattr(prim, name):
            return np.asarray(getattr(prim, name), dtype=float)
    raise ValueError(f"task.direction: a turn of a {prim.kind} needs the axis it turns about")


def _direction_of(point: InteractionPoint) -> np.ndarray:
    prim, task = point.primitive, point.task
    if task.direction is not None:
        return np.asarray(task.direction, dtype=float)
    if hasattr(prim, "normal"):  # into a push point's surface, out of it for a pull
        normal = np.asarray(prim.normal, dtype=float)
        return -normal if task.kind == "push" else normal
    raise ValueError(f"task.direction: a {task.kind} of a {prim.kind} needs the direction "
                     "the hand moves")


def _centre_of(point: InteractionPoint) -> np.ndarray:
    return point.primitive.location


def _is_round_about(primitive, axis: np.ndarray) -> bool:
    """Whether ``primitive`` is symmetric about ``axis`` through its centre: a sphere, or a
    cylinder turned about its own axis."""
    if primitive.kind == "sphere":
        return True
    own = getattr(primitive, "axis", None)
    return primitive.kind == "cylinder" and own is not None and abs(
        float(np.dot(own, axis))) > math.cos(math.radians(1.0))


def task_path(point: InteractionPoint) -> TaskPath | None:
    """The path of ``point``'s task, or None for a point held still (no task, or a push or
    pull without a distance: a press, judged as a static posture).

    Raises
    ------
    ValueError
        If the task needs a direction the primitive cannot give (a push on a cylinder
        without ``task.direction``), naming the field.
    """
    task = point.task
    if task is None:
        return None
    if task.kind == "turn":
        if task.angle_deg is None:
            return None
        angle = math.radians(task.angle_deg)
        n = max(2, math.ceil(abs(task.angle_deg) / STEP_DEG) + 1)
        progress = np.linspace(0.0, angle, n)
        axis = _axis_of(point)
        # A lever swings about its pivot; a knob turns about its own centre.
        centre = _centre_of(point) if task.pivot is None else np.asarray(task.pivot, float)
        round_ = task.pivot is None and _is_round_about(point.primitive, axis)
        path = TaskPath("turn", progress, np.empty((n, 4, 4)), axis, centre, round_)
        for i, a in enumerate(progress):
            path.motions[i] = path.turned(a)
        return path
    if task.distance_m is None:
        return None
    n = max(2, math.ceil(task.distance_m / STEP_M) + 1)
    progress = np.linspace(0.0, task.distance_m, n)
    direction = _direction_of(point)
    motions = np.tile(np.eye(4), (n, 1, 1))
    motions[:, :3, 3] = progress[:, None] * direction
    return TaskPath(task.kind, progress, motions)


def polyline_path(points_m, step_m: float = STEP_M) -> TaskPath:
    """A free path for scripts: the hand, holding what it holds, carried through ``points_m``
    ((k, 3), metres, in the frame the motion is followed in; the first is where the hand
    starts) at its own orientation, a step every ``step_m`` of the way (progress: metres
    along it). Follow it with :func:`follow` from a posture at the first point.

    Raises
    ------
    ValueError
        For fewer than two points, a non-finite one, or a path of no length.
    """
    p = np.asarray(points_m, dtype=float)
    if p.ndim != 2 or p.shape[1] != 3 or len(p) < 2 or not np.all(np.isfinite(p)):
        raise ValueError(f"points_m: expected two or more finite [x, y, z] points in metres, "
                         f"got shape {p.shape}")
    if not (0.0 < step_m <= 1.0):
        raise ValueError(f"step_m: must lie in (0, 1] m, got {step_m!r}")
    length = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(p, axis=0), axis=1))])
    if length[-1] <= 0.0:
        raise ValueError("points_m: the path has no length")
    progress = np.linspace(0.0, length[-1], max(2, math.ceil(length[-1] / step_m) + 1))
    at = np.stack([np.interp(progress, length, p[:, k]) for k in range(3)], axis=1)
    motions = np.tile(np.eye(4), (len(progress), 1, 1))
    motions[:, :3, 3] = at - p[0]
    return TaskPath("path", progress, motions, origin=p[0].copy())


def elliptic_path(centre_m, a_m: float, b_m: float, sigma_deg: float, mu_deg: float,
                  nu_deg: float, steps: int = 72) -> TaskPath:
    """The seed paper's periodic motion (section 4, Eqs. 6, 7 and 9): one cycle of
    ``u = a sin s``, ``v = b sin(s - sigma)`` on the plane whose u-axis is horizontal at
    ``nu`` from x and whose normal is tilted ``mu`` from the horizontal, centred on
    ``centre_m`` (shoulder frame, metres), ``steps`` steps from ``s = 0``; for
    :func:`follow` from a posture at the path's first point, ``origin`` (progress: metres
    along it)."""
    if not (is_number(a_m) and is_number(b_m) and 0.0 <= a_m <= 1.0 and 0.0 <= b_m <= 1.0
            and a_m + b_m > 0.0):
        raise ValueError(f"a_m, b_m: the ellipse's half-axes in metres (0 to 1, not both 0), "
                         f"got {a_m!r} and {b_m!r}")
    if not (isinstance(steps, int) and 4 <= steps <= 10_000):
        raise ValueError(f"steps: an integer from 4 to 10000, got {steps!r}")
    s = np.linspace(0.0, 2.0 * math.pi, steps + 1)
    mu, nu, sigma = (math.radians(v) for v in (mu_deg, nu_deg, sigma_deg))
    centre = np.asarray(centre_m, dtype=float)
    u, v = a_m * np.sin(s), b_m * np.sin(s - sigma)
    points = np.stack([  # Eq. 9
        centre[0] + u * math.cos(nu) + v * math.sin(mu) * math.sin(nu),
        centre[1] + u * math.sin(nu) - v * math.sin(mu) * math.cos(nu),
        centre[2] - v * math.cos(mu),
    ], axis=1)
    length = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(points, axis=0),
                                                             axis=1))])
    motions = np.tile(np.eye(4), (len(points), 1, 1))
    motions[:, :3, 3] = points - points[0]  # the cycle's own samples, not resampled
    return TaskPath("path", length, motions, origin=points[0].copy())


def moving_sides(point: InteractionPoint) -> tuple[str, ...]:
    """The hands that move with the task: those on the point's own primitive (of a
    two-handed task with a separate left grasp, the paper's bottle cap, the left hand holds
    the bottle still while the right turns the cap)."""
    if point.left is not None:
        return ("right",)
    return ("right", "left")
