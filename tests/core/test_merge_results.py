"""Incremental recompute: analyse only the edited points and merge into the earlier results;
the merged document must be what a full analysis of the edited layout gives."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from workbench.core.analysis import analyze, merge_results
from workbench.core.checks import DEFAULT_SETTINGS
from workbench.core.collision import CollisionWorld
from workbench.core.scene import moved_point
from workbench.io.geometry import load_layout_geometry
from workbench.io.layout_file import load_layout

PANEL = Path(__file__).resolve().parents[2] / "layouts" / "operation_panel.json"
VOLATILE = ("created",)


@pytest.fixture(scope="module")
def panel():
    layout = load_layout(PANEL)
    geometry = load_layout_geometry(layout)
    return layout, geometry, analyze(layout, geometry).to_dict()


def same(a: dict, b: dict):
    assert {k: v for k, v in a.items() if k not in VOLATILE} == \
        {k: v for k, v in b.items() if k not in VOLATILE}
    assert list(a) == list(b)  # the same keys in the same order


def test_points_option_analyses_only_those(panel):
    layout, geometry, full = panel
    part = analyze(layout, geometry, points=["handle_low", "knob_speed"]).to_dict()
    assert [p["id"] for p in part["points"]] == ["knob_speed", "handle_low"]  # layout order
    assert [c["point"] for c in part["cells"]] == ["knob_speed"] * 3 + ["handle_low"] * 3
    assert part["cells"] == [c for c in full["cells"]
                             if c["point"] in ("knob_speed", "handle_low")]
    with pytest.raises(KeyError, match="nope"):
        analyze(layout, points=["nope"])
    with pytest.raises(ValueError, match="string"):
        analyze(layout, points="knob_speed")


def test_world_option_equals_geometry(panel):
    layout, geometry, full = panel
    again = analyze(layout, world=CollisionWorld(geometry)).to_dict()
    same(again, full)


def test_merge_after_moving_a_point_equals_the_full_reanalysis(panel):
    layout, geometry, full = panel
    edited = layout.copy()
    edited.replace_point(moved_point(layout.point("knob_speed"), [0.05, 0.0, 0.25]))
    world = CollisionWorld(geometry)
    new = analyze(edited, world=world, points=["knob_speed"]).to_dict()
    merged = merge_results(full, new, edited)
    reference = analyze(edited, geometry).to_dict()
    assert merged["cells"] == reference["cells"]
    assert merged["summary"] == reference["summary"]
    same(merged, reference)
    assert merged["cells"] != full["cells"]  # the edit changed something
    assert sum(merged["summary"].values()) == len(merged["cells"]) == 30


def test_merge_drops_removed_points_and_manikins_and_follows_the_order(panel):
    layout, geometry, full = panel
    edited = layout.copy()
    edited.remove_point("dial_setpoint")
    edited.remove_manikin("95M")
    moved = moved_point(edited.point("button_start"), [0.0, 0.0, -0.1])
    edited.replace_point(moved)
    new = analyze(edited, geometry, points=["button_start"]).to_dict()
    merged = merge_results(full, new, edited)
    reference = analyze(edited, geometry).to_dict()
    same(merged, reference)
    assert [m["id"] for m in merged["manikins"]] == ["5F", "50M"]
    assert "dial_setpoint" not in {c["point"] for c in merged["cells"]}


def test_merge_refuses_stale_or_missing_cells(panel):
    layout, geometry, full = panel
    edited = layout.copy()
    edited.replace_point(moved_point(layout.point("knob_speed"), [0.0, 0.0, 0.1]))
    nothing = analyze(edited, geometry, points=[]).to_dict()
    # knob_speed moved but was not re-analysed: its old cells are stale.
    with pytest.raises(ValueError, match="knob_speed/5F"):
        merge_results(full, nothing, edited)
    dropped = merge_results(full, nothing, edited, missing="drop")
    assert "knob_speed" not in {c["point"] for c in dropped["cells"]}
    assert sum(dropped["summary"].values()) == len(dropped["cells"]) == 27
    with pytest.raises(ValueError, match="missing"):
        merge_results(full, nothing, edited, missing="ignore")


def test_merge_refuses_other_settings_and_other_documents(panel):
    layout, geometry, full = panel
    other = dataclasses.replace(DEFAULT_SETTINGS, clearance_warning_mm=25.0)
    new = analyze(layout, geometry, settings=other, points=["knob_speed"]).to_dict()
    with pytest.raises(ValueError, match="settings"):
        merge_results(full, new, layout)
    with pytest.raises(ValueError, match="new"):
        merge_results(full, {"format": "something else"}, layout)


def test_merge_carries_each_manikins_placement_to_the_cells_it_kept(panel):
    """The ledge pushed 160 mm towards the people, into the bodies: re-analysing one point
    judges every manikin's placement again, and the cells kept from the earlier results
    carry it as a full re-analysis does (same placement findings; where the arm's result is
    unchanged, the same status and reason)."""
    layout, geometry, full = panel
    world = CollisionWorld(geometry)
    move = np.eye(4)
    move[1, 3] = -0.16
    world.move_part("ledge", move)
    new = analyze(layout, world=world, points=["knob_speed"]).to_dict()
    merged = merge_results(full, new, layout)
    ref = analyze(layout, world=world).to_dict()
    assert any(p["status"] == "problem" for p in ref["placements"].values())
    assert merged["placements"] == ref["placements"]
    for got, want in zip(merged["cells"], ref["cells"], strict=True):
        assert got["placement"] == want["placement"]
        if got["hands"] == want["hands"]:
            assert (got["status"], got["reason"]) == (want["status"], want["reason"])
    assert merged["summary"]["problem"] >= sum(
        1 for c in merged["cells"] if ref["placements"][c["manikin"]]["status"] == "problem")
