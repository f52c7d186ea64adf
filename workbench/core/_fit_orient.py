"""Which way a fitted axis or push normal points: away from the part's body, towards the
person (:func:`workbench.core.fitting.fit_primitive`, "Axis sign"). The sign decides the
thumb side of a grip and the sense of a turn, and a least-squares fit leaves it to chance.

Pure: numpy; no Qt, no VTK.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from workbench.core.primitives import Cylinder, Primitive, PushPoint, Rod, _canonical_sign

if TYPE_CHECKING:  # the patch and part the fitter reads (only their fields are used here)
    from workbench.core.fitting import _Part, _Patch

__all__ = ["ORIENT_FEATURE_SIZE_RATIO", "ORIENT_MIN_COS", "PERSON_DIRECTION", "orient"]

#: A fitted axis takes its sign from the part's body (away from it) only when the part is at
#: least this many times the primitive's size: a knob moulded on a panel, not a knob that is
#: its own part (whose skirt would otherwise turn it round). An engineering estimate.
ORIENT_FEATURE_SIZE_RATIO = 2.0

#: A cue decides an axis' sign only when it lies within 60 deg of the axis (|cos| >= 0.5);
#: a cue across the axis says nothing about its ends. An engineering estimate.
ORIENT_MIN_COS = 0.5

#: Where the person is when no position is given: the product frame has y away from them
#: (``workbench.core.scene``), so they are towards -y.
PERSON_DIRECTION = (0.0, -1.0, 0.0)


def _towards_person(centre: np.ndarray, person_at_m: np.ndarray | None) -> np.ndarray:
    if person_at_m is not None:
        d = person_at_m - centre
        n = float(np.linalg.norm(d))
        if n > 0.0:
            return d / n
    return np.asarray(PERSON_DIRECTION, dtype=float)


def _oriented(direction: np.ndarray, centre: np.ndarray, size: float, half_length: float,
              part: _Part, person_at_m: np.ndarray | None,
              normals: np.ndarray | None = None) -> tuple[np.ndarray, str]:
    """The sign of a fitted axis or push normal, and the cue that chose it: the first of

    1. ``normals`` (a push point): the mean of the patch's outward unit normals, when its
       component along the axis is at least :data:`ORIENT_MIN_COS` (the normals agree: a
       closed part's cancel out);
    2. the part's body, when the part is at least :data:`ORIENT_FEATURE_SIZE_RATIO` times
       the primitive's ``size`` (a knob moulded on a panel, not a knob that is its own
       part): away from the part's centroid, when that lies beyond an end of the primitive
       (more than ``half_length`` along the axis: the panel behind the knob, wherever on the
       panel the knob is) or, for a push point, within 60 deg of the axis;
    3. the person: towards ``person_at_m`` (or :data:`PERSON_DIRECTION`), when that lies
       within 60 deg of the axis;
    4. else the sign whose largest component is positive (a convention: nothing says).
    """
    d = np.asarray(direction, dtype=float)
    if normals is not None:
        mean = np.mean(normals, axis=0)
        if abs(float(d @ mean)) >= ORIENT_MIN_COS:  # they agree (a closed part's cancel)
            return (d if d @ mean > 0.0 else -d), "out of the surface (its face normals)"
    behind = part.centroid - centre
    along = float(d @ behind)
    if part.size >= ORIENT_FEATURE_SIZE_RATIO * size and along != 0.0:
        beyond = (abs(along) > half_length if half_length > 0.0
                  else abs(along) >= ORIENT_MIN_COS * float(np.linalg.norm(behind)))
        if beyond:
            return (-d if along > 0.0 else d), "away from the part's body"
    towards = _towards_person(centre, person_at_m)
    cos = float(d @ towards)
    if abs(cos) >= ORIENT_MIN_COS:
        return (d if cos > 0.0 else -d), "towards the person"
    return _canonical_sign(d), ("by convention: nothing on the part tells which way it "
                                 "faces; check it")


def orient(prim: Primitive, patch: _Patch, part: _Part,
            person_at_m: np.ndarray | None) -> tuple[Primitive, str]:
    """The primitive with its axis or normal given its sign (:func:`_oriented`), and a note
    saying what chose it; spheres and boxes come back unchanged."""
    if isinstance(prim, Cylinder | Rod):
        size = float(np.hypot(2.0 * prim.radius, prim.length))
        axis, reason = _oriented(prim.axis, prim.centre, size, 0.5 * prim.length, part,
                                 person_at_m)
        return type(prim)(prim.centre, axis, prim.radius, prim.length), f"axis {reason}"
    if isinstance(prim, PushPoint):
        size = float(np.linalg.norm(np.ptp(patch.vertices, axis=0)))
        normal, reason = _oriented(prim.normal, prim.position, size, 0.0, part, person_at_m,
                                   patch.normals)
        return PushPoint(prim.position, normal), f"push normal {reason}"
    return prim, ""
