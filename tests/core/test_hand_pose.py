"""A posture is drawn from a ``HandPose``: the engine's own figures during a drag, the results
file's when an analysis is read back. The two must be the same posture, to the precision the
file keeps (docs/results-format.md: millimetres to 0.1, joint angles to 0.01 deg, the grasp's
axes to 6 decimals), and say the same of what the arm goes into."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from workbench.core.analysis import analyze
from workbench.core.hand_pose import HandPose, cell_poses
from workbench.core.results import HandResult
from workbench.io.geometry import load_layout_geometry
from workbench.io.layout_file import load_layout

PANEL = Path(__file__).resolve().parents[2] / "layouts" / "operation_panel.json"

#: Half the file's last digit: what its rounding can move a figure by.
HALF_TENTH_MM = 0.05e-3 + 1e-12
HALF_HUNDREDTH_DEG = np.radians(0.005) + 1e-12


@pytest.fixture(scope="module")
def panel_hands():
    """The hands of the sample panel's low handle (the 50M's forearm into the writing
    ledge) and speed knob (clear), analysed with the product."""
    layout = load_layout(PANEL)
    result = analyze(layout, load_layout_geometry(layout),
                     points=["handle_low", "knob_speed"])
    return [h for c in result.cells for h in (*c.hands, *c.alternatives)
            if isinstance(h, HandResult)]


def test_the_engines_posture_and_the_files_are_one_posture(panel_hands):
    assert len(panel_hands) >= 6
    for hand in panel_hands:
        typed, read = HandPose.of_result(hand), HandPose.of_dict(hand.to_dict())
        assert typed.hand == read.hand == hand.hand
        for name in ("shoulder", "elbow", "wrist", "grasp"):
            np.testing.assert_allclose(getattr(typed, name), getattr(read, name), rtol=0,
                                       atol=HALF_TENTH_MM, err_msg=name)
        np.testing.assert_allclose(typed.q_rad, read.q_rad, rtol=0, atol=HALF_HUNDREDTH_DEG)
        np.testing.assert_allclose(typed.grasp_axes, read.grasp_axes, rtol=0, atol=5e-7)
        assert typed.shortfall_m == pytest.approx(read.shortfall_m, abs=HALF_TENTH_MM)
        assert typed.parts_hit == read.parts_hit
        assert typed.segments_hit == read.segments_hit


def test_an_arm_in_the_product_says_which_segment_and_part_from_either_source(panel_hands):
    hit = [h for h in panel_hands if h.clearance is not None and h.clearance.collides]
    assert hit, "the 50M's low handle puts the forearm into the writing ledge"
    for hand in hit:
        for pose in (HandPose.of_result(hand), HandPose.of_dict(hand.to_dict())):
            assert set(pose.parts_hit) == {h.part for h in hand.clearance.hits}
            assert set(pose.segments_hit) <= {"upper arm", "forearm", "hand"}
            assert pose.segments_hit


def test_a_files_hand_without_a_posture_or_with_a_bad_one_is_refused_by_name(panel_hands):
    good = panel_hands[0].to_dict()
    (only,) = cell_poses({"hands": [good, {"hand": "right", "converged": False}]})
    np.testing.assert_array_equal(only.elbow, HandPose.of_dict(good).elbow)
    with pytest.raises(KeyError, match="elbow_mm"):
        HandPose.of_dict({k: v for k, v in good.items() if k != "elbow_mm"})
    with pytest.raises(ValueError, match="wrist_mm: expected 3 numbers"):
        HandPose.of_dict({**good, "wrist_mm": [1.0, 2.0]})
    no_angles = HandPose.of_dict({**good, "q_deg": {"shoulder_flexion": 10.0}})
    assert no_angles.q_rad is None  # drawn from its positions alone
    (left,) = cell_poses({"hands": [good, {**good, "hand": "left"}]}, side="left")
    assert left.hand == "left"
