"""Benchmark: is a bar handle on a panel, in front of the person, judged as an ergonomist would?

Third-party CAD, the Heathkit carry handle (109 x 27 x 28 mm, ``tests/data/meshes``: a bar on
two legs, 20 mm clear of the surface it is mounted on), on a panel facing each default
manikin: the handle's bar taken in a power grip (the grasp fitted to the bar's faces, as a
designer tags it), at x 100 and 250 mm right of the midline, 400 and 500 mm ahead, 0.9 to
1.2 m high (16 places), analysed with the product (static postures, collisions, the
person's own body as her arm's obstacle), and the same without the product. Counts the
verdicts per manikin, and prints those not ok with their reasons (``-v``).

    python tests/bench/scan_bar_handle.py            # the counts, a power grip
    python tests/bench/scan_bar_handle.py --hook -v  # a hook grip, every cell not ok

What it showed on 2026-12-25 (docs/validation.md, "A bar handle on a panel"): with the
product, the 95M's handle at his own side 400 mm ahead at 1.0-1.1 m was a problem, "the
upper arm hits the body's chest (42 mm deep); no collision-free posture", where the same
cell without the product is ok (``tests/core/test_own_body.py``).
"""

from __future__ import annotations

import itertools
import sys
from collections import Counter
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "core"))

from test_own_body import handle_on_a_panel

from workbench.core.analysis import analyze
from workbench.core.scene import Layout, MeshRef, Part, default_manikins

XS_M = (0.10, 0.25)
AHEAD_M = (0.40, 0.50)
HEIGHTS_M = (0.9, 1.0, 1.1, 1.2)


def main(argv: list[str]) -> int:
    counts: Counter = Counter()
    mode = "hook" if "--hook" in argv else "cylindrical"
    for x, ahead, height in itertools.product(XS_M, AHEAD_M, HEIGHTS_M):
        parts, point = handle_on_a_panel(x, ahead, height, mode)
        layout = Layout(name="bar handle", points=[point],
                        parts=[Part(p, p.title(), MeshRef("product.stl")) for p in parts],
                        manikins=default_manikins())
        alone = {c.manikin: c for c in analyze(layout, None).cells}
        for cell in analyze(layout, parts).cells:
            counts[cell.manikin, "product", cell.status] += 1
            counts[cell.manikin, "alone", alone[cell.manikin].status] += 1
            if "-v" in argv and cell.status != "ok":
                print(f"{cell.manikin} {point.label}: {cell.status}: {cell.reason[:200]} "
                      f"(without the product: {alone[cell.manikin].status})")
    print("| manikin | with the product: ok / warning / problem | without it |")
    print("|---|---|---|")
    for m in ("5F", "50M", "95M"):
        row = [" / ".join(str(counts[m, where, s]) for s in ("ok", "warning", "problem"))
               for where in ("product", "alone")]
        print(f"| {m} | {row[0]} | {row[1]} |")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
