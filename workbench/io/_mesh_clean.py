"""Small pure functions that clean triangle soups, used by :mod:`workbench.io.meshes`.

Every function takes and returns plain arrays, in the spirit of trimesh's ``grouping`` and
``triangles`` modules, so that each cleaning step can be tested and counted on its own:
the loader turns the counts into the human-readable ``LoadedMesh.report``.

All coordinates here are already in metres; the tolerance is one absolute length.
"""

from __future__ import annotations

import numpy as np

from workbench.io import _mesh_kernels as kernels

#: Vertices closer than this (per axis, in metres) are one vertex.  One nanometre is far
#: below any CAD or scan tolerance yet above the float32 noise of a part a metre across,
#: so it merges what exporters duplicated (STL facets, cascadio's per-B-rep-face
#: vertices, UV seams) and nothing a designer drew.
MERGE_TOLERANCE_M = 1e-9

#: Coordinates beyond this magnitude (metres) are refused: no product is 1000 km across,
#: such numbers are garbage or a unit error, and they would overflow the integer grid
#: that :func:`merge_duplicate_vertices` snaps to.
MAX_COORDINATE_M = 1e6

#: How strongly :func:`cluster_vertices` pulls a cube's point towards the mean of its
#: vertices, relative to the planes' weight: enough to pick one point where the planes
#: leave a line or a plane free (a flat or an edge cube), too little to move a point the
#: planes fix (a corner) by more than a millionth of its distance from the mean (a
#: nanometre in a millimetre cube), and the 3 x 3 solve stays well conditioned (1e6).
CLUSTER_REGULARISATION = 1e-6


def _group_rows_sorted(rows: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Group equal integer rows by a stable lexicographic sort: the first index of every
    group in order of first appearance, and each row's group. O(n log n) whatever the
    rows; :func:`group_rows` falls back to it when its hash table probes too long."""
    order = np.lexsort(rows.T[::-1])
    ordered = rows[order]
    starts = np.ones(len(rows), dtype=bool)
    starts[1:] = (ordered[1:] != ordered[:-1]).any(axis=1)
    sorted_group = np.cumsum(starts) - 1
    first = order[starts]  # the stable sort puts each group's lowest index first
    by_appearance = np.argsort(first, kind="stable")
    rank = np.empty_like(by_appearance)
    rank[by_appearance] = np.arange(len(by_appearance))
    group = np.empty(len(rows), dtype=np.int64)
    group[order] = rank[sorted_group]
    return first[by_appearance], group


def group_rows(rows: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Group equal rows of an integer array: ``(first, group)``, the first index of every
    group in order of first appearance and each row's group number.

    One pass of a hash table (:func:`workbench.io._mesh_kernels.group_rows`, 0.15 s for the
    3.8M vertices of a 1.27M-facet STL where a sort of a 64-bit row hash took 0.7 s), exact
    (rows are compared, not only hashed); rows that probe the table too long are grouped
    by a sort instead.
    """
    rows = np.ascontiguousarray(rows, dtype=np.int64)
    if rows.ndim != 2:
        raise ValueError(f"rows must be 2-D, got shape {rows.shape}")
    if len(rows) == 0:
        return np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.int64)
    first, group, ok = kernels.group_rows(
        rows.view(np.uint64), kernels.SALT, kernels.MAX_PROBES_PER_ROW
    )
    if ok:
        return first, group
    return _group_rows_sorted(rows)


def merge_duplicate_vertices(
    vertices: np.ndarray, faces: np.ndarray, tol: float = MERGE_TOLERANCE_M
) -> tuple[np.ndarray, np.ndarray, int]:
    """Merge vertices that share a position, keeping the first occurrence's order.

    Positions are snapped to a grid of ``tol`` and compared as integers, which is exact
    and O(n); two points within ``tol`` of each other but on both sides of a grid
    line stay apart, which is harmless for the duplicates exporters write.

    Parameters
    ----------
    vertices : (n, 3) float
        Positions in metres, all finite and within :data:`MAX_COORDINATE_M`.
    faces : (m, 3) int
        Indices into ``vertices``.
    tol : float
        Grid spacing in metres.

    Returns
    -------
    vertices : (k, 3) float
        The first vertex of every group, in the order the groups first appear.
    faces : (m, 3) int64
        ``faces`` re-indexed into the merged vertices.
    n_merged : int
        ``n - k``, how many vertices were folded into another.
    """
    n = len(vertices)
    if n == 0:
        return vertices, faces.astype(np.int64), 0
    first, group = group_rows(np.round(vertices / tol).astype(np.int64))
    merged = vertices[first]
    return merged, group[faces].astype(np.int64), n - len(merged)


def degenerate_face_mask(
    vertices: np.ndarray, faces: np.ndarray, tol: float = MERGE_TOLERANCE_M
) -> np.ndarray:
    """Say which faces have no area: a repeated vertex, or a height below ``tol``.

    The height test (twice the area over the longest edge) rather than an area test keeps
    the criterion a length, the same as the merge tolerance, so it does not depend on how
    large the triangle is.

    Parameters
    ----------
    vertices : (n, 3) float
        Positions in metres.
    faces : (m, 3) int
        Indices into ``vertices``.
    tol : float
        Heights at or below this (metres) count as zero.

    Returns
    -------
    (m,) bool
        True for every degenerate face.
    """
    if len(faces) == 0:
        return np.zeros(0, dtype=bool)
    return kernels.degenerate_faces(
        np.ascontiguousarray(vertices, dtype=np.float64),
        np.ascontiguousarray(faces, dtype=np.int64),
        float(tol),
    )


def remove_unreferenced_vertices(
    vertices: np.ndarray, faces: np.ndarray
) -> tuple[np.ndarray, np.ndarray, int]:
    """Drop vertices that no face uses, keeping the order of the rest.

    Parameters
    ----------
    vertices : (n, 3) float
    faces : (m, 3) int

    Returns
    -------
    vertices : (k, 3) float
    faces : (m, 3) int64
        Re-indexed into the kept vertices.
    n_removed : int
        ``n - k``.
    """
    used = np.zeros(len(vertices), dtype=bool)
    used[faces.reshape(-1)] = True
    new_index = np.cumsum(used) - 1
    return vertices[used], new_index[faces].astype(np.int64), int(len(vertices) - used.sum())


def face_components(faces: np.ndarray, n_vertices: int) -> tuple[int, np.ndarray]:
    """Label faces by the connected component (faces sharing vertices) they belong to.

    Components are numbered in the order of their first face, so labels follow the file
    and do not change when an unrelated part of the mesh is edited.

    Parameters
    ----------
    faces : (m, 3) int
        Indices into a vertex array of length ``n_vertices``, after merging duplicates
        (otherwise every STL facet is its own component).
    n_vertices : int

    Returns
    -------
    n_components : int
    labels : (m,) int64
        Component of every face, 0 for the component of face 0.
    """
    # Imported here: only split="components" needs scipy, and importing the loaders
    # should stay cheap for the GUI's start-up.
    import scipy.sparse
    from scipy.sparse.csgraph import connected_components

    if len(faces) == 0:
        return 0, np.zeros(0, dtype=np.int64)
    edges = np.concatenate([faces[:, [0, 1]], faces[:, [1, 2]]])
    graph = scipy.sparse.coo_matrix(
        (np.ones(len(edges), dtype=np.int8), (edges[:, 0], edges[:, 1])),
        shape=(n_vertices, n_vertices),
    )
    _, vertex_labels = connected_components(graph, directed=False)
    raw = vertex_labels[faces[:, 0]]
    _, first = np.unique(raw, return_index=True)
    order = np.argsort(first, kind="stable")
    rank = np.empty(raw.max() + 1, dtype=np.int64)
    rank[np.unique(raw)[order]] = np.arange(len(order))
    return len(order), rank[raw]


def cluster_vertices(
    vertices: np.ndarray, faces: np.ndarray, cell: float
) -> tuple[np.ndarray, np.ndarray]:
    """Simplify a triangle mesh by quadric vertex clustering (Lindstrom, "Out-of-core
    simplification of large polygonal models", SIGGRAPH 2000).

    Space is cut into cubes of side ``cell``; all the vertices in one cube become one, at
    the point that best fits the planes of the faces around them (the cube's summed plane
    quadrics, lightly pulled towards the vertices' mean where they do not fix a point), held
    inside the cube. Faces whose corners fall in fewer than three cubes vanish, and repeats
    are kept once. One pass, O(n).

    What it guarantees: every vertex moves by less than the cube's diagonal,
    ``cell * sqrt(3)``, so each face's image is that close to it, point for point; the
    collision copy is that close to the full surface wherever the surface is covered by
    the faces that remain. What it does not keep: orientation consistency and manifoldness
    where a cube holds two sheets (both sides of a wall thinner than a cube meet in the
    middle), which the collision queries do not need.

    Parameters
    ----------
    vertices : (n, 3) float
        Positions, in the unit of ``cell``.
    faces : (m, 3) int
    cell : float
        The cube's side, > 0.

    Returns
    -------
    vertices : (k, 3) float64
        One per cube that a remaining face uses.
    faces : (p, 3) int64
        Distinct faces (as vertex sets) with three distinct cubes and a non-zero area.
    """
    vertices = np.ascontiguousarray(vertices, dtype=np.float64)
    faces = np.ascontiguousarray(faces, dtype=np.int64)
    if not cell > 0.0:
        raise ValueError(f"cell must be positive, got {cell!r}")
    if len(faces) == 0:
        return np.zeros((0, 3)), np.zeros((0, 3), dtype=np.int64)
    low = vertices.min(axis=0)
    cube = np.floor((vertices - low) / cell).astype(np.int64)
    first, vertex_cell = group_rows(cube)
    a_sum, b_sum, mean = kernels.cell_quadrics(vertices, faces, vertex_cell, len(first))
    cube_low = low + cube[first] * cell
    points = kernels.cell_representatives(
        a_sum, b_sum, mean, cube_low, cube_low + cell, CLUSTER_REGULARISATION
    )
    cells = vertex_cell[faces]
    distinct = (cells[:, 0] != cells[:, 1]) & (cells[:, 1] != cells[:, 2]) & (
        cells[:, 2] != cells[:, 0]
    )
    cells = cells[distinct]
    if len(cells):
        kept, _ = group_rows(np.sort(cells, axis=1))
        cells = cells[kept]
        cells = cells[~degenerate_face_mask(points, cells, tol=cell * 1e-6)]
    points, cells, _ = remove_unreferenced_vertices(points, cells)
    return points, cells
