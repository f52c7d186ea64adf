"""The PDF report's method page: how the postures were found and judged, the settings with
their meanings, and the sources, for :mod:`workbench.io.report_pdf`.
"""

from __future__ import annotations

from reportlab.lib.units import mm
from reportlab.platypus import (
    Flowable,
    PageBreak,
    Spacer,
    Table,
    TableStyle,
)

from workbench.core.arm import JOINT_NAMES
from workbench.core.checks import rula_action, setting_meaning
from workbench.io._pdf_figures import _JOINT_SHORT
from workbench.io._pdf_sections import _Index
from workbench.io._pdf_style import _BODY_W, _GRID, _HEAD_BG, _esc, _p

_METHOD = [
    ("The posture at each control is the natural arm posture of the seed paper, Kondo's "
     "<i>Inverse Kinematics of a Human Arm</i>, computed in its four stages. The workbench "
     "keeps the stages as its model of a natural posture and makes each exact where the "
     "paper leaves it vague."),
    ("<b>1. The sensorimotor estimate.</b> Soechting and Flanders' regression (the paper's "
     "Eqs. 1-2) gives the elevation and yaw of the upper arm and of the forearm from the "
     "target's distance, azimuth and elevation seen from the shoulder. The workbench applies "
     "it to the wrist centre, with the wrist in its functional position (20 deg extension, "
     "10 deg ulnar deviation, forearm neutral), uses atan2 for the angles and keeps the "
     "published coefficients (they are not rescaled to the manikin)."),
    ("<b>2. The humeral rotation repair by the elbow swivel.</b> Where the estimate needs a "
     "humeral rotation outside its range, the paper swivels the elbow about the "
     "shoulder-wrist axis. The workbench puts the elbow on the exact swivel circle of the "
     "target, at the estimate's swivel angle, computes every arm joint along that circle in "
     "closed form, and takes the swivel nearest the estimate, in whichever direction is "
     "nearer, at which all four arm joints (not only the humeral rotation) are within their "
     "limits."),
    ("<b>3. The functional wrist and its alignment.</b> The hand is aligned with the "
     "control's grasp frame: the whole pose, the grip axis of a handle, a pinch "
     "perpendicular to a rod, or the position alone. Each case is solved exactly; where the "
     "grip leaves the spin about the handle free, the workbench chooses, among the exact "
     "solutions, the one whose wrist is nearest the functional position (abduction least) "
     "and which swivels the elbow only when needed, as the paper orders its preferences. The "
     "weights of that choice are engineering choices, not measured values."),
    ("<b>4. The null-space minimum-norm final adjustment.</b> The paper's iteration "
     "(Eqs. 3-4) removes what error is left, with the minimum-norm joint step inside the "
     "limits. Because stages 1-3 are exact, the workbench runs it only where they find no "
     "posture within the joint limits; it then returns the closest posture within the "
     "limits, marks it not converged and reports the shortfall and the joints at their "
     "limits."),
    ("<b>Beyond the paper.</b> The checks of the analysis: reach, joint limits, RULA and "
     "clearance to the product's parts; where an arm segment hits a part, a search over the "
     "elbow swivel and the hand's spin for a collision-free posture (\"resolved\"), reported "
     "with how far it moved."),
]


_SOURCES = [
    ("Joint ranges",
     "The AAOS column of Norkin &amp; White, <i>Measurement of Joint Motion: A Guide to "
     "Goniometry</i>, Table A.1, applied as box limits on the engine's Euler angles. Shoulder "
     "abduction is capped at 90 deg by the shoulder's X-Y'-Z'' sequence; horizontal "
     "adduction, 45 deg past the sagittal plane, rests on secondary sources (unverified). "
     "The limits are the same for every manikin (range of motion barely depends on body "
     "size). The values used:"),
    ("Anthropometry",
     "ANSUR II, the 2012 survey of U.S. Army personnel (Gordon et al. 2014, NATICK/TR-15/007; "
     "4,082 men and 1,986 women): unweighted sample percentiles of the public data, each "
     "dimension taken on its own. Upper arm = acromion-radiale length, forearm = "
     "radiale-stylion length. The glenohumeral centre is placed after Reed, Manary &amp; "
     "Schneider (1999), with an estimated medial offset (unverified)."),
    ("RULA",
     "McAtamney, L., Corlett, E.N. (1993) RULA: a survey method for the investigation of "
     "work-related upper limb disorders, <i>Applied Ergonomics</i> 24(2):91-99. The "
     "workbench scores the arm and wrist only (posture score A, plus muscle use and "
     "force/load): the neck, trunk and legs are not scored, so RULA's action levels, meant "
     "for the grand score, are applied to the arm-and-wrist score: {levels}. The analysis "
     "raises a warning from a score of {warning} and a problem from {problem}."),
    ("Grasp offsets",
     "Hand-to-grasp transforms scaled by each manikin's hand length and breadth: the grip "
     "axis 0.32 hand lengths from the wrist crease and the palm length 0.60 (measured on "
     "ANSUR II), finger segment lengths and joint positions after Buchholz, Armstrong &amp; "
     "Goldstein (1992) and An et al. (1979), finger thicknesses after Sancho-Bru; the finger "
     "postures of each grasp and the palm contact are engineering estimates."),
]


def _setting_value(value) -> str:
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, float):
        return f"{value:g}"
    return "-" if value is None else str(value)


def _method(ix: _Index) -> list[Flowable]:
    story: list[Flowable] = [PageBreak(), _p("Method and sources", "h1"),
                             _p("The posture engine", "h2")]
    story += [_p(text, "para") for text in _METHOD]
    story.append(_p("Sources of the figures", "h2"))
    story.append(_p(f"<b>{_SOURCES[0][0]}.</b> {_SOURCES[0][1]}", "para"))
    limits = next((h["limits_deg"] for c in ix.results["cells"] for h in c["hands"]
                   if "limits_deg" in h), None)
    if limits is not None:
        rows = [[_p("<b>Joint</b>", "cell"), _p("<b>Lower (deg)</b>", "cell"),
                 _p("<b>Upper (deg)</b>", "cell")]]
        rows += [[_p(_JOINT_SHORT[j], "cell"), _p(f"{limits[j][0]:g}", "cell"),
                  _p(f"{limits[j][1]:g}", "cell")] for j in JOINT_NAMES]
        t = Table(rows, colWidths=[45 * mm, 25 * mm, 25 * mm], hAlign="LEFT")
        t.setStyle(TableStyle([("BACKGROUND", (0, 0), (-1, 0), _HEAD_BG),
                               ("GRID", (0, 0), (-1, -1), 0.4, _GRID),
                               ("TOPPADDING", (0, 0), (-1, -1), 1),
                               ("BOTTOMPADDING", (0, 0), (-1, -1), 1.5)]))
        story += [Spacer(1, 1.5 * mm), t, Spacer(1, 2 * mm)]
    levels = ", ".join(f"{band} {_esc(rula_action(low))}" for band, low in
                       (("1-2", 1), ("3-4", 3), ("5-6", 5), ("7 and more", 7)))
    for title, text in _SOURCES[1:]:
        text = text.format(levels=levels, warning=ix.rula_warning, problem=ix.rula_problem) \
            if title == "RULA" else text
        story.append(_p(f"<b>{title}.</b> {text}", "para"))
    story.append(_p("<b>Analysis thresholds</b> (the document's settings):", "para"))
    settings = ix.results["settings"]
    if settings:
        rows = [[_p("<b>Setting</b>", "cell"), _p("<b>Value</b>", "cell"),
                 _p("<b>Meaning</b>", "cell")]]
        rows += [[_p(_esc(k), "cell"), _p(_esc(_setting_value(v)), "cell"),
                  _p(_esc(setting_meaning(k)), "cell")] for k, v in settings.items()]
        t = Table(rows, colWidths=[48 * mm, 20 * mm, _BODY_W - 68 * mm], hAlign="LEFT")
        t.setStyle(TableStyle([("BACKGROUND", (0, 0), (-1, 0), _HEAD_BG),
                               ("VALIGN", (0, 0), (-1, -1), "TOP"),
                               ("GRID", (0, 0), (-1, -1), 0.4, _GRID),
                               ("TOPPADDING", (0, 0), (-1, -1), 1),
                               ("BOTTOMPADDING", (0, 0), (-1, -1), 1.5)]))
        story += [Spacer(1, 1.5 * mm), t]
    else:
        story.append(_p("The document lists none.", "grey"))
    story.append(_p("Every figure and its source in detail: docs/sources.md of the workbench; "
                    "the posture engine: docs/posture-engine.md.", "grey"))
    return story
