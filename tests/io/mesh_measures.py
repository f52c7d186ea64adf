"""What a user relies on in a mesh, measured independently of any mesh library.

Triangulations change between releases of the libraries that make or read them (manifold3d's
booleans, cascadio's tessellation, trimesh's processing), so tests compare what survives a
re-triangulation: bounds, enclosed volume, surface area and closedness, within tolerances.
Plain numpy, written here so that the expected values do not come from the code under test.
"""

from __future__ import annotations

import numpy as np


def surface_area(vertices, faces) -> float:
    """Total triangle area (m^2)."""
    v = np.asarray(vertices, dtype=float)[np.asarray(faces)]
    return float(0.5 * np.linalg.norm(np.cross(v[:, 1] - v[:, 0], v[:, 2] - v[:, 0]),
                                      axis=1).sum())


def enclosed_volume(vertices, faces) -> float:
    """Signed volume (m^3) by the divergence theorem: positive for a closed mesh whose faces
    wind counter-clockwise seen from outside."""
    v = np.asarray(vertices, dtype=float)[np.asarray(faces)]
    return float(np.einsum("ij,ij->i", v[:, 0], np.cross(v[:, 1], v[:, 2])).sum() / 6.0)


def is_closed(faces) -> bool:
    """Every edge is used exactly twice, once in each direction (closed and consistently
    oriented)."""
    f = np.asarray(faces, dtype=np.int64)
    directed = np.concatenate([f[:, [0, 1]], f[:, [1, 2]], f[:, [2, 0]]])
    keys = set(map(tuple, directed.tolist()))
    if len(keys) != len(directed):
        return False  # an edge used twice in the same direction
    return all((b, a) in keys for a, b in keys)


def surface_points(vertices, faces, n, rng):
    """``n`` points uniformly on a triangle surface (area-weighted, uniform barycentric)."""
    tri = np.asarray(vertices)[np.asarray(faces)]
    area = 0.5 * np.linalg.norm(np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]), axis=1)
    pick = rng.choice(len(tri), size=n, p=area / area.sum())
    r1, r2 = rng.random(n), rng.random(n)
    flip = r1 + r2 > 1.0
    r1[flip], r2[flip] = 1.0 - r1[flip], 1.0 - r2[flip]
    t = tri[pick]
    return t[:, 0] + r1[:, None] * (t[:, 1] - t[:, 0]) + r2[:, None] * (t[:, 2] - t[:, 0])
