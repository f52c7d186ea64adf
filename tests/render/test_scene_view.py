"""The scene view: one actor group per model object, following the layout's events."""

from __future__ import annotations

import dataclasses
import gc
import weakref
from contextlib import contextmanager
from pathlib import Path

import numpy as np
import pytest
from helpers import hue_mask, is_arm_blue, load_ref, near
from vtkmodules.vtkRenderingCore import vtkRenderer

from workbench.core import anthropometry as anthro
from workbench.core.analysis import analyze
from workbench.core.hand_pose import HandPose
from workbench.core.primitives import Box, PushPoint
from workbench.core.scene import InteractionPoint, ManikinPlacement, MeshRef, Part
from workbench.render import colours
from workbench.render.scene_view import SceneView, marker_anchor
from workbench.render.snapshot import OffscreenRenderer


def _props(renderer) -> list:
    coll = renderer.GetViewProps()
    return [coll.GetItemAsObject(i) for i in range(coll.GetNumberOfItems())]


@contextmanager
def scene(layout, renderer=None, **kwargs):
    """A view of ``layout`` for one test, closed after (a fixture's value would outlive the
    leak check, pytest holding it until the test's report)."""
    kwargs.setdefault("mesh_loader", load_ref)
    sv = SceneView(layout, vtkRenderer() if renderer is None else renderer, **kwargs)
    try:
        yield sv
    finally:
        sv.close()


def test_one_group_per_part_and_point(layout):
    with scene(layout) as view:
        assert {k for k in view.groups if k[0] == "part"} == {("part", p.id) for p in layout.parts}
        assert {k for k in view.groups if k[0] == "point"} == {("point", p.id)
                                                              for p in layout.points}
        # everything in the renderer belongs to a group, and the other way round
        grouped = [a for props in view.groups.values() for a in props]
        assert len(_props(view.renderer)) == len(grouped)
        assert not view.errors


def test_removing_a_point_removes_its_actors(layout):
    with scene(layout) as view:
        mine = view.group("point", "button")
        others = {k: v for k, v in view.groups.items() if k != ("point", "button")}
        before = len(_props(view.renderer))
        layout.remove_point("button")
        assert view.group("point", "button") == ()
        assert len(_props(view.renderer)) == before - len(mine)
        for actor in mine:  # out of the renderer: only this test's reference is left
            assert not view.renderer.GetViewProps().IsItemPresent(actor)
            assert actor.GetReferenceCount() == 1
        assert {k: v for k, v in view.groups.items()} == others  # the rest untouched


def test_a_changed_point_rebuilds_only_its_group(layout):
    with scene(layout) as view:
        near_before = view.group("point", "near")
        far_before = view.group("point", "far")
        old = layout.point("near")
        moved = InteractionPoint(old.id, old.label, old.primitive.transformed(
            np.array([[1, 0, 0, 0.05], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1.0]])),
            old.grasp_mode, old.hand, old.part)
        layout.replace_point(moved)
        assert view.group("point", "far") == far_before  # the very same actors
        # moved only: its actors are shifted, not rebuilt (a drag moves it per mouse move)
        assert view.group("point", "near") == near_before
        marker = view.group("point", "near")[-1]
        centre = 0.5 * np.add(marker.GetBounds()[::2], marker.GetBounds()[1::2])
        assert centre[0] == pytest.approx(moved.primitive.centre[0], abs=0.01)
        # reshaped: rebuilt
        p = moved.primitive
        fatter = InteractionPoint(old.id, old.label, dataclasses.replace(p, radius=2 * p.radius),
                                  old.grasp_mode, old.hand, old.part)
        layout.replace_point(fatter)
        assert view.group("point", "near") != near_before
        marker = view.group("point", "near")[-1]
        centre = 0.5 * np.add(marker.GetBounds()[::2], marker.GetBounds()[1::2])
        assert centre[0] == pytest.approx(moved.primitive.centre[0], abs=0.01)


def test_adding_and_removing_parts_and_points(layout, tmp_path):
    with scene(layout) as view:
        import trimesh

        box = trimesh.creation.box(extents=(0.1, 0.1, 0.1))
        box.apply_scale(1000.0)
        box.export(tmp_path / "extra.stl")
        layout.add_part(Part("extra", "Extra", MeshRef(str(tmp_path / "extra.stl"), units="mm")))
        assert len(view.group("part", "extra")) == 2  # surface and outline
        layout.add_point(InteractionPoint("tab", "Tab", Box((0.0, 0.4, 1.3), np.eye(3),
                                                            (0.02, 0.05, 0.08)),
                                          "lateral_pinch", "left", "extra"))
        assert len(view.group("point", "tab")) == 2  # primitive and marker
        layout.remove_point("tab")
        layout.remove_part("extra")
        assert view.group("part", "extra") == () and view.group("point", "tab") == ()


def test_a_broken_mesh_is_reported_not_fatal(layout, tmp_path):
    (tmp_path / "broken.stl").write_bytes(b"solid nothing\nendsolid\n")
    layout.add_part(Part("broken", "Broken", MeshRef(str(tmp_path / "broken.stl"),
                                                     units="mm")))
    sv = SceneView(layout, vtkRenderer(), mesh_loader=load_ref)
    try:
        assert "broken" in sv.errors and sv.group("part", "broken") == ()
        assert len(sv.group("part", "panel")) == 2
    finally:
        sv.close()


def test_results_colour_the_markers_by_worst_status(analysed_layout):
    layout, results = analysed_layout
    statuses = {c["point"]: c["status"] for c in results["cells"]}
    assert statuses == {"near": "warning", "far": "problem", "button": "ok"}
    sv = SceneView(layout, vtkRenderer(), mesh_loader=load_ref)
    try:
        for pid in statuses:
            marker = sv.group("point", pid)[-1]
            assert np.allclose(marker.GetProperty().GetColor(), colours.UNKNOWN_RGB)
        sv.set_results(results)
        for pid, status in statuses.items():
            marker = sv.group("point", pid)[-1]
            assert np.allclose(marker.GetProperty().GetColor(), colours.SEVERITY_RGB[status])
        # an edited point's results are stale: its marker turns grey, the others stay
        old = layout.point("far")
        layout.replace_point(InteractionPoint(old.id, "renamed", old.primitive, old.grasp_mode,
                                              old.hand, old.part))
        assert sv.status_of("far") is None and sv.status_of("near") == "warning"
        assert np.allclose(sv.group("point", "far")[-1].GetProperty().GetColor(),
                           colours.UNKNOWN_RGB)
    finally:
        sv.close()


def test_posture_groups_follow_the_model(analysed_layout):
    layout, results = analysed_layout
    sv = SceneView(layout, vtkRenderer(), mesh_loader=load_ref)
    try:
        with pytest.raises(KeyError, match="set_results"):
            sv.show_posture("near", "50M")
        sv.set_results(results)
        sv.show_posture("near", "50M")
        posture = sv.group("posture")
        assert len(posture) >= 4  # upper arm, forearm, hand, triad, body sketch
        layout.remove_point("near")  # the posture goes with its point
        assert sv.group("posture") == ()
        for a in posture:
            assert not sv.renderer.GetViewProps().IsItemPresent(a)
        sv.show_posture("far", "50M")
        assert sv.group("posture")
        m = layout.manikin("50M")
        layout.replace_manikin(ManikinPlacement(m.id, m.anthropometry, m.posture,
                                                (0.0, -0.1, 0.0)))
        assert sv.group("posture") == ()  # moved manikin: the posture is stale
    finally:
        sv.close()


def test_a_dragged_points_posture_keeps_the_persons_actors_until_the_person_changes(
        analysed_layout):
    """A drag moves the point (the posture shown goes, the person at rest comes back) and
    shows the new posture, at every mouse move: the person's body is drawn once, not at
    every move (it cost a drag half its rate), and drawn anew when she moves."""
    layout, results = analysed_layout
    shift = np.array([[1, 0, 0, 0.01], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1.0]])
    with scene(layout, people=True) as sv:
        sv.set_results(results)
        people = sv.group("people")
        assert people
        sv.show_posture("near", "50M")
        cell = analyze(layout, None, points=["near"]).cell("near", "50M")  # typed, as a drag's
        body = set(sv.group("posture")) - set(people)
        for _ in range(2):
            old = layout.point("near")
            layout.replace_point(dataclasses.replace(old, primitive=old.primitive.transformed(
                shift)))
            assert sv.group("posture") == () and sv.group("people") == people
            sv.results.set_live_cell("near", cell)  # as the drag does
            sv.show_posture("near", "50M")
            assert not sv.group("people")
            shown = set(sv.group("posture"))
            assert len(shown & body) >= 10  # the body's segments, the floor: the same actors
            assert len(shown - body) >= 3  # the arm is the new posture's
        m = layout.manikin("50M")
        layout.replace_manikin(dataclasses.replace(m, position=(0.0, -0.1, 0.0)))
        moved = sv.group("people")
        assert moved and not set(moved) & set(people)
        def back(props):  # the body's, not the floor grid's (the last, snapped to its mesh)
            return min(p.GetBounds()[2] for p in props[:-1])

        assert back(moved) == pytest.approx(back(people) - 0.1, abs=1e-6)  # 100 mm back

def test_reach_envelope_group(layout):
    sv = SceneView(layout, vtkRenderer(), mesh_loader=load_ref)
    try:
        sv.show_reach_preview("50M", "right")  # at once: the arm's full reach
        (preview,) = sv.group("envelope", "50M", "right")
        shoulder = layout.manikin("50M").shoulder2world("right")[:3, 3]
        np.testing.assert_allclose(np.reshape(preview.GetBounds(), (3, 2)).mean(axis=1),
                                   shoulder, atol=0.01)
        sv.set_reach_envelope("50M", "right", True)
        actor, *reached = sv.group("envelope", "50M", "right")
        assert 0 < actor.GetProperty().GetOpacity() < 0.5
        b = np.reshape(actor.GetBounds(), (3, 2)).T
        assert np.all(b[0] < shoulder) and np.all(b[1] > shoulder)
        # The panel's face within reach, drawn on it: the panel is one box whose corners
        # are all out of reach, yet the point of its face straight ahead of the shoulder
        # (0.45 m off, the 50M reaching about 0.7 m) is within the region drawn.
        front_y = sv.group("part", "panel")[0].GetBounds()[2]
        (panel,) = [a for a in reached if abs(a.GetBounds()[2] - front_y) < 1e-6]
        lo, hi = np.reshape(panel.GetBounds(), (3, 2)).T
        ahead = np.array([shoulder[0], front_y, shoulder[2]])
        assert np.all(lo[[0, 2]] < ahead[[0, 2]]) and np.all(ahead[[0, 2]] < hi[[0, 2]])
        assert hi[0] - lo[0] < 1.0  # a region of the 1 m wide face, not all of it
        sv.set_reach_envelope("50M", "right", False)
        assert sv.group("envelope", "50M", "right") == ()
        sv.set_reach_envelope("50M", "left", True)
        layout.remove_manikin("50M")
        assert sv.group("envelope", "50M", "left") == ()
        with pytest.raises(ValueError, match="side"):
            sv.set_reach_envelope("50M", "middle")
    finally:
        sv.close()


def test_highlight_and_views(layout):
    with scene(layout) as view:
        view.highlight("far")
        assert len(view.group("highlight")) == 2
        view.highlight(None)
        assert view.group("highlight") == ()
        with pytest.raises(KeyError):
            view.highlight("nope")
        for name in ("front", "back", "top", "side", "left", "right", "iso", "fit", "posture"):
            view.view(name)
        with pytest.raises(ValueError, match="view"):
            view.view("sideways")
        view.highlight("button")
        layout.remove_point("button")  # the halo goes with its point
        assert view.group("highlight") == ()


def test_close_disconnects_and_frees_the_view(layout):
    renderer = vtkRenderer()
    sv = SceneView(layout, renderer, mesh_loader=load_ref)
    sv.close()
    assert not _props(renderer)
    layout.remove_point("button")  # no handler runs on a closed view
    assert not _props(renderer)
    ref = weakref.ref(sv)
    del sv
    gc.collect()
    assert ref() is None  # the layout's signals do not keep it alive


def test_front_view_pixels_show_the_problem_marker_red(analysed_layout):
    """Render the layout with results: the far (problem) knob's marker is red where the
    renderer projects it, the ok button's green, and the warning knob's amber."""
    layout, results = analysed_layout
    with OffscreenRenderer((800, 600)) as off:
        sv = SceneView(layout, off.renderer, mesh_loader=load_ref, subscribe=False)
        try:
            sv.set_results(results)
            sv.view("front")
            rgb = off.image()
            for pid, status in (("far", "problem"), ("button", "ok"), ("near", "warning")):
                col, row = off.world_to_pixel(sv.marker_position(pid))
                window = near(rgb, col, row, 2)
                mask = hue_mask(window[None], status)[0]
                assert mask.mean() > 0.5, (pid, status, window[:4])
            # red appears only at the problem marker (and its stem)
            red = hue_mask(rgb, "problem")
            rows, cols = np.nonzero(red)
            col, row = off.world_to_pixel(sv.marker_position("far"))
            assert len(rows) > 20
            assert np.all(np.hypot(cols - col, rows - row) < 60)
        finally:
            sv.close()


def test_arm_appears_where_the_results_put_it(analysed_layout):
    layout, results = analysed_layout
    cell = next(c for c in results["cells"] if c["point"] == "near")
    hand = cell["hands"][0]
    s, e, w = (np.array(hand[k]) / 1000.0 for k in ("shoulder_mm", "elbow_mm", "wrist_mm"))
    with OffscreenRenderer((800, 600)) as off:
        sv = SceneView(layout, off.renderer, mesh_loader=load_ref, subscribe=False)
        try:
            sv.set_results(results)
            sv.show_posture("near", "50M")
            sv.view("posture")
            rgb = off.image()
            for p in (0.5 * (s + e), 0.5 * (e + w)):
                col, row = off.world_to_pixel(p)
                assert 0 <= col < 800 and 0 <= row < 600
                assert any(is_arm_blue(px) for px in near(rgb, col, row, 2)), p
        finally:
            sv.close()


def test_marker_anchor_sits_on_top_of_the_control():
    base, up = marker_anchor(Box((0, 0, 1), np.eye(3), (0.1, 0.1, 0.3)))
    assert np.allclose(base, (0, 0, 1)) and up == pytest.approx(0.15)
    base, up = marker_anchor(PushPoint((0, 0.4, 1), (0, -1, 0)))
    assert up == 0.0


def test_scene_view_checks_its_arguments(layout):
    with pytest.raises(ValueError, match="layout"):
        SceneView("layout", vtkRenderer())
    with pytest.raises(ValueError, match="renderer"):
        SceneView(layout, None)


def test_seated_manikin_posture(analysed_layout):
    """A seated manikin draws its body from the seat (no error, arm in front)."""
    layout, results = analysed_layout
    m = ManikinPlacement("seated", anthro.preset("5F"), "seated", (0.0, 0.0, 0.45))
    layout.add_manikin(m)
    sv = SceneView(layout, vtkRenderer(), mesh_loader=load_ref, subscribe=False)
    try:
        results["cells"].append(dict(results["cells"][0], manikin="seated"))
        sv.set_results(results)
        sv.show_posture(results["cells"][0]["point"], "seated")
        assert sv.group("posture")
    finally:
        sv.close()


def test_mesh_sources(layout):
    """A geometry mapping (part id -> arrays, as the analysis gets it), a shared cache, or
    nothing: render never reads files on its own."""
    from workbench.render.scene_view import MeshCache

    geometry = {p.id: load_ref(p.mesh).combined() for p in layout.parts}
    with scene(layout, mesh_loader=geometry) as sv:
        assert not sv.errors and all(sv.group("part", p.id) for p in layout.parts)
    with scene(layout, mesh_loader=None) as sv:
        assert set(sv.errors) == {p.id for p in layout.parts}
        assert "mesh loader" in sv.errors["panel"]
        assert all(sv.group("point", p.id) for p in layout.points)  # points still drawn
    cache = MeshCache(load_ref)
    with scene(layout, mesh_loader=cache) as a, scene(layout, mesh_loader=cache) as b:
        pa = a.group("part", "panel")[0].GetMapper().GetInput()
        pb = b.group("part", "panel")[0].GetMapper().GetInput()
        assert pa is pb  # read and converted once
    with pytest.raises(ValueError, match="mesh_loader"):
        SceneView(layout, vtkRenderer(), mesh_loader=42)


def test_new_results_without_the_cell_take_the_posture_away(analysed_layout):
    layout, results = analysed_layout
    with scene(layout) as sv:
        sv.set_results(results)
        sv.show_posture("far", "50M")
        sv.set_results({"cells": []})
        assert sv.group("posture") == ()
        assert sv.status_of("far") is None


def test_a_body_inside_the_product_is_drawn_in_the_problem_colour(analysed_layout):
    """The 50M standing with his chest 40 mm into the panel (a real analysis): with a
    posture shown, his chest is red where the camera sees it; standing clear (the fixture's
    results), it is not. The body has legs on a floor."""
    from workbench.core.analysis import analyze
    from workbench.core.body import body_segments
    from workbench.io.geometry import load_layout_geometry
    from workbench.render.body_actors import FLOOR_RGB

    layout, clear_results = analysed_layout
    geometry = load_layout_geometry(layout)
    panel_front = float(geometry["panel"][0][:, 1].min())
    chest = next(s for s in body_segments(anthro.preset("50M")) if s.name == "chest")
    y = panel_front - float(chest.centre[1] + chest.extent[1]) + 0.04
    layout.replace_manikin(dataclasses.replace(layout.manikin("50M"), position=(0, y, 0)))
    results = analyze(layout, geometry).to_dict()
    assert results["placements"]["50M"]["status"] == "problem"
    centre = np.array([0.0, y, float(chest.centre[2])])
    for res, red in ((results, True), (clear_results, False)):
        if not red:
            layout.replace_manikin(dataclasses.replace(layout.manikin("50M"),
                                                       position=(0, 0, 0)))
            centre = np.array([0.0, 0.0, float(chest.centre[2])])
        with OffscreenRenderer((800, 600)) as off:
            sv = SceneView(layout, off.renderer, mesh_loader=load_ref, subscribe=False)
            try:
                sv.set_results(res)
                sv.show_posture("button", "50M")
                colours_drawn = [tuple(round(c, 2) for c in p.GetProperty().GetColor())
                                 for p in sv.group("posture")]
                assert tuple(round(c, 2) for c in FLOOR_RGB) in colours_drawn
                sv.view("posture")
                rgb = off.image()
                col, row = off.world_to_pixel(centre)
                window = near(rgb, col, row, 3)
                assert (hue_mask(window[None], "problem")[0].mean() > 0.5) == red, window[:3]
            finally:
                sv.close()


def test_a_part_of_several_nodes_is_drawn_as_one_mesh_of_them():
    """A merged part (a gear wheel and its bar): its nodes' triangles in the order named, the
    second's vertex indices moved past the first's; a node the file lacks is named."""
    from workbench.render.scene_view import MeshCache

    tri = np.array([[0, 1, 2]])

    def body(x):
        return np.array([[x, 0, 0], [x + 1, 0, 0], [x, 1, 0]], dtype=float) / 100.0

    def read(ref):
        return [("wheel", body(0), tri), ("bar", body(5), tri), ("knob", body(9), tri)]

    cache = MeshCache(read)
    ref = MeshRef("lever.stl", split="components")
    v, f = cache.arrays(Part("lever", "Gear lever", ref, ("bar", "wheel")))
    np.testing.assert_allclose(v, np.vstack([body(5), body(0)]))
    np.testing.assert_array_equal(f, [[0, 1, 2], [3, 4, 5]])
    v, f = cache.arrays(Part("knob", "Knob", ref, "knob"))
    np.testing.assert_allclose(v, body(9))
    with pytest.raises(ValueError, match=r"no node 'gear' \(the file has wheel, bar, knob\)"):
        cache.arrays(Part("x", "X", ref, ("wheel", "gear")))


class _HandSpy:
    """The hands a view draws (``actors.arm_actors`` watched), and how near the drawn hand
    comes to a grasp point."""

    def __init__(self, monkeypatch):
        from workbench.render import actors

        self.drawn: list[dict] = []
        real = actors.arm_actors

        def spy(*args, **kwargs):
            self.drawn.append(real(*args, **kwargs))
            return self.drawn[-1]

        monkeypatch.setattr(actors, "arm_actors", spy)

    def gap(self, draw, grasp_mm) -> float:
        """The drawn hand's nearest point to ``grasp_mm`` (m), as ``draw()`` draws it."""
        from vtkmodules.util.numpy_support import vtk_to_numpy

        self.drawn.clear()
        draw()
        pts = vtk_to_numpy(self.drawn[0]["hand"].GetMapper().GetInput().GetPoints().GetData())
        self.drawn.clear()  # no actor outlives the view
        return float(np.linalg.norm(pts - np.asarray(grasp_mm) / 1000.0, axis=1).min())


@contextmanager
def _shown(layout, results):
    """An offscreen view of ``layout`` with ``results``, closed after."""
    with OffscreenRenderer((320, 240)) as off:
        sv = SceneView(layout, off.renderer, mesh_loader=load_ref, subscribe=False)
        sv.set_results(results)
        try:
            yield sv
        finally:
            sv.close()


def _panel_results(points, geometry: bool):
    from workbench.core.analysis import analyze
    from workbench.io.geometry import load_layout_geometry
    from workbench.io.layout_file import load_layout

    layout = load_layout(Path(__file__).resolve().parents[2] / "layouts"
                         / "operation_panel.json")
    geom = load_layout_geometry(layout) if geometry else None
    return layout, analyze(layout, geom, points=points).to_dict()


def test_the_drawn_fingers_curl_as_the_posture_chose_and_reach_the_knob(monkeypatch):
    """The hand's freedom curls or straightens the fingers about the knuckles (a knob the
    fingers point at is pinched with them straighter): the grasp turns with them, so a hand
    drawn with the grasp mode's fingers left them 30-50 mm off the knob. Drawn with the
    posture's curl (read from the results' grasp axes), the fingers come to within the
    knob's radius and 20 mm (the sketch's fingers are the four's middle, the index pinches)
    of the grasp point, for every manikin on the speed knob and the guarded knob."""
    layout, results = _panel_results(["knob_speed", "knob_guarded"], geometry=True)
    curls = [c["hands"][0]["grasp_choice"].get("finger_curl_deg", 0.0) for c in results["cells"]]
    assert any(abs(c) > 10 for c in curls)  # the freedom did curl them
    spy = _HandSpy(monkeypatch)
    with _shown(layout, results) as sv:
        for cell in results["cells"]:
            gap = spy.gap(lambda c=cell: sv.show_posture(c["point"], c["manikin"]),
                          cell["hands"][0]["grasp_mm"])
            radius = layout.point(cell["point"]).primitive.radius
            assert gap <= radius + 0.020, (cell["point"], cell["manikin"], gap)


def test_a_left_hands_fingers_are_drawn_as_its_posture_curled_them(monkeypatch):
    """A left hand's frames are the mirror of the engine's (right-arm) ones: its curl was
    read from them unmirrored, matched a wrong half turn of the grasp and drew the fingers
    bent back, 50-90 mm off the control (the console's trim lever and stop button, the
    panel's set-point dial). Drawn with the posture's curl, the fingers come within the
    control's radius and 30 mm of the grasp point (the sketch's fingers are the middle of
    the four, 16 mm from the index that presses or pinches), as a right hand's do."""
    from workbench.core.analysis import analyze
    from workbench.io.geometry import load_layout_geometry
    from workbench.io.layout_file import load_layout

    spy = _HandSpy(monkeypatch)
    lefts = 0
    for sample, points in (("seated_console", ["lever_trim", "button_3"]),
                           ("operation_panel", ["dial_setpoint"])):
        layout = load_layout(Path(__file__).resolve().parents[2] / "layouts"
                             / f"{sample}.json")
        results = analyze(layout, load_layout_geometry(layout), points=points).to_dict()
        with _shown(layout, results) as sv:
            for cell in results["cells"]:
                hand = cell["hands"][0]
                lefts += hand["hand"] == "left"
                gap = spy.gap(lambda c=cell: sv.show_posture(c["point"], c["manikin"]),
                              hand["grasp_mm"])
                radius = getattr(layout.point(cell["point"]).primitive, "radius", 0.0)
                assert gap <= radius + 0.030, (cell["point"], cell["manikin"], hand["hand"],
                                               gap)
    assert lefts >= 5


def test_a_dragged_cell_is_drawn_as_its_results_file_draws_it(analysed_layout, monkeypatch):
    """A drag's cell reaches the view typed (metres and radians, not rounded), an analysis
    read back as the results file's millimetres: the arm, the hand and the fingers drawn
    from either are the same, to what the file's 0.1 mm and 0.01 deg can move them (the
    hand's axes by up to 7 x 0.005 deg of rounded joint angles, 0.6 mrad)."""
    from workbench.render import actors

    layout, _ = analysed_layout
    result = analyze(layout, None, points=["near", "far"])
    drawn = []
    real = actors.arm_actors
    monkeypatch.setattr(actors, "arm_actors", lambda *a, **k: drawn.append((a, k)) or real(
        *a, **k))
    try:
        with scene(layout, subscribe=True) as sv:
            sv.set_results(result.to_dict())
            for cell in result.cells:
                drawn.clear()
                sv.show_posture(cell.point, cell.manikin)
                sv.results.set_live_cell(cell.point, cell)  # as a drag gives it
                sv.show_posture(cell.point, cell.manikin)
                sv.results.set_live_cell(cell.point, None)
                (read, read_kw), (live, live_kw) = drawn
                for a, b in zip(read[:2], live[:2], strict=True):  # the elbow, the wrist
                    np.testing.assert_allclose(a, b, rtol=0, atol=1e-4)
                np.testing.assert_allclose(read[2][:3, 3], live[2][:3, 3], rtol=0, atol=1e-4)
                np.testing.assert_allclose(read[3], live[3], rtol=0, atol=1e-4)
                hand, live_hand = read_kw["hand_frame"], live_kw["hand_frame"]
                np.testing.assert_allclose(hand[:3, :3], live_hand[:3, :3], rtol=0, atol=1e-3)
                np.testing.assert_allclose(hand[:3, 3], live_hand[:3, 3], rtol=0, atol=1e-4)
                np.testing.assert_allclose(read[2][:3, :3], live[2][:3, :3], rtol=0,
                                           atol=1e-5)  # the grasp's axes: to 6 decimals
                assert read_kw["finger_curl_deg"] == pytest.approx(
                    live_kw["finger_curl_deg"], abs=0.1)
                assert read_kw["grasp_mode"] == live_kw["grasp_mode"] is not None
    finally:
        drawn.clear()  # no actor outlives the view


def test_every_step_of_a_turn_draws_the_fingers_on_the_knob(monkeypatch):
    """A turn's video and its player draw each step's hand (``core.results.step_hands``):
    the hand turns with the knob (and rolls on its pinch), and its fingers must stay on the
    knob as the static posture's do (within its radius and 20 mm of the step's grasp
    point). Drawn with the static posture's grasp axes at every step, as they were, the
    curl read from them was lost after step 0 and the fingers stood off the knob."""
    from workbench.core.results import step_hands

    layout, results = _panel_results(["knob_speed"], geometry=False)
    radius = layout.point("knob_speed").primitive.radius
    spy = _HandSpy(monkeypatch)
    with _shown(layout, results) as sv:
        for cell in results["cells"]:
            steps = step_hands(cell)
            assert len(steps) > 10
            for i, hands in enumerate(steps):
                poses = [HandPose.of_dict(h) for h in hands]
                gap = spy.gap(lambda h=poses, c=cell: sv.show_hands(
                    "knob_speed", c["manikin"], h, c["status"]), hands[0]["grasp_mm"])
                assert gap <= radius + 0.020, (cell["manikin"], i, gap)


def test_an_arm_in_a_part_is_drawn_red_where_it_hits_and_the_part_see_through(
        analysed_layout, monkeypatch):
    """A collision shows where it is: the segment that goes into the part in the problem
    colour, the part drawn see-through while the posture is shown (a contact behind a
    wall shows through it), and as it was once the posture goes."""
    from workbench.render import actors

    layout, results = analysed_layout
    cell = next(c for c in results["cells"] if c["point"] == "near")
    hand = dict(cell["hands"][0])
    hand["clearance"] = {"min_clearance_mm": -12.0, "nearest_part": "panel",
                         "segment": "forearm", "parts_hit": ["panel"],
                         "hits": [{"segment": "forearm", "part": "panel", "depth_mm": 12.0}]}
    drawn = []
    real = actors.arm_actors
    monkeypatch.setattr(actors, "arm_actors",
                        lambda *a, **k: drawn.append(real(*a, **k)) or drawn[-1])
    sv = SceneView(layout, vtkRenderer(), mesh_loader=load_ref, subscribe=False)
    try:
        panel, knob = sv.group("part", "panel"), sv.group("part", "knob_near")
        before = [a.GetProperty().GetOpacity() for a in panel]
        knob_before = [a.GetProperty().GetOpacity() for a in knob]
        sv.set_results(results)
        sv.show_hands("near", "50M", [HandPose.of_dict(hand)], "problem")
        arm = drawn[-1]
        red = colours.SEVERITY_RGB["problem"]
        assert np.allclose(arm["forearm"].GetProperty().GetColor(), red)
        assert not np.allclose(arm["upper_arm"].GetProperty().GetColor(), red)
        assert all(a.GetProperty().GetOpacity() < 0.5 for a in panel)
        assert [a.GetProperty().GetOpacity() for a in knob] == knob_before  # not hit
        sv.clear_posture()
        assert [a.GetProperty().GetOpacity() for a in panel] == before
    finally:
        drawn.clear()
        sv.close()
