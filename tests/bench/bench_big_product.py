"""Benchmark: a 1M-triangle product made collision-ready (issue 11, "A big product").

The product is real CAD: the 8-part operation panel STEP of ``tests/data/meshes`` (see its
README), tessellated finely by cascadio (0.6 mm chord, 0.05 rad) as a CAD exporter writes a
dense STL, subdivided once (each triangle into four, the surface unchanged) to pass a
million triangles, and written as one binary STL in a temporary directory. For it:

- (a) reading the STL: ``workbench.io.meshes.load_mesh`` (trimesh's reader and our
  cleaning);
- (b) the decimation to ``COLLISION_FACES`` (50,000): the old path (pymeshlab's quadric
  edge collapse in a child, what ``decimate`` did before) and ``decimate`` now
  (fast-simplification in a child, pymeshlab finishing only where it stops short);
- (c) the collision BVH (``core.collision.CollisionWorld``) of each result and of the full
  mesh;
- (d) collision-ready: (a) + (b) + (c);
- how far each decimated surface is from the full one (points sampled on each surface,
  their distance to the other one by fcl; the larger of the two maxima is the Hausdorff
  distance of the samples), and the collision answers: the arm's clearance
  (``CollisionWorld.arm_clearance``) of 300 random arm postures near the product, on the
  decimated meshes against the full one, the largest difference in mm;
- the GUI thread's longest stall while each step runs in a worker thread (a 5 ms ticker in
  the main thread: what the window would feel).

A second product, the G1000 knob (``tests/data/meshes``) subdivided three times (1.08M
faces, every original thin triangle split into 64 coplanar ones), is fast-simplification's
worst case: it stops above the target there and pymeshlab finishes.

    python tests/bench/bench_big_product.py
"""

from __future__ import annotations

import os
import sys
import tempfile
import threading
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]
sys.path.insert(0, str(HERE))
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(HERE.parent / "io"))

import machine  # noqa: E402
from mesh_measures import surface_points  # noqa: E402

if "numpy" not in sys.modules:  # run alone (run_all.py has set the limits)
    machine.limit_threads()

import numpy as np  # noqa: E402

DATA = ROOT / "tests" / "data" / "meshes"
PANEL_STEP = DATA / "operation_panel.step"
G1000_STL = DATA / "g1000_inner_knob_std.stl"
TARGET = 50_000
POSTURES = 300
SAMPLES = 5_000
SEED = 20261217


def _panel_stl(tmp: Path) -> Path:
    """The panel STEP tessellated finely and subdivided once, as one binary STL (mm)."""
    import cascadio
    import trimesh

    from workbench.io.meshes import load_mesh

    glb = tmp / "panel_fine.glb"
    cascadio.step_to_glb(str(PANEL_STEP), str(glb), tol_linear=0.0006, tol_angular=0.05)
    part = load_mesh(glb).combined()
    vertices, faces = trimesh.remesh.subdivide(part.vertices * 1000.0, part.faces)
    out = tmp / "panel_big.stl"
    trimesh.Trimesh(vertices, faces, process=False).export(out)
    return out


def _knob_stl(tmp: Path) -> Path:
    """The G1000 knob subdivided three times (64 coplanar triangles per original)."""
    import trimesh

    from workbench.io.meshes import load_mesh

    part = load_mesh(G1000_STL).parts[0]
    vertices, faces = part.vertices * 1000.0, part.faces
    for _ in range(3):
        vertices, faces = trimesh.remesh.subdivide(vertices, faces)
    out = tmp / "knob_big.stl"
    trimesh.Trimesh(vertices, faces, process=False).export(out)
    return out


def _timed(fn, *args):
    """``(result, seconds, longest main-thread stall in s)``: ``fn`` runs in a worker thread
    while the main thread ticks every 5 ms, as a GUI's event loop would."""
    box = {}

    def work():
        t0 = time.perf_counter()
        box["result"] = fn(*args)
        box["seconds"] = time.perf_counter() - t0

    thread = threading.Thread(target=work)
    last = time.perf_counter()
    stall = 0.0
    thread.start()
    while thread.is_alive():
        time.sleep(0.005)
        now = time.perf_counter()
        stall = max(stall, now - last)
        last = now
    thread.join()
    return box["result"], box["seconds"], stall


def _old_decimate(part):
    """What ``decimate`` did before: pymeshlab's quadric edge collapse in a child."""
    from workbench.io import _pymeshlab_runner
    from workbench.io.meshes import MeshError, MeshPart

    meshes = _pymeshlab_runner.run_job(
        {"op": "decimate", "target_faces": TARGET}, timeout_s=600.0,
        what="pymeshlab decimation", error=MeshError,
        inputs={"vertices": part.vertices, "faces": part.faces})
    _, vertices, faces = meshes[0]
    return MeshPart(part.name, vertices, faces, part.colour)


def _quadric_decimate(part):
    """What ``decimate`` did before clustering: fast-simplification in a child on the full
    part, pymeshlab finishing where it stops short."""
    from workbench.io import meshes, simplify

    vertices, faces = simplify._quadric_decimate(part.vertices, part.faces, TARGET, 600.0,
                                                 meshes.MeshError)
    return meshes.MeshPart(part.name, vertices, faces, part.colour)


def _world(part):
    from workbench.core.collision import CollisionWorld

    return CollisionWorld({"product": (part.vertices, part.faces)})


def _surface_samples(part, n, rng):
    """``n`` points uniformly on the part's surface (``tests/io/mesh_measures.py``)."""
    return surface_points(part.vertices, part.faces, n, rng)


def _distances(world, points):
    """Distance (m) from each point to the world's product (a 1 um sphere, fcl)."""
    import fcl

    target = world._objects["product"]
    request = fcl.DistanceRequest()
    out = np.empty(len(points))
    for i, p in enumerate(points):
        sphere = fcl.CollisionObject(fcl.Sphere(1e-6), fcl.Transform(np.asarray(p)))
        out[i] = max(fcl.distance(sphere, target, request, fcl.DistanceResult()), 0.0)
    return out


def _hausdorff_mm(full, full_world, small, small_world, rng) -> float:
    """The larger of the two one-sided maxima over surface samples, in mm."""
    to_small = _distances(small_world, _surface_samples(full, SAMPLES, rng))
    to_full = _distances(full_world, _surface_samples(small, SAMPLES, rng))
    return 1000.0 * float(max(to_small.max(), to_full.max()))


def _postures(part, rng, n):
    """Arm postures near the product: the wrist within 60 mm of a random surface point
    (in front of it or into it), the forearm and upper arm reaching back to a shoulder 0.5 m
    away, a random hand rotation."""
    from scipy.spatial.transform import Rotation

    lo, hi = part.bounds
    span = float(np.linalg.norm(hi - lo))
    out = []
    if n == 0:
        return out
    for point in _surface_samples(part, n, rng):
        wrist = point + rng.normal(scale=0.03, size=3)
        back = rng.normal(size=3)
        back /= np.linalg.norm(back)
        reach = min(0.3, 0.5 * span + 0.1)
        elbow = wrist + back * reach * 0.5 + rng.normal(scale=0.02, size=3)
        shoulder = elbow + back * reach * 0.5 + rng.normal(scale=0.02, size=3)
        out.append((shoulder, elbow, wrist, Rotation.random(random_state=rng).as_matrix()))
    return out


def _clearances(world, postures):
    from workbench.core.collision import ArmVolumes

    volumes = ArmVolumes(upper_arm_radius=0.05, forearm_radius=0.04, hand_breadth=0.085,
                         hand_thickness=0.03, palm_length=0.1)
    out = [world.arm_clearance(s, e, w, r, volumes).min_clearance_m
           for s, e, w, r in postures]
    return np.array(out or [0.0])  # a 0 for np.max when there are no postures


def _say(*what) -> None:
    print(f"[{time.strftime('%H:%M:%S')}]", *what, file=sys.stderr, flush=True)


def _recording_fast_simplify(record: dict):
    """``simplify._fast_simplify`` wrapped to record its time and the faces it reached."""
    from workbench.io import simplify

    inner = simplify._fast_simplify

    def wrapped(*args, **kwargs):
        t0 = time.perf_counter()
        vertices, faces = inner(*args, **kwargs)
        record.update(seconds=time.perf_counter() - t0, faces=len(faces))
        return vertices, faces

    return inner, wrapped


def _product(name, stl, run_old: bool, postures: int = POSTURES):
    from workbench.io.meshes import decimate, load_mesh

    _say(name, "reading")
    loaded, read_s, read_stall = _timed(load_mesh, stl)
    full = loaded.parts[0]
    rows = {"name": name, "faces": len(full.faces), "read": (read_s, read_stall)}
    full_world, bvh_full_s, bvh_full_stall = _timed(_world, full)
    rows["bvh_full"] = (bvh_full_s, bvh_full_stall)
    _say(name, f"read {read_s:.1f} s, full BVH {bvh_full_s:.1f} s; clearances on the full mesh")
    methods = [("quadric", _quadric_decimate), ("new", lambda p: decimate(p, TARGET))]
    if run_old:
        methods.insert(0, ("old", _old_decimate))
    rng = np.random.default_rng(SEED)
    postures = _postures(full, rng, postures)
    reference = _clearances(full_world, postures)
    rows["near"] = int(np.sum(reference < 0.1))
    rows["postures"] = len(postures)
    from workbench.io import simplify

    for key, fn in methods:
        _say(name, key, "decimating")
        fast = {}
        inner, simplify._fast_simplify = _recording_fast_simplify(fast)
        try:
            small, dec_s, dec_stall = _timed(fn, full)
        finally:
            simplify._fast_simplify = inner
        _say(name, key, f"decimated in {dec_s:.1f} s; BVH, clearances, deviation")
        world, bvh_s, bvh_stall = _timed(_world, small)
        answers = _clearances(world, postures)
        diff = 1000.0 * np.abs(answers - reference)
        rows[key] = {
            "faces": len(small.faces), "decimate": (dec_s, dec_stall), "bvh": (bvh_s, bvh_stall),
            "ready": read_s + dec_s + bvh_s,
            "hausdorff_mm": _hausdorff_mm(full, full_world, small, world,
                                          np.random.default_rng(SEED)),
            "clearance_max_mm": float(diff.max()), "clearance_p99_mm": float(
                np.percentile(diff, 99)),
            "verdict_changes": int(np.sum((answers < 0) != (reference < 0))),
            "fast": fast,
        }
    return rows


def _read_peers(stl) -> list[str]:
    """``load_mesh`` with the merge of duplicate vertices by a sort (the fallback, forced)
    and by the hash table (now), alternately, twice each: the medians."""
    from workbench.io import _mesh_kernels as kernels
    from workbench.io.meshes import load_mesh

    probes = kernels.MAX_PROBES_PER_ROW
    times = {"sorted": [], "hashed": []}
    results = {}
    try:
        for _ in range(2):
            for key in times:
                kernels.MAX_PROBES_PER_ROW = probes if key == "hashed" else 0
                t0 = time.perf_counter()
                results[key] = load_mesh(stl).parts[0]
                times[key].append(time.perf_counter() - t0)
    finally:
        kernels.MAX_PROBES_PER_ROW = probes
    same = all(np.array_equal(getattr(results["sorted"], a), getattr(results["hashed"], a))
               for a in ("vertices", "faces"))
    return ["", "Reading the panel's STL again (`load_mesh`, everything imported and "
            "compiled), the merge of duplicate vertices by a lexicographic sort (the "
            "fallback) and by the hash table (now), alternately, median of 2 each: "
            f"{np.median(times['sorted']):.2f} s and {np.median(times['hashed']):.2f} s; "
            f"the same vertices and faces: {same}."]


def _table(products) -> list[str]:
    lines = ["| product | faces | path | read (a) | decimate to 50k (b) | BVH (c) | "
             "collision-ready (d) | GUI-thread stall: read / decimate / BVH | "
             "surface deviation (Hausdorff of samples) | clearance difference: max / p99 | "
             "collide-or-not changed |",
             "|---|---:|---|---:|---:|---:|---:|---:|---:|---:|---:|"]
    for p in products:
        read_s, read_stall = p["read"]
        for key in ("old", "quadric", "new"):
            if key not in p:
                continue
            r = p[key]
            answers, changes = "-", "-"
            if p["postures"]:
                answers = f"{r['clearance_max_mm']:.3f} / {r['clearance_p99_mm']:.3f} mm"
                changes = f"{r['verdict_changes']} of {p['postures']}"
            label = {"old": "old: pymeshlab", "quadric": "before: quadric",
                     "new": "new: vertex clustering"}[key]
            if r["fast"]:
                label += (f", fast-simplification {r['fast']['seconds']:.2f} s to "
                          f"{r['fast']['faces']:,} faces"
                          + (", then pymeshlab" if r["fast"]["faces"] > TARGET else ""))
            lines.append(
                f"| {p['name']} | {p['faces']:,} | {label} ({r['faces']:,} faces) | "
                f"{read_s:.2f} s | {r['decimate'][0]:.2f} s | {r['bvh'][0]:.2f} s | "
                f"**{r['ready']:.2f} s** | {read_stall:.2f} / {r['decimate'][1]:.2f} / "
                f"{r['bvh'][1]:.2f} s | {r['hausdorff_mm']:.3f} mm | "
                f"{answers} | {changes} |")
        bvh_s, bvh_stall = p["bvh_full"]
        lines.append(
            f"| {p['name']} | {p['faces']:,} | BVH on the full mesh | {read_s:.2f} s | - | "
            f"{bvh_s:.2f} s | **{read_s + bvh_s:.2f} s** | {read_stall:.2f} / - / "
            f"{bvh_stall:.2f} s | 0 | 0 | 0 |")
        lines.append("| | | | | | | | | | | |")
    return lines


def main(run_old: bool = True) -> str:
    with tempfile.TemporaryDirectory(prefix="workbench-bench-big-") as tmp:
        tmp = Path(tmp)
        t0 = time.perf_counter()
        panel = _panel_stl(tmp)
        knob = _knob_stl(tmp)
        made = time.perf_counter() - t0
        products = [_product("operation panel, fine STEP tessellation x4", panel, run_old),
                    # No arm postures: a 40 mm forearm near a 12 mm knob engulfs it, and
                    # fcl's distance to 1M triangles inside a capsule takes minutes.
                    _product("G1000 knob x64 (worst case)", knob, run_old, postures=0)]
        _say("reading peers")
        read_lines = _read_peers(panel)
    near = products[0]["near"]
    lines = ["## A big product (issue 11)", "",
             f"One binary STL per product, made at run time ({made:.0f} s); "
             f"{POSTURES} random arm postures near the panel ({near} of them within the "
             "100 mm the clearance is measured to); the deviation from "
             f"{SAMPLES:,} samples on each surface. Times are wall clock of one run "
             f"(the CPU count: {os.cpu_count()}; the decimation's child processes may use "
             "the other core).", ""]
    lines += _table(products)
    lines += read_lines
    return "\n".join(lines)


if __name__ == "__main__":
    print(machine.machine_markdown(), "\n")
    print(main("--no-old" not in sys.argv))
