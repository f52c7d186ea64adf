"""Collision copies of big parts: vertex clustering first (a bound on the error), quadric
edge collapse in a child where that is not enough (:func:`decimate`).

No Qt and no VTK here.
"""

from __future__ import annotations

import importlib
import importlib.metadata
import importlib.util
from collections.abc import Callable

import numpy as np

from workbench.io import _loader_runner, _pymeshlab_runner
from workbench.io import _mesh_clean as clean
from workbench.io.mesh_formats import LOAD_MEMORY_LIMIT_MB, MeshError, MeshPart

#: The cube of :func:`decimate`'s first pass, vertex clustering (m). No vertex moves by
#: more than its diagonal, 0.87 mm: under half the collision tolerance
#: (:data:`workbench.io.geometry.COLLISION_TOLERANCE_M`, 2 mm), leaving the rest to the
#: quadric pass that follows where clustering alone does not reach the target. Half a
#: millimetre keeps what a hand meets on a control (a 1 mm rib, a knurl's 0.5 mm pitch
#: collapses to its mean surface) and takes a CAD exporter's dense STL to what its shape
#: needs: a 1.27M-face panel to 41,781 faces, a 1.08M-face knob to 9,328.
CLUSTER_CELL_M = 0.5e-3


#: Wall-clock limit for one decimation (s), for each of its child processes. A 1.27M-face
#: part took 5.5-11.5 s to 50,000 faces on a loaded 2-core machine (pymeshlab alone 30-59 s).
DECIMATE_TIMEOUT_S = 300.0


#: fast-simplification's aggressiveness (its own default): its collapse threshold grows as
#: ``1e-9 * (iteration + 3) ** aggression`` in squared working units.
DECIMATE_AGGRESSION = 7.0


#: The working unit of the decimation (m): the part is centred and scaled to millimetres
#: first, because fast-simplification's thresholds are absolute; in metres its first pass
#: would already accept errors of about a millimetre, in any order.
DECIMATE_UNIT_M = 1e-3


def decimate(
    part: MeshPart, target_faces: int, *, timeout_s: float = DECIMATE_TIMEOUT_S
) -> MeshPart:
    """A copy of ``part`` with at most ``target_faces`` faces, for the collision checks.

    First quadric vertex clustering in cubes of :data:`CLUSTER_CELL_M`
    (:func:`workbench.io._mesh_clean.cluster_vertices`): one compiled pass in this process
    (0.25 s for 1.27M faces, the GIL released), which moves no vertex by more than the
    cube's diagonal (0.87 mm) and takes the dense tessellation of CAD surfaces to what
    their shape needs. Only where that is still above the target (a large, finely shaped
    part), quadric edge collapse by fast-simplification (the decimator trimesh uses) takes
    the clustered copy the rest of the way, in a child process with a timeout, on the part
    centred and in millimetres (:data:`DECIMATE_UNIT_M`). A child and not this process: the
    library keeps its mesh in global variables (two threads decimating at once would mix
    them), holds the GIL for the whole simplification, and cannot be stopped from outside.
    Where fast-simplification stops above the target (its collapses must keep every angle
    above 2.6 deg, which long thin CAD strips can block), pymeshlab's quadric edge collapse
    with planar quadrics finishes the job, in its own child.

    Parameters
    ----------
    part : MeshPart
        Left untouched (it is immutable); returned as it is when it already has at most
        ``target_faces`` faces.
    target_faces : int
        Upper bound on the faces of the result, at least 4.
    timeout_s : float
        Wall-clock limit for each child (the decimation, and pymeshlab's if needed).

    Returns
    -------
    MeshPart
        Same name and colour; the shape is approximated, so keep the full mesh for the
        final exact checks. Clustering alone bounds the error by the cube's diagonal; a
        quadric pass after it minimises the error, it does not cap it. Measured
        (``docs/performance.md``, "A big product"), against the stated tolerance
        :data:`workbench.io.geometry.COLLISION_TOLERANCE_M` (2 mm).

    Raises
    ------
    MeshError
        When the quadric pass is needed and fast-simplification is missing, crashes, runs
        out of time or returns no faces, or stops above the target and pymeshlab is
        missing, fails or cannot reach it either; the message names the part.
    """
    if not isinstance(part, MeshPart):
        raise TypeError(f"decimate needs a MeshPart, got {type(part).__name__}")
    if isinstance(target_faces, bool) or not isinstance(target_faces, int | np.integer):
        raise MeshError(f"part {part.name!r}: target_faces must be an int, got {target_faces!r}")
    if target_faces < 4:
        raise MeshError(f"part {part.name!r}: target_faces must be at least 4, got {target_faces}")
    if len(part.faces) <= target_faces:
        return part

    def error(problem: str) -> MeshError:
        return MeshError(f"part {part.name!r}: decimating to {target_faces} faces: {problem}")

    vertices, faces = clean.cluster_vertices(part.vertices, part.faces, CLUSTER_CELL_M)
    if len(faces) == 0:  # a part smaller than a cube: leave it all to the quadric pass
        vertices, faces = part.vertices, part.faces
    if len(faces) > target_faces:
        vertices, faces = _quadric_decimate(vertices, faces, int(target_faces), timeout_s,
                                            error)
    vertices, faces, _ = clean.remove_unreferenced_vertices(vertices, faces)
    try:
        return MeshPart(part.name, vertices, faces, part.colour)
    except ValueError as exc:
        raise error(f"the decimation returned a broken mesh ({exc})") from None


def _quadric_decimate(
    vertices: np.ndarray,
    faces: np.ndarray,
    target_faces: int,
    timeout_s: float,
    error: Callable[[str], MeshError],
) -> tuple[np.ndarray, np.ndarray]:
    """fast-simplification, then pymeshlab where it stops above the target, both in a
    child, on the mesh centred and in millimetres; the result in the input's frame."""
    centre = 0.5 * (vertices.min(axis=0) + vertices.max(axis=0))
    scale = 1.0 / DECIMATE_UNIT_M
    vertices, faces = _fast_simplify(
        (vertices - centre) * scale, faces, target_faces, timeout_s, error
    )
    if len(faces) > target_faces:
        meshes = _pymeshlab_runner.run_job(
            {"op": "decimate", "target_faces": target_faces},
            timeout_s=timeout_s,
            what=f"pymeshlab decimation (fast-simplification stopped at {len(faces)} faces)",
            error=error,
            inputs={"vertices": vertices, "faces": faces},
        )
        _, vertices, faces = meshes[0]
        if len(faces) > target_faces:
            raise error(f"pymeshlab stopped at {len(faces)} faces")
    if len(faces) == 0:
        raise error("the decimation left no faces")
    return vertices / scale + centre, faces


def _fast_simplify(
    vertices: np.ndarray,
    faces: np.ndarray,
    target_faces: int,
    timeout_s: float,
    error: Callable[[str], MeshError],
) -> tuple[np.ndarray, np.ndarray]:
    """fast-simplification's quadric edge collapse in a child process, with the native
    readers' time and memory limits (:mod:`workbench.io._loader_runner`);
    ``(vertices (k, 3) float64, faces (m, 3) int64)``, ``m`` possibly above the target."""
    if importlib.util.find_spec("fast_simplification") is None:
        raise error("fast-simplification is not installed: pip install fast-simplification")
    arrays = {"vertices": np.ascontiguousarray(vertices, dtype=np.float64),
              "faces": np.ascontiguousarray(faces, dtype=np.int64)}

    def read(out: str, _output: str) -> tuple[np.ndarray, np.ndarray]:
        with np.load(out, allow_pickle=False) as data:
            return data["vertices_0"], data["faces_0"].astype(np.int64)

    return _loader_runner.run_job(
        {"op": "simplify", "target_faces": int(target_faces),
         "aggression": float(DECIMATE_AGGRESSION)},
        read,
        timeout_s=timeout_s,
        memory_limit_bytes=LOAD_MEMORY_LIMIT_MB * 2**20,
        what="fast-simplification decimation",
        error=error,
        write_inputs=lambda path: np.savez(path, **arrays),
    )
