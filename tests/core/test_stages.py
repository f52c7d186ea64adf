"""The seed paper's four stages of one cell: solved as the analysis solves it, so the last
stage is the results' posture of that hand."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from workbench.core.analysis import analyze
from workbench.core.collision import CollisionWorld
from workbench.core.posture import STAGE_NAMES
from workbench.core.stages import stage_postures
from workbench.io.geometry import load_layout_geometry
from workbench.io.layout_file import load_layout

PANEL = Path(__file__).resolve().parents[2] / "layouts" / "operation_panel.json"
DRAW_KEYS = ("hand", "shoulder_mm", "elbow_mm", "wrist_mm", "grasp_mm", "q_deg")


@pytest.fixture(scope="module")
def panel():
    layout = load_layout(PANEL)
    geometry = load_layout_geometry(layout)
    return layout, CollisionWorld(geometry), analyze(layout, geometry).to_dict()


def test_the_last_stage_is_the_results_posture_for_every_hand(panel):
    layout, world, results = panel
    checked = resolved = 0
    for cell in results["cells"]:
        for hand in (*cell["hands"], *cell["alternatives"]):
            if hand["hand"] == "none":
                continue
            stages = stage_postures(layout, cell["point"], cell["manikin"], hand["hand"],
                                    world=world)
            assert [s["stage"] for s in stages] == list(STAGE_NAMES)
            last = stages[-1]
            # The algorithm's last stage is the natural posture: the hand's own, or, where
            # that collides and a clear one is reported, the one kept as "natural".
            natural = hand["natural"] or hand
            for key in ("elbow_mm", "wrist_mm", "grasp_mm"):
                assert np.allclose(last[key], natural[key], atol=0.1), (cell["point"], key)
            assert np.allclose(last["shoulder_mm"], hand["shoulder_mm"], atol=0.1)
            assert last["q_deg"].keys() == natural["q_deg"].keys()
            assert np.allclose(list(last["q_deg"].values()), list(natural["q_deg"].values()),
                               atol=0.01)
            assert last["position_error_mm"] == pytest.approx(hand["position_error_mm"],
                                                              abs=1e-3)
            assert last["reached"] == hand["converged"]
            found = bool(hand["resolved"] and hand["resolved"]["found"])
            assert last["resolved_differs"] == found
            if found:
                resolved += 1
                assert "collision-free" in last["title"]
            assert not any(s["resolved_differs"] for s in stages[:-1])
            checked += 1
    assert checked >= 30 and resolved >= 1


def test_stage_dicts_have_the_drawing_keys_and_titles(panel):
    layout, _, _ = panel
    stages = stage_postures(layout, "knob_high", "5F", "right")  # out of reach: stage 4 runs
    for k, s in enumerate(stages, start=1):
        for key in DRAW_KEYS:
            assert key in s
        assert s["hand"] == "right"
        assert s["title"].startswith(f"{k}. ")
        assert len(s["elbow_mm"]) == 3 and len(s["q_deg"]) == 7
        assert s["resolved_differs"] is False  # no world given: not judged
    assert "Sensorimotor estimate" in stages[0]["title"] and "Eqs. 1-2" in stages[0]["title"]
    assert "Eqs. 3-4" in stages[3]["title"] and "short of the target" in stages[3]["title"]
    assert stages[3]["reached"] is False
    # The final adjustment improves on the closed form's wrist stage.
    assert stages[3]["position_error_mm"] <= stages[2]["position_error_mm"]


def test_a_reached_cell_needs_no_final_adjustment(panel):
    layout, _, _ = panel
    stages = stage_postures(layout, "knob_speed", "50M")  # the point names the right hand
    assert "not needed" in stages[3]["title"]
    assert stages[3]["elbow_mm"] == stages[2]["elbow_mm"]
    assert stages[3]["reached"] and stages[3]["position_error_mm"] < 0.1


def test_stage_postures_validates(panel):
    layout, _, _ = panel
    with pytest.raises(ValueError, match="side"):
        stage_postures(layout, "knob_high", "5F")  # "either": which hand?
    with pytest.raises(ValueError, match="side"):
        stage_postures(layout, "knob_speed", "5F", "left")  # a right-hand point
    with pytest.raises(KeyError):
        stage_postures(layout, "knob_speed", "99X", "right")
    with pytest.raises(KeyError):
        stage_postures(layout, "nope", "5F", "right")


def test_each_stage_is_judged_against_the_limits_as_a_result_is(panel):
    """The stages' joints carry the same judgement as a result's (issue 10: a stage-3 wrist
    deviation of 35 deg against -30..20 was shown as ok): the findings of
    ``checks.joint_limit_findings`` for the stage's angles; an intermediate stage may be
    beyond a limit, the last one never."""
    from workbench.core.arm import JOINT_NAMES, Arm
    from workbench.core.checks import joint_limit_findings

    layout, _, results = panel
    beyond = 0
    arm = Arm.preset("50M")  # the limits are every manikin's
    for cell in results["cells"]:
        for hand in cell["hands"]:
            if hand["hand"] == "none":
                continue
            stages = stage_postures(layout, cell["point"], cell["manikin"], hand["hand"])
            for k, stage in enumerate(stages):
                q = [stage["q_deg"][j] for j in JOINT_NAMES]
                expected = [f.to_dict() for f in joint_limit_findings(q, arm)]
                got = stage["joint_findings"]
                assert [f["reason"] for f in got] == [f["reason"] for f in expected]
                n = sum(" beyond its " in f["reason"] for f in got)
                if k == len(stages) - 1:
                    assert n == 0, (cell["point"], cell["manikin"])
                beyond += n
    assert beyond > 0  # the estimate (stage 1) does leave the limits somewhere
