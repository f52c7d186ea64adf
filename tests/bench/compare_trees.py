"""Benchmark: the engine and the analyses of two checkouts, side by side in one run.

A speed change is measured against the code before it on the same machine in the same
minutes: each tree runs in a process of its own (``PYTHONPATH`` puts its ``workbench``
ahead of the installed one), pinned to one core with one BLAS thread, the trees taking
turns ``--rounds`` times; each figure is the best of its round's repeats, and the table
gives the best round. The rows: ``solve_many`` of 1,000 full-pose and position-only and
300 axis targets (``bench_ik``'s random in-limit postures of the 50M), the median of 400
single full-pose ``solve`` calls, and ``analyze`` of ``bench_analysis``'s two 30-point
layouts (with and without collision checks) and of the three sample layouts.

    git worktree add /tmp/before <commit>
    python tests/bench/compare_trees.py /tmp/before .        # the first tree is "before"

Each tree's numba kernels are compiled into its own cache on its first run (a minute).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent

# Rows: (label, key in the child's JSON, unit, higher is better)
ROWS = (
    ("`solve_many`, 1,000 full poses", "solve_many pose", "/s", True),
    ("`solve_many`, 1,000 positions", "solve_many position", "/s", True),
    ("`solve_many`, 300 axis targets", "solve_many axis", "/s", True),
    ("`solve`, full pose, median of 400", "solve pose median", "ms", False),
    ("30-point layout, comfortable", "30-point comfortable", "s", False),
    ("30-point layout, comfortable, no collisions", "30-point comfortable no collisions",
     "s", False),
    ("30-point layout, wide", "30-point wide", "s", False),
    ("30-point layout, wide, no collisions", "30-point wide no collisions", "s", False),
    ("operation_panel (tasks, collisions)", "operation_panel", "s", False),
    ("seated_console", "seated_console", "s", False),
    ("bottle_cap", "bottle_cap", "s", False),
)


def measure(tree: Path) -> dict:
    """This process's measurements of the ``workbench`` it imports (run as the child)."""
    sys.path[:0] = [str(tree / "tests" / "bench"), str(tree / "tests" / "core")]
    import machine

    machine.limit_threads()
    machine.pin_one_core()
    import time
    import timeit

    import numpy as np
    from bench_analysis import thirty_point_layout
    from bench_ik import _workbench_target, bench_arm, random_postures

    from workbench.core.analysis import analyze
    from workbench.core.kinematics import forward_many
    from workbench.core.posture import solve, solve_many, warm_up
    from workbench.io.geometry import load_layout_geometry
    from workbench.io.layout_file import load_layout

    def best(fn, repeat: int) -> float:
        fn()  # warm: every kernel loaded
        return min(timeit.repeat(fn, "gc.enable()", repeat=repeat, number=1))

    warm_up()
    out = {}
    arm, spec, _ = bench_arm()
    grasps = forward_many(arm, random_postures(spec, 1000, 20240611)).grasp
    for kind, n in (("pose", 1000), ("position", 1000), ("axis", 300)):
        targets = [_workbench_target(t, kind) for t in grasps[:n]]
        out[f"solve_many {kind}"] = n / best(lambda t=targets: solve_many(arm, t), 5)
    times = []
    for target in (_workbench_target(t, "pose") for t in grasps[:400]):
        start = time.perf_counter()
        solve(arm, target)
        times.append(time.perf_counter() - start)
    out["solve pose median"] = float(np.median(times)) * 1000.0
    for spread in ("comfortable", "wide"):
        layout = thirty_point_layout(spread)
        geometry = load_layout_geometry(layout)
        out[f"30-point {spread}"] = best(lambda la=layout, g=geometry: analyze(la, g), 3)
        out[f"30-point {spread} no collisions"] = best(lambda la=layout: analyze(la, None), 3)
    for name in ("operation_panel", "seated_console", "bottle_cap"):
        layout = load_layout(tree / "layouts" / f"{name}.json")
        geometry = load_layout_geometry(layout)
        out[name] = best(lambda la=layout, g=geometry: analyze(la, g), 3)
    return out


def _run(tree: Path) -> dict:
    env = {**os.environ, "PYTHONPATH": str(tree)}
    done = subprocess.run([sys.executable, __file__, "--child", str(tree)], env=env,
                          capture_output=True, text=True, check=True)
    return json.loads(done.stdout.strip().splitlines()[-1])


def main(argv: list[str] | None = None) -> str:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("before", type=Path)
    parser.add_argument("after", type=Path)
    parser.add_argument("--rounds", type=int, default=2)
    args = parser.parse_args(argv)
    trees = (args.before.resolve(), args.after.resolve())
    runs: dict[Path, list[dict]] = {t: [] for t in trees}
    for _ in range(args.rounds):
        for tree in trees:
            runs[tree].append(_run(tree))
    lines = [f"| row | before ({trees[0].name}) | after ({trees[1].name}) | change |",
             "|---|---:|---:|---:|"]
    for label, key, unit, higher in ROWS:
        pick = max if higher else min
        b, a = (pick(r[key] for r in runs[t]) for t in trees)
        fmt = "{:,.0f}" if unit == "/s" else ("{:.4f}" if unit == "ms" else "{:.2f}")
        change = (a / b - 1.0) * 100.0
        lines.append(f"| {label} | {fmt.format(b)} {unit} | {fmt.format(a)} {unit} | "
                     f"{change:+.0f} % |")
    return "\n".join(lines)


if __name__ == "__main__":
    if len(sys.argv) == 3 and sys.argv[1] == "--child":
        print(json.dumps(measure(Path(sys.argv[2]))))
    else:
        print(main())
