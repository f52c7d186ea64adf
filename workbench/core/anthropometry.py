"""Manikins: the body dimensions the arm model and the scene need, with their sources.

A manikin is a frozen :class:`Anthropometry`: segment lengths for the arm chain of
``docs/kinematics.md`` and the few body dimensions that place the shoulders in a scene.
Presets (``"5F"`` ... ``"95M"``) are unweighted sample percentiles of the public ANSUR II
data, each dimension taken on its own, as digital human models usually do; a custom manikin
scales every length from its stature by the sex-specific mean ratios of the same data. The
figures are read at import from ``workbench/data/anthropometry.json``, which
``tools/derive_anthropometry.py`` derives from the CSVs shipped in ``assets/anthropometry/``;
``docs/sources.md`` says where each number comes from and which are unverified.

Everything here is in metres. The module is pure: numpy and the standard library only.
"""

from __future__ import annotations

import dataclasses
import json
import math
from collections.abc import Mapping
from dataclasses import dataclass
from importlib import resources
from typing import Any

import numpy as np

from workbench.core.transforms import is_number

__all__ = [
    "POSTURES",
    "PRESET_NAMES",
    "SEXES",
    "STATURE_RANGE_M",
    "Anthropometry",
    "body_table",
    "custom",
    "preset",
    "shoulder_centres_m",
]

SEXES: tuple[str, ...] = ("female", "male")
POSTURES: tuple[str, ...] = ("standing", "seated")
# The stature a custom manikin may have: wider than ANSUR II's range (about 1.41-2.00 m)
# so that designers can try children-sized or very tall users, narrow enough to catch a
# height typed in centimetres or feet.
STATURE_RANGE_M: tuple[float, float] = (1.2, 2.2)

_LENGTH_FIELDS: tuple[str, ...] = (
    "stature_m",
    "upper_arm_m",
    "forearm_m",
    "hand_length_m",
    "hand_breadth_m",
    "upper_arm_circumference_m",
    "forearm_circumference_m",
    "wrist_circumference_m",
    "biacromial_breadth_m",
    "acromion_height_m",
    "acromion_height_sitting_m",
    "sitting_height_m",
    "eye_height_sitting_m",
)
_OFFSET_FIELDS: tuple[str, ...] = (
    "shoulder_joint_below_acromion_m",
    "shoulder_joint_medial_of_acromion_m",
)
_TEXT_FIELDS: tuple[str, ...] = ("name", "sex", "source")


@dataclass(frozen=True)
class Anthropometry:
    """The body dimensions of one manikin, in metres.

    Every instance is validated when it is made (finite positive lengths, a known sex, a
    plausible stature and consistent heights), so a manikin read from a session file cannot
    carry a typo into the solver.

    Attributes
    ----------
    name : str
        ``"5F"``, ``"50M"``, ``"95M"``, ... or a custom label.
    sex : str
        ``"female"`` or ``"male"``.
    stature_m : float
        Standing height.
    upper_arm_m : float
        Glenohumeral joint centre to elbow joint centre. Presets use ANSUR's
        acromion-radiale length, the surface-landmark approximation of this distance.
    forearm_m : float
        Elbow joint centre to wrist joint centre; presets use radiale-stylion length.
    hand_length_m : float
        Wrist crease to the tip of the middle finger.
    hand_breadth_m : float
        Breadth of the palm across the metacarpal heads.
    upper_arm_circumference_m, forearm_circumference_m, wrist_circumference_m : float
        Flexed biceps, flexed forearm and wrist circumferences: the arm's girth, from which
        the collision check sizes its segment volumes.
    biacromial_breadth_m : float
        Distance between the lateral edges of the two acromions.
    acromion_height_m : float
        Acromion above the floor, standing.
    acromion_height_sitting_m : float
        Acromion above the seat, sitting erect (derived, ANSUR II does not measure it).
    sitting_height_m : float
        Top of the head above the seat, sitting erect.
    eye_height_sitting_m : float
        Outer corner of the eye above the seat, sitting erect.
    shoulder_joint_below_acromion_m : float
        Vertical offset from the acromion landmark down to the glenohumeral centre.
    shoulder_joint_medial_of_acromion_m : float
        Horizontal offset from the acromion landmark towards the midline.
    source : str
        One line naming where the figures come from.
    """

    name: str
    sex: str
    stature_m: float
    upper_arm_m: float
    forearm_m: float
    hand_length_m: float
    hand_breadth_m: float
    upper_arm_circumference_m: float
    forearm_circumference_m: float
    wrist_circumference_m: float
    biacromial_breadth_m: float
    acromion_height_m: float
    acromion_height_sitting_m: float
    sitting_height_m: float
    eye_height_sitting_m: float
    shoulder_joint_below_acromion_m: float
    shoulder_joint_medial_of_acromion_m: float
    source: str

    def __post_init__(self) -> None:
        for field in _TEXT_FIELDS:
            value = getattr(self, field)
            if not isinstance(value, str) or not value.strip():
                raise ValueError(f"{field} must be a non-empty string, got {value!r}")
        if self.sex not in SEXES:
            raise ValueError(f"sex must be one of {', '.join(SEXES)}, got {self.sex!r}")
        for field in _LENGTH_FIELDS + _OFFSET_FIELDS:
            value = _as_metres(field, getattr(self, field))
            minimum_ok = value >= 0.0 if field in _OFFSET_FIELDS else value > 0.0
            if not minimum_ok:
                bound = "non-negative" if field in _OFFSET_FIELDS else "positive"
                raise ValueError(f"{field} must be {bound}, got {value!r}")
            # Frozen: store the coerced float so that to_dict() is plain JSON.
            object.__setattr__(self, field, value)
        _check_stature(self.stature_m)
        self._check_consistency()

    def _check_consistency(self) -> None:
        """Reject dimensions that cannot belong to one body (a swapped field, a unit slip)."""
        checks = (
            ("acromion_height_m", "stature_m"),
            ("sitting_height_m", "stature_m"),
            ("eye_height_sitting_m", "sitting_height_m"),
            ("acromion_height_sitting_m", "sitting_height_m"),
            ("shoulder_joint_below_acromion_m", "acromion_height_sitting_m"),
            ("shoulder_joint_below_acromion_m", "upper_arm_m"),
        )
        for smaller, larger in checks:
            if not getattr(self, smaller) < getattr(self, larger):
                raise ValueError(
                    f"{smaller} ({getattr(self, smaller):g} m) must be less than "
                    f"{larger} ({getattr(self, larger):g} m)"
                )
        if not 2.0 * self.shoulder_joint_medial_of_acromion_m < self.biacromial_breadth_m:
            raise ValueError(
                "twice shoulder_joint_medial_of_acromion_m "
                f"({2.0 * self.shoulder_joint_medial_of_acromion_m:g} m) must be less than "
                f"biacromial_breadth_m ({self.biacromial_breadth_m:g} m)"
            )

    def to_dict(self) -> dict[str, Any]:
        """Return the manikin as a plain, JSON-able dict (session files store custom ones).

        Keys are the field names (so the units are in the keys); values are ``str`` and
        ``float``. :meth:`from_dict` reads it back.
        """
        return dataclasses.asdict(self)

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> Anthropometry:
        """Rebuild a manikin from :meth:`to_dict` output, validating every field.

        Parameters
        ----------
        data
            A mapping with exactly the fields of :class:`Anthropometry`.

        Raises
        ------
        ValueError
            Naming the missing or unknown fields, or the value that is out of range. Unknown
            fields are refused rather than dropped: in a hand-edited session file they are
            most likely misspelt names of fields whose values would otherwise be lost.
        """
        if not isinstance(data, Mapping):
            raise ValueError(f"an anthropometry must be a mapping, got {type(data).__name__}")
        names = [field.name for field in dataclasses.fields(cls)]
        missing = [name for name in names if name not in data]
        if missing:
            raise ValueError(f"anthropometry is missing field(s): {', '.join(missing)}")
        unknown = sorted(str(key) for key in data if key not in names)
        if unknown:
            raise ValueError(f"anthropometry has unknown field(s): {', '.join(unknown)}")
        return cls(**{name: data[name] for name in names})


def _as_metres(field: str, value: Any) -> float:
    """Coerce a real number (not a bool, not a string) to a finite float, or raise."""
    if not is_number(value):
        raise ValueError(f"{field} must be a number of metres, got {value!r}")
    value = float(value)
    if not math.isfinite(value):
        raise ValueError(f"{field} must be finite, got {value!r}")
    return value


def _check_stature(stature_m: float) -> None:
    low, high = STATURE_RANGE_M
    if not low <= stature_m <= high:
        raise ValueError(
            f"stature_m must be between {low:g} and {high:g} m, got {stature_m!r} "
            "(is it in metres?)"
        )


def _check_sex(sex: Any) -> str:
    """Accept ``"female"``/``"male"`` in any case and return the canonical spelling."""
    canonical = sex.strip().lower() if isinstance(sex, str) else None
    if canonical not in SEXES:
        raise ValueError(f"sex must be one of {', '.join(SEXES)}, got {sex!r}")
    return canonical


def _load_table() -> dict[str, Any]:
    """Read the derived table shipped as package data (a few kB, read once at import)."""
    text = resources.files("workbench").joinpath("data/anthropometry.json").read_text("utf-8")
    return json.loads(text)


_TABLE = _load_table()
_SEX_LETTER = {"female": "F", "male": "M"}
_SOURCE_NOTE = "shoulder offsets per docs/sources.md"


def _shoulder_offsets_m(sex: str, stature_m: float, biacromial_breadth_m: float) -> dict:
    """Glenohumeral-centre offsets from the acromion landmark, scaled to this body.

    The vertical offset scales with stature (Reed et al. 1999, via a derived C7-suprasternale
    distance); the medial one with biacromial breadth (an unverified estimate).
    """
    offsets = _TABLE["shoulder_offsets"]
    below_ratio = offsets["below_acromion_ratio_to_stature"][sex]
    medial_ratio = offsets["medial_of_acromion_ratio_to_biacromial"]
    return {
        "shoulder_joint_below_acromion_m": below_ratio * stature_m,
        "shoulder_joint_medial_of_acromion_m": medial_ratio * biacromial_breadth_m,
    }


def _build_presets() -> dict[str, Anthropometry]:
    presets = {}
    for sex in SEXES:
        subjects = _TABLE["subjects"][sex]
        for percentile, dims_mm in _TABLE["percentiles"][sex].items():
            name = f"{percentile}{_SEX_LETTER[sex]}"
            lengths = {key.removesuffix("_mm") + "_m": v / 1000.0 for key, v in dims_mm.items()}
            presets[name] = Anthropometry(
                name=name,
                sex=sex,
                **lengths,
                **_shoulder_offsets_m(sex, lengths["stature_m"], lengths["biacromial_breadth_m"]),
                source=(
                    f"ANSUR II 2012 public data ({sex}, n={subjects}), unweighted "
                    f"{percentile}th percentile of each dimension; {_SOURCE_NOTE}"
                ),
            )
    return presets


_PRESETS = _build_presets()
PRESET_NAMES: tuple[str, ...] = ("5F", "50F", "95F", "5M", "50M", "95M")
if not set(PRESET_NAMES) <= set(_PRESETS):
    raise RuntimeError(f"workbench/data/anthropometry.json lacks presets of {PRESET_NAMES}")


def body_table() -> dict[str, Any]:
    """The whole body's ANSUR II table (``anthropometry.json``'s ``body``: percentiles and
    ratios to stature, in mm), read by :mod:`workbench.core.body`."""
    return _TABLE["body"]


def preset(name: str) -> Anthropometry:
    """Return a preset manikin by name (``"5F"``, ``"50F"``, ``"95F"``, ``"5M"``, ...).

    A 5th-percentile manikin is a family of 5th-percentile dimensions, each taken on its own:
    the usual practice of digital human models, with the known caveat that percentiles do
    not add up (the 5th-percentile upper arm plus forearm is not the 5th-percentile reach).

    Raises
    ------
    ValueError
        Naming the unknown name and the valid ones. Letter case is forgiven (``"50m"``).
    """
    key = name.strip().upper() if isinstance(name, str) else name
    if key not in PRESET_NAMES:
        raise ValueError(f"unknown manikin preset {name!r}; valid: {', '.join(PRESET_NAMES)}")
    return _PRESETS[key]


def custom(stature_m: float, sex: str, name: str | None = None) -> Anthropometry:
    """Make a manikin of a given stature, every length scaled by ANSUR II's mean ratios.

    The ratios are the sex-specific means of each subject's dimension divided by their
    stature, so a custom manikin of the median stature is close to (not equal to) the
    median preset, whose dimensions are medians taken one by one.

    Parameters
    ----------
    stature_m
        Standing height in metres, finite and within :data:`STATURE_RANGE_M`.
    sex
        ``"female"`` or ``"male"`` (any letter case): selects the ratios.
    name
        Label shown to people; defaults to e.g. ``"custom 1755 mm male"``.

    Raises
    ------
    ValueError
        If the stature is not a finite number in range or the sex is unknown, naming the
        value given.
    """
    stature_m = _as_metres("stature_m", stature_m)
    _check_stature(stature_m)
    sex = _check_sex(sex)
    ratios = _TABLE["ratios_to_stature"][sex]
    lengths = {f"{key}_m": ratio * stature_m for key, ratio in ratios.items()}
    if name is None:
        name = f"custom {stature_m * 1000:.0f} mm {sex}"
    subjects = _TABLE["subjects"][sex]
    return Anthropometry(
        name=name,
        sex=sex,
        stature_m=stature_m,
        **lengths,
        **_shoulder_offsets_m(sex, stature_m, lengths["biacromial_breadth_m"]),
        source=(
            f"stature {stature_m:.3f} m times ANSUR II 2012 mean ratios to stature "
            f"({sex}, n={subjects}); {_SOURCE_NOTE}"
        ),
    )


def shoulder_centres_m(a: Anthropometry, posture: str = "standing") -> np.ndarray:
    """Return the glenohumeral joint centres of a manikin in its body frame.

    The body frame has x to the person's right, y forward and z up (the axes of the
    shoulder frame of ``docs/kinematics.md``). Its origin is at the midline, in the coronal
    plane of the two shoulder centres (so both have y = 0): on the floor when standing,
    on the seat surface (the seat reference point) when seated, heights being those of
    ANSUR's standing and erect-sitting measurements. Each centre lies
    ``shoulder_joint_medial_of_acromion_m`` inside the acromion landmark, half the
    biacromial breadth from the midline, and ``shoulder_joint_below_acromion_m`` below it.

    Parameters
    ----------
    a
        The manikin.
    posture
        ``"standing"`` or ``"seated"``.

    Returns
    -------
    numpy.ndarray
        ``(2, 3) float``: row 0 the right shoulder (x > 0), row 1 the left.

    Raises
    ------
    ValueError
        If ``a`` is not an :class:`Anthropometry` or the posture is unknown.
    """
    if not isinstance(a, Anthropometry):
        raise ValueError(f"expected an Anthropometry, got {type(a).__name__}")
    if posture == "standing":
        acromion_z = a.acromion_height_m
    elif posture == "seated":
        acromion_z = a.acromion_height_sitting_m
    else:
        raise ValueError(f"posture must be one of {', '.join(POSTURES)}, got {posture!r}")
    half_width = 0.5 * a.biacromial_breadth_m - a.shoulder_joint_medial_of_acromion_m
    z = acromion_z - a.shoulder_joint_below_acromion_m
    return np.array([[half_width, 0.0, z], [-half_width, 0.0, z]])
