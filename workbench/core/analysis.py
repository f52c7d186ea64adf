"""The ergonomic analysis of a layout: every interaction point for every manikin.

The run over a layout: for each point and manikin the posture engine solves the
hand(s) the point names (``either``: both hands, the better kept and why; ``both``: each hand
on its own grasp, as in the seed paper's two-handed cap task), then reach, joint limits, RULA
and collision are judged (:mod:`workbench.core.checks`, :mod:`workbench.core.collision`).
Where the natural posture collides, the elbow swivel (and, where the grasp leaves it free,
the spin of the hand about the grasp axis) is searched for the collision-free posture
nearest the natural one: the obstacle avoidance the paper's conclusion names as missing.

How one hand is solved and judged is :mod:`workbench.core.cell`'s, the results are
:mod:`workbench.core.results`' objects. Pure: the product geometry comes in as arrays
(``part id -> (vertices, faces)``, metres, product frame); :mod:`workbench.io` loads it.
Results serialise to the JSON of ``docs/results-format.md``.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from datetime import UTC, datetime

from workbench.core.arm import Arm
from workbench.core.cell import candidates, cell_result, hand_sides, judge, posture_key
from workbench.core.checks import DEFAULT_SETTINGS, SEVERITIES, Settings
from workbench.core.collision import ArmVolumes, CollisionWorld
from workbench.core.placement import check_placements, points_off_their_parts, with_own_body
from workbench.core.posture import solve_many
from workbench.core.results import (
    RESULTS_FORMAT,
    RESULTS_VERSION,
    AnalysisResult,
    manikin_dict,
    point_dict,
    with_placement,
)
from workbench.core.scene import InteractionPoint, Layout, ManikinPlacement, default_manikins

__all__ = [
    "Progress",
    "analyze",
    "merge_results",
]

Progress = Callable[[int, int, str], None]


def _select_points(layout: Layout, points) -> tuple[InteractionPoint, ...]:
    if points is None:
        return layout.points
    if isinstance(points, str):
        raise ValueError("points: expected a sequence of point ids, got a string")
    wanted = list(points)
    missing = [p for p in wanted if p not in layout.point_ids]
    if missing:
        raise KeyError(f"points: the layout has no point(s) {', '.join(map(repr, missing))}")
    wanted = set(wanted)
    return tuple(p for p in layout.points if p.id in wanted)


def analyze(layout: Layout, geometry: dict | None = None,
            manikins: tuple[ManikinPlacement, ...] | None = None,
            settings: Settings = DEFAULT_SETTINGS, progress: Progress | None = None,
            layout_file: str | None = None, world: CollisionWorld | None = None,
            points: Sequence[str] | None = None) -> AnalysisResult:
    """Evaluate every interaction point of ``layout`` for every manikin.

    Parameters
    ----------
    geometry
        ``part id -> (vertices (n, 3), faces (m, 3))`` in the product frame, metres, for the
        collision checks; ``None`` skips them.
    manikins
        Defaults to the layout's manikins, or the 5F / 50M / 95M family standing at the
        origin when the layout has none.
    progress
        Called as ``progress(done, total, message)``.
    world
        A collision world already built (from ``geometry``, parts moved with
        ``CollisionWorld.move_part``), used instead of building one: an incremental
        recompute after an edit need not rebuild every part's BVH. Takes precedence over
        ``geometry``.
    points
        Analyse only the points with these ids (in layout order, whatever the order given);
        ``None``: all. The result then holds only those points and their cells; combine it
        with an earlier full result by :func:`merge_results`.
    """
    import time

    t0 = time.perf_counter()
    manikins = tuple(manikins) if manikins is not None else (
        layout.manikins or default_manikins())
    points = _select_points(layout, points)
    if world is None:
        world = CollisionWorld(geometry) if geometry else None
    if world is not None:  # an arm may rest on a desk, never on a control
        world = world.with_controls(layout.control_part_ids)
    t_world = time.perf_counter() - t0
    # Where each manikin is, judged before any posture: a body inside the product makes
    # each of her postures moot, and every cell of hers says so.
    if progress is not None:
        progress(0, len(points) * len(manikins), "checking where the manikins are")
    names = {part.id: part.name for part in layout.parts}
    notes = () if world is None else tuple(points_off_their_parts(
        layout, {pid: world.part_box(pid) for pid in world.part_ids}))
    tagged = {p.part for p in layout.points if p.part is not None}
    placements = check_placements(manikins, world, settings, names)
    # Group the solves by arm (manikin, side, grasp mode and size): one solve_many each.
    jobs: dict[tuple, list] = {}
    arms: dict[tuple, Arm] = {}
    unsolved: dict[tuple, str] = {}
    for mi, m in enumerate(manikins):
        for pi, p in enumerate(points):
            for side in hand_sides(p):
                try:
                    key, targets = candidates(p, m, mi, side, arms)
                except ValueError as exc:
                    unsolved[(mi, pi, side)] = str(exc)
                    continue
                for target in targets:
                    jobs.setdefault(key, []).append((pi, target))
    # Stages 1-3 for every candidate (both ends of a handle); the best is kept, and only a
    # kept candidate that the closed form could not solve goes through stage 4.
    solved: dict[tuple, tuple] = {}
    for key, items in jobs.items():
        batch = solve_many(arms[key], [t for _, t in items], adjust=False)
        arm = arms[key]
        for (pi, target), i in zip(items, range(len(items)), strict=True):
            cell_key = (key[0], pi, key[1])
            candidate = (arm, batch[i], target)
            if cell_key not in solved or posture_key(candidate, settings) < posture_key(
                    solved[cell_key], settings):
                solved[cell_key] = candidate
    redo: dict[int, list] = {}
    for cell_key, (arm, sol, target) in solved.items():
        if not sol.converged:
            redo.setdefault(id(arm), []).append((cell_key, arm, target))
    for items in redo.values():
        arm = items[0][1]
        batch = solve_many(arm, [t for _, _, t in items])
        for (cell_key, _, target), i in zip(items, range(len(items)), strict=True):
            solved[cell_key] = (arm, batch[i], target)
    t_solve = time.perf_counter() - t0 - t_world
    volumes = {mi: ArmVolumes.from_anthropometry(m.anthropometry)
               for mi, m in enumerate(manikins)}
    # Each manikin's own trunk, head and thighs, obstacles for her arms (built once each).
    bodies = {mi: with_own_body(world, m, manikins) for mi, m in enumerate(manikins)}
    cells = []
    total = len(points) * len(manikins)
    done = 0
    for pi, p in enumerate(points):
        for mi, m in enumerate(manikins):
            hands = []
            for side in hand_sides(p):
                if (mi, pi, side) in unsolved:
                    continue
                arm, sol, target = solved[(mi, pi, side)]
                hands.append(judge(p, m, side, arm, sol, target, bodies.get(mi), volumes[mi],
                                    settings, names=names, tagged=tagged))
            cells.append(cell_result(p, m, hands, unsolved, mi, pi,
                                     placements[m.id].cell_findings))
            done += 1
            if progress is not None:
                progress(done, total, f"{p.label} / {m.id}")
    t_total = time.perf_counter() - t0
    return AnalysisResult(
        layout_name=layout.name, layout_file=layout_file,
        created=datetime.now(UTC).replace(microsecond=0).isoformat(),
        settings=settings, manikins=manikins, points=points, cells=tuple(cells),
        timings_s={"collision_world": round(t_world, 4), "solve": round(t_solve, 4),
                   "total": round(t_total, 4)}, placements=placements, notes=notes,
        part_names=names)


# ---------------------------------------------------------------------------------------
# Incremental recompute: merging a partial analysis into an earlier one
# ---------------------------------------------------------------------------------------
def merge_results(old: dict, new: dict, layout: Layout,
                  manikins: tuple[ManikinPlacement, ...] | None = None,
                  missing: str = "error") -> dict:
    """A results document (``docs/results-format.md``) from an earlier one and a partial
    re-analysis: what a full ``analyze(layout).to_dict()`` would give, without re-analysing
    the cells an edit left unchanged.

    The cells of ``new`` replace those of ``old`` for the same (point, manikin); the
    ``points`` and ``manikins`` entries, the cell order (points in layout order, manikins in
    order within a point) and the ``summary`` are made from ``layout`` as it is now, so a
    point or manikin the layout no longer has loses its cells. ``layout``, ``layout_file``,
    ``created`` and ``workbench_version`` come from ``new`` (the later run).

    Parameters
    ----------
    old, new : dict
        Results documents (``AnalysisResult.to_dict()``), ``new`` typically from
        ``analyze(layout, points=[...])``.
    layout : Layout
        The layout as it is now.
    manikins : tuple of ManikinPlacement, optional
        As :func:`analyze` takes them (default: the layout's, or the default family).
    missing : {"error", "drop"}
        What to do with a (point, manikin) of the layout that neither document has a current
        cell for: raise a ValueError naming them (the default: a merged document silently
        short of cells would misreport the summary) or leave it out.

    Returns
    -------
    dict
        A new document; the inputs are not changed.

    Raises
    ------
    ValueError
        If either is not a results document, their settings differ (cells judged by other
        thresholds cannot be mixed), or cells are missing (``missing="error"``).

    Notes
    -----
    Which cells an edit made stale is the caller's to say: moving a part can change the
    clearance of any cell whose arm passes it, not only the cells of the points on it. As a
    cheap guard, an ``old`` cell is not used when the point's or manikin's entry in ``old``
    differs from the layout's now (it moved, or its grasp or the manikin changed) and
    ``new`` has no cell for it: that counts as missing.
    """
    if missing not in ("error", "drop"):
        raise ValueError(f"missing: must be 'error' or 'drop', got {missing!r}")
    for name, doc in (("old", old), ("new", new)):
        if not isinstance(doc, dict) or doc.get("format") != RESULTS_FORMAT:
            raise ValueError(f"{name}: not a results document ({RESULTS_FORMAT!r})")
        if doc.get("version") != RESULTS_VERSION:
            raise ValueError(f"{name}: results version {doc.get('version')!r}, expected "
                             f"{RESULTS_VERSION}")
    if old.get("settings") != new.get("settings"):
        raise ValueError("settings: the two documents were judged with different settings; "
                         "re-analyse everything")
    manikins = tuple(manikins) if manikins is not None else (
        layout.manikins or default_manikins())
    point_entries = {p.id: point_dict(p) for p in layout.points}
    manikin_entries = {m.id: manikin_dict(m) for m in manikins}
    old_points = {d["id"]: d for d in old.get("points", ())}
    old_manikins = {d["id"]: d for d in old.get("manikins", ())}
    new_cells = {(c["point"], c["manikin"]): c for c in new.get("cells", ())}
    old_cells = {(c["point"], c["manikin"]): c for c in old.get("cells", ())}
    cells, absent = [], []
    for p in layout.points:
        for m in manikins:
            key = (p.id, m.id)
            cell = new_cells.get(key)
            if cell is None and old_points.get(p.id) == point_entries[p.id] \
                    and old_manikins.get(m.id) == manikin_entries[m.id]:
                cell = old_cells.get(key)
            if cell is None:
                absent.append(f"{p.id}/{m.id}")
                continue
            cells.append(cell)
    # Each manikin's placement as the later run judged it (every run judges every manikin):
    # a cell kept from ``old`` carries her body's finding as it is now.
    placements = new.get("placements") or {}
    cells = [with_placement(c, placements[c["manikin"]]) if c["manikin"] in placements
             else c for c in cells]
    if absent and missing == "error":
        raise ValueError(f"cells: no current cell for {', '.join(absent)} (re-analyse those "
                         "points, or pass missing='drop')")
    summary = dict.fromkeys(SEVERITIES, 0)
    for c in cells:
        summary[c["status"]] += 1
    import copy

    out = {k: copy.deepcopy(v) for k, v in new.items()}  # any later keys of the format
    out.update({
        "format": RESULTS_FORMAT, "version": RESULTS_VERSION,
        "layout": layout.name, "layout_file": new.get("layout_file"),
        "created": new.get("created"), "workbench_version": new.get("workbench_version"),
        "settings": copy.deepcopy(new["settings"]),
        "manikins": list(manikin_entries.values()),
        "points": list(point_entries.values()),
        "summary": summary,
        "cells": copy.deepcopy(cells),
        "parts": {part.id: part.name for part in layout.parts},
    })
    # The documented key order, whatever ``new`` had first.
    order = ("format", "version", "layout", "layout_file", "created", "workbench_version",
             "settings", "manikins", "points", "summary", "cells")
    return {**{k: out[k] for k in order}, **{k: v for k, v in out.items() if k not in order}}
