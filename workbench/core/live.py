"""One interaction point for one manikin, re-evaluated as fast as possible while it is dragged.

A live drag wants the cell of the results (status, reason, posture, findings) at every mouse
move, tens of times a second. A full :func:`~workbench.core.analysis.analyze` of the moved
layout would rebuild the collision world and the arms, and judge every point; a
:class:`LiveCell` keeps everything that does not change during the drag and redoes only what
does:

- the arm(s) of the point's grasp (lengths, limits, hand-to-grasp transform) are made once;
- the collision world is built once and the dragged part is moved in it by
  :meth:`~workbench.core.collision.CollisionWorld.move_part` (the fcl object's transform;
  its bounding-volume tree is kept);
- the arm's collision volumes are made once.

Each :meth:`LiveCell.update` then solves the point's targets (the seed paper's stages 1-3 in
closed form, stage 4 where they do not reach), judges reach, joint limits, RULA and
collisions, and returns the cell *exactly* as ``analyze(moved layout)`` would give it, typed
(metres and radians: the results file's dictionary is made only by a view that shows it,
``core.results_model``): the same code (:mod:`workbench.core.cell`: ``candidates``, ``solve_one``,
``judge``, ``cell_result``) does the work, only the set-up is shared.

Pure: numpy, fcl; no Qt, no VTK. Not thread-safe: one LiveCell per drag, used from one
thread (it moves a part of the collision world it holds).
"""

from __future__ import annotations

import numpy as np

from workbench.core.body import floor_height
from workbench.core.cell import candidates, cell_result, hand_sides, judge, solve_one
from workbench.core.checks import DEFAULT_SETTINGS, Settings
from workbench.core.collision import ArmVolumes, CollisionWorld
from workbench.core.placement import check_placement, own_body
from workbench.core.results import CellResult
from workbench.core.scene import (
    InteractionPoint,
    Layout,
    ManikinPlacement,
    Part,
    default_manikins,
    moved_control,
    moved_point,
)

__all__ = ["LiveCell"]


class LiveCell:
    """The results cell of one point x manikin, for the point translated by a drag.

    Parameters
    ----------
    layout : Layout
        The layout at the start of the drag (copied: later edits of it are not seen).
    point_id, manikin_id : str
        The cell. The point's part (if any) moves with it, as
        :func:`~workbench.core.scene.moved_control` moves them.
    geometry : dict, CollisionWorld or None
        ``part id -> (vertices, faces)`` of the layout as it is (a world is built from it
        and owned by the LiveCell), or a prebuilt :class:`CollisionWorld` of that geometry
        (shared: the dragged part is moved in it, and put back by :meth:`close`), or
        ``None`` for no collision checks.
    settings : Settings
        As for ``analyze``.
    manikins : tuple of ManikinPlacement, optional
        As ``analyze`` takes them (default: the layout's, or the default family).
    move_part : bool
        Move the point's part with it (default), or the point alone over a part that stays.
    follow_tasks : bool
        Follow the point's task as a motion at every update, as ``analyze`` does (default);
        ``False`` judges the static posture only, two to three times faster: the window's
        drag, whose release starts the analysis that follows the task.
    max_checks : int, optional
        The budget of collision queries the collision-free search may make per hand
        (``analyze`` uses 200). Smaller makes a colliding update faster; a cell whose
        search ran out of budget says so in its collision finding's reason and then may
        differ from a full analysis. ``None``: exactly as ``analyze``.

    Examples
    --------
    >>> live = LiveCell(layout, "knob_speed", "50M", geometry)      # doctest: +SKIP
    >>> cell = live.update([0.0, 0.0, 0.05])  # 50 mm up             # doctest: +SKIP
    >>> cell["status"], live.point.primitive.centre                   # doctest: +SKIP
    """

    def __init__(self, layout: Layout, point_id: str, manikin_id: str,
                 geometry: dict | CollisionWorld | None = None,
                 settings: Settings = DEFAULT_SETTINGS, *,
                 manikins: tuple[ManikinPlacement, ...] | None = None,
                 max_checks: int | None = None, move_part: bool = True,
                 follow_tasks: bool = True) -> None:
        if not isinstance(layout, Layout):
            raise ValueError(f"layout: must be a Layout, got {type(layout).__name__}")
        if max_checks is not None and (not isinstance(max_checks, int) or max_checks < 0):
            raise ValueError(f"max_checks: must be a non-negative int or None, got "
                             f"{max_checks!r}")
        self._layout = layout.copy()
        self._point0 = self._layout.point(point_id)
        manikins = tuple(manikins) if manikins is not None else (
            self._layout.manikins or default_manikins())
        ids = [m.id for m in manikins]
        if manikin_id not in ids:
            raise KeyError(f"no manikin with id {manikin_id!r}")
        self._mi = ids.index(manikin_id)
        self._manikin = manikins[self._mi]
        self._settings = settings
        self._max_checks = max_checks
        self._follow_tasks = bool(follow_tasks)
        if isinstance(geometry, CollisionWorld):
            self._world, self._owns_world = geometry, False
        elif geometry:
            self._world, self._owns_world = CollisionWorld(geometry), True
        else:
            self._world, self._owns_world = None, True
        pid = self._point0.part
        #: Whether the point's part moves with it (a knob is its own part) or stays (a
        #: grasp point moved over a large panel).
        self.moves_part = bool(move_part) and pid is not None
        self._moves_part = self.moves_part and self._world is not None \
            and pid in self._world.part_ids
        self._t0 = self._world.part_transform(pid) if self._moves_part else None
        self._arms: dict = {}
        self._volumes = ArmVolumes.from_anthropometry(self._manikin.anthropometry)
        self._floor_z = floor_height(manikins)
        self._names = {p.id: p.name for p in self._layout.parts}
        self._tagged = {p.part for p in self._layout.points if p.part is not None}
        self._controls = self._layout.control_part_ids  # an arm never rests on these
        self._placement = self._judge_placement()
        # Her own trunk, head and thighs, built once, joined to the product at each update
        # (a join copies no BVH: it sees the dragged part where it is now).
        self._own = None if self._world is None else CollisionWorld(
            own_body(self._manikin, self._floor_z))
        self._translation = np.zeros(3)
        self._point = self._point0
        self._part: Part | None = None  # made on demand (the drag does not need it)

    # -- the drag ---------------------------------------------------------------------------
    def update(self, translation_m) -> CellResult:
        """The cell for the point (and its part) translated by ``translation_m`` from where
        they were at the start of the drag (not from the previous update).

        Parameters
        ----------
        translation_m : (3,) float
            Metres, product frame.

        Returns
        -------
        CellResult
            The cell, as ``analyze(moved_layout).cells[i]`` gives it (its ``to_dict()`` is
            the results file's cell); metres and radians, not rounded.

        Raises
        ------
        ValueError
            ``"translation_m: ..."`` unless 3 finite numbers.
        """
        point = moved_point(self._point0, translation_m)  # validates translation_m
        self._translation = np.array(translation_m, dtype=float)
        self._point, self._part = point, None
        if self._moves_part:
            move = np.eye(4)
            move[:3, 3] = self._translation
            self._world.move_part(self._point0.part, move @ self._t0)
            self._placement = self._judge_placement()  # the part may come to her body
        return self._evaluate(point)

    def _judge_placement(self):
        """The manikin's body against the product as it is (a millisecond or two)."""
        return check_placement(self._manikin, self._world, self._settings, self._floor_z,
                               self._names).cell_findings

    def _evaluate(self, point: InteractionPoint) -> CellResult:
        m, mi, settings = self._manikin, self._mi, self._settings
        hands, unsolved = [], {}
        world = None if self._world is None else self._world.joined(
            self._own).with_controls(self._controls)
        for side in hand_sides(point):
            try:
                key, targets = candidates(point, m, mi, side, self._arms)
            except ValueError as exc:
                unsolved[(mi, 0, side)] = str(exc)
                continue
            arm, sol, target = solve_one(self._arms[key], targets, settings)
            hands.append(judge(point, m, side, arm, sol, target, world, self._volumes,
                                settings, max_checks=self._max_checks,
                                follow_task=self._follow_tasks, names=self._names,
                                tagged=self._tagged))
        return cell_result(point, m, hands, unsolved, mi, 0, self._placement)

    # -- what the drag has moved ------------------------------------------------------------
    @property
    def translation_m(self) -> np.ndarray:
        """(3,) float: the translation of the last :meth:`update` (metres)."""
        return self._translation.copy()

    @property
    def point(self) -> InteractionPoint:
        """The interaction point as the last :meth:`update` moved it."""
        return self._point

    @property
    def part(self) -> Part | None:
        """The point's part as the last :meth:`update` moved it (``None``: no part)."""
        if self._point0.part is None:
            return None
        if not self.moves_part:
            return self._layout.part(self._point0.part)
        if self._part is None:
            self._part = moved_control(self._layout, self._point0.part, self._translation)[0]
        return self._part

    def moved(self) -> tuple[Part | None, tuple[InteractionPoint, ...]]:
        """The part and every point on it as the last :meth:`update` moved them: what to
        apply to the layout when the drag ends (``replace_part`` / ``replace_point``)."""
        if self._point0.part is None or not self.moves_part:
            return None, (self._point,)
        return moved_control(self._layout, self._point0.part, self._translation)

    @property
    def world(self) -> CollisionWorld | None:
        """The collision world the cell is judged against (the dragged part moved in it)."""
        return self._world

    def close(self) -> None:
        """Put the dragged part back where it was in a shared collision world (a world the
        LiveCell built itself is simply dropped)."""
        if self._moves_part and not self._owns_world:
            self._world.move_part(self._point0.part, self._t0)

    def __enter__(self) -> LiveCell:
        return self

    def __exit__(self, *exc) -> None:
        self.close()
