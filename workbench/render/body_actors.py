"""The whole person drawn: the body of :mod:`workbench.core.body` (each segment the swept
sphere the collision check uses, so what is drawn is what is checked), the seat a seated
manikin sits on, the floor under the people, and the arms not in use hanging.

A segment inside the product is drawn in the problem colour, solid, the rest of the body
faint: a body collision shows where it is.
"""

from __future__ import annotations

import numpy as np
from vtkmodules.util.numpy_support import numpy_to_vtk
from vtkmodules.vtkCommonCore import vtkPoints
from vtkmodules.vtkCommonDataModel import vtkCellArray, vtkPolyData
from vtkmodules.vtkFiltersCore import vtkPolyDataNormals
from vtkmodules.vtkRenderingCore import vtkActor, vtkProp

from workbench.core.body import BodySegment, floor_height, seat
from workbench.core.placement import BODY_FACETS, placed_body
from workbench.core.scene import ManikinPlacement
from workbench.render import actors, colours

__all__ = ["BODY_OPACITY", "body_props", "floor_grid_actor", "hit_points", "swept_sphere_actor"]

#: The body drawn with a posture is context: faint, so that it never hides the arm.
BODY_OPACITY = 0.3
#: A segment inside the product: solid enough to be seen through the part.
HIT_OPACITY = 0.85
SEAT_RGB = (0.45, 0.47, 0.52)
FLOOR_RGB = (0.60, 0.62, 0.66)


def _polydata(vertices, faces):
    normals = vtkPolyDataNormals()
    normals.SetInputData(actors.polydata_from_arrays(vertices, faces))
    normals.SplittingOff()
    normals.ConsistencyOn()
    normals.Update()
    return normals.GetOutput()


def swept_sphere_actor(segment, color=colours.BODY_RGB, opacity: float = 1.0) -> vtkActor:
    """A body segment (:class:`workbench.core.body.BodySegment`) as a solid."""
    return actors._actor(_polydata(*segment.mesh(0.0, *BODY_FACETS)), color, opacity)


def _box_actor(centre, size, body2world, color, opacity) -> vtkActor:
    """A box of the seat, its edges rounded by a centimetre (a swept sphere too)."""
    half = 0.5 * np.asarray(size, dtype=float)
    rot = body2world[:3, :3]
    radius = float(min(0.01, half.min()))
    box = BodySegment("seat", rot @ centre + body2world[:3, 3], rot,
                      np.maximum(half - radius, 0.0), radius)
    return actors._actor(_polydata(*box.mesh(0.0, *BODY_FACETS)), color, opacity)


def floor_grid_actor(lo, hi, z: float, step_m: float = 0.25) -> vtkActor:
    """A floor grid at height ``z`` over the box [lo, hi] (x, y; metres), lines every
    ``step_m`` on whole multiples of it (so grids of different extents line up)."""
    x0, x1 = np.floor(lo[0] / step_m) * step_m, np.ceil(hi[0] / step_m) * step_m
    y0, y1 = np.floor(lo[1] / step_m) * step_m, np.ceil(hi[1] / step_m) * step_m
    ends = [((x, y0, z), (x, y1, z)) for x in np.arange(x0, x1 + 1e-9, step_m)]
    ends += [((x0, y, z), (x1, y, z)) for y in np.arange(y0, y1 + 1e-9, step_m)]
    pts = np.array(ends, dtype=float).reshape(-1, 3)
    points = vtkPoints()
    points.SetData(numpy_to_vtk(pts, deep=True))
    lines = vtkCellArray()
    for i in range(len(ends)):
        lines.InsertNextCell(2)
        lines.InsertCellPoint(2 * i)
        lines.InsertCellPoint(2 * i + 1)
    poly = vtkPolyData()
    poly.SetPoints(points)
    poly.SetLines(lines)
    actor = actors.lines_actor(poly, FLOOR_RGB)
    actor.GetProperty().SetOpacity(0.7)
    return actor


def _hit_segments(placement: dict | None) -> set[str]:
    """The segments a results ``placements`` entry finds inside the product."""
    if not placement or not placement.get("clearance"):
        return set()
    return {h["segment"] for h in placement["clearance"].get("hits", ())}


def hit_points(manikin: ManikinPlacement, placement: dict | None, manikins=()
               ) -> list[np.ndarray]:
    """The centres of the body's segments inside the product (for the camera to frame)."""
    hits = _hit_segments(placement)
    if not hits:
        return []
    floor_z, tilt = _floor_and_tilt(manikin, placement, manikins)
    return [s.centre for s in placed_body(manikin, floor_z, tilt) if s.name in hits]


def _floor_and_tilt(manikin, placement, manikins) -> tuple[float, float]:
    floor_z = (placement or {}).get("floor_z_mm")
    floor_z = floor_height(manikins or (manikin,)) if floor_z is None else floor_z / 1000.0
    return floor_z, float((placement or {}).get("shank_tilt_deg") or 0.0)


def body_props(manikin: ManikinPlacement, used: set[str], placement: dict | None = None,
               manikins=()) -> tuple[list[vtkProp], vtkActor]:
    """The manikin drawn around the arm(s) ``used``: her body as the placement check has it
    (``placement``: the results' ``placements`` entry, for the floor and the lower legs'
    tilt and the segments inside the product), the arms not in use hanging and her seat
    when seated; and the floor under her (``manikins``: all of them, who share the floor).
    Returns ``(the body's props, the floor grid)``."""
    floor_z, tilt = _floor_and_tilt(manikin, placement, manikins)
    hits = _hit_segments(placement)
    props: list[vtkProp] = []
    segments = placed_body(manikin, floor_z, tilt)
    for s in segments:
        hit = s.name in hits
        props.append(swept_sphere_actor(s, colours.SEVERITY_RGB["problem"] if hit
                                        else colours.BODY_RGB,
                                        HIT_OPACITY if hit else BODY_OPACITY))
    body = manikin.body2world()
    a = manikin.anthropometry
    if manikin.posture == "seated":
        chair = seat(a, float(manikin.position[2]) - floor_z)
        for centre, size in (chair.pan, chair.backrest, chair.column):
            if size.min() > 0:
                props.append(_box_actor(centre, size, body, SEAT_RGB, 0.55))
    props += _hanging_arms(manikin, used)
    lo = np.min([s.centre - s.extent for s in segments], axis=0) - 0.3
    hi = np.max([s.centre + s.extent for s in segments], axis=0) + 0.3
    return props, floor_grid_actor(lo, hi, floor_z)


def _hanging_arms(manikin: ManikinPlacement, used: set[str]) -> list[vtkProp]:
    """The arms not in use, hanging at the sides, slightly forward."""
    a = manikin.anthropometry
    body = manikin.body2world()
    up = body[:3, 2]
    props: list[vtkProp] = []
    for side in ("right", "left"):
        if side in used:
            continue
        s = manikin.shoulder2world(side)[:3, 3]
        lateral = body[:3, 0] * (1.0 if side == "right" else -1.0)
        e = s - up * a.upper_arm_m * 0.99 + lateral * 0.03
        w = e - up * a.forearm_m * 0.94 + body[:3, 1] * 0.08
        for actor in (actors.capsule_actor(s, e, 0.038, colours.BODY_RGB),
                      actors.capsule_actor(e, w, (0.032, 0.024), colours.BODY_RGB)):
            actor.GetProperty().SetOpacity(BODY_OPACITY)
            props.append(actor)
    return props
