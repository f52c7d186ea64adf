"""Benchmark: is a quarter turn of an everyday knob judged as an ergonomist would judge it?

The forearm turns through 160 deg (Norkin & White), so a quarter turn of a knob in front of
a person leaves the forearm room at both ends: a person takes the knob so that the turn goes
comfortably, and a verdict that flags the turn is a false flag unless something else (the
shoulder, the wrist, the reach) is at fault. This puts a pinched knob (36 mm across) facing
each of the three default manikins on a grid in front of them (x 0 to 300 mm right of the
midline, 350 and 450 mm ahead, 1.0 to 1.3 m high: 32 places), turns it 90 deg each way
with no product around it, and counts the turn's verdicts (the task finding: ok, warning,
problem) per manikin, with the reasons of those not ok.

    python tests/bench/scan_turns.py          # the counts (docs/validation.md)
    python tests/bench/scan_turns.py -v       # and every turn not ok, with its reason

(``tests/core/test_motion.py`` asserts the knobs ahead of the shoulder; this is the wider
survey.)
"""

from __future__ import annotations

import itertools
import sys
import time
from collections import Counter

from workbench.core.analysis import analyze
from workbench.core.primitives import Cylinder
from workbench.core.scene import InteractionPoint, Layout, Task, default_manikins

XS_M = (0.0, 0.1, 0.2, 0.3)
AHEAD_M = (0.35, 0.45)
HEIGHTS_M = (1.0, 1.1, 1.2, 1.3)
TURNS_DEG = (90.0, -90.0)


def knobs() -> list[InteractionPoint]:
    return [InteractionPoint(f"k{i}", f"x {x * 1000:.0f} mm, {y * 1000:.0f} mm ahead, "
                                      f"{z * 1000:.0f} mm high, turned {a:+.0f} deg",
                             Cylinder(centre=(x, y, z), axis=(0, -1, 0), radius=0.018,
                                      length=0.02),
                             "pad_to_pad", "right", task=Task("turn", angle_deg=a))
            for i, (x, y, z, a) in enumerate(itertools.product(XS_M, AHEAD_M, HEIGHTS_M,
                                                               TURNS_DEG))]


def main(argv: list[str]) -> int:
    points = knobs()
    labels = {p.id: p.label for p in points}
    start = time.perf_counter()
    result = analyze(Layout(name="quarter turns", parts=[], points=points,
                            manikins=default_manikins()))
    seconds = time.perf_counter() - start
    counts: Counter = Counter()
    for cell in result.cells:
        task = next(f for f in cell.hands[0].findings if f.code == "task")
        counts[cell.manikin, task.severity] += 1
        if "-v" in argv and task.severity != "ok":
            print(f"{cell.manikin} {labels[cell.point]}: {task.reason}")
    print("| manikin | ok | warning | problem |\n|---|---:|---:|---:|")
    for manikin in ("5F", "50M", "95M"):
        print(f"| {manikin} | " + " | ".join(str(counts[manikin, s])
                                             for s in ("ok", "warning", "problem")) + " |")
    print(f"{len(result.cells)} turns in {seconds:.1f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
