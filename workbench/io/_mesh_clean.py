"""Small pure functions that clean triangle soups, used by :mod:`workbench.io.meshes`.

Every function takes and returns plain arrays, in the spirit of trimesh's ``grouping`` and
``triangles`` modules, so that each cleaning step can be tested and counted on its own:
the loader turns the counts into the human-readable ``LoadedMesh.report``.

All coordinates here are already in metres; the tolerance is one absolute length.
"""

from __future__ import annotations

import numpy as np

#: Vertices closer than this (per axis, in metres) are one vertex.  One nanometre is far
#: below any CAD or scan tolerance yet above the float32 noise of a part a metre across,
#: so it merges what exporters duplicated (STL facets, cascadio's per-B-rep-face
#: vertices, UV seams) and nothing a designer drew.
MERGE_TOLERANCE_M = 1e-9

#: Coordinates beyond this magnitude (metres) are refused: no product is 1000 km across,
#: such numbers are garbage or a unit error, and they would overflow the integer grid
#: that :func:`merge_duplicate_vertices` snaps to.
MAX_COORDINATE_M = 1e6


def _group_rows(grid: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Group equal integer rows: the first index of every group and each row's group.

    A stable lexicographic sort is used rather than ``np.unique(axis=0)``, which compares
    rows as byte strings: 1.8 s against 10 s for the 3.9M vertices of a 1.3M-facet STL.
    Groups come out in sorted order; each starts at its lowest row index.
    """
    order = np.lexsort(grid.T[::-1])
    ordered = grid[order]
    starts = np.ones(len(grid), dtype=bool)
    starts[1:] = (ordered[1:] != ordered[:-1]).any(axis=1)
    inverse = np.empty(len(grid), dtype=np.int64)
    inverse[order] = np.cumsum(starts) - 1
    return order[starts], inverse


#: Odd 64-bit multipliers of :func:`_group_rows_hashed`'s row hash (from SplitMix64).
_HASH_MULTIPLIERS = np.array(
    [0x9E3779B97F4A7C15, 0xBF58476D1CE4E5B9, 0x94D049BB133111EB], dtype=np.uint64
)


def _group_rows_hashed(grid: np.ndarray) -> tuple[np.ndarray, np.ndarray] | None:
    """Like :func:`_group_rows` but by one stable sort of a 64-bit hash of each row: the
    same groups with the same first rows and row-to-group map up to the groups' numbering
    (here in hash order); ``None`` if two different rows share a hash, which the caller
    then resolves exactly. About 0.6 s against 1.0 s for the 2.6M vertices of an 874k-facet
    STL (``tests/bench/bench_big_product.py``).
    """
    g = grid.view(np.uint64)  # two's complement: equal rows, equal words
    m = _HASH_MULTIPLIERS
    with np.errstate(over="ignore"):
        key = g[:, 0] * m[0] + g[:, 1] * m[1] + g[:, 2] * m[2]
        key ^= key >> np.uint64(31)
    order = np.argsort(key, kind="stable")
    ordered_key = key[order]
    starts = np.empty(len(grid), dtype=bool)
    starts[:1] = True
    np.not_equal(ordered_key[1:], ordered_key[:-1], out=starts[1:])
    inside = ~starts[1:]
    for column in range(3):
        values = grid[:, column][order]
        if np.any(inside & (values[1:] != values[:-1])):
            return None  # a hash collision inside a run: different rows, one hash
    inverse = np.empty(len(grid), dtype=np.int64)
    inverse[order] = np.cumsum(starts) - 1
    return order[starts], inverse


def merge_duplicate_vertices(
    vertices: np.ndarray, faces: np.ndarray, tol: float = MERGE_TOLERANCE_M
) -> tuple[np.ndarray, np.ndarray, int]:
    """Merge vertices that share a position, keeping the first occurrence's order.

    Positions are snapped to a grid of ``tol`` and compared as integers, which is exact
    and O(n log n); two points within ``tol`` of each other but on both sides of a grid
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
    grid = np.round(vertices / tol).astype(np.int64)
    grouped = _group_rows_hashed(grid)
    first, inverse = grouped if grouped is not None else _group_rows(grid)
    # Renumber the groups by first appearance, so that a clean mesh comes back unchanged
    # and the output does not depend on how the groups happened to sort.
    order = np.argsort(first, kind="stable")
    rank = np.empty_like(order)
    rank[order] = np.arange(len(order))
    merged = vertices[first[order]]
    return merged, rank[inverse][faces].astype(np.int64), n - len(merged)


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
    repeated = (
        (faces[:, 0] == faces[:, 1]) | (faces[:, 1] == faces[:, 2]) | (faces[:, 2] == faces[:, 0])
    )
    tri = vertices[faces]
    e0 = tri[:, 1] - tri[:, 0]
    e1 = tri[:, 2] - tri[:, 1]
    e2 = tri[:, 0] - tri[:, 2]
    twice_area = np.linalg.norm(np.cross(e0, -e2), axis=1)
    longest = np.sqrt(np.max([np.einsum("ij,ij->i", e, e) for e in (e0, e1, e2)], axis=0))
    return repeated | (twice_area <= tol * longest)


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
