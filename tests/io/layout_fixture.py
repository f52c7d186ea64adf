"""Layout documents and files for the layout-file tests (``test_layout_file.py``,
``test_layout_file_save.py``, ``test_layout_file_versions.py``): mesh files written by
trimesh, a layout with every kind of item and field the format has, and the smallest
documents.

Meshes are small trimesh exports written into the folder given; nothing here reads
/work/shared.
"""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import numpy as np
import trimesh
from scipy.spatial.transform import Rotation

from workbench.core import anthropometry as anthro
from workbench.core.primitives import Box, Cylinder, PushPoint, Rod, Sphere
from workbench.core.scene import (
    HandGrasp,
    InteractionPoint,
    Layout,
    ManikinPlacement,
    MeshRef,
    Part,
    Task,
    default_manikins,
)
from workbench.io.layout_file import LAYOUT_FORMAT, LAYOUT_VERSION
from workbench.io.meshes import file_sha256


def write_meshes(folder: Path) -> dict[str, Path]:
    folder.mkdir(parents=True, exist_ok=True)
    panel = folder / "panel.stl"
    trimesh.creation.box(extents=(600.0, 100.0, 400.0)).export(panel)  # millimetres
    bottle = folder / "bottle.obj"
    trimesh.creation.cylinder(radius=0.04, height=0.2).export(bottle)  # metres
    return {"panel": panel, "bottle": bottle}


def rich_layout(meshes: dict[str, Path]) -> Layout:
    """Every kind of item and field the format has, with awkward numbers on purpose."""
    placed = np.eye(4)
    placed[:3, :3] = Rotation.from_euler("XYZ", [10.0, -35.5, 123.25], degrees=True).as_matrix()
    placed[:3, 3] = (0.1 + 0.2, 0.45, 0.8)  # 0.30000000000000004
    locked = np.eye(4)  # gimbal lock: ry = 90 deg
    locked[:3, :3] = Rotation.from_euler("XYZ", [0.0, 90.0, 30.0], degrees=True).as_matrix()
    panel = MeshRef(meshes["panel"].as_posix(), "mm", file_sha256(meshes["panel"]), placed)
    bottle = MeshRef(meshes["bottle"].as_posix(), "m", None, locked)
    tweaked = dataclasses.replace(anthro.preset("50M"), name="long arms", upper_arm_m=0.371)
    cap = Cylinder((0.0, 0.3, 0.95), (0.0, 0.0, 1.0), 0.016, 0.015)
    body = Cylinder((0.0, 0.3, 0.85), (0.0, 0.0, 1.0), 0.04, 0.2)
    return Layout(
        "Test bench", "all features, \u00e9 and \u2192 in text",
        parts=[Part("body", "Body", panel), Part("knob", "Knob", panel, "knob"),
               Part("bottle", "Bottle", bottle, "bottle"), Part("cap", "Cap", bottle, "cap")],
        points=[
            InteractionPoint("knob", "Turn the knob", Cylinder(
                (0.1 / 3, 0.37, 1.0), (0.0, -1.0, 0.0), 0.0175, 0.02), "cylindrical", "right",
                "knob", Task("turn", angle_deg=90.0)),
            InteractionPoint("toggle", "Flip", Rod((0.2, 0.38, 1.05), (1.0, 1.0, 0.0), 0.004,
                                                   0.03), "pad_to_pad", "left", "body",
                             Task("push", distance_m=0.012, direction=(0.0, 0.0, -1.0))),
            InteractionPoint("ball", "Gear knob", Sphere((0.3, 0.2, 0.9), 0.025), "spherical"),
            InteractionPoint("lever", "Pull the lever", Box(
                (0.0, 0.35, 0.7), Rotation.from_euler("z", 20, degrees=True).as_matrix(),
                (0.12, 0.02, 0.015)), "cylindrical", "either", "body",
                Task("pull", distance_m=0.1)),
            InteractionPoint("start", "", PushPoint((-0.1, 0.35, 1.1), (0.0, -1.0, 0.2)),
                             "fingertip_push", part="body", task=Task("push")),
            InteractionPoint("cap", "Open the bottle", cap, "cylindrical", "both", "cap",
                             Task("turn", angle_deg=-180.0, direction=(0, 0, 1)),
                             left=HandGrasp(body, "cylindrical")),
            InteractionPoint("wheel", "Two hands on one handle", body, "hook", "both"),
        ],
        manikins=[
            *default_manikins(),
            ManikinPlacement("tall", anthro.custom(1.93, "male"), "seated", (0.1, -0.55, 0.47),
                             -12.5),
            ManikinPlacement("named", anthro.custom(1.6, "female", name="Anna"), heading_deg=5),
            ManikinPlacement("full", tweaked, "standing", (0.0, -0.4, 0.0), 180.0),
        ],
    )


def minimal_doc(**extra) -> dict:
    doc = {"format": LAYOUT_FORMAT, "version": LAYOUT_VERSION,
           "units": {"length": "mm", "angle": "deg"}}
    doc.update(extra)
    return doc


def write_json(path: Path, doc) -> Path:
    path.write_text(json.dumps(doc, indent=1), encoding="utf-8")
    return path


def good_doc(mesh_path: str = "panel.stl") -> dict:
    return minimal_doc(
        name="good",
        meshes=[{"id": "m", "path": mesh_path, "units": "mm"}],
        parts=[{"id": "body", "name": "Body", "mesh": "m"}],
        points=[{"id": "k", "label": "Knob", "grasp_mode": "cylindrical", "part": "body",
                 "primitive": {"kind": "cylinder", "centre_mm": [0, 400, 1000],
                               "axis": [0, -1, 0], "radius_mm": 15, "length_mm": 20}}],
        manikins=[{"id": "5F", "preset": "5F"}],
    )


def listing(folder: Path) -> list[str]:
    return sorted(p.name for p in folder.iterdir())
