"""Benchmark: a native reader's job forked from the standing worker against a process of its
own (the way every STEP, IGES and pymeshlab load ran before), alternately, in one run.

    python tests/bench/bench_native_loaders.py [ROUNDS]

Each round loads each file once each way (median of the rounds); the first load of a process
(the standing worker's start, numba's kernels) is made before the timing.
"""

from __future__ import annotations

import statistics
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]
sys.path.insert(0, str(HERE))

import machine  # noqa: E402

machine.limit_threads()

from workbench.io import _loader_runner  # noqa: E402
from workbench.io.meshes import load_mesh  # noqa: E402

FILES = [ROOT / "assets" / "bottle_with_cap.step",
         ROOT / "tests" / "data" / "meshes" / "operation_panel.step"]


def _own_process(job_file: str) -> list[str]:
    """The worker started afresh for the job (``-u`` makes it differ from the standard
    command, so the runner does not fork it from the standing worker)."""
    return [sys.executable, "-u", str(_loader_runner._WORKER), job_file]


def main(rounds: int = 7) -> str:
    standard = _loader_runner._worker_argv
    times: dict[tuple[str, str], list[float]] = {}
    for path in FILES:
        load_mesh(path)  # the standing worker started, everything imported
    for _ in range(rounds):
        for path in FILES:
            for how, argv in (("forked", standard), ("own process", _own_process)):
                _loader_runner._worker_argv = argv
                try:
                    start = time.perf_counter()
                    load_mesh(path)
                    times.setdefault((path.name, how), []).append(time.perf_counter() - start)
                finally:
                    _loader_runner._worker_argv = standard
    lines = ["| file | forked from the standing worker | a process of its own |",
             "|---|---:|---:|"]
    for path in FILES:
        forked = statistics.median(times[(path.name, "forked")])
        own = statistics.median(times[(path.name, "own process")])
        lines.append(f"| {path.name} | {forked:.3f} s | {own:.3f} s |")
    return "\n".join(lines)


if __name__ == "__main__":
    print(main(int(sys.argv[1]) if len(sys.argv) > 1 else 7))
