"""Picking in the scene view: a part's face and a point's marker under a display position,
display <-> world, and the preview and picked-patch groups (offscreen, the sample panel)."""

from __future__ import annotations

from contextlib import contextmanager
from pathlib import Path

import numpy as np
import pytest
from helpers import load_ref, near

from workbench.core.patches import grow_patch
from workbench.core.primitives import Cylinder
from workbench.io.layout_file import load_layout
from workbench.render import colours
from workbench.render.scene_view import Pick, SceneView
from workbench.render.snapshot import OffscreenRenderer

OPERATION_PANEL = Path(__file__).resolve().parents[2] / "layouts" / "operation_panel.json"
SIZE = (800, 600)


@contextmanager
def panel_view(view: str = "front"):
    """The operation panel in an offscreen renderer, drawn once with the camera ``view``."""
    layout = load_layout(OPERATION_PANEL)
    with OffscreenRenderer(SIZE) as off:
        sv = SceneView(layout, off.renderer, mesh_loader=load_ref, subscribe=True)
        try:
            sv.view(view)
            off.render()
            yield off, sv
        finally:
            sv.close()


def _centroid(sv: SceneView, part_id: str) -> np.ndarray:
    v, _ = sv._cache.arrays(sv.layout.part(part_id))
    return 0.5 * (v.min(axis=0) + v.max(axis=0))


def _in_triangle(p, tri, tol=1e-6) -> bool:
    a, b, c = tri
    n = np.cross(b - a, c - a)
    n /= np.linalg.norm(n)
    if abs(np.dot(p - a, n)) > tol:
        return False
    for u, v in ((a, b), (b, c), (c, a)):
        if np.dot(np.cross(v - u, p - u), n) < -tol:
            return False
    return True


@pytest.mark.parametrize("view", ["front", "iso"])
def test_pick_on_the_knob_gives_its_face(view):
    with panel_view(view) as (off, sv):
        x, y = sv.world_to_display(_centroid(sv, "knob_speed"))
        assert 0 <= x < SIZE[0] and 0 <= y < SIZE[1]
        pick = sv.pick_part(x, y)
        assert isinstance(pick, Pick)
        assert pick.part_id == "knob_speed"
        v, f = sv._cache.arrays(sv.layout.part("knob_speed"))
        assert 0 <= pick.face_id < len(f)
        assert np.linalg.norm(pick.position - _centroid(sv, "knob_speed")) < 0.035
        # the face id numbers the part's arrays: the picked point lies on that triangle
        assert _in_triangle(pick.position, v[f[pick.face_id]], tol=1e-5)
        assert np.linalg.norm(pick.normal) == pytest.approx(1.0)
        cam = np.array(off.renderer.GetActiveCamera().GetPosition())
        assert np.dot(pick.normal, cam - pick.position) > 0  # the face looks at the camera
        # the pick projects back where it was made
        px, py = sv.world_to_display(pick.position)
        assert np.hypot(px - x, py - y) < 1.0


def test_front_pick_on_the_knob_face_grows_its_cap():
    with panel_view("front") as (_, sv):
        pick = sv.pick_part(*sv.world_to_display(_centroid(sv, "knob_speed")))
        v, f = sv._cache.arrays(sv.layout.part("knob_speed"))
        ids = grow_patch(v, f, pick.face_id)
        n = np.cross(v[f[ids, 1]] - v[f[ids, 0]], v[f[ids, 2]] - v[f[ids, 0]])
        n /= np.linalg.norm(n, axis=1, keepdims=True)
        assert np.all(n @ pick.normal > np.cos(np.radians(30)))  # the front face, not the side
        assert len(ids) < len(f)


def test_pick_on_the_background_is_none():
    with panel_view("front") as (_, sv):
        assert sv.pick_part(3, SIZE[1] - 3) is None  # top-left corner: above the cabinet
        assert sv.pick_part(-50, -50) is None


def test_pick_sees_through_markers_and_translucent_parts():
    with panel_view("front") as (off, sv):
        # a marker stands in front of the panel above the knob: the part behind is picked
        x, y = sv.world_to_display(sv.marker_position("knob_speed"))
        pick = sv.pick_part(x, y)
        assert pick is not None and pick.part_id == "panel_body"
        knob = sv.group("part", "knob_speed")[0]
        knob.GetProperty().SetOpacity(0.3)
        off.render()
        pick = sv.pick_part(*sv.world_to_display(_centroid(sv, "knob_speed")))
        assert pick is not None and pick.part_id == "knob_speed"
        knob.VisibilityOff()
        off.render()
        pick = sv.pick_part(*sv.world_to_display(_centroid(sv, "knob_speed")))
        assert pick is not None and pick.part_id == "panel_body"  # the cabinet behind it


def test_point_at_the_marker():
    with panel_view("front") as (_, sv):
        x, y = sv.world_to_display(sv.marker_position("knob_speed"))
        assert sv.point_at(x, y) == "knob_speed"
        assert sv.point_at(x + 3, y - 2) == "knob_speed"
        assert sv.point_at(x, y, tolerance_px=0) == "knob_speed"
        assert sv.point_at(3, 3) is None
        far = sv.point_at(x + 80, y)
        assert far != "knob_speed"
        with pytest.raises(ValueError, match="tolerance_px"):
            sv.point_at(x, y, tolerance_px=-1)


def test_display_world_round_trip():
    with panel_view("iso") as (off, sv):
        p = np.array([0.1, -0.05, 1.3])
        x, y = sv.world_to_display(p)
        cam = off.renderer.GetActiveCamera()
        normal = np.array(cam.GetDirectionOfProjection())
        back = sv.display_to_world_on_plane(x, y, p, normal)
        np.testing.assert_allclose(back, p, atol=1e-6)
        # moving right on the screen moves along the camera's right on that plane
        moved = sv.display_to_world_on_plane(x + 40, y, p, normal)
        right = np.cross(normal, np.array(cam.GetViewUp()))
        right /= np.linalg.norm(right)
        d = moved - back
        assert np.dot(d, right) > 0.95 * np.linalg.norm(d) > 0
        # a plane containing the view ray: parallel, no intersection
        origin, direction = sv.display_ray(x, y)
        side = np.cross(direction, right)
        assert sv.display_to_world_on_plane(x, y, origin, side) is None
        with pytest.raises(ValueError, match="plane_normal"):
            sv.display_to_world_on_plane(x, y, p, (0, 0, 0))


def _patch_pixels(rgb, col, row):
    px = near(rgb, col, row, 2).astype(float)
    assert colours.PATCH_RGB[1] < 0.5 * min(colours.PATCH_RGB[0], colours.PATCH_RGB[2])
    # magenta under shading: red and blue well above green
    return float(np.mean((px[:, 0] > px[:, 1] + 40) & (px[:, 2] > px[:, 1] + 30)))


def test_preview_and_patch_groups_come_and_go():
    with panel_view("front") as (off, sv):
        before = off.renderer.GetViewProps().GetNumberOfItems()
        cyl = Cylinder((0.0, -0.0165, 1.42), (0.0, -1.0, 0.0), 0.03, 0.03)
        sv.set_preview(cyl)
        assert len(sv.group("preview")) == 1 and sv.preview is cyl
        sv.set_preview(cyl)  # replaces, does not add
        assert off.renderer.GetViewProps().GetNumberOfItems() == before + 1
        # the preview is not a part: a pick still finds the knob through it
        pick = sv.pick_part(*sv.world_to_display(_centroid(sv, "knob_speed")))
        assert pick.part_id == "knob_speed"
        sv.set_preview(None)
        assert sv.group("preview") == () and sv.preview is None

        # the display window (a part no point's primitive covers): its picked face drawn
        display = sv.pick_part(*sv.world_to_display(_centroid(sv, "display")))
        assert display.part_id == "display"
        dv, df = sv._cache.arrays(sv.layout.part("display"))
        front = grow_patch(dv, df, display.face_id)
        col, row = off.world_to_pixel(display.position)
        plain = off.image()
        sv.set_patch_highlight("display", front)
        assert len(sv.group("patch")) == 1
        part_id, shown = sv.patch_highlight
        assert part_id == "display" and np.array_equal(shown, front)
        lit = off.image()
        assert _patch_pixels(lit, col, row) > 0.8
        assert _patch_pixels(plain, col, row) == 0.0
        v, f = sv._cache.arrays(sv.layout.part("knob_speed"))
        ids = grow_patch(v, f, pick.face_id)
        sv.set_patch_highlight("knob_speed")  # the whole part
        assert len(sv.patch_highlight[1]) == len(f)
        with pytest.raises(ValueError, match="face_ids"):
            sv.set_patch_highlight("knob_speed", [len(f)])
        with pytest.raises(KeyError):
            sv.set_patch_highlight("no_such_part", [0])
        sv.set_patch_highlight(None)
        assert sv.group("patch") == () and sv.patch_highlight is None
        assert off.renderer.GetViewProps().GetNumberOfItems() == before

        # close() takes them away with everything else
        sv.set_preview(cyl)
        sv.set_patch_highlight("knob_speed", ids)
        sv.close()
        assert off.renderer.GetViewProps().GetNumberOfItems() == 0
        assert sv.preview is None and sv.patch_highlight is None


def test_patch_highlight_goes_with_its_part():
    with panel_view("front") as (_, sv):
        sv.set_patch_highlight("display", [0, 1])
        sv.layout.remove_part("display")
        assert sv.patch_highlight is None and sv.group("patch") == ()
