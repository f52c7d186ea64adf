"""Compiled loops over triangle soups, for :mod:`workbench.io._mesh_clean`.

numba kernels, each a single pass where numpy needs a sort or several temporary arrays:
reading a 1.27M-facet STL spent a second sorting its 3.8M vertices to merge them, and a
collision copy of it is made by one pass of vertex clustering. The kernels touch no Python
object and release the GIL (``nogil``), so the GUI thread runs while a worker thread loads a
big product; they are cached on disk (``cache``), compiled once per install.

Every kernel takes and returns plain arrays; the meaning of each result is documented by
the public function in :mod:`workbench.io._mesh_clean` that calls it.
"""

from __future__ import annotations

import os

import numpy as np
from numba import njit

#: Per-process salt of the row hash: the output never depends on it (groups are numbered
#: by first appearance), but a file crafted to make every row collide in the hash table
#: cannot know it. A table that still probes too long gives up (``ok`` False) and the
#: caller groups by sorting instead, so no input makes the grouping quadratic.
SALT = np.uint64(int.from_bytes(os.urandom(8), "little"))
MAX_PROBES_PER_ROW = 32


@njit(cache=True, nogil=True)
def _mix(h):
    """SplitMix64's finaliser: every input bit moves every output bit."""
    h ^= h >> np.uint64(30)
    h *= np.uint64(0xBF58476D1CE4E5B9)
    h ^= h >> np.uint64(27)
    h *= np.uint64(0x94D049BB133111EB)
    h ^= h >> np.uint64(31)
    return h


@njit(cache=True, nogil=True)
def group_rows(rows, salt, max_probes_per_row):
    """Group equal rows of a (n, k) uint64 array with an open-addressing hash table.

    Returns ``(first, group, ok)``: the first row of every group in order of first
    appearance, every row's group, and False if the table probed more than
    ``max_probes_per_row`` slots per row on average (the results are then meaningless).
    """
    n, width = rows.shape
    size = 16
    while size < 2 * n:
        size *= 2
    mask = np.uint64(size - 1)
    table = np.full(size, -1, np.int64)
    group = np.empty(n, np.int64)
    first = np.empty(n, np.int64)
    groups = 0
    budget = max_probes_per_row * n
    for i in range(n):
        h = salt
        for c in range(width):
            h = _mix(h ^ rows[i, c])
        slot = np.int64(h & mask)
        while True:
            j = table[slot]
            if j < 0:
                table[slot] = i
                group[i] = groups
                first[groups] = i
                groups += 1
                break
            same = True
            for c in range(width):
                if rows[j, c] != rows[i, c]:
                    same = False
                    break
            if same:
                group[i] = group[j]
                break
            slot = (slot + 1) & (size - 1)
            budget -= 1
            if budget < 0:
                return first[:0].copy(), group, False
    return first[:groups].copy(), group, True


@njit(cache=True, nogil=True)
def degenerate_faces(vertices, faces, tol):
    """True where a face repeats a vertex or its height (twice its area over its longest
    edge) is at most ``tol``."""
    m = faces.shape[0]
    out = np.empty(m, np.bool_)
    for f in range(m):
        a, b, c = faces[f, 0], faces[f, 1], faces[f, 2]
        if a == b or b == c or c == a:
            out[f] = True
            continue
        e0 = vertices[b] - vertices[a]
        e1 = vertices[c] - vertices[b]
        e2 = vertices[a] - vertices[c]
        nx = e0[1] * (-e2[2]) - e0[2] * (-e2[1])
        ny = e0[2] * (-e2[0]) - e0[0] * (-e2[2])
        nz = e0[0] * (-e2[1]) - e0[1] * (-e2[0])
        twice_area = np.sqrt(nx * nx + ny * ny + nz * nz)
        longest = max(e0 @ e0, e1 @ e1, e2 @ e2)
        out[f] = twice_area <= tol * np.sqrt(longest)
    return out


@njit(cache=True, nogil=True)
def cell_quadrics(vertices, faces, vertex_cell, n_cells):
    """Sum, per cell, the area-weighted plane quadrics of the faces around its vertices
    (Lindstrom 2000): ``(A (c, 3, 3), b (c, 3))`` with the error of a point x in the cell
    ``x'Ax + 2b'x + const``, and the mean of its vertices ``(c, 3)``."""
    a_sum = np.zeros((n_cells, 3, 3))
    b_sum = np.zeros((n_cells, 3))
    mean = np.zeros((n_cells, 3))
    count = np.zeros(n_cells)
    for v in range(vertices.shape[0]):
        c = vertex_cell[v]
        mean[c] += vertices[v]
        count[c] += 1.0
    for c in range(n_cells):
        mean[c] /= count[c]
    for f in range(faces.shape[0]):
        p0 = vertices[faces[f, 0]]
        e0 = vertices[faces[f, 1]] - p0
        e1 = vertices[faces[f, 2]] - p0
        n = np.array([e0[1] * e1[2] - e0[2] * e1[1],
                      e0[2] * e1[0] - e0[0] * e1[2],
                      e0[0] * e1[1] - e0[1] * e1[0]])
        twice_area = np.sqrt(n @ n)
        if twice_area == 0.0:
            continue
        n /= twice_area
        d = -(n @ p0)
        w = 0.5 * twice_area
        for k in range(3):
            c = vertex_cell[faces[f, k]]
            for i in range(3):
                b_sum[c, i] += w * n[i] * d
                for j in range(3):
                    a_sum[c, i, j] += w * n[i] * n[j]
    return a_sum, b_sum, mean


@njit(cache=True, nogil=True)
def _det3(a):
    return (a[0, 0] * (a[1, 1] * a[2, 2] - a[1, 2] * a[2, 1])
            - a[0, 1] * (a[1, 0] * a[2, 2] - a[1, 2] * a[2, 0])
            + a[0, 2] * (a[1, 0] * a[2, 1] - a[1, 1] * a[2, 0]))


@njit(cache=True, nogil=True)
def cell_representatives(a_sum, b_sum, mean, low, high, regularisation):
    """The point of each cell that minimises its quadric plus ``regularisation`` times the
    quadric's scale times the squared distance to the cell's mean (so a flat cell gets its
    mean projected onto the plane, an edge cell a point on the edge), clamped into the cell
    box ``[low, high]`` so that no vertex moves further than the cell's diagonal."""
    n = a_sum.shape[0]
    out = np.empty((n, 3))
    for c in range(n):
        a = a_sum[c].copy()
        lam = regularisation * (a[0, 0] + a[1, 1] + a[2, 2]) + 1e-30
        for i in range(3):
            a[i, i] += lam
        rhs = -b_sum[c] + lam * mean[c]
        det = _det3(a)
        x = mean[c].copy()
        if np.isfinite(det) and abs(det) > 1e-300:
            for i in range(3):  # Cramer's rule
                ai = a.copy()
                ai[:, i] = rhs
                x[i] = _det3(ai) / det
        for i in range(3):
            out[c, i] = min(max(x[i], low[c, i]), high[c, i])
    return out
