"""Benchmark: a live drag, LiveCell updates per second against re-analysing at every step.

On the sample operation panel, three controls (the spindle speed knob, the low pull-out
handle, the guarded override knob) for the 50M and the 5F, each dragged along a straight
path of 200 steps from where it is, 0.3 m across and 0.7 m up the panel face: from in reach
(and near the guard, the ledge and the cabinet) to out of reach above the head. With and
without collision checks. Compared with the naive ways of getting the same cell at every
step:

- ``analyze`` of the moved point for that manikin with a prebuilt collision world (the part
  moved in it with ``CollisionWorld.move_part``);
- the geometry rebuilt at every step: ``GeometryCache`` (no file read) and a new
  ``CollisionWorld``, then ``analyze``;
- the geometry read from the file at every step (``load_layout_geometry``), then
  ``analyze`` (sampled on every 20th step: it is slow).

Every LiveCell cell is checked equal to the prebuilt-world analysis at every 10th step.
Timed after a warm-up (the compiled kernels loaded), one core.

    python tests/bench/bench_live.py
"""

from __future__ import annotations

import sys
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
from workbench.core.collision import CollisionWorld  # noqa: E402
from workbench.core.live import LiveCell  # noqa: E402
from workbench.core.posture import warm_up  # noqa: E402
from workbench.core.scene import moved_control  # noqa: E402
from workbench.io.geometry import GeometryCache, load_layout_geometry  # noqa: E402
from workbench.io.layout_file import load_layout  # noqa: E402

POINTS = ("knob_speed", "handle_low", "knob_guarded")
MANIKINS = ("50M", "5F")
STEPS = 200
END = np.array([0.3, 0.0, 0.7])  # across and up the panel face, out of reach at the end


def _moved(layout, part_id, t):
    new = layout.copy()
    part, points = moved_control(layout, part_id, t)
    new.replace_part(part)
    for p in points:
        new.replace_point(p)
    return new


def _rate(fn, steps) -> float:
    t0 = time.perf_counter()
    for t in steps:
        fn(t)
    return len(steps) / (time.perf_counter() - t0)


def main(steps: int = STEPS) -> str:
    warm_up()
    layout = load_layout(ROOT / "layouts" / "operation_panel.json")
    geometry = load_layout_geometry(layout)
    path = np.linspace(np.zeros(3), END, steps)
    rows = []
    for pid in POINTS:
        part_id = layout.point(pid).part
        for mid in MANIKINS:
            m = (layout.manikin(mid),)
            for collisions in (True, False):
                live = LiveCell(layout, pid, mid, geometry if collisions else None)
                live.update(path[0])  # warm
                statuses: dict[str, int] = {}

                def step_live(t, live=live, statuses=statuses):
                    c = live.update(t)  # typed, as the drag keeps it
                    statuses[c.status] = statuses.get(c.status, 0) + 1

                r_live = _rate(step_live, path)
                world = CollisionWorld(geometry) if collisions else None

                def step_analyze(t, world=world, pid=pid, part_id=part_id, m=m):
                    if world is not None:
                        world.move_part(part_id, _translation(t))
                    return analyze(_moved(layout, part_id, t), manikins=m, world=world,
                                   points=[pid]).cells[0]

                r_analyze = _rate(step_analyze, path)
                for t in path[::10]:  # exactness, checked outside the timings
                    assert live.update(t).to_dict() == step_analyze(t).to_dict(), (pid, mid,
                                                                                   t)
                if collisions:
                    cache = GeometryCache()
                    cache.geometry(layout)

                    def step_cache(t, cache=cache, pid=pid, part_id=part_id, m=m):
                        moved = _moved(layout, part_id, t)
                        analyze(moved, cache.geometry(moved), manikins=m, points=[pid])

                    r_cache = _rate(step_cache, path)

                    def step_read(t, pid=pid, part_id=part_id, m=m):
                        moved = _moved(layout, part_id, t)
                        analyze(moved, load_layout_geometry(moved), manikins=m, points=[pid])

                    r_read = _rate(step_read, path[::20])
                else:
                    r_cache = r_read = None
                live.close()
                rows.append((pid, mid, collisions, r_live, r_analyze, r_cache, r_read,
                             statuses))
                print(rows[-1], flush=True)
    lines = [
        "## Live drag (LiveCell)", "",
        f"The sample panel; each control dragged in {steps} steps by (0, 0, 0) -> "
        f"({END[0] * 1000:.0f}, {END[1] * 1000:.0f}, {END[2] * 1000:.0f}) mm (across and up "
        "the panel face, from in reach to out of reach). Updates per second, one core; "
        "statuses: how many of the steps' cells were ok / warning / problem.",
        "",
        "| point | manikin | collisions | LiveCell | analyze, prebuilt world | "
        "analyze, geometry rebuilt (cache) | analyze, geometry read | statuses |",
        "|---|---|---|---:|---:|---:|---:|---|",
    ]
    for pid, mid, coll, r_live, r_an, r_cache, r_read, st in rows:
        lines.append(f"| {pid} | {mid} | {'yes' if coll else 'no'} | {r_live:.0f}/s | "
                     f"{r_an:.0f}/s | {fmt(r_cache)} | {fmt(r_read)} | "
                     f"{st.get('ok', 0)} / {st.get('warning', 0)} / {st.get('problem', 0)} |")
    with_c = [r[3] for r in rows if r[2]]
    lines += ["", f"LiveCell with collisions: {min(with_c):.0f}-{max(with_c):.0f} updates/s "
              f"(mean of the drags {np.mean(with_c):.0f}/s); every cell checked equal to the "
              "full analysis of the moved layout at every 10th step."]
    return "\n".join(lines)


def fmt(r) -> str:
    return "-" if r is None else f"{r:.0f}/s"


def _translation(t) -> np.ndarray:
    out = np.eye(4)
    out[:3, 3] = t
    return out


if __name__ == "__main__":
    print(machine.machine_markdown())
    print()
    print(main())
