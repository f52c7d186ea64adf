"""Benchmark: what the whole body costs an analysis (issue 14), on the sample layouts.

    python tests/bench/bench_body.py [ROUNDS]

For each sample: the placement check of every manikin (her body against the product, her
seat against the floor), building her own body's collision world (the arm's obstacles), and
the whole analysis against the same product world with the body (as shipped) and without it
(``placement.with_own_body`` replaced by the product's world alone: the arm free to pass
through the trunk, as before issue 14). Each the median of ROUNDS runs (default 5) after one
untimed run, pinned to one core and one BLAS thread; CPU time of the process and wall time.
"""

from __future__ import annotations

import statistics
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]
sys.path.insert(0, str(HERE))
sys.path.insert(0, str(ROOT))

import machine  # noqa: E402

machine.limit_threads()

from workbench.core import analysis, placement  # noqa: E402
from workbench.core.collision import CollisionWorld  # noqa: E402
from workbench.io.geometry import load_layout_geometry  # noqa: E402
from workbench.io.layout_file import load_layout  # noqa: E402

SAMPLES = ("operation_panel", "seated_console", "bottle_cap")


def _median(call, rounds: int) -> tuple[float, float]:
    call()  # untimed: imports, compiled kernels, caches
    cpu, wall = [], []
    for _ in range(rounds):
        c0, w0 = time.process_time(), time.perf_counter()
        call()
        cpu.append(time.process_time() - c0)
        wall.append(time.perf_counter() - w0)
    return statistics.median(cpu), statistics.median(wall)


def _row(name: str, rounds: int) -> str:
    layout = load_layout(ROOT / "layouts" / f"{name}.json")
    world = CollisionWorld(load_layout_geometry(layout))
    manikins = layout.manikins
    check, _ = _median(lambda: placement.check_placements(manikins, world), rounds)
    own, _ = _median(lambda: [placement.with_own_body(world, m, manikins) for m in manikins],
                     rounds)
    with_body, _ = _median(lambda: analysis.analyze(layout, world=world), rounds)
    real = analysis.with_own_body
    try:
        analysis.with_own_body = lambda w, m, ms: w
        without, _ = _median(lambda: analysis.analyze(layout, world=world), rounds)
    finally:
        analysis.with_own_body = real
    return (f"| {name} | {len(manikins)} | {check * 1000:.1f} ms | {own * 1000:.1f} ms | "
            f"{with_body:.2f} s | {without:.2f} s | "
            f"{(with_body - without) / without * 100:+.0f} % |")


def main(rounds: int = 5) -> str:
    machine.pin_one_core()
    machine.limit_blas_runtime()
    lines = [machine.machine_markdown(), "",
             "| layout | manikins | placement check (all) | own-body worlds (all) | "
             "analysis | analysis without the arm's own-body obstacles | difference |",
             "|---|---:|---:|---:|---:|---:|---:|"]
    lines += [_row(name, rounds) for name in SAMPLES]
    return "## The whole body (issue 14): what it costs\n\n" + "\n".join(lines) + "\n"


if __name__ == "__main__":
    print(main(int(sys.argv[1]) if len(sys.argv) > 1 else 5))
