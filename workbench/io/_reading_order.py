"""A multi-body mesh's bodies as parts, named in the order a person reads them.

One mesh file often holds many controls as separate bodies: a keypad's 74 key caps, a set
of knobs. ``load_mesh(split="components")`` makes each connected component a part, and a
designer has to find "the third key of the second row" among them, so the parts are named
as a person reads the product, not in the order an exporter wrote the triangles: rows from
top to bottom, each row left to right, in the mesh's main plane.

The main plane is the one across the two largest extents of the whole mesh's bounding box,
in the file's own axes (CAD exports a keypad or a panel square to them) before any
placement, so that moving the product renames nothing. "Up" and "right" in it follow the
product frame the workbench reads every file in (x to the person's right, y away from them,
z up; a file's own up-axis convention is not applied, ``workbench.io.meshes``):

- lying flat (thinnest along z, a keyboard on a desk): the top row is the one farthest
  from the person (+y), right is +x, as the person reads it from the front;
- standing, facing the person (thinnest along y, a panel): up is +z, right is +x;
- standing sideways (thinnest along x): up is +z, right is +y.

A body belongs to a row when their centres each lie within the other's extent along up
(a row of keys of different sizes, a knob beside a smaller one); bodies in a row go by
their centres along right. The names are ``<stem> 1``, ``<stem> 2``... when all the bodies
make one row, and ``<stem> row 2 #3`` (the third from the left in the second row from
the top) otherwise. They depend only on the file, so a layout's ``node`` keeps finding
its part.

No Qt and no VTK here.
"""

from __future__ import annotations

import numpy as np

#: For the axis the mesh is thinnest along (x, y, z): its "up" and "right" axes.
_UP_RIGHT = {0: (2, 1), 1: (2, 0), 2: (1, 0)}
#: Extents within this share of each other count as equal: then z is the thinnest (a
#: square keypad lies flat), then y.
_SAME_EXTENT = 1e-9


def _thinnest_axis(low: np.ndarray, high: np.ndarray) -> int:
    extent = high.max(axis=0) - low.min(axis=0)
    scale = max(float(extent.max()), 1e-300)
    for axis in (2, 1, 0):
        if extent[axis] <= extent.min() + _SAME_EXTENT * scale:
            return axis
    return 2  # pragma: no cover - one of the three is the minimum


def reading_order(low: np.ndarray, high: np.ndarray) -> list[tuple[int, int, int]]:
    """The bodies in reading order, as ``(body, row, place)``, row and place from 1.

    Parameters
    ----------
    low, high : (n, 3) float
        Each body's bounding-box corners, in the file's frame.
    """
    low, high = np.asarray(low, dtype=float), np.asarray(high, dtype=float)
    if len(low) == 0:
        return []
    up, right = _UP_RIGHT[_thinnest_axis(low, high)]
    centre = (low + high) / 2
    order = sorted(range(len(low)), key=lambda i: (-centre[i, up], centre[i, right], i))
    rows: list[list[int]] = []
    for i in order:
        for row in rows:
            first = row[0]
            if (low[first, up] <= centre[i, up] <= high[first, up]
                    and low[i, up] <= centre[first, up] <= high[i, up]):
                row.append(i)
                break
        else:
            rows.append([i])
    out = []
    for r, row in enumerate(rows, start=1):
        for place, i in enumerate(sorted(row, key=lambda i: (centre[i, right], i)), start=1):
            out.append((i, r, place))
    return out


def reading_names(stem: str, order: list[tuple[int, int, int]]) -> list[str]:
    """The names of the bodies in ``order`` (:func:`reading_order`), in that order."""
    if all(row == 1 for _, row, _ in order):
        return [f"{stem} {place}" for _, _, place in order]
    return [f"{stem} row {row} #{place}" for _, row, place in order]
