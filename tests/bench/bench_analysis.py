"""Benchmark: the analysis of a 30-point layout for three manikins, and its reports.

The sample operation panel (10 controls, 14 parts, guards and a ledge) plus 20 more
controls spread over its front (buttons, knobs and small handles on a grid from 0.9 to 1.8 m):
30 points x 5F / 50M / 95M, collisions included. Timed after a warm-up (the compiled kernels
loaded), best of 3, one core. Also: the same without collision checks, the CSV, and the PDF
with its offscreen renderings.

    python tests/bench/bench_analysis.py
"""

from __future__ import annotations

import os
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]
sys.path.insert(0, str(HERE))

import machine  # noqa: E402

machine.limit_threads()
machine.pin_one_core()

import numpy as np  # noqa: E402

from workbench.core.analysis import analyze  # noqa: E402
from workbench.core.posture import warm_up  # noqa: E402
from workbench.core.primitives import Cylinder, PushPoint  # noqa: E402
from workbench.core.scene import InteractionPoint  # noqa: E402
from workbench.io.geometry import load_layout_geometry  # noqa: E402
from workbench.io.layout_file import load_layout  # noqa: E402


def thirty_point_layout(spread: str = "wide"):
    """The sample panel plus 20 controls on a grid over its front: ``"wide"`` spreads them
    from 0.95 to 1.75 m high and 0.8 m across (many awkward: a hard case), ``"comfortable"``
    keeps them between 1.05 and 1.45 m and 0.5 m across, where a designer would put them."""
    layout = load_layout(ROOT / "layouts" / "operation_panel.json")
    rng = np.random.default_rng(30)
    if spread == "wide":
        xs, zs = np.linspace(-0.40, 0.40, 5), np.linspace(0.95, 1.75, 4)
    else:
        xs, zs = np.linspace(-0.25, 0.25, 5), np.linspace(1.05, 1.45, 4)
    slots = [(x, z) for z in zs for x in xs]
    rng.shuffle(slots)
    for i, (x, z) in enumerate(slots[:20]):
        kind = i % 3
        if kind == 0:
            prim = PushPoint(position=(x, -0.002, z), normal=(0.0, -1.0, 0.0))
            p = InteractionPoint(f"extra_button_{i}", f"Extra button {i}", prim,
                                 "fingertip_push", "either", part="panel_body")
        elif kind == 1:
            prim = Cylinder(centre=(x, -0.015, z), axis=(0.0, -1.0, 0.0), radius=0.015,
                            length=0.02)
            p = InteractionPoint(f"extra_knob_{i}", f"Extra knob {i}", prim, "pad_to_pad",
                                 "right", part="panel_body")
        else:
            prim = Cylinder(centre=(x, -0.05, z), axis=(0.0, 0.0, 1.0), radius=0.012,
                            length=0.10)
            p = InteractionPoint(f"extra_handle_{i}", f"Extra handle {i}", prim,
                                 "cylindrical", "either", part="panel_body")
        layout.add_point(p)
    return layout


def _best(fn, repeat=3):
    times = []
    out = None
    for _ in range(repeat):
        t = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t)
    return min(times), out


def main() -> str:
    warm_up()
    lines = ["## Analysis of a 30-point layout, three manikins", ""]
    for spread in ("comfortable", "wide"):
        layout = thirty_point_layout(spread)
        t_geo, geometry = _best(lambda layout=layout: load_layout_geometry(layout), 1)
        faces = sum(len(f) for _, f in geometry.values())
        analyze(layout, geometry)  # warm: every kernel loaded
        t_full, result = _best(lambda layout=layout, g=geometry: analyze(layout, g))
        t_nocoll, _ = _best(lambda layout=layout: analyze(layout, None))
        results = result.to_dict()
        n_cells = len(results["cells"])
        resolved = sum(1 for c in result.cells for h in c.hands
                       if getattr(h, "resolved", None) is not None)
        lines += [
            f"**{spread}** (the sample panel plus 20 controls, see thirty_point_layout): "
            f"{len(layout.points)} points x {len(result.manikins)} manikins = {n_cells} "
            f"cells, {len(geometry)} parts, {faces} triangles. Summary: "
            f"{results['summary']}; {resolved} colliding postures searched for a "
            "collision-free one.",
            "",
            "| step | time |",
            "|---|---:|",
            f"| load the product meshes (once) | {t_geo:.2f} s |",
            f"| analysis, collisions included (best of 3) | {t_full:.3f} s |",
            f"| analysis without collision checks | {t_nocoll:.3f} s |",
            "",
        ]
    lines += [f"Reports of the {spread} layout:", "", "| step | time |", "|---|---:|"]
    with tempfile.TemporaryDirectory() as tmp:
        try:
            from workbench.io.report_csv import write_results_csv

            t_csv, _ = _best(lambda: write_results_csv(results, Path(tmp) / "r.csv"), 1)
            lines.append(f"| CSV report | {t_csv:.3f} s |")
        except ImportError as exc:  # the report module is not there yet
            lines.append(f"| CSV report | not run: {exc} |")
        window_class = os.environ.get("VTK_DEFAULT_OPENGL_WINDOW")
        try:
            if not os.environ.get("DISPLAY"):  # as `workbench analyze --pdf` does headless
                os.environ["VTK_DEFAULT_OPENGL_WINDOW"] = "vtkEGLRenderWindow"
            from workbench.cli.analyze import _write_pdf
            from workbench.io.geometry import load_part_meshes

            meshes = load_part_meshes(layout)

            class _Quiet:
                def __call__(self, *a, **k):
                    pass

            t_pdf, _ = _best(lambda: _write_pdf(results, layout, Path(tmp) / "r.pdf",
                                                _Quiet(), meshes), 1)
            size = (Path(tmp) / "r.pdf").stat().st_size
            lines.append(f"| PDF report with {n_cells} renderings | {t_pdf:.2f} s "
                         f"({size / 1e6:.1f} MB) |")
        except ImportError as exc:
            lines.append(f"| PDF report | not run: {exc} |")
        finally:
            # put back what the run was given: the window benchmark that follows in the
            # same process needs Qt's OSMesa window, and an EGL one beside Qt aborts
            if window_class is None:
                os.environ.pop("VTK_DEFAULT_OPENGL_WINDOW", None)
            else:
                os.environ["VTK_DEFAULT_OPENGL_WINDOW"] = window_class
    lines += ["", f"Analysis phases (last run): {result.timings_s}"]
    return "\n".join(lines)


if __name__ == "__main__":
    print(machine.machine_markdown())
    print()
    print(main())
