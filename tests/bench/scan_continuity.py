"""Benchmark: do everyday controls keep their posture and their verdict when moved a little?

A designer nudging a control expects the manikin to follow it smoothly, and its verdict to
change once at most where it crosses a threshold, not to flicker. This moves a knob pinched
facing the person, a knob on a desk (its axis up) and a vertical handle in a power grip along
lines of 2 mm steps in front of the three default manikins (x from -150 to 400 mm, at 300
and 500 mm ahead, 950 and 1,250 mm high: 276 positions a line) and counts, per control:

- **jumps**: neighbours whose postures differ by more than 10 deg in some joint (a change of
  grasp a person would see);
- **changes**: neighbours with different verdicts;
- **flickers**: a verdict that changes and changes back at the next step.

    python tests/bench/scan_continuity.py                 # all three controls
    python tests/bench/scan_continuity.py knob            # one

(``tests/core/test_continuity.py`` asserts the line where a flicker was found; this is the
wider survey, written to docs/validation.md.)
"""

from __future__ import annotations

import sys
import time
from itertools import pairwise

import numpy as np

from workbench.core.analysis import analyze
from workbench.core.primitives import Cylinder
from workbench.core.scene import InteractionPoint, Layout, default_manikins

STEP_M = 0.002
XS = np.arange(-0.15, 0.40 + 1e-9, STEP_M)
AHEAD_M = (0.30, 0.50)
HEIGHTS_M = (0.95, 1.25)
JUMP_DEG = 10.0


def _control(kind: str, x: float, y: float, z: float):
    """(primitive, grasp mode) of one control at a point of a line (product frame)."""
    if kind == "knob":
        return Cylinder((x, y, z), (0.0, -1.0, 0.0), 0.02, 0.025), "pad_to_pad"
    if kind == "desk knob":
        return Cylinder((x, y, z - 0.1), (0.0, 0.0, 1.0), 0.02, 0.025), "pad_to_pad"
    if kind == "vertical handle":
        return Cylinder((x, y, z), (0.0, 0.0, 1.0), 0.015, 0.12), "cylindrical"
    raise ValueError(f"kind: 'knob', 'desk knob' or 'vertical handle', got {kind!r}")


def scan(kind: str) -> dict[str, int]:
    """The counts of one control over every line and manikin."""
    manikins = default_manikins()
    total = {"jumps": 0, "changes": 0, "flickers": 0}
    for y in AHEAD_M:
        for z in HEIGHTS_M:
            points = [InteractionPoint(f"p{i}", f"{kind} {i}", *_control(kind, x, y, z),
                                       "right") for i, x in enumerate(XS)]
            result = analyze(Layout(name="scan", parts=[], points=points, manikins=manikins),
                             None)
            cells = {(c.point, c.manikin): c for c in result.cells}
            for m in manikins:
                line = [cells[(p.id, m.id)] for p in points]
                q = np.array([c.hands[0].solution.q for c in line])
                seen = [c.status for c in line]
                dq = np.abs((np.diff(q, axis=0) + 180.0) % 360.0 - 180.0).max(axis=1)
                total["jumps"] += int((dq > JUMP_DEG).sum())
                total["changes"] += sum(a != b for a, b in pairwise(seen))
                total["flickers"] += sum(a == c != b for a, b, c in
                                         zip(seen, seen[1:], seen[2:], strict=False))
    return total


def main(kinds) -> str:
    lines = ["| control | jumps > 10 deg | verdict changes | flickers | time |",
             "|---|---:|---:|---:|---:|"]
    for kind in kinds:
        start = time.perf_counter()
        t = scan(kind)
        lines.append(f"| {kind} | {t['jumps']} | {t['changes']} | {t['flickers']} | "
                     f"{time.perf_counter() - start:.1f} s |")
    return "\n".join(lines)


if __name__ == "__main__":
    print(main(sys.argv[1:] or ["knob", "desk knob", "vertical handle"]))
