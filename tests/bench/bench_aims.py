"""Benchmark: the speed and responsiveness aims that are measured, not asserted in tests.

A wall-clock limit in a test fails at random on a shared CI machine, so the suite asserts
behaviour only and these aims are measured here, each against the figure it once asserted:

- the PDF report of 30 points x 3 manikins with 90 pictures (placeholder renderings, so the
  PDF writer alone is timed): aim under 15 s;
- sampling the reach envelope of one arm: aim under 15 s (about 1 s idle);
- one offscreen posture picture (400 x 300): aim under 5 s a picture;
- the window's GUI thread during an analysis (``tests/ui/responsiveness_probe.py``, the real
  window in its own process): the longest gap between 10 ms timer ticks under 0.5 s, and at
  least 25 % of the idle tick rate, in each half of the run.

    python tests/bench/bench_aims.py
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]
sys.path.insert(0, str(HERE))
sys.path.insert(0, str(ROOT / "tests" / "io"))

import machine  # noqa: E402

machine.limit_threads()

os.environ.setdefault("VTK_DEFAULT_OPENGL_WINDOW", "vtkOSOpenGLRenderWindow")


def _pdf_of_ninety_cells() -> float:
    from results_fixture import build_results, cell_keys, fake_png

    from workbench.io.report_pdf import write_report_pdf

    results = build_results(30)
    images = {k: fake_png(i) for i, k in enumerate(cell_keys(results))}
    with tempfile.TemporaryDirectory() as tmp:
        start = time.perf_counter()
        write_report_pdf(results, Path(tmp) / "big.pdf", images=images,
                         overview_png=fake_png(7, 1200, 500))
        return time.perf_counter() - start


def _reach_envelope() -> float:
    from workbench.core.arm import Arm
    from workbench.core.envelope import reach_envelope
    from workbench.core.posture import warm_up

    warm_up()
    arm = Arm.preset("50M")
    start = time.perf_counter()
    reach_envelope(arm)
    return time.perf_counter() - start


def _snapshot_per_picture(n: int = 30) -> float:
    from vtkmodules.vtkRenderingCore import vtkRenderer

    from workbench.core.analysis import analyze
    from workbench.io.geometry import load_layout_geometry
    from workbench.io.layout_file import load_layout
    from workbench.io.meshes import load_mesh
    from workbench.render import snapshot
    from workbench.render.scene_view import SceneView

    layout = load_layout(ROOT / "layouts" / "operation_panel.json")
    results = analyze(layout, load_layout_geometry(layout)).to_dict()
    def loader(ref):
        return load_mesh(ref.path, units=ref.units, placement=ref.placement)

    sv = SceneView(layout, vtkRenderer(), mesh_loader=loader, subscribe=False)
    try:
        sv.set_results(results)
        snapshot.render_png(sv, (400, 300))  # warm-up: shaders
        start = time.perf_counter()
        for i in range(n):
            snapshot.render_png(sv, (400, 300), view=("iso", "front", "top")[i % 3])
        return (time.perf_counter() - start) / n
    finally:
        sv.close()


def _responsiveness() -> list[dict]:
    probe = ROOT / "tests" / "ui" / "responsiveness_probe.py"
    env = dict(os.environ, QT_QPA_PLATFORM="offscreen")
    with tempfile.TemporaryDirectory() as tmp:
        done = subprocess.run([sys.executable, str(probe),
                               str(ROOT / "layouts" / "operation_panel.json"),
                               str(Path(tmp) / "settings"), "6"],
                              capture_output=True, text=True, timeout=900, env=env)
    if done.returncode != 0:
        raise RuntimeError(done.stderr[-2000:])
    return json.loads(done.stdout.strip().splitlines()[-1])["runs"]


def main() -> str:
    rows = []
    t = _pdf_of_ninety_cells()
    rows.append(("PDF of 30 points x 3 manikins, 90 placeholder pictures", "< 15 s",
                 f"{t:.1f} s", t < 15.0))
    t = _reach_envelope()
    rows.append(("reach envelope of the 50M right arm", "< 15 s", f"{t:.2f} s", t < 15.0))
    try:
        t = _snapshot_per_picture()
        rows.append(("one offscreen posture picture, 400 x 300", "< 5 s", f"{t:.3f} s",
                     t < 5.0))
    except Exception as exc:  # no OpenGL here: say so, the other rows stand
        rows.append(("one offscreen posture picture, 400 x 300", "< 5 s",
                     f"not measured: {exc}", False))
    for k, run in enumerate(_responsiveness()):
        ideal = run["seconds"] / 0.010
        share = run["ticks"] / ideal
        second = run["ticks_second_half"] / (ideal / 2)
        met = run["max_gap_s"] < 0.5 and share >= 0.25 and second >= 0.25
        rows.append((f"GUI thread during an analysis, run {k + 1} ({run['seconds']:.1f} s)",
                     "gap < 0.5 s, >= 25 % of idle ticks",
                     f"longest gap {run['max_gap_s'] * 1000:.0f} ms, {share:.0%} of idle "
                     f"({second:.0%} in the second half)", met))
    lines = ["## Aims measured instead of asserted in tests", "",
             "| what | aim | measured | met |", "|---|---|---|---|"]
    lines += [f"| {a} | {b} | {c} | {'yes' if d else 'NO'} |" for a, b, c, d in rows]
    lines += ["", "`python tests/bench/bench_aims.py` (also run by `make bench`)."]
    return "\n".join(lines)


if __name__ == "__main__":
    print(main())
