"""What a click on a part selects: the whole part, or the smooth patch of faces under it.

A designer tags a control by clicking it in the 3D view; the faces picked are then fitted
with a primitive (:func:`workbench.core.fitting.fit_primitive`). A control such as a knob is
usually its own part in the CAD file, so its whole mesh is the natural pick; on a large part
(a cabinet with a handle moulded into it) only the surface around the click is meant. That
surface is found by region growing: from the clicked face across edge-shared neighbours while
the surface bends less than a threshold between two faces, so a knob's cylindrical side stops
at the sharp edge to its cap, the way CAD's "select tangent faces" does.

Everything is in metres, the mesh's own frame. Pure numpy and trimesh (no Qt, no VTK).
"""

from __future__ import annotations

from collections import deque

import numpy as np

from workbench.core.transforms import is_number

__all__ = [
    "CONTROL_MAX_DIAGONAL_M",
    "DEFAULT_MAX_BEND_DEG",
    "PICK_SCOPES",
    "anchored",
    "default_scope",
    "face_adjacency",
    "face_normals",
    "grow_patch",
    "pick_faces",
]

#: What a pick selects: ``"part"`` (every face of the part's mesh) or ``"patch"`` (the smooth
#: region around the clicked face, :func:`grow_patch`).
PICK_SCOPES: tuple[str, ...] = ("part", "patch")

#: A part whose bounding-box diagonal is below this is taken as a control of its own (a knob,
#: a button, a handle), so a click selects all of it; a larger part (a panel, a housing) is
#: picked by patch. 0.25 m is about the diagonal of a large door handle (200 x 40 x 60 mm is
#: 0.21 m) and well below a cabinet's: an engineering estimate (``docs/sources.md``).
CONTROL_MAX_DIAGONAL_M = 0.25

#: The largest bend between two neighbouring faces that still counts as one smooth surface.
#: A cylinder tessellated with 16 or more facets bends 22.5 deg or less between them, a
#: chamfer or a cap edge 45 deg or more.
DEFAULT_MAX_BEND_DEG = 25.0


# ---------------------------------------------------------------------------------------
# Validation at the boundary
# ---------------------------------------------------------------------------------------
def _check_mesh(vertices, faces) -> tuple[np.ndarray, np.ndarray]:
    try:
        v = np.asarray(vertices, dtype=float)
    except (TypeError, ValueError):
        raise ValueError("vertices: expected an (n, 3) array of floats") from None
    if v.ndim != 2 or v.shape[1] != 3 or v.shape[0] == 0:
        raise ValueError(f"vertices: expected shape (n, 3) with n >= 1, got {v.shape}")
    if not np.all(np.isfinite(v)):
        raise ValueError("vertices: must be finite")
    try:
        f = np.asarray(faces)
    except (TypeError, ValueError):
        raise ValueError("faces: expected an (m, 3) array of vertex indices") from None
    if f.ndim != 2 or f.shape[1] != 3 or f.shape[0] == 0:
        raise ValueError(f"faces: expected shape (m, 3) with m >= 1, got {f.shape}")
    if not np.issubdtype(f.dtype, np.integer):
        raise ValueError("faces: must be integer vertex indices")
    if f.min() < 0 or f.max() >= len(v):
        raise ValueError(f"faces: vertex indices must be in [0, {len(v) - 1}]")
    return v, f.astype(np.int64, copy=False)


def _check_face(seed_face, n_faces: int) -> int:
    if isinstance(seed_face, bool) or not isinstance(seed_face, int | np.integer):
        raise ValueError(f"seed_face: expected an integer face index, got {seed_face!r}")
    i = int(seed_face)
    if not 0 <= i < n_faces:
        raise ValueError(f"seed_face: face index {i} out of range [0, {n_faces - 1}]")
    return i


def _check_positive(value, name: str, upper: float | None = None) -> float:
    if not is_number(value):
        raise ValueError(f"{name}: expected a number, got {value!r}")
    x = float(value)
    if not np.isfinite(x) or x <= 0.0 or (upper is not None and x > upper):
        limit = f" and <= {upper:g}" if upper is not None else ""
        raise ValueError(f"{name}: must be > 0{limit}, got {value!r}")
    return x


# ---------------------------------------------------------------------------------------
# Mesh topology
# ---------------------------------------------------------------------------------------
def face_normals(vertices, faces) -> np.ndarray:
    """``(m, 3)`` unit normals of the triangles (right-hand rule); zero for a degenerate
    (zero-area) triangle, so that it never counts as smooth with a neighbour."""
    v, f = _check_mesh(vertices, faces)
    n = np.cross(v[f[:, 1]] - v[f[:, 0]], v[f[:, 2]] - v[f[:, 0]])
    length = np.linalg.norm(n, axis=1)
    out = np.zeros_like(n)
    ok = length > 0.0
    out[ok] = n[ok] / length[ok, None]
    return out


def face_adjacency(faces) -> np.ndarray:
    """``(k, 2) int`` pairs of faces that share an edge (each pair once).

    trimesh's topology (edges matched by their sorted vertex ids), so it does not depend on
    the winding; an edge shared by more than two faces (non-manifold) joins none of them,
    which is where a CAD export's separate bodies touch.
    """
    import trimesh

    f = np.asarray(faces)
    if f.ndim != 2 or f.shape[1] != 3:
        raise ValueError(f"faces: expected shape (m, 3), got {f.shape}")
    if len(f) == 0:
        return np.zeros((0, 2), dtype=np.int64)
    return np.asarray(trimesh.graph.face_adjacency(faces=f), dtype=np.int64).reshape(-1, 2)


# ---------------------------------------------------------------------------------------
# Picks
# ---------------------------------------------------------------------------------------
def grow_patch(vertices, faces, seed_face, max_bend_deg: float = DEFAULT_MAX_BEND_DEG,
               max_radius_m: float | None = None) -> np.ndarray:
    """The smooth patch of a mesh around a face: region growing across shared edges.

    Breadth-first from ``seed_face``: a neighbour joins when the angle between its normal and
    the normal of the face it is reached from is below ``max_bend_deg`` (the bend is local,
    so a cylinder's side is one patch, although its normals turn all the way round), and,
    with ``max_radius_m``, when its centroid lies within that distance of the seed face's
    centroid (a large smooth panel is then cut to the area around the click).

    Parameters
    ----------
    vertices : (n, 3) float
        Metres.
    faces : (m, 3) int
        Triangles.
    seed_face : int
        The clicked face, an index into ``faces``.
    max_bend_deg : float
        In (0, 180].
    max_radius_m : float, optional
        > 0.

    Returns
    -------
    (k,) int
        Sorted face ids, the seed among them.
    """
    v, f = _check_mesh(vertices, faces)
    seed = _check_face(seed_face, len(f))
    bend = _check_positive(max_bend_deg, "max_bend_deg", upper=180.0)
    radius = None if max_radius_m is None else _check_positive(max_radius_m, "max_radius_m")

    normals = face_normals(v, f)
    pairs = face_adjacency(f)
    # cos of the bend across each shared edge; a degenerate face's zero normal gives 0, a
    # 90 deg bend, so slivers do not bridge a sharp edge
    cos_bend = np.einsum("ij,ij->i", normals[pairs[:, 0]], normals[pairs[:, 1]])
    smooth = pairs[cos_bend > np.cos(np.radians(bend))] if bend < 180.0 else pairs
    allowed = np.ones(len(f), dtype=bool)
    if radius is not None:
        centroids = v[f].mean(axis=1)
        allowed = np.linalg.norm(centroids - centroids[seed], axis=1) <= radius
        smooth = smooth[allowed[smooth[:, 0]] & allowed[smooth[:, 1]]]

    # neighbour lists (CSR) over the smooth edges, both directions
    both = np.concatenate([smooth, smooth[:, ::-1]])
    order = np.argsort(both[:, 0], kind="stable")
    both = both[order]
    starts = np.searchsorted(both[:, 0], np.arange(len(f) + 1))
    seen = np.zeros(len(f), dtype=bool)
    seen[seed] = True
    queue = deque([seed])
    while queue:
        i = queue.popleft()
        for j in both[starts[i]:starts[i + 1], 1]:
            if not seen[j]:
                seen[j] = True
                queue.append(int(j))
    return np.flatnonzero(seen)


def pick_faces(vertices, faces, seed_face, scope: str, *,
               max_bend_deg: float = DEFAULT_MAX_BEND_DEG,
               max_radius_m: float | None = None) -> np.ndarray:
    """The faces a click on ``seed_face`` selects in a scope (:data:`PICK_SCOPES`).

    ``"part"``: every face of the mesh (the part is the control); ``"patch"``:
    :func:`grow_patch` around the clicked face. Returns sorted ``(k,) int`` face ids.
    """
    if scope not in PICK_SCOPES:
        raise ValueError(f"scope: must be one of {', '.join(PICK_SCOPES)}, got {scope!r}")
    v, f = _check_mesh(vertices, faces)
    _check_face(seed_face, len(f))
    if scope == "part":
        return np.arange(len(f), dtype=np.int64)
    return grow_patch(v, f, seed_face, max_bend_deg=max_bend_deg, max_radius_m=max_radius_m)


def default_scope(vertices) -> str:
    """The scope a click on a part starts in: ``"part"`` for a part smaller than
    :data:`CONTROL_MAX_DIAGONAL_M` (its bounding box' diagonal), else ``"patch"``."""
    try:
        v = np.asarray(vertices, dtype=float)
    except (TypeError, ValueError):
        raise ValueError("vertices: expected an (n, 3) array of floats") from None
    if v.ndim != 2 or v.shape[1] != 3 or v.shape[0] == 0:
        raise ValueError(f"vertices: expected shape (n, 3) with n >= 1, got {v.shape}")
    if not np.all(np.isfinite(v)):
        raise ValueError("vertices: must be finite")
    diagonal = float(np.linalg.norm(v.max(axis=0) - v.min(axis=0)))
    return "part" if diagonal < CONTROL_MAX_DIAGONAL_M else "patch"


def anchored(primitive, anchor_m):
    """A primitive fitted to a patch, put where the person clicked when its kind has no
    place of its own: a push point fitted to a flat patch sits at the patch's centroid,
    which on a large face (a button on a cabinet's front) is nowhere near the click; it
    moves to the click projected onto the fitted plane. Other kinds (a cylinder, a sphere,
    a box) are located by their own surface and come back unchanged.

    Parameters
    ----------
    primitive : Primitive
    anchor_m : (3,) float
        The picked position, metres, product frame.
    """
    from workbench.core.primitives import PushPoint

    a = np.asarray(anchor_m, dtype=float).reshape(-1)
    if a.shape != (3,) or not np.all(np.isfinite(a)):
        raise ValueError(f"anchor_m: expected 3 finite numbers, got {anchor_m!r}")
    if not isinstance(primitive, PushPoint):
        return primitive
    n = np.asarray(primitive.normal, dtype=float)
    p0 = np.asarray(primitive.position, dtype=float)
    return PushPoint(a - float(np.dot(a - p0, n)) * n, n)

