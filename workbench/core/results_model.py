"""The results shown for the current layout, held once, and which of them an edit has made
stale: one rule for every view.

The analysis results (``docs/results-format.md``) are not part of the layout: they are a
picture of the layout as it was when the analysis ran. A :class:`ResultsModel` holds them for
a layout and follows the layout's events: editing a point makes its cells stale, editing a
manikin that manikin's cells, and moving, adding or removing a part the cells whose arms pass
near it (:class:`~workbench.core.results.ArmSamples`) and the points on it. The table, the
scene tree, the details panel, the 3D view and the reports all ask it "what does this cell
say, and is it still true?", so they never disagree; a drag's live cell is set here once and
every view hears of it through :attr:`ResultsModel.changed`.

A drag's cell stays as the engine made it (``core.results.CellResult``, metres and radians):
its status, reason and postures are read from it (:meth:`ResultsModel.poses`), and the
results file's dictionary of it is made only for a view that shows that (the details), once.

Pure: psygnal, numpy; no Qt, no VTK.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from psygnal import Signal

from workbench.core.body import floor_height
from workbench.core.checks import SEVERITIES, worst_status
from workbench.core.hand_pose import HandPose, cell_poses
from workbench.core.placement import body_extent, placed_body
from workbench.core.results import AFFECTED_WITHIN_M, ArmSamples, CellResult, HandResult
from workbench.core.scene import Layout, Part, connect_all, default_manikins, disconnect_all

__all__ = ["ResultsModel"]


class _Live:
    """A drag's cell: typed, as ``core.live.LiveCell`` made it; the results file's dictionary
    of it made the first time a view asks for it."""

    __slots__ = ("_dict", "cell")

    def __init__(self, cell: CellResult) -> None:
        self.cell = cell
        self._dict: dict | None = None

    def as_dict(self) -> dict:
        if self._dict is None:
            self._dict = self.cell.to_dict()
        return self._dict


class ResultsModel:
    """A results document for a layout, with staleness tracked from the layout's events.

    Parameters
    ----------
    layout : Layout
    part_bounds : callable, optional
        ``part -> (lo (3,), hi (3,))`` in metres, product frame, or None if unknown: with
        it, a moved part makes stale only the cells whose arms pass near it; without it,
        every point.
    """

    #: The results were replaced, some of them went stale, or a live cell came or went.
    changed = Signal()

    def __init__(self, layout: Layout,
                 part_bounds: Callable[[Part], tuple | None] | None = None) -> None:
        self._layout = layout
        self.part_bounds = part_bounds
        self._parts_seen: dict[str, Part] = {p.id: p for p in layout.parts}
        self._stale_cells: set[tuple[str, str]] = set()
        self._arm_samples: ArmSamples | None = None
        self._results: dict | None = None
        self._cells: dict[tuple[str, str], dict] = {}
        self._stale_points: set[str] = set()
        self._stale_manikins: set[str] = set()
        self._live: dict[str, _Live] = {}  # point id -> the cell computed during a drag
        self._colour_manikin: str | None = None  # whose status the markers show; None: worst
        self._connections: list[tuple] = []
        self._connect()

    # -- the layout ---------------------------------------------------------------------
    @property
    def layout(self) -> Layout:
        return self._layout

    def _connect(self) -> None:
        ev = self._layout.events
        self._connections += connect_all(((ev.point_changed, self._on_point_changed),
                                          (ev.point_removed, self._on_point_changed),
                                          (ev.point_added, self._on_point_changed),
                                          (ev.manikin_changed, self._on_manikin_changed),
                                          (ev.manikin_removed, self._on_manikin_changed),
                                          (ev.manikin_added, self._on_manikin_changed),
                                          (ev.part_added, self._on_part_changed),
                                          (ev.part_changed, self._on_part_changed),
                                          (ev.part_removed, self._on_part_changed)))

    def set_layout(self, layout: Layout, results: dict | None = None) -> None:
        """Follow another layout, with its results (or none)."""
        disconnect_all(self._connections)
        self._layout = layout
        self._parts_seen = {p.id: p for p in layout.parts}
        self._connect()
        self.set_results(results)

    def close(self) -> None:
        """Stop following the layout."""
        disconnect_all(self._connections)

    def _on_point_changed(self, point_id: str) -> None:
        if self._results is not None and point_id not in self._stale_points:
            self._stale_points.add(point_id)
            self.changed.emit()

    def _on_manikin_changed(self, manikin_id: str) -> None:
        if self._results is not None and manikin_id not in self._stale_manikins:
            self._stale_manikins.add(manikin_id)
            self.changed.emit()

    def _on_part_changed(self, part_id: str) -> None:
        old = self._parts_seen.get(part_id)
        new = self._layout.part(part_id) if part_id in self._layout.part_ids else None
        if new is None:
            self._parts_seen.pop(part_id, None)
        else:
            self._parts_seen[part_id] = new
        if self._results is not None and self._mark_near_parts([old, new]):
            self.changed.emit()

    def _mark_near_parts(self, parts) -> bool:
        """A part that moved, came or went (its old and new selves in ``parts``) can block
        or free the arms near it: those cells (``core.results.cells_near``), and the points
        on it, are stale; every point is when the part's extent is unknown."""
        boxes = []
        known = self.part_bounds is not None
        for part in parts:
            if part is None:
                continue
            box = self.part_bounds(part) if known else None
            if box is None:
                known = False
                break
            boxes.append(np.asarray(box, dtype=float))
        before = (len(self._stale_points), len(self._stale_cells))
        if not known or not boxes:
            self._stale_points.update(self._layout.point_ids)
        else:
            lo = np.min([b[0] for b in boxes], axis=0)
            hi = np.max([b[1] for b in boxes], axis=0)
            ids = {p.id for p in parts if p is not None}
            self._stale_points.update(p.id for p in self._layout.points if p.part in ids)
            if self._arm_samples is None:  # once per results: a drag asks at every move
                self._arm_samples = ArmSamples(self._results)
            self._stale_cells.update(self._arm_samples.near(lo, hi))
            self._stale_cells.update(self._bodies_near(lo, hi))
        return (len(self._stale_points), len(self._stale_cells)) != before

    def _bodies_near(self, lo, hi) -> list[tuple[str, str]]:
        """A cell of each manikin whose body a part in the box [lo, hi] can touch: its
        re-analysis judges her placement again, and the merge carries it to all her cells
        (``core.analysis.merge_results``)."""
        points = self._layout.point_ids
        if not points:
            return []
        manikins = self._layout.manikins or default_manikins()
        floor = floor_height(manikins)
        out = []
        for m in manikins:
            blo, bhi = body_extent(placed_body(m, floor))
            gap = np.maximum(np.maximum(lo - bhi, blo - hi), 0.0)
            if float(np.linalg.norm(gap)) <= AFFECTED_WITHIN_M:
                out.append((points[0], m.id))
        return out

    def to_recompute(self) -> tuple[tuple[str, ...], bool]:
        """What an incremental analysis must redo: ``(point ids, everything)``.

        The points edited since the analysis or without a result (added since), in layout
        order; ``everything`` is True when a manikin changed, came or went (every point is
        redone for it) or there are no results at all.
        """
        ids = self._layout.point_ids
        if self._results is None or self._stale_manikins or any(
                m not in {c[1] for c in self._cells} for m in self._layout.manikin_ids):
            return ids, True
        known = {c[0] for c in self._cells}
        stale_cells = {p for p, _ in self._stale_cells}
        todo = tuple(p for p in ids if p in self._stale_points or p not in known
                     or p in stale_cells)
        return todo, len(todo) == len(ids)

    # -- the results --------------------------------------------------------------------
    @property
    def results(self) -> dict | None:
        """The results document, or None before an analysis."""
        return self._results

    def set_results(self, results, analysed: Layout | None = None) -> None:
        """Replace the results (a results dict or an ``AnalysisResult``; ``None``: none).

        ``analysed`` is the layout as the analysis saw it (the worker's copy): the points,
        manikins and parts edited since it was taken are stale at once. Without it nothing
        is stale.
        """
        if results is not None and hasattr(results, "to_dict"):
            results = results.to_dict()
        if results is not None and not isinstance(results, dict):
            raise ValueError(f"results: expected a results dict, got {type(results).__name__}")
        self._results = results
        self._arm_samples = None
        self._live.clear()
        self._cells = {(c["point"], c["manikin"]): c
                       for c in (results or {}).get("cells", [])}
        self._stale_points.clear()
        self._stale_manikins.clear()
        self._stale_cells.clear()
        self._parts_seen = {p.id: p for p in self._layout.parts}
        if results is not None and analysed is not None:
            then = {p.id: p for p in analysed.parts}  # parts edited while the analysis ran
            for pid in set(then) | set(self._parts_seen):
                if then.get(pid) != self._parts_seen.get(pid):
                    self._mark_near_parts([then.get(pid), self._parts_seen.get(pid)])
            before = {p.id: p for p in analysed.points}
            self._stale_points.update(p.id for p in self._layout.points
                                      if p.id in before and before[p.id] != p)
            before_m = {m.id: m for m in analysed.manikins}
            self._stale_manikins.update(m.id for m in self._layout.manikins
                                        if m.id in before_m and before_m[m.id] != m)
        self.changed.emit()

    @property
    def manikin_ids(self) -> tuple[str, ...]:
        """The manikins the results are laid out by: the layout's, or those of the results
        (the default family the analysis uses when the layout has none)."""
        if self._layout.manikins:
            return self._layout.manikin_ids
        if self._results is not None:
            return tuple(m["id"] for m in self._results.get("manikins", []))
        return tuple(m.id for m in default_manikins())

    def manikin(self, manikin_id: str):
        """The placement of a manikin the results are laid out by: the layout's, or one of
        the default family the analysis used when the layout has none (so that a cell of
        theirs can be drawn). Raises KeyError for another id."""
        if self._layout.manikins:
            return self._layout.manikin(manikin_id)
        for m in default_manikins():
            if m.id == manikin_id:
                return m
        raise KeyError(f"no manikin with id {manikin_id!r}")

    def manikin_label(self, manikin_id: str) -> str:
        """How a manikin is named to people (its anthropometry's name)."""
        try:
            return self._layout.manikin(manikin_id).anthropometry.name
        except KeyError:
            return manikin_id

    def is_stale(self, point_id: str, manikin_id: str) -> bool:
        """True when an edit since the analysis makes this cell's result untrue (a live
        cell is current: it was computed for the point as it is now)."""
        if self.is_live(point_id, manikin_id):
            return False
        return point_id in self._stale_points or manikin_id in self._stale_manikins or \
            (point_id, manikin_id) in self._stale_cells

    @property
    def any_stale(self) -> bool:
        return bool(self._stale_points or self._stale_manikins or self._stale_cells)

    def cell(self, point_id: str, manikin_id: str) -> dict | None:
        """The results cell (stale or not), or None when the results have none; the live
        cell of a point being dragged (:meth:`set_live_cell`) comes first."""
        live = self._live_of(point_id, manikin_id)
        if live is not None:
            return live.as_dict()
        return self._cells.get((point_id, manikin_id))

    def current_cell(self, point_id: str, manikin_id: str) -> dict | None:
        """The cell as it is still true: :meth:`cell`, or None when stale."""
        return None if self.is_stale(point_id, manikin_id) else self.cell(point_id,
                                                                          manikin_id)

    def has_cell(self, point_id: str, manikin_id: str) -> bool:
        """Whether the results (or a drag) have this cell, stale or not."""
        return self.is_live(point_id, manikin_id) or (point_id, manikin_id) in self._cells

    def _live_of(self, point_id: str, manikin_id: str) -> _Live | None:
        live = self._live.get(point_id)
        return live if live is not None and live.cell.manikin == manikin_id else None

    def is_live(self, point_id: str, manikin_id: str) -> bool:
        return self._live_of(point_id, manikin_id) is not None

    def set_live_cell(self, point_id: str, cell: CellResult | None) -> None:
        """A cell computed during a drag (``core.live.LiveCell``), shown as current for its
        point and manikin until the drag ends (``None``) or results arrive."""
        if cell is None:
            if self._live.pop(point_id, None) is None:
                return
        elif not isinstance(cell, CellResult):
            raise TypeError(f"a live cell is a CellResult, not {type(cell).__name__}")
        else:
            self._live[point_id] = _Live(cell)
        self.changed.emit()

    def status(self, point_id: str, manikin_id: str) -> str | None:
        """``"ok"``, ``"warning"`` or ``"problem"``; None when there is no current result."""
        live = self._live_of(point_id, manikin_id)
        if live is not None:
            return live.cell.status
        cell = self.current_cell(point_id, manikin_id)
        return None if cell is None else cell.get("status")

    def reason(self, point_id: str, manikin_id: str) -> str | None:
        """The cell's verdict in words (stale or not), or None when there is no cell."""
        live = self._live_of(point_id, manikin_id)
        if live is not None:
            return live.cell.reason
        cell = self._cells.get((point_id, manikin_id))
        return None if cell is None else cell.get("reason", "")

    def poses(self, point_id: str, manikin_id: str, side: str | None = None
              ) -> list[HandPose] | None:
        """The postures of the cell as it is still true (each hand that has one, or only
        ``side``'s): a drag's from the engine's own figures, others from the results file;
        None when there is no current cell.

        Raises
        ------
        KeyError, ValueError
            If a results file's hand has a posture that cannot be read.
        """
        live = self._live_of(point_id, manikin_id)
        if live is not None:
            return [HandPose.of_result(h) for h in live.cell.hands
                    if isinstance(h, HandResult) and (side is None or h.hand == side)]
        cell = self.current_cell(point_id, manikin_id)
        return None if cell is None else cell_poses(cell, side)

    def worst(self, point_id: str) -> str | None:
        """The point's worst status over the manikins; None when any of them is unknown
        (the point would otherwise look better than it may be). A point being dragged
        shows its live cell's status: the one posture computed as it is now."""
        live = self._live.get(point_id)
        if live is not None:
            return live.cell.status
        statuses = [self.status(point_id, m) for m in self.manikin_ids]
        if not statuses or any(s is None for s in statuses):
            return None
        return worst_status(statuses)

    @property
    def colour_manikin(self) -> str | None:
        """The manikin whose status the points' markers show, or None for the worst of all
        (:meth:`marker_status`)."""
        return self._colour_manikin

    def set_colour_manikin(self, manikin_id: str | None) -> None:
        """Colour the points for one manikin (``None``: the worst over all of them)."""
        if manikin_id != self._colour_manikin:
            self._colour_manikin = manikin_id
            self.changed.emit()

    def marker_status(self, point_id: str) -> str | None:
        """The status a point's marker and icon show: the :meth:`colour_manikin`'s (a point
        ok for the 5th-percentile woman is green while she is the one looked at), or the
        worst over the manikins when none is chosen or the chosen one is not analysed
        (:meth:`worst`); a dragged point's live cell speaks for it."""
        mid = self._colour_manikin
        if mid is None or mid not in self.manikin_ids or point_id in self._live:
            return self.worst(point_id)
        return self.status(point_id, mid)

    def summary(self) -> dict[str, int] | None:
        """Cells per status, over the current (non-stale) cells; None without results."""
        if self._results is None:
            return None
        out = dict.fromkeys(SEVERITIES, 0)
        for p, m in self._cells:
            status = self.status(p, m)  # a live cell (a drag) counts as it is now
            if status in out:
                out[status] += 1
        return out
