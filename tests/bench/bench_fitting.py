"""Benchmark: fitting a primitive to a whole third-party part, as the tag dialog does on a
click (issue 14: "a whole-part fit takes 3-4 s").

    python tests/bench/bench_fitting.py [ROUNDS]

For each real part in ``tests/data/meshes`` (millimetre STLs) the automatic whole-part fit and
the forced cylinder, each the median of ROUNDS runs (default 7), after one untimed run (the
imports, trimesh's caches). Pinned to one core and one BLAS thread; CPU time of the process
(what the fit costs, whatever else the machine runs) and wall time.

To time another version of the fitter, put its ``workbench`` package first on the path, e.g.
the last commit's: ``git archive HEAD workbench | tar -x -C /tmp/before`` and
``PYTHONPATH=/tmp/before python tests/bench/bench_fitting.py``. The script uses only
``fit_primitive(vertices, faces, face_ids, kind)``, which every version has.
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

import numpy as np  # noqa: E402
import trimesh  # noqa: E402

from workbench.core import fitting  # noqa: E402

MESHES = ROOT / "tests" / "data" / "meshes"
PARTS = ("heathkit_knob_medium_concentric.stl", "g1000_inner_knob_std.stl",
         "heathkit_handle.stl")


def _part(name: str) -> tuple[np.ndarray, np.ndarray]:
    mesh = trimesh.load(MESHES / name, force="mesh")
    return np.asarray(mesh.vertices) * 1e-3, np.asarray(mesh.faces)


def _time(vertices, faces, kind, rounds: int) -> tuple[float, float, str]:
    fitting.fit_primitive(vertices, faces, None, kind)  # untimed: imports, caches
    cpu, wall = [], []
    for _ in range(rounds):
        c0, w0 = time.process_time(), time.perf_counter()
        prim, _ = fitting.fit_primitive(vertices, faces, None, kind)
        cpu.append(time.process_time() - c0)
        wall.append(time.perf_counter() - w0)
    return statistics.median(cpu), statistics.median(wall), prim.kind


def main(rounds: int = 7) -> str:
    machine.pin_one_core()
    machine.limit_blas_runtime()
    lines = [machine.machine_markdown(), "",
             f"fitter: `{Path(fitting.__file__).resolve()}`", "",
             "| part | triangles | fit | result | CPU (median) | wall (median) |",
             "|---|---:|---|---|---:|---:|"]
    for name in PARTS:
        vertices, faces = _part(name)
        for kind in (None, "cylinder"):
            cpu, wall, got = _time(vertices, faces, kind, rounds)
            lines.append(f"| {name} | {len(faces):,} | {kind or 'automatic'} | {got} | "
                         f"{cpu * 1000:.0f} ms | {wall * 1000:.0f} ms |")
    return "\n".join(lines)


if __name__ == "__main__":
    print(main(int(sys.argv[1]) if len(sys.argv) > 1 else 7))
