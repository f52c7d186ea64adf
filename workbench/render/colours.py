"""Every colour the 3D view and the report pictures use, in one place.

The status colours carry meaning (``docs/results-format.md``: a cell's ``status`` is
``"ok"``, ``"warning"`` or ``"problem"``) and must read at a glance, so nothing else in the
scene is drawn in a strong green, amber or red: the product is a neutral grey (a mesh
file's own colours are not used by default, since a red housing would read as a problem), the
arm a steel blue, the selection a cyan. The three status colours differ in lightness as well
as hue, so that they stay apart for the most common colour-vision deficiencies and in a
greyscale print: green is mid, amber light, red dark.

All colours are RGB triples of floats in [0, 1].
"""

from __future__ import annotations

from workbench.core.checks import SEVERITIES, worst_status

__all__ = [
    "ARM_RGB",
    "BACKGROUND_BOTTOM_RGB",
    "BACKGROUND_TOP_RGB",
    "BODY_RGB",
    "EDGE_RGB",
    "ENVELOPE_RGB",
    "HAND_RGB",
    "HIGHLIGHT_RGB",
    "PART_RGB",
    "PATCH_RGB",
    "PREVIEW_RGB",
    "PRIMITIVE_RGB",
    "SEVERITY_ORDER",
    "SEVERITY_RGB",
    "TRIAD_RGB",
    "UNKNOWN_RGB",
    "status_rgb",
    "worst_status",
]

#: Severities from least to most severe: the analysis' own table (``core.checks``), and
#: :func:`worst_status` its rule, re-exported for the views.
SEVERITY_ORDER: tuple[str, ...] = SEVERITIES

#: The status of a point, as its marker shows it.
SEVERITY_RGB: dict[str, tuple[float, float, float]] = {
    "ok": (0.16, 0.66, 0.30),  # green
    "warning": (1.00, 0.70, 0.05),  # amber
    "problem": (0.84, 0.09, 0.09),  # red
}
#: A point with no result yet (before the analysis has run, or for another manikin).
UNKNOWN_RGB = (0.55, 0.55, 0.58)

#: Product parts: a light neutral grey that lets every status colour stand out.
PART_RGB = (0.80, 0.81, 0.83)
#: The parts' outlines (sharp edges).
EDGE_RGB = (0.35, 0.36, 0.40)
#: The fitted primitive drawn over its control: dark, so the fit reads against the grey part.
PRIMITIVE_RGB = (0.28, 0.30, 0.36)
#: Upper arm and forearm, and the hand (a shade darker so that the wrist reads).
ARM_RGB = (0.33, 0.52, 0.80)
HAND_RGB = (0.22, 0.38, 0.66)
#: The rest of the manikin (torso, head), drawn faintly for context.
BODY_RGB = (0.62, 0.68, 0.78)
#: The reach envelope, translucent.
ENVELOPE_RGB = (0.45, 0.62, 0.95)
#: The selected point's halo.
HIGHLIGHT_RGB = (0.00, 0.78, 0.92)
#: A proposed primitive (a fit not yet accepted), drawn translucent: a violet that is none
#: of the status colours nor the selection's cyan, so a proposal never reads as a result.
PREVIEW_RGB = (0.62, 0.36, 0.90)
#: The faces a pick selected on a part: a magenta, apart from the part's grey, the status
#: colours (much more blue than the problem red), the selection's cyan and the preview's
#: violet (lighter and redder).
PATCH_RGB = (0.92, 0.30, 0.72)
#: The grasp frame's x, y and z axes. The convention (x red, y green, z blue) is what every
#: CAD user reads; the triad is small and only drawn with a posture, where the status colour
#: is on the marker, not on the arm.
TRIAD_RGB = ((0.85, 0.15, 0.15), (0.15, 0.65, 0.20), (0.15, 0.30, 0.90))
#: A soft vertical gradient behind everything (light, for reports printed on white).
BACKGROUND_TOP_RGB = (0.97, 0.97, 0.98)
BACKGROUND_BOTTOM_RGB = (0.80, 0.82, 0.86)


def status_rgb(status: str | None) -> tuple[float, float, float]:
    """The colour of a status; ``None`` or an unknown string gives :data:`UNKNOWN_RGB`."""
    return SEVERITY_RGB.get(status, UNKNOWN_RGB) if status is not None else UNKNOWN_RGB
