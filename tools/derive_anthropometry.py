"""Derive the manikin table of ``workbench/data/anthropometry.json`` from the ANSUR II CSVs.

The workbench ships the public ANSUR II files (``assets/anthropometry/``) and a small table
derived from them, so that the figures the engine uses can be recomputed by anyone and checked
by a test. Run from the repository root::

    python tools/derive_anthropometry.py           # rewrite the JSON
    python tools/derive_anthropometry.py --check   # exit 1 if the JSON is out of date

What it computes (all in millimetres, as in the CSVs), per sex:

- the 5th, 50th and 95th **unweighted sample percentiles** of each dimension, each dimension
  taken on its own (numpy's default linear interpolation). NATICK/TR-15/007 weights its
  statistics to the Army's demographic mix, so its published values differ by a few mm;
- the **mean of the per-subject ratios** of each dimension to stature, used to scale a custom
  manikin from its stature;
- the glenohumeral-centre offsets from the acromion landmark (see ``shoulder_offsets``).

Only numpy and the standard library are used, so the tool runs in the bare venv.
"""

from __future__ import annotations

import argparse
import csv
import hashlib
import json
import math
import sys
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
ASSETS_DIR = REPO / "assets" / "anthropometry"
OUTPUT = REPO / "workbench" / "data" / "anthropometry.json"

CSV_FILES = {"female": "ANSUR_II_FEMALE_Public.csv", "male": "ANSUR_II_MALE_Public.csv"}
CSV_ENCODING = "latin-1"  # one "Métis" value in the demographic columns
PERCENTILES = (5, 50, 95)

# Workbench dimension (mm) -> ANSUR II column measured directly.
MEASURED_COLUMNS = {
    "stature_mm": "stature",
    "upper_arm_mm": "acromionradialelength",
    "forearm_mm": "radialestylionlength",
    "hand_length_mm": "handlength",
    "hand_breadth_mm": "handbreadth",
    "upper_arm_circumference_mm": "bicepscircumferenceflexed",
    "forearm_circumference_mm": "forearmcircumferenceflexed",
    "wrist_circumference_mm": "wristcircumference",
    "biacromial_breadth_mm": "biacromialbreadth",
    "acromion_height_mm": "acromialheight",
    "sitting_height_mm": "sittingheight",
    "eye_height_sitting_mm": "eyeheightsitting",
}
# Columns read only to derive other quantities.
AUXILIARY_COLUMNS = ("cervicaleheight", "suprasternaleheight", "neckcircumferencebase")
# The whole body's dimensions (``workbench.core.body``): body dimension (mm) -> ANSUR II
# column, each measured directly (NATICK/TR-15/007 defines each measurement).
BODY_COLUMNS = {
    "chest_depth_mm": "chestdepth",
    "chest_breadth_mm": "chestbreadth",
    "waist_depth_mm": "waistdepth",
    "waist_breadth_mm": "waistbreadth",
    "tenth_rib_height_mm": "tenthribheight",
    "abdominal_depth_sitting_mm": "abdominalextensiondepthsitting",
    "hip_breadth_mm": "hipbreadth",
    "hip_breadth_sitting_mm": "hipbreadthsitting",
    "buttock_depth_mm": "buttockdepth",
    "buttock_knee_length_mm": "buttockkneelength",
    "buttock_popliteal_length_mm": "buttockpopliteallength",
    "knee_height_sitting_mm": "kneeheightsitting",
    "popliteal_height_mm": "poplitealheight",
    "thigh_clearance_mm": "thighclearance",
    "thigh_circumference_mm": "thighcircumference",
    "lower_thigh_circumference_mm": "lowerthighcircumference",
    "calf_circumference_mm": "calfcircumference",
    "ankle_circumference_mm": "anklecircumference",
    "foot_length_mm": "footlength",
    "foot_breadth_mm": "footbreadthhorizontal",
    "lateral_malleolus_height_mm": "lateralmalleolusheight",
    "knee_joint_height_mm": "lateralfemoralepicondyleheight",
    "hip_joint_height_mm": "trochanterionheight",
    "crotch_height_mm": "crotchheight",
    "iliac_crest_height_mm": "iliocristaleheight",
    "cervicale_height_mm": "cervicaleheight",
    "neck_circumference_mm": "neckcircumference",
    "head_breadth_mm": "headbreadth",
    "head_length_mm": "headlength",
    "tragion_top_of_head_mm": "tragiontopofhead",
}

# Reed, Manary & Schneider (1999), SAE 1999-01-0959, as transcribed in kineticstoolkit's
# anthropometrics.infer_joint_centers and HuMoD's JointCenterEstimation.m: the glenohumeral
# centre lies 0.42 x |C7-suprasternale| from the acromion landmark, in the sagittal plane,
# 67 deg below the C7->suprasternale direction (male coefficients, used for both sexes).
REED_GH_RATIO = 0.42
REED_GH_ANGLE_DEG = 67.0
# UNVERIFIED engineering estimate (docs/sources.md): the glenohumeral centre lies about 1 cm
# medial of ANSUR's acromion landmark (the lateral edge of the acromion), as a fraction of the
# biacromial breadth so that it scales with the shoulders.
GH_MEDIAL_FRACTION_OF_BIACROMIAL = 0.025


def sha256_of(path: Path) -> str:
    """Return the hex SHA-256 of a file, so the JSON records exactly which CSV it came from."""
    digest = hashlib.sha256()
    with path.open("rb") as stream:
        for block in iter(lambda: stream.read(1 << 16), b""):
            digest.update(block)
    return digest.hexdigest()


def read_ansur(path: Path) -> dict[str, np.ndarray]:
    """Read the columns the workbench needs from one ANSUR II CSV.

    Parameters
    ----------
    path
        An ``ANSUR_II_*_Public.csv`` file (Latin-1, header row, one soldier per row).

    Returns
    -------
    dict
        ANSUR column name -> ``(n,) float`` array in millimetres.

    Raises
    ------
    ValueError
        If a needed column is missing or a value is not a finite number: the table must not
        be built silently from a damaged file.
    """
    wanted = tuple(dict.fromkeys((*MEASURED_COLUMNS.values(), *AUXILIARY_COLUMNS,
                                  *BODY_COLUMNS.values())))
    with path.open(newline="", encoding=CSV_ENCODING) as stream:
        reader = csv.DictReader(stream)
        missing = [name for name in wanted if name not in (reader.fieldnames or [])]
        if missing:
            raise ValueError(f"{path.name}: missing column(s) {', '.join(missing)}")
        rows = list(reader)
    columns: dict[str, np.ndarray] = {}
    for name in wanted:
        try:
            values = np.array([float(row[name]) for row in rows])
        except ValueError as error:
            raise ValueError(f"{path.name}: column {name!r} is not numeric ({error})") from None
        if not np.all(np.isfinite(values)):
            raise ValueError(f"{path.name}: column {name!r} has non-finite values")
        columns[name] = values
    return columns


def acromion_height_sitting_mm(columns: dict[str, np.ndarray]) -> np.ndarray:
    """Derive acromion height, sitting, per subject: ANSUR II has no such column.

    ``sittingheight - (stature - acromialheight)``: the vertical distance from the acromion
    up to the top of the head is taken to be the same standing and sitting erect, so the
    acromion sits that far below the top of the head measured from the seat.
    """
    return columns["sittingheight"] - (columns["stature"] - columns["acromialheight"])


def shoulder_joint_below_acromion_mm(columns: dict[str, np.ndarray]) -> np.ndarray:
    """Estimate, per subject, how far the glenohumeral centre lies below the acromion landmark.

    Reed et al. (1999) place the centre ``0.42 L`` from the acromion, ``67 deg`` below the
    C7 -> suprasternale line, ``L`` the C7-suprasternale distance. ANSUR II does not measure
    ``L``; it is estimated here from the neck base circumference as a circle's diameter
    (``circumference / pi``), and the line's downward tilt from the measured height difference
    of cervicale and suprasternale. Only the vertical component is returned; the fore-aft one
    (about 1 cm backwards) is dropped by the body frame's convention (docs/sources.md).
    """
    drop = columns["cervicaleheight"] - columns["suprasternaleheight"]
    length = np.maximum(columns["neckcircumferencebase"] / math.pi, np.abs(drop))
    tilt = np.arcsin(drop / length)
    below_horizontal = np.radians(REED_GH_ANGLE_DEG) + tilt
    return REED_GH_RATIO * length * np.sin(below_horizontal)


def dimensions_mm(columns: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """Return every workbench dimension (mm) per subject, measured and derived."""
    dims = {field: columns[column] for field, column in MEASURED_COLUMNS.items()}
    dims["acromion_height_sitting_mm"] = acromion_height_sitting_mm(columns)
    return dims


def body_dimensions_mm(columns: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """Return the whole body's dimensions (mm) per subject (``BODY_COLUMNS``)."""
    return {field: columns[column] for field, column in BODY_COLUMNS.items()}


def _percentiles_and_ratios(dims: dict[str, np.ndarray], stature: np.ndarray) -> tuple:
    """The 5th/50th/95th percentiles of each dimension and its mean ratio to stature."""
    percentiles = {
        str(p): {field: round(float(np.percentile(v, p)), 3) for field, v in dims.items()}
        for p in PERCENTILES
    }
    ratios = {
        field.removesuffix("_mm"): round(float(np.mean(v / stature)), 6)
        for field, v in dims.items()
        if field != "stature_mm"
    }
    return percentiles, ratios


def _summary(values: np.ndarray) -> dict[str, float]:
    return {
        "mean": round(float(np.mean(values)), 3),
        **{f"p{p}": round(float(np.percentile(values, p)), 3) for p in PERCENTILES},
    }


def derive(assets_dir: Path = ASSETS_DIR) -> dict:
    """Build the whole JSON document from the CSVs in ``assets_dir``.

    Percentiles are rounded to 0.001 mm and ratios to 1e-6, far below any measuring error,
    so that the file is stable and readable.
    """
    percentiles: dict[str, dict[str, dict[str, float]]] = {}
    ratios: dict[str, dict[str, float]] = {}
    below_ratio: dict[str, float] = {}
    below_summary: dict[str, dict[str, float]] = {}
    body_percentiles: dict[str, dict[str, dict[str, float]]] = {}
    body_ratios: dict[str, dict[str, float]] = {}
    sources = {}
    counts = {}
    for sex, filename in CSV_FILES.items():
        path = assets_dir / filename
        columns = read_ansur(path)
        dims = dimensions_mm(columns)
        stature = dims["stature_mm"]
        counts[sex] = int(stature.size)
        sources[sex] = {"file": f"assets/anthropometry/{filename}", "sha256": sha256_of(path)}
        percentiles[sex], ratios[sex] = _percentiles_and_ratios(dims, stature)
        body_percentiles[sex], body_ratios[sex] = _percentiles_and_ratios(
            body_dimensions_mm(columns), stature)
        below = shoulder_joint_below_acromion_mm(columns)
        below_ratio[sex] = round(float(np.mean(below / stature)), 6)
        below_summary[sex] = _summary(below)
    return {
        "about": (
            "Manikin table derived by tools/derive_anthropometry.py from the ANSUR II public "
            "CSVs; see docs/sources.md. Unweighted sample percentiles, each dimension taken "
            "independently; mean per-subject ratios to stature."
        ),
        "units": "mm (percentiles), dimensionless (ratios)",
        "percentile_method": "numpy.percentile, method='linear'",
        "subjects": counts,
        "sources": sources,
        "derived": {
            "acromion_height_sitting_mm": "sittingheight - (stature - acromialheight)",
        },
        "percentiles": percentiles,
        "ratios_to_stature": ratios,
        "shoulder_offsets": {
            "below_acromion_ratio_to_stature": below_ratio,
            "below_acromion_mm_summary": below_summary,
            "below_acromion_method": (
                f"Reed et al. 1999: {REED_GH_RATIO} x |C7-SUP| at {REED_GH_ANGLE_DEG:g} deg "
                "below the C7->SUP line; |C7-SUP| estimated as neckcircumferencebase / pi, its "
                "tilt from cervicaleheight - suprasternaleheight; vertical component"
            ),
            "medial_of_acromion_ratio_to_biacromial": GH_MEDIAL_FRACTION_OF_BIACROMIAL,
            "medial_of_acromion_method": "UNVERIFIED engineering estimate (docs/sources.md)",
        },
        "body": {
            "about": "the whole body's dimensions (workbench.core.body), measured columns",
            "columns": {field.removesuffix("_mm"): column
                        for field, column in BODY_COLUMNS.items()},
            "percentiles": body_percentiles,
            "ratios_to_stature": body_ratios,
        },
    }


def render(document: dict) -> str:
    """Serialise the document the one way the repository stores it."""
    return json.dumps(document, indent=2) + "\n"


def main(argv: list[str] | None = None) -> int:
    """Write (or with ``--check`` verify) ``workbench/data/anthropometry.json``."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--assets", type=Path, default=ASSETS_DIR, help="folder of the CSVs")
    parser.add_argument("--output", type=Path, default=OUTPUT, help="JSON file to write")
    parser.add_argument("--check", action="store_true", help="only compare with the file")
    args = parser.parse_args(argv)
    text = render(derive(args.assets))
    if args.check:
        current = args.output.read_text(encoding="utf-8") if args.output.exists() else ""
        if current != text:
            print(f"{args.output} is out of date: run tools/derive_anthropometry.py")
            return 1
        print(f"{args.output} is up to date")
        return 0
    args.output.parent.mkdir(parents=True, exist_ok=True)
    args.output.write_text(text, encoding="utf-8")
    print(f"wrote {args.output}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
