"""The analysis of a layout: every point for every manikin, judged, and the results document."""

import dataclasses
import json
import re
from pathlib import Path

import numpy as np
import pytest
import trimesh

from workbench.core import cell as cell_module
from workbench.core import clear_search
from workbench.core.analysis import analyze
from workbench.core.checks import joint_limit_findings
from workbench.core.kinematics import forward
from workbench.core.posture import candidate_postures
from workbench.core.primitives import Cylinder, PushPoint, Rod
from workbench.core.results import RESULTS_FORMAT
from workbench.core.scene import InteractionPoint, Layout, MeshRef, Part, default_manikins
from workbench.io.geometry import load_layout_geometry
from workbench.io.layout_file import load_layout


def box(size, centre):
    m = trimesh.creation.box(size)
    m.apply_translation(centre)
    return m.vertices, m.faces


MESH = MeshRef("product.glb")
POINTS = {
    # Above the 5th-percentile woman's reach, within the 95th-percentile man's.
    "high": InteractionPoint("high", "High handle", Cylinder(centre=(0.10, 0.30, 1.85),
                             axis=(1, 0, 0), radius=0.015, length=0.12), "cylindrical",
                             "right"),
    # A button on the far side of a panel, facing away: pressed towards the person, the
    # hand turned back on itself (an extreme wrist). (A handle low beside the thigh with its
    # axis fore and aft is not extreme: it is held like a suitcase's.)
    "back": InteractionPoint("back", "Back button", PushPoint(position=(0.15, 0.30, 1.05),
                             normal=(0, 1, 0)), "fingertip_push", "right"),
    "knob": InteractionPoint("knob", "Knob", Rod(centre=(0.10, 0.42, 1.20), axis=(0, -1, 0),
                             radius=0.01, length=0.02), "pad_to_pad", "either", part="knob"),
    "bar": InteractionPoint("bar", "Bar", Cylinder(centre=(0.0, 0.40, 1.05), axis=(1, 0, 0),
                            radius=0.015, length=0.5), "cylindrical", "both"),
    "button": InteractionPoint("button", "Button", PushPoint(position=(0.15, 0.45, 1.25),
                               normal=(0, -1, 0)), "fingertip_push", "right", part="panel"),
}


BASE_PARTS = [Part("knob", "Knob", MESH), Part("panel", "Panel", MESH)]


def layout_of(*ids, parts=()):
    return Layout(name="test rig", parts=[*BASE_PARTS, *parts],
                  points=[POINTS[i] for i in ids], manikins=default_manikins())


@pytest.fixture(scope="module")
def plain():
    return analyze(layout_of("high", "back", "knob", "bar"))


def test_out_of_reach_for_the_small_not_for_the_large(plain):
    small, large = plain.cell("high", "5F"), plain.cell("high", "95M")
    assert small.status == "problem" and "out of reach" in small.reason
    reach = next(f for f in small.findings if f.code == "reach")
    assert reach.figures["shortfall_mm"] > 50
    assert not any(f.code == "reach" and f.severity == "problem" for f in large.findings)


def test_an_extreme_wrist_gets_a_joint_limit_flag(plain):
    for manikin in ("5F", "50M", "95M"):
        cell = plain.cell("back", manikin)
        flags = [f for f in cell.findings if f.code == "joint_limit"]
        assert cell.status != "ok", manikin
        assert any(f.figures["joint"].startswith(("wrist", "forearm")) for f in flags), manikin


def test_either_hand_keeps_the_better_with_a_reason(plain):
    cell = plain.cell("knob", "50M")
    assert cell.chosen_hand in ("right", "left")
    assert cell.choice_reason.startswith("either hand:")
    assert len(cell.hands) == 1 and len(cell.alternatives) == 1
    assert cell.alternatives[0].hand != cell.chosen_hand


def test_both_hands_each_on_their_grasp(plain):
    cell = plain.cell("bar", "50M")
    assert cell.chosen_hand == "both" and [h.hand for h in cell.hands] == ["right", "left"]
    right, left = cell.hands
    # Each hand on its own half of the bar: the right hand on the +x end.
    assert right.grasp[0, 3] > 0.05 and left.grasp[0, 3] < -0.05
    assert right.solution.converged and left.solution.converged


def test_postures_are_real(plain):
    """The stored product-frame joints are the forward kinematics of the stored angles, and
    the grasp frame the hand's own (its fingers curled as its grasp chose) on it."""
    manikins = {m.id: m for m in plain.manikins}
    for cell in plain.cells:
        for h in cell.hands:
            f = forward(h.arm.with_grasp(h.solution.hand2grasp), np.radians(h.solution.q))
            s2w = manikins[cell.manikin].shoulder2world(h.hand)
            for world, local in ((h.elbow, f.elbow), (h.wrist, f.wrist)):
                np.testing.assert_allclose(world, s2w[:3, :3] @ local + s2w[:3, 3],
                                           atol=1e-9)
            np.testing.assert_allclose(h.grasp, s2w @ f.grasp, atol=1e-9)


def test_a_collision_and_the_posture_that_clears_it():
    """An obstacle placed where the natural forearm passes would be hit; the most natural
    posture clear of it is what the hand does (judged, reported), and it still holds the
    handle; the colliding natural posture stays as a note."""
    first = analyze(layout_of("bar"))
    hand = first.cell("bar", "50M").hands[0]
    near_elbow = hand.elbow + 0.3 * (hand.wrist - hand.elbow)
    fin = box((0.05, 0.05, 0.05), near_elbow)  # a block on the forearm, near the elbow
    parts = [Part("fin", "Cooling fin", MESH)]
    result = analyze(layout_of("bar", parts=parts), {"fin": fin})
    hit = result.cell("bar", "50M").hands[0]
    assert hit.natural is not None and hit.natural.clearance.collides
    assert "fin" in hit.natural.clearance.parts_hit
    np.testing.assert_allclose(hit.natural.elbow, hand.elbow, atol=1e-9)  # as without it
    assert not hit.clearance.collides and hit.clearance.min_clearance_m >= 0.0
    collision = next(f for f in hit.findings if f.code == "collision")
    assert collision.severity in ("ok", "warning")
    # Named as the layout names the part (the figures keep its id).
    assert "into Cooling fin" in collision.reason and "natural posture" in collision.reason
    assert hit.resolved is not None and hit.resolved.found
    np.testing.assert_allclose(hit.solution.q, hit.resolved.q_deg)
    assert np.linalg.norm(hit.elbow - hand.elbow) > 0.01  # the elbow moved
    # The reported posture still holds the bar: its forward kinematics lands on the bar's
    # axis (the hand may have slid along it), on the right hand's half.
    f = forward(hit.arm, np.radians(hit.solution.q))
    grasp_world = hit.grasp[:3, 3]
    shoulder2world = result.manikins[1].shoulder2world("right")
    np.testing.assert_allclose(shoulder2world[:3, :3] @ f.grasp[:3, 3] + shoulder2world[:3, 3],
                               grasp_world, atol=1e-9)
    np.testing.assert_allclose(grasp_world[1:], [0.40, 1.05], atol=1e-6)
    assert 0.0 <= grasp_world[0] <= 0.25
    assert "fin" in hit.to_dict()["natural"]["clearance"]["parts_hit"]


def test_no_collision_free_posture_is_said_so():
    """A wall through the wrist of a push (the hand fixed by the push direction): no swivel
    clears it."""
    first = analyze(layout_of("button"))
    wrist = first.cell("button", "50M").hands[0].wrist
    parts = [Part("wall", "Side wall", MESH)]
    geometry = {"wall": box((0.4, 0.01, 0.4), wrist), "panel": box((1, 0.02, 1),
                                                                   (0, 0.46, 1.2))}
    hand = analyze(layout_of("button", parts=parts), geometry).cell("button", "50M").hands[0]
    assert hand.clearance.collides
    assert hand.resolved is not None and not hand.resolved.found
    assert "no collision-free posture" in hand.resolved.reason
    collision = next(f for f in hand.findings if f.code == "collision")
    assert re.search(r"the \w[\w ]* hits Side wall \(\d+ mm deep\)", collision.reason), \
        collision.reason
    # What stopped the search, by the name the layout gave the part: every posture checked
    # is accounted for, the wall most often (the others swing the elbow into the body).
    blocked = hand.resolved.blocked
    assert blocked and sum(n for _, _, n in blocked) == hand.resolved.checked
    assert blocked[0][1] == "wall"
    assert all(part == "wall" or part.startswith("the body's ") for _, part, _ in blocked)
    assert f"of the {hand.resolved.checked} postures checked, " in collision.reason
    assert re.search(r"\d+ put the (hand|forearm|upper arm) into Side wall", collision.reason)
    doc = hand.to_dict()["resolved"]
    assert sum(b["postures"] for b in doc["blocked"]) == hand.resolved.checked


def test_results_document(plain):
    doc = plain.to_dict()
    text = json.dumps(doc)  # plain JSON: no numpy left inside
    doc = json.loads(text)
    assert doc["format"] == RESULTS_FORMAT and doc["version"] == 1
    assert len(doc["cells"]) == 4 * 3
    assert sum(doc["summary"].values()) == len(doc["cells"])
    cell = next(c for c in doc["cells"] if c["point"] == "high" and c["manikin"] == "5F")
    assert cell["status"] == "problem"
    (hand,) = cell["hands"]
    assert set(hand["q_deg"]) == {"shoulder_flexion", "shoulder_abduction", "humeral_rotation",
                                  "elbow_flexion", "forearm_pronation", "wrist_flexion",
                                  "wrist_abduction"}
    assert {f["code"] for f in hand["findings"]} >= {"reach", "rula"}
    assert hand["rula"]["arm_wrist_score"] >= 1 and len(hand["elbow_mm"]) == 3
    assert {m["id"] for m in doc["manikins"]} == {"5F", "50M", "95M"}
    assert doc["parts"] == {"knob": "Knob", "panel": "Panel"}  # for the reports' people


def test_an_ok_cell_says_what_was_found_not_only_ok(plain):
    """The details' banner and the reports read "OK: within reach (54% of the arm's reach);
    clear of the product (...)", not "OK: ok"."""
    oks = [c for c in plain.cells if c.status == "ok"]  # analysed without a product
    assert oks
    for cell in oks:  # both hands on the bar: each named
        for clause in cell.reason.split("; "):
            assert re.fullmatch(r"((right|left) hand: )?within reach \(\d+% of the arm's "
                                r"reach\)", clause), cell.reason
    layout = layout_of("knob")
    knob = box((0.02, 0.02, 0.02), (0.10, 0.43, 1.20))
    with_product = [c for c in analyze(layout, {"knob": knob}).cells if c.status == "ok"]
    assert with_product
    for cell in with_product:  # the knob is held: no obstacle
        assert re.fullmatch(r"within reach \(\d+% of the arm's reach\); clear of the product "
                            r"\(more than \d+ mm\)", cell.reason), cell.reason


def test_progress_is_reported():
    """First where the manikins are (before any posture), then one cell at a time."""
    calls = []
    analyze(layout_of("knob"), progress=lambda d, t, m: calls.append((d, t, m)))
    assert [(d, t) for d, t, _ in calls] == [(0, 3), (1, 3), (2, 3), (3, 3)]
    assert calls[0][2] == "checking where the manikins are"


def test_either_hand_prefers_the_one_that_reaches_then_the_nearer():
    """Issue 10: 'either' chose the left hand, 200 mm short of a key, over the right, 120 mm
    short, on its RULA score. A hand that reaches beats one that does not; of two that do
    not, the nearer wins; the reason says which rule decided."""
    def cell_at(x, y):
        point = InteractionPoint("key", "Key", PushPoint(position=(x, y, 1.38),
                                                         normal=(0, -1, 0)),
                                 "fingertip_push", "either")
        layout = Layout(name="either", parts=[], points=[point],
                        manikins=default_manikins())
        return analyze(layout).cell("key", "50M")

    far_right = cell_at(0.30, 0.82)  # out of reach of both, nearer the right shoulder
    assert far_right.status == "problem"
    assert far_right.chosen_hand == "right"
    assert "neither reaches it; the right hand comes nearer" in far_right.choice_reason
    right, left = far_right.hand("right"), far_right.hand("left")
    assert right.solution.shortfall_m < left.solution.shortfall_m
    near_left = cell_at(-0.45, 0.60)  # the left reaches, the right does not
    assert near_left.chosen_hand == "left"
    assert near_left.hand("left").solution.converged
    assert not near_left.hand("right").solution.converged
    assert "the left hand reaches it" in near_left.choice_reason


def test_the_search_says_what_it_covered_in_the_grasps_terms():
    """A push is free to roll and to tilt within its friction cone; the reason says that (and
    nothing about a handle's length, which a push has not)."""
    first = analyze(layout_of("button"))
    wrist = first.cell("button", "50M").hands[0].wrist
    geometry = {"wall": box((0.4, 0.01, 0.4), wrist), "panel": box((1, 0.02, 1),
                                                                   (0, 0.46, 1.2))}
    hand = analyze(layout_of("button", parts=[Part("wall", "Wall", MESH)]),
                   geometry).cell("button", "50M").hands[0]
    reason = hand.resolved.reason
    assert "any roll" in reason and "tilted up to 30 deg" in reason
    assert "along" not in reason and "either way round" not in reason


# ---------------------------------------------------------------------------------------
# The search for a clear posture against every candidate checked (the sample layouts)
# ---------------------------------------------------------------------------------------
SAMPLES = Path(__file__).resolve().parents[2] / "layouts"


def _every_candidate(call):
    """The slow path: every candidate of the grid checked against the product, no budget.
    Returns (cost, clear, at a limit) arrays."""
    arm, sol, target, settings = call[3], call[4], call[5], call[8]
    cand = candidate_postures(arm, target, sol,
                              max_swivel_deg=settings.collision_search_max_deg,
                              step_deg=settings.collision_search_step_deg)
    clear = np.array([_is_clear(call, q) for q in cand.q_deg], dtype=bool)
    at_limit = np.array([_at_limit(call, q) for q in cand.q_deg], dtype=bool)
    return cand, clear, at_limit


def _is_clear(call, q_deg) -> bool:
    """One posture (deg) checked against the product on its own."""
    point, manikin, side, arm, _, _, world, volumes, _ = call
    s2w = manikin.shoulder2world(side)
    f = forward(arm, np.radians(q_deg))
    elbow = s2w[:3, :3] @ f.elbow + s2w[:3, 3]
    wrist = s2w[:3, :3] @ f.wrist + s2w[:3, 3]
    hand_rot = s2w[:3, :3] @ f.hand[:3, :3]
    return not world.arm_clearance(s2w[:3, 3], elbow, wrist, hand_rot, volumes,
                                   point.held_parts(side)).collides


def _at_limit(call, q_deg) -> bool:
    arm, settings = call[3], call[8]
    return any(x.severity == "problem" for x in joint_limit_findings(q_deg, arm, settings))


@pytest.mark.slow
@pytest.mark.parametrize("sample", ["seated_console.json", "operation_panel.json"])
def test_where_a_clear_posture_exists_the_analysis_reports_one(sample, monkeypatch):
    """Every colliding natural posture of the samples: where any candidate of the grid is
    clear, the analysis found a clear posture (checked here on its own: the search refines
    its pick between the grid's points), no more than the preference margin less natural
    than the grid's most natural clear one, and with no joint at its limit where a clear
    candidate within that margin has none."""
    layout = load_layout(SAMPLES / sample)
    calls = []
    real = cell_module._resolve

    def spy(*args, **kwargs):
        out = real(*args, **kwargs)
        calls.append((args, out))
        return out

    monkeypatch.setattr(cell_module, "_resolve", spy)
    analyze(layout, load_layout_geometry(layout))
    assert calls, "the sample has colliding natural postures"
    exhaustive = 0
    for args, found in calls:
        cand, clear, at_limit = _every_candidate(args)
        label = f"{args[0].label} / {args[1].id}"
        if not clear.any():
            assert not found.found, label
            continue
        assert found.found, label
        assert _is_clear(args, found.q_deg), label
        if found.exhausted:  # the budget ran out: a clear one, not necessarily the best
            assert found.checked >= clear_search.MAX_CHECKS, label
            continue
        exhaustive += 1
        cheapest = cand.cost[clear].min()
        assert found.choice.cost <= cheapest + clear_search.ROOMIER_COST + 1e-9, label
        if (clear & ~at_limit & (cand.cost <= cheapest + clear_search.ROOMIER_COST)).any():
            assert not _at_limit(args, found.q_deg), label
    assert exhaustive >= len(calls) // 2  # most searches end on their own



def test_a_two_handed_tasks_object_is_no_obstacle_for_either_hand():
    """The paper's cap task (the sample): the right hand grips the 18.5 mm cap, the left the
    bottle it is screwed on. A hand that holds the object rests against it (a palm as broad
    as the hand spans the cap and the bottle's neck): neither part is an obstacle for either
    palm. The same grip on the cap in one hand, the bottle no part of its grasp, hits it."""
    layout = load_layout(SAMPLES / "bottle_cap.json")
    geometry = load_layout_geometry(layout)
    point = layout.point("unscrew_cap")
    assert point.held_parts("right") == ("cap", "bottle")
    assert point.held_parts("left") == ("bottle", "cap")

    def palm_hits(result):
        return {h.part for c in result.cells for hand in c.hands
                for clear in (hand.clearance, hand.natural and hand.natural.clearance)
                if clear is not None for h in clear.hits if h.segment == "hand"}

    result = analyze(layout, geometry)
    assert not palm_hits(result)
    # As the cap turns, the turning hand's contact zone is the same: the bottle is no
    # obstacle for its palm at any step.
    for cell in result.cells:
        turning = next(h for h in cell.hands if h.hand == "right")
        task = next(f for f in turning.findings if f.code == "task")
        assert "Bottle" not in task.reason, (cell.manikin, task.reason)
    one_handed = dataclasses.replace(point, hand="right", left=None, task=None)
    assert one_handed.held_parts("right") == ("cap",)
    layout.replace_point(one_handed)
    assert palm_hits(analyze(layout, geometry)) == {"bottle"}


def test_a_manikin_standing_in_the_product_flags_every_cell_of_hers():
    """The issue's case: the 5F so close to a ledge that it is in her chest. Each of her
    cells is a problem that says so, with the part's name; the others' cells do not carry
    it; the results document holds every manikin's placement."""
    from workbench.core.anthropometry import preset
    from workbench.core.body import body_segments
    from workbench.core.scene import ManikinPlacement

    small = ManikinPlacement("5F", preset("5F"), position=(0.0, 0.0, 0.0))
    chest = next(s for s in body_segments(small.anthropometry) if s.name == "chest")
    front = float(chest.centre[1] + chest.extent[1])
    ledge = box((0.8, 0.2, 0.03), (0.0, front - 0.03 + 0.1, float(chest.centre[2])))
    manikins = [small, ManikinPlacement("95M", preset("95M"), position=(0.0, -0.6, 0.0))]
    layout = Layout(name="ledge", parts=[*BASE_PARTS, Part("ledge", "Writing ledge", MESH)],
                    points=[POINTS["knob"], POINTS["bar"]], manikins=manikins)
    result = analyze(layout, {"ledge": ledge})
    for point in ("knob", "bar"):
        cell = result.cell(point, "5F")
        assert cell.status == "problem"
        assert cell.reason.startswith("the chest is 30 mm inside Writing ledge")
        assert not any(f.code == "body" and f.severity != "ok"
                       for f in result.cell(point, "95M").findings)
    doc = json.loads(json.dumps(result.to_dict()))
    assert doc["placements"]["5F"]["status"] == "problem"
    assert doc["placements"]["95M"]["status"] == "ok"
    assert doc["cells"][0]["placement"][0]["code"] == "body"


def test_a_collision_free_postures_grasp_choice_is_its_own():
    """Where the hand takes a collision-free posture instead of the natural one, what the
    results say it chose of the hand's freedom (around, tilt, spin, curl, which way round)
    is that posture's: the admissible grasp frame of its parameters is the frame it holds.
    Before, it was the natural posture's."""
    from workbench.core import freedom
    from workbench.core.targets import _as_arrays

    layout = load_layout(SAMPLES / "operation_panel.json")
    result = analyze(layout, load_layout_geometry(layout))
    checked = 0
    for c in result.cells:
        point = layout.point(c.point)
        manikin = next(m for m in result.manikins if m.id == c.manikin)
        for hand in c.hands:
            if hand.resolved is None or not hand.resolved.found or hand.arm.side != "right" \
                    or hand.solution.freedom_theta is None:
                continue
            _, (target,) = cell_module.candidates(point, manikin, 0, hand.hand, {})
            rows = _as_arrays([target], "right").freedom_targets(np.zeros(1, dtype=int))
            rot, pos = np.empty((1, 3, 3)), np.empty((1, 3))
            freedom.grasp_frames_batch(rows, np.array([hand.solution.flip_code]),
                                       hand.solution.freedom_theta[None], rot, pos)
            np.testing.assert_allclose(rot[0], hand.solution.grasp[:3, :3], atol=1e-6)
            np.testing.assert_allclose(pos[0], hand.solution.grasp[:3, 3], atol=1e-6)
            assert hand.solution.grasp_choice["flipped"] == (hand.solution.flip_code != 0)
            checked += 1
    assert checked >= 3


def test_a_forearm_over_the_consoles_desk_rests_on_it_but_not_on_a_control():
    """The seated console's lights button on its slope: the forearm lies a few millimetres
    over the desk as the finger presses, where a person rests it; that was a clearance
    warning ("the forearm passes 4 mm from Console desk") an ergonomist would not sign. The
    mode selector's forearm by the joystick keeps its warning: an arm on a control may move
    it."""
    layout = load_layout(SAMPLES / "seated_console.json")
    result = analyze(layout, load_layout_geometry(layout), points=["button_1", "knob_mode"])
    for manikin in ("50M", "95M"):
        cell = result.cell("button_1", manikin)
        hand = cell.hands[0]
        assert cell.status == "ok", cell.reason
        assert not hand.clearance.collides
        assert any((r.segment, r.part) == ("forearm", "console_body") and r.gap_m < 0.010
                   for r in hand.clearance.resting)
        collision = next(f for f in hand.findings if f.code == "collision")
        assert collision.severity == "ok" and "forearm may rest on Console desk" in \
            collision.reason
    selector = result.cell("knob_mode", "50M").hands[0]
    collision = next(f for f in selector.findings if f.code == "collision")
    assert collision.severity == "warning" and "Joystick" in collision.reason
    assert not {r.part for r in selector.clearance.resting} & layout.control_part_ids


def test_a_lever_nudged_past_its_neighbour_is_taken_so_that_the_stroke_ends_clear():
    """The console's trim lever, pinched 50 mm from the second throttle's handle and nudged
    30 mm forward: the hand at rest keeps 5-10 mm from its neighbours, and held so, the
    nudge ran it into them for every manikin (a problem). A person takes a lever so that
    its stroke ends clear: the hand taken clear where the push ends, carried back to start,
    and the finding says so."""
    layout = load_layout(SAMPLES / "seated_console.json")
    result = analyze(layout, load_layout_geometry(layout), points=["lever_trim"])
    for manikin in ("5F", "50M", "95M"):
        hand = result.cell("lever_trim", manikin).hands[0]
        task = next(f for f in hand.findings if f.code == "task")
        assert task.severity != "problem", (manikin, task.reason)
        assert "hits" not in task.reason
        assert not hand.motion.collides.any()
        assert "so that the push ends clear of the product" in task.reason
