"""The person's own body (her trunk, head and thighs) as her arm's obstacle, with a product:
it keeps an elbow out of the belly where a clear posture exists, but it is the person, not
the layout. Where no posture keeps the arm clear of it, the arm pressing on it (a big man's
upper arm on his flank) is not the product's problem (without a product it is not checked
at all); an arm that would pass through it (reaching across the chest) still is.

Third-party CAD: the Heathkit carry handle (``tests/data/meshes``), a bar on two legs 20 mm
clear of its panel, taken in a power grip (the grasp fitted to the bar's faces, as a designer
tags it); ``tests/bench/scan_bar_handle.py`` is the survey over 16 places."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import trimesh

from workbench.core.analysis import analyze
from workbench.core.fitting import fit_primitive
from workbench.core.scene import InteractionPoint, Layout, MeshRef, Part, default_manikins

HANDLE = Path(__file__).resolve().parents[1] / "data" / "meshes" / "heathkit_handle.stl"
#: The handle's frame on the panel: its bar along x, its legs (its z) towards the person.
MOUNT = np.column_stack([(1.0, 0.0, 0.0), (0.0, 0.0, 1.0), (0.0, -1.0, 0.0)])


def handle_on_a_panel(x_m: float, ahead_m: float, height_m: float, mode: str = "cylindrical"):
    """The product (a panel whose face is ``ahead_m`` ahead, the handle's middle at ``x_m``
    and ``height_m``; metres) and the point on the handle's bar, for the right hand."""
    mesh = trimesh.load(HANDLE)
    vertices = (mesh.vertices / 1000.0) @ MOUNT.T + np.array([x_m - 0.049, ahead_m,
                                                              height_m])
    bar = np.flatnonzero((vertices[mesh.faces][:, :, 1] < ahead_m - 0.019).all(axis=1))
    primitive, _ = fit_primitive(vertices, mesh.faces, face_ids=bar)
    panel = trimesh.creation.box((1.2, 0.05, 1.4))
    panel.apply_translation([0.0, ahead_m + 0.025, 1.0])
    parts = {"panel": (panel.vertices, panel.faces), "handle": (vertices, mesh.faces)}
    point = InteractionPoint("handle", f"x {x_m * 1000:.0f} mm, {ahead_m * 1000:.0f} mm "
                                       f"ahead, {height_m * 1000:.0f} mm high",
                             primitive, mode, "right", part="handle")
    return parts, point


def _cells(x_m, ahead_m, height_m, manikin="95M"):
    parts, point = handle_on_a_panel(x_m, ahead_m, height_m)
    layout = Layout(name="bar handle", points=[point],
                    parts=[Part(p, p.title(), MeshRef("product.stl")) for p in parts],
                    manikins=[m for m in default_manikins() if m.id == manikin])
    return analyze(layout, parts).cells[0], analyze(layout, None).cells[0]


@pytest.mark.parametrize("height_m", [1.0, 1.1])
def test_a_big_mans_arm_on_his_flank_is_not_the_products_problem(height_m):
    """The 95M's bar handle at his own side, 400 mm ahead at elbow height: every in-limit
    swivel of the grasp put his upper arm (its radius the flexed biceps') into his trunk's
    model, and the cell was a problem, "the upper arm hits the body's chest (42 mm deep); no
    collision-free posture", where the same cell without the panel is ok."""
    cell, alone = _cells(0.25, 0.40, height_m)
    assert alone.status == "ok"
    assert cell.status != "problem", cell.reason
    hand = cell.hands[0]
    assert not hand.clearance.collides  # clear of the product
    collision = next(f for f in hand.findings if f.code == "collision")
    assert collision.severity != "problem"
    assert "presses on the body's" in collision.reason
    pressed = collision.figures["own_body_hits"]
    assert pressed and all(h["part"].startswith("the body's") for h in pressed)


def test_an_arm_across_the_chest_still_cannot_pass_through_it():
    """The right hand to a handle at the left of the 95M, 300 mm ahead at chest height: the
    upper arm's axis would pass through his trunk, which no person does."""
    cell, _ = _cells(-0.25, 0.30, 1.25)
    collision = next(f for f in cell.hands[0].findings if f.code == "collision")
    assert cell.status == collision.severity == "problem"
    assert "the body's chest" in collision.reason
