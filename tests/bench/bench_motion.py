"""Benchmark: what following the tasks as motions (issue 13) costs an analysis.

Each sample layout analysed as it is (its turns, pushes and pulls followed every 5 deg or
5 mm) and with every task removed (static postures only), with and without the collision
checks; best of 3 after a warm-up, one core. Also the motion alone against the static solve
for one knob turned 90 deg and one handle pulled 100 mm (no product: issue 13's "at most 3
times a static solve").

    python tests/bench/bench_motion.py
"""

from __future__ import annotations

import dataclasses
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]
sys.path.insert(0, str(HERE))
sys.path.insert(0, str(ROOT / "tests" / "core"))

import machine  # noqa: E402

machine.limit_threads()
machine.pin_one_core()

from workbench.core.analysis import analyze  # noqa: E402
from workbench.core.posture import warm_up  # noqa: E402
from workbench.io.geometry import load_layout_geometry  # noqa: E402
from workbench.io.layout_file import load_layout  # noqa: E402

SAMPLES = ("operation_panel", "seated_console", "bottle_cap")


def _best(fn, repeat: int = 3) -> float:
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return min(times)


def main() -> str:
    from test_motion import _analyze, _handle, _knob

    warm_up()
    lines = ["## Tasks as motions (issue 13): what they cost", "",
             "| layout | points with a task | with tasks | tasks removed | ratio | "
             "with tasks, no collisions | tasks removed, no collisions |",
             "|---|---:|---:|---:|---:|---:|---:|"]
    for name in SAMPLES:
        layout = load_layout(ROOT / "layouts" / f"{name}.json")
        geometry = load_layout_geometry(layout)
        tasks = sum(p.task is not None for p in layout.points)
        analyze(layout, geometry)
        with_tasks = _best(lambda layout=layout, g=geometry: analyze(layout, g))
        no_coll = _best(lambda layout=layout: analyze(layout, None))
        static = load_layout(ROOT / "layouts" / f"{name}.json")
        for p in list(static.points):
            if p.task is not None:
                static.replace_point(dataclasses.replace(p, task=None))
        static_t = _best(lambda s=static, g=geometry: analyze(s, g))
        static_nc = _best(lambda s=static: analyze(s, None))
        lines.append(f"| {name} | {tasks} of {len(layout.points)} | {with_tasks:.2f} s | "
                     f"{static_t:.2f} s | {with_tasks / static_t:.1f} | {no_coll:.2f} s | "
                     f"{static_nc:.2f} s |")
    lines += ["", "| one control, 3 manikins each, no product | static | with the motion | "
              "ratio |", "|---|---:|---:|---:|"]
    for label, point in (("knob turned 90 deg", _knob(90.0)),
                         ("handle pulled 100 mm", _handle(100.0))):
        for manikin in ("5F", "50M", "95M"):
            _analyze(point, manikin=manikin)
            moving = _best(lambda p=point, m=manikin: _analyze(p, manikin=m), 5)
            held = dataclasses.replace(point, task=None)
            still = _best(lambda p=held, m=manikin: _analyze(p, manikin=m), 5)
            lines.append(f"| {label}, {manikin} | {still * 1000:.1f} ms | "
                         f"{moving * 1000:.1f} ms | {moving / still:.1f} |")
    return "\n".join(lines)


if __name__ == "__main__":
    print(main())
