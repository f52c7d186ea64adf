"""Reach, joint-limit and RULA checks of single postures."""

import itertools
import math

import numpy as np
import pytest

from workbench.core.arm import JOINT_NAMES, Arm
from workbench.core.checks import (
    RULA_TABLE_A,
    Finding,
    joint_limit_findings,
    reach_finding,
    rula_finding,
    rula_score,
    upper_arm_finding,
    worst,
)
from workbench.core.kinematics import forward
from workbench.core.posture import Target, solve

ARM = Arm.preset("50M")


def q_of(**deg):
    q = np.zeros(7)
    for name, v in deg.items():
        q[JOINT_NAMES.index(name)] = v
    return q


def score(**deg):
    q = q_of(**deg)
    f = forward(ARM, np.radians(q))
    return rula_score(q, f.elbow, f.wrist, ARM, midline_offset_m=0.2)


# -- RULA Table A ---------------------------------------------------------------------------
def test_table_a_corners_and_monotonicity():
    def a(u, lo, w, t):
        return RULA_TABLE_A[(u - 1) * 3 + lo - 1, (w - 1) * 2 + t - 1]

    assert a(1, 1, 1, 1) == 1 and a(6, 3, 4, 2) == 9
    # A worse posture of any one body part never lowers the posture score (RULA93).
    for u, lo, w, t in itertools.product(range(1, 7), range(1, 4), range(1, 5), range(1, 3)):
        here = a(u, lo, w, t)
        if u < 6:
            assert a(u + 1, lo, w, t) >= here
        if lo < 3:
            assert a(u, lo + 1, w, t) >= here
        if w < 4:
            assert a(u, lo, w + 1, t) >= here
        if t < 2:
            assert a(u, lo, w, t + 1) >= here


def test_relaxed_posture_scores_1():
    s = score(elbow_flexion=90)
    assert (s.upper_arm, s.lower_arm, s.wrist, s.wrist_twist) == (1, 1, 1, 1)
    assert s.posture_score_a == 1 and s.arm_wrist_score == 1
    assert rula_finding(s).severity == "ok"


@pytest.mark.parametrize(("flexion", "expected"), [(10, 1), (30, 2), (60, 3), (120, 4)])
def test_upper_arm_bands_by_elevation(flexion, expected):
    assert score(shoulder_flexion=flexion, elbow_flexion=90).upper_arm == expected


def test_upper_arm_extension_and_abduction():
    assert score(shoulder_flexion=-40, elbow_flexion=90).upper_arm == 2  # extension > 20
    # Raised 60 deg out to the side: 45-90 band (3), +1 for abduction.
    s = score(shoulder_abduction=60, elbow_flexion=90)
    assert s.upper_arm_abduction_deg == pytest.approx(60, abs=1) and s.upper_arm == 4


@pytest.mark.parametrize(("behind_deg", "expected"), [(10, "ok"), (30, "warning"),
                                                      (55, "problem")])
def test_an_upper_arm_swung_behind_the_body_is_iso_11226s_retroflexion(behind_deg, expected):
    """ISO 11226 rates upper-arm retroflexion not acceptable: the elbow swung back in the
    sagittal plane by 10, 30 and 55 deg (y forward, z up: the elbow at (0, -sin a, -cos a)),
    counted from 20 deg, a problem beyond 45."""
    a = math.radians(behind_deg)
    finding = upper_arm_finding(0.3 * np.array([0.0, -math.sin(a), -math.cos(a)]))
    assert finding.severity == expected, finding.reason
    assert finding.figures["upper_arm_retroflexion_deg"] == pytest.approx(behind_deg, abs=0.1)
    if expected != "ok":
        assert f"{behind_deg} deg behind the body" in finding.reason
    # Out to the side and a little back is abduction, not retroflexion: 6 deg behind.
    side = upper_arm_finding(0.3 * np.array([1.0, -0.1, 0.0]) / math.hypot(1.0, 0.1))
    assert side.figures["upper_arm_retroflexion_deg"] == pytest.approx(5.7, abs=0.1)
    assert "behind" not in side.reason


@pytest.mark.parametrize(("elbow", "expected"), [(30, 2), (80, 1), (130, 2)])
def test_lower_arm_bands(elbow, expected):
    assert score(elbow_flexion=elbow).lower_arm == expected


@pytest.mark.parametrize(("wflex", "wdev", "expected"),
                         [(0, 0, 1), (10, 0, 2), (-30, 0, 3), (-30, -20, 4), (10, 15, 3)])
def test_wrist_bands_and_deviation(wflex, wdev, expected):
    assert score(elbow_flexion=90, wrist_flexion=wflex, wrist_abduction=wdev).wrist == expected


def test_wrist_twist_near_the_end_of_range():
    assert score(elbow_flexion=90, forearm_pronation=20).wrist_twist == 1
    assert score(elbow_flexion=90, forearm_pronation=70).wrist_twist == 2
    assert score(elbow_flexion=90, forearm_pronation=-70).wrist_twist == 2


def test_working_across_the_midline_adds_to_the_lower_arm():
    # Forearm swung across the body (internal humeral rotation): the hand past the midline.
    s = score(elbow_flexion=90, humeral_rotation=70, shoulder_flexion=30)
    assert s.lower_arm == 2


def test_rula_severity_and_action_text():
    worst_case = score(shoulder_flexion=120, shoulder_abduction=40, elbow_flexion=30,
                       wrist_flexion=-50, wrist_abduction=-25, forearm_pronation=75)
    assert worst_case.arm_wrist_score >= 7
    assert rula_finding(worst_case).severity == "problem"
    reach = score(shoulder_flexion=60, elbow_flexion=90, wrist_flexion=-20)
    assert reach.arm_wrist_score in (3, 4)  # the functional wrist alone scores 3 in RULA
    f = rula_finding(reach)
    assert f.severity == "ok" and "investigate further" in f.reason


# -- reach and limits -------------------------------------------------------------------------
def test_reach_findings():
    far = solve(ARM, Target([0.1, 1.0, 0.0]))
    f = reach_finding(far, ARM)
    assert f.severity == "problem" and f.figures["shortfall_mm"] > 300
    assert "out of reach by" in f.reason
    near = solve(ARM, Target([0.0, 0.62, 0.0]))
    assert near.converged
    assert reach_finding(near, ARM).severity == "warning"
    comfy = solve(ARM, Target([0.1, 0.35, -0.2]))
    assert reach_finding(comfy, ARM).severity == "ok"


def test_joint_limit_findings_name_the_joint_and_angle():
    q = q_of(forearm_pronation=80, wrist_flexion=-66, elbow_flexion=90)
    found = {(f.figures["joint"], f.severity) for f in joint_limit_findings(q, ARM)}
    assert ("forearm_pronation", "problem") in found
    assert ("wrist_flexion", "warning") in found
    assert not any(j == "elbow_flexion" for j, _ in found)
    text = " ".join(f.reason for f in joint_limit_findings(q, ARM))
    assert "forearm rotation at its pronation limit (80 deg)" in text
    assert "wrist flexion near its extension limit (-66 of -70 deg)" in text


def test_worst_and_bad_severity():
    assert worst([]) == "ok"
    assert worst([Finding("a", "ok", ""), Finding("b", "problem", ""),
                  Finding("c", "warning", "")]) == "problem"
    with pytest.raises(ValueError, match="severity"):
        Finding("x", "bad", "")
