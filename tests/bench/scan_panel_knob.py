"""Benchmark: does the posture follow a knob moved along a panel, where the natural posture
would put the hand into the panel?

Third-party CAD, the Heathkit knob on a panel 450 mm ahead (``test_continuity``'s rig),
moved along the panel in 4 mm steps (x 60 to 140 mm) at 1.1 and 1.2 m, for each default
manikin, static postures with collisions: the largest change of any joint between
neighbouring steps, and the verdicts along the line (o ok, w warning, p problem).

    python tests/bench/scan_panel_knob.py        # the table of docs/validation.md

(``tests/core/test_continuity.py`` asserts the 95M's lines; this is every manikin's.)
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "core"))

from test_continuity import _knob_on_a_panel

from workbench.core.analysis import analyze
from workbench.core.scene import Layout, MeshRef, Part, default_manikins

XS_M = np.arange(0.060, 0.1401, 0.004)
HEIGHTS_M = (1.1, 1.2)


def line(manikin: str, height_m: float) -> tuple[float, str]:
    postures, verdicts = [], []
    for x in XS_M:
        parts, point = _knob_on_a_panel(float(x), height_m)
        layout = Layout(name="knob on a panel", points=[point],
                        parts=[Part(p, p.title(), MeshRef("product.glb")) for p in parts],
                        manikins=[m for m in default_manikins() if m.id == manikin])
        (cell,) = analyze(layout, parts).cells
        postures.append(cell.hands[0].solution.q)
        verdicts.append(cell.status[0])
    jumps = np.max(np.abs((np.diff(postures, axis=0) + 180.0) % 360.0 - 180.0), axis=1)
    return float(jumps.max()), "".join(verdicts)


def main() -> int:
    print("| manikin, height | largest change | verdicts |\n|---|---:|---|")
    for manikin in ("5F", "50M", "95M"):
        for height in HEIGHTS_M:
            jump, verdicts = line(manikin, height)
            print(f"| {manikin}, {height:.1f} m | {jump:.0f} deg | {verdicts} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
