"""Benchmark: the PDF report's pictures, timed by step.

``render.snapshot.report_pictures`` of ``bench_analysis``'s wide 30-point layout (90 cells,
the whole manikin and the close-up of her hand for each: 180 pictures), with the steps it
spends its time in wrapped and summed: drawing the posture, the highlight, choosing the
two cameras, rendering, reading the frame back and the JPEG encoding. One llvmpipe thread
(``LP_NUM_THREADS=1``) unless the environment says otherwise.

    python tests/bench/bench_pictures.py
"""

from __future__ import annotations

import os
import sys
import time
from collections import defaultdict
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

os.environ.setdefault("LP_NUM_THREADS", "1")
os.environ.setdefault("VTK_DEFAULT_OPENGL_WINDOW", "vtkOSOpenGLRenderWindow")

import machine  # noqa: E402

machine.limit_threads()


def main() -> str:
    from bench_analysis import thirty_point_layout

    from workbench.core.analysis import analyze
    from workbench.core.posture import warm_up
    from workbench.io.geometry import load_layout_geometry, load_part_meshes
    from workbench.render import snapshot
    from workbench.render.scene_view import MeshCache, SceneView

    warm_up()
    layout = thirty_point_layout("wide")
    results = analyze(layout, load_layout_geometry(layout)).to_dict()
    meshes = load_part_meshes(layout)
    spent: dict[str, float] = defaultdict(float)

    def timed(name, f):
        def wrapped(*a, **k):
            start = time.perf_counter()
            try:
                return f(*a, **k)
            finally:
                spent[name] += time.perf_counter() - start
        return wrapped

    SceneView.show_posture = timed("drawing the posture", SceneView.show_posture)
    SceneView.highlight = timed("the highlight", SceneView.highlight)
    SceneView._posture_camera = timed("the whole view's camera", SceneView._posture_camera)
    SceneView._hand_camera = timed("the close-up's camera", SceneView._hand_camera)
    snapshot.OffscreenRenderer.render = timed("rendering", snapshot.OffscreenRenderer.render)
    snapshot.window_rgb = timed("reading the frame", snapshot.window_rgb)
    snapshot.jpeg_bytes = timed("JPEG encoding", snapshot.jpeg_bytes)
    start = time.perf_counter()
    pictures = snapshot.report_pictures(layout, results, mesh_loader=MeshCache(meshes))
    total = time.perf_counter() - start
    n = 2 * len(pictures.postures)
    lines = [f"{n} pictures of the wide 30-point layout: {total:.2f} s "
             f"(LP_NUM_THREADS={os.environ['LP_NUM_THREADS']})", "",
             "| step | s |", "|---|---:|"]
    lines += [f"| {name} | {t:.2f} |" for name, t in spent.items()]
    return "\n".join(lines)


if __name__ == "__main__":
    print(main())
