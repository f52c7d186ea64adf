"""Loading a layout's mesh reference as the layout says: its file, units, placement and how
the file is cut into parts (:attr:`workbench.core.scene.MeshRef.split`).

No Qt and no VTK here.
"""

from __future__ import annotations

import os

import numpy as np

from workbench.core.scene import MESH_SPLITS, MeshRef
from workbench.io import meshes
from workbench.io.mesh_formats import LoadedMesh

__all__ = ["SPLITS", "load_reference"]

#: What a mesh reference's ``split`` may be; ``"auto"`` first, the default.
SPLITS: tuple[str, ...] = MESH_SPLITS


def load_reference(ref: MeshRef, placed: bool = True, **limits) -> LoadedMesh:
    """The reference's file read as the layout says: its units, its split and (``placed``)
    its placement (:func:`workbench.io.meshes.load_mesh`, which ``limits`` go to).

    Raises
    ------
    MeshError
        As ``load_mesh``, naming the file.
    """
    placement = np.asarray(ref.placement, dtype=float) if placed else None
    # By the module's name: a test that replaces the loader replaces it here too.
    return meshes.load_mesh(os.fspath(ref.path), units=ref.units, placement=placement,
                            split=ref.split, **limits)
