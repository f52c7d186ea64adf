"""Build the sample layouts of ``layouts/`` from the sample products of ``assets/``.

Run from the repository root (after ``tools/make_assets.py``)::

    python tools/make_layouts.py             # write layouts/*.json, validate and reload them
    python tools/make_layouts.py --report    # also print who can reach which control
    python tools/make_layouts.py --report --no-write   # only the report

Three layouts, each a product, its interaction points and the 5F / 50M / 95M manikins:

- ``operation_panel.json``: a floor-standing machine control panel with ten controls, the
  family standing in front of its ledge. Two controls are out of the 5th-percentile woman's
  reach on purpose (a knob high up, a reset button deep in a niche), one is behind a guard
  (for the collision check) and one demands an extreme wrist.
- ``bottle_cap.json``: the seed paper's Fig. 6, unscrewing a cap, two-handed: the right hand
  turns the cap, the left holds the bottle, both in a cylindrical grip whose rotation about
  the bottle's axis is left free (an ``axis`` constraint). Seated at a table.
- ``seated_console.json``: a seated control desk with throttle levers, a trim lever, a
  joystick, a grab handle, buttons and a knob.

Primitives are fitted to the parts' own triangles with ``workbench.core.fitting.
fit_primitive`` where the part is a plain shape (knobs, dials, buttons, the cap and the
bottle: the faces of the grip surface are picked by position, as a designer would pick them)
and then snapped to 0.1 mm and 0.001 in the axis (the tessellation's own error is ~0.02 mm);
every fit is checked against the construction parameters of ``tools/make_assets.py``.
Composite parts (a handle on posts, a lever on a hub) are tagged from those parameters.

The report compares, for every point and manikin, the distance from the shoulder centre to
the grasp point with the arm's reach (shoulder to wrist with the elbow straight, plus the grasp
mode's wrist-to-grasp offset), and runs the posture engine (``workbench.core.posture.solve``)
on the same target.
"""

from __future__ import annotations

import argparse
import os
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
TOOLS = REPO / "tools"
for _p in (REPO, TOOLS):
    if str(_p) not in sys.path:
        sys.path.insert(0, str(_p))

import make_assets as A  # noqa: E402

from workbench.core.arm import JOINT_NAMES, Arm  # noqa: E402
from workbench.core.fitting import fit_primitive  # noqa: E402
from workbench.core.grasps import grasp_constraint, grasp_size_m  # noqa: E402
from workbench.core.posture import Target, solve  # noqa: E402
from workbench.core.primitives import Box, Cylinder, PushPoint, Rod  # noqa: E402
from workbench.core.scene import (  # noqa: E402
    HandGrasp,
    InteractionPoint,
    Layout,
    MeshRef,
    Part,
    Task,
    default_manikins,
)
from workbench.io.meshes import file_sha256, load_mesh  # noqa: E402

ASSETS = REPO / "assets"
LAYOUTS = REPO / "layouts"

MM = 1e-3
#: Fitted primitives are snapped to this (m) and their axes to 1e-3.
SNAP_M = 1e-4
#: A fit must agree with the construction parameters to within this (m, and rad for axes).
FIT_TOL_M = 5e-4
FIT_TOL_RAD = np.radians(0.5)
#: Surface samples per fit: plenty for a clean CAD surface, and fast (a fit takes ~0.1 s).
FIT_SAMPLES = 1500

#: Where the manikins are (m, product frame; ``ManikinPlacement.position``).
#: Standing: the floor point under the shoulders, 400 mm in front of the panel face, i.e.
#: the body against the 200 mm ledge with a hand's breadth to spare.
PANEL_STANCE = (0.0, -0.40, 0.0)
#: Seated: the seat reference point (the body frame's origin on the seat surface, under the
#: shoulders), seat 450 mm high, shoulders 280 mm behind the desk's front edge.
CONSOLE_SEAT = (0.0, -0.28, 0.45)
#: Seated at the table for the bottle task, shoulders 250 mm behind its front edge.
TABLE_SEAT = (0.0, -0.25, 0.45)

LAYOUT_FILES = ("operation_panel.json", "bottle_cap.json", "seated_console.json")


# ---------------------------------------------------------------------------------------
# Fitting primitives to the asset meshes
# ---------------------------------------------------------------------------------------
def _snap(v):
    """Round metres to SNAP_M, dividing an integer by a power of ten so that the value is the
    double nearest the short decimal (files then show ``180``, not ``180.00000000000003``)."""
    scale = round(1.0 / SNAP_M)
    return np.round(np.asarray(v, float) * scale) / scale + 0.0


def _snap_axis(a, sign_like) -> np.ndarray:
    a = np.round(np.asarray(a, float), 3) + 0.0
    a /= np.linalg.norm(a)
    return a if a @ np.asarray(sign_like, float) >= 0 else -a


def _axial_faces(part, mount_m, axis, t0_m, t1_m) -> np.ndarray:
    """Faces whose centroid lies between t0 and t1 along ``axis`` from ``mount``."""
    centroids = part.vertices[part.faces].mean(axis=1)
    t = (centroids - np.asarray(mount_m)) @ np.asarray(axis)
    return np.flatnonzero((t > t0_m) & (t < t1_m))


def fit_grip(part, mount_mm, axis, t0_mm, t1_mm, expect: dict, cls=Cylinder):
    """Fit a cylinder to a part's side faces between t0 and t1 (mm along ``axis``).

    ``expect`` holds the construction values (mm): centre, radius, length. The fitted
    primitive is snapped, its axis given the sign of ``axis`` and checked against them.
    """
    axis = np.asarray(axis, float)
    mount = np.asarray(mount_mm, float) * MM
    ids = _axial_faces(part, mount, axis, t0_mm * MM, t1_mm * MM)
    fitted, res = fit_primitive(part.vertices, part.faces, ids, kind="cylinder",
                                n_samples=FIT_SAMPLES)
    prim = cls(_snap(fitted.centre), _snap_axis(fitted.axis, axis), float(_snap(fitted.radius)),
               float(_snap(fitted.length)))
    want_c = np.asarray(expect["centre"], float) * MM
    errors = (np.linalg.norm(prim.centre - want_c), abs(prim.radius - expect["radius"] * MM),
              abs(prim.length - expect["length"] * MM))
    angle = float(np.arccos(np.clip(abs(prim.axis @ axis), -1.0, 1.0)))
    if max(errors) > FIT_TOL_M or angle > FIT_TOL_RAD:
        raise RuntimeError(f"{part.name}: fitted {prim.to_dict()} (rms {res.rms_m:.2e} m) does "
                           f"not match the construction {expect}")
    return prim


def fit_knob(part, c: dict, axis=A.TOWARDS_PERSON, mount=None) -> Cylinder:
    """A knob's grip cylinder, from its side faces (not the skirt, not the front face)."""
    mount = c["mount"] if mount is None else mount
    g = A.knob_grip(c) if "mount" in c else A.slope_knob_grip(c)
    return fit_grip(part, mount, axis, c["skirt_length"] + 0.1,
                    c["skirt_length"] + c["length"] - 0.6, g)


def fit_button(part, mount_mm, axis, c: dict) -> PushPoint:
    """A button's push point: the centre of its front face, from a fit of the cap's side."""
    expect = {"centre": np.asarray(mount_mm) + np.asarray(axis) * (c["bezel_length"]
                                                                   + c["length"] / 2),
              "radius": c["diameter"] / 2, "length": c["length"]}
    cyl = fit_grip(part, mount_mm, axis, c["bezel_length"] + 0.1,
                   c["bezel_length"] + c["length"] - 0.1, expect)
    # The side faces end where the cap meets the bezel and at the front face: the fitted
    # length is the cap's exposed length, so its front end is the front face.
    return PushPoint(_snap(cyl.centre + cyl.axis * cyl.length / 2), cyl.axis)


def cylinder_mm(centre, axis, radius, length, cls=Cylinder):
    """A primitive from construction values in millimetres."""
    return cls(_snap(np.asarray(centre, float) * MM), np.asarray(axis, float),
               float(_snap(radius * MM)), float(_snap(length * MM)))


# ---------------------------------------------------------------------------------------
# The layouts
# ---------------------------------------------------------------------------------------
def _mesh_ref(filename: str, units: str, assets_dir: Path, layouts_dir: Path,
              placement=None) -> MeshRef:
    path = Path(os.path.relpath(assets_dir / filename, layouts_dir)).as_posix()
    return MeshRef(path, units=units, sha256=file_sha256(assets_dir / filename),
                   placement=np.eye(4) if placement is None else placement)


def _parts(mesh: MeshRef, names: dict[str, str]) -> list[Part]:
    return [Part(node, label, mesh, node=node) for node, label in names.items()]


PANEL_PART_NAMES = {
    "panel_body": "Cabinet (with the reset niche)",
    "ledge": "Writing ledge",
    "guard": "Guard hood over the override knob",
    "display": "Display window",
    "knob_speed": "Spindle speed knob",
    "knob_high": "Calibration knob",
    "dial_setpoint": "Set-point dial",
    "toggle_pump": "Coolant pump toggle switch",
    "button_start": "Cycle start button",
    "button_reset": "Reset button",
    "handle_door": "Door pull handle",
    "lever_feed": "Feed lever",
    "knob_guarded": "Override knob",
    "handle_low": "Low pull-out handle",
}


def build_operation_panel(assets_dir: Path = ASSETS, layouts_dir: Path = LAYOUTS) -> Layout:
    mesh = _mesh_ref("operation_panel.glb", "m", assets_dir, layouts_dir)
    parts = {p.name: p for p in load_mesh(assets_dir / "operation_panel.glb").parts}
    c = A.PANEL_CONTROLS
    layout = Layout(
        name="Operation panel",
        description=(
            "A floor-standing machine control panel (tools/make_assets.py): ten controls at "
            "mixed heights and depths above and below a 200 mm writing ledge. The 5F, 50M and "
            "95M stand with their shoulders 400 mm in front of the panel face. On purpose: the "
            "calibration knob (1.9 m) and the recessed reset button (280 mm deep) are out of "
            "the 5F's reach; the override knob sits in a guard hood open to the right and "
            "front; the low handle points at the person, which twists the wrist hard."),
    )
    for part in _parts(mesh, PANEL_PART_NAMES):
        layout.add_part(part)

    toggle = A.toggle_bat(c["toggle_pump"])
    door = A.pull_handle_bar(c["handle_door"])
    lever = A.lever_grip(c["lever_feed"])
    low = A.axial_handle_grip(c["handle_low"])
    # The grip's path as the arm turns back about the pivot: towards the person, a little down.
    arc = np.cross(lever["pivot_axis"], lever["arm_direction"])
    points = [
        InteractionPoint("knob_speed", "Turn the spindle speed knob a quarter turn",
                         fit_knob(parts["knob_speed"], c["knob_speed"]), "pad_to_pad",
                         hand="right", part="knob_speed", task=Task("turn", angle_deg=90.0)),
        InteractionPoint("knob_high", "Turn the calibration knob (top of the cabinet)",
                         fit_knob(parts["knob_high"], c["knob_high"]), "pad_to_pad",
                         hand="either", part="knob_high", task=Task("turn", angle_deg=90.0)),
        InteractionPoint("dial_setpoint", "Set the set-point dial (half a turn)",
                         fit_knob(parts["dial_setpoint"], c["dial_setpoint"]), "pad_to_pad",
                         hand="either", part="dial_setpoint",
                         task=Task("turn", angle_deg=180.0)),
        InteractionPoint("toggle_pump", "Flip the coolant pump toggle down",
                         cylinder_mm(toggle["centre"], toggle["axis"], toggle["radius"],
                                     toggle["length"], cls=Rod), "pad_to_pad",
                         hand="right", part="toggle_pump",
                         task=Task("push", distance_m=0.012, direction=(0.0, 0.0, -1.0))),
        InteractionPoint("button_start", "Press cycle start",
                         fit_button(parts["button_start"], c["button_start"]["mount"],
                                    A.TOWARDS_PERSON, c["button_start"]), "fingertip_push",
                         hand="right", part="button_start",
                         task=Task("push", distance_m=0.005)),
        InteractionPoint("button_reset", "Press the recessed reset button",
                         fit_button(parts["button_reset"], c["button_reset"]["mount"],
                                    A.TOWARDS_PERSON, c["button_reset"]), "fingertip_push",
                         hand="either", part="button_reset",
                         task=Task("push", distance_m=0.005)),
        InteractionPoint("handle_door", "Pull the door open by its handle",
                         cylinder_mm(door["centre"], door["axis"], door["radius"],
                                     door["length"]), "cylindrical",
                         hand="left", part="handle_door",
                         task=Task("pull", distance_m=0.100, direction=(0.0, -1.0, 0.0))),
        InteractionPoint("lever_feed", "Pull the feed lever down towards you",
                         cylinder_mm(lever["centre"], lever["axis"], lever["radius"],
                                     lever["length"]), "cylindrical",
                         hand="right", part="lever_feed",
                         task=Task("pull", distance_m=0.100, direction=arc)),
        InteractionPoint("knob_guarded", "Turn the override knob inside the guard",
                         fit_knob(parts["knob_guarded"], c["knob_guarded"]), "pad_to_pad",
                         hand="right", part="knob_guarded", task=Task("turn", angle_deg=90.0)),
        InteractionPoint("handle_low", "Pull out the low handle (it points at you)",
                         cylinder_mm(low["centre"], -np.asarray(low["axis"]), low["radius"],
                                     low["length"]),
                         "cylindrical", hand="right", part="handle_low",
                         task=Task("pull", distance_m=0.100, direction=(0.0, -1.0, 0.0))),
    ]
    for point in points:
        layout.add_point(point)
    for manikin in default_manikins("standing", PANEL_STANCE, 0.0):
        layout.add_manikin(manikin)
    return layout


def build_bottle_cap(assets_dir: Path = ASSETS, layouts_dir: Path = LAYOUTS) -> Layout:
    placement = np.eye(4)
    placement[:3, 3] = np.asarray(A.BOTTLE_ON_TABLE) * MM
    # A STEP's units are the ones it declares (SI_UNIT(.MILLI.,.METRE.)): OpenCASCADE
    # applies them, so the layout says them.
    bottle_ref = _mesh_ref("bottle_with_cap.step", "mm", assets_dir, layouts_dir, placement)
    table_ref = _mesh_ref("table.glb", "m", assets_dir, layouts_dir)
    loaded = load_mesh(assets_dir / "bottle_with_cap.step", placement=placement)
    parts = {p.name: p for p in loaded.parts}
    b = A.BOTTLE
    base = np.asarray(A.BOTTLE_ON_TABLE, float)
    up = A.AXIS_Z
    # The cap's cylindrical side runs from its open end (z 182) to its rounded top edge
    # (r 1.5: z 200.5), the body's from z 4 to 136.2 (the data README); the faces are picked
    # by height and the fit stops where the curved edges begin.
    cap_side = (b["cap_z"][0], b["cap_z"][1] - 1.5)
    cap = fit_grip(parts["cap"], base, up, cap_side[0] + 0.5, cap_side[1] - 0.5,
                   {"centre": base + up * sum(cap_side) / 2, "radius": b["cap_radius"],
                    "length": cap_side[1] - cap_side[0]})
    body = fit_grip(parts["bottle"], base, up, b["body_z"][0] + 0.5, b["body_z"][1] - 0.5,
                    {"centre": base + up * sum(b["body_z"]) / 2, "radius": b["body_radius"],
                     "length": b["body_z"][1] - b["body_z"][0]})
    layout = Layout(
        name="Unscrewing a bottle cap",
        description=(
            "The seed paper's Fig. 6: a two-handed task, seated at a table. The right hand "
            "turns the cap (Ø32) anticlockwise seen from above, the left hand holds the "
            "bottle (Ø70), both in a cylindrical grip about the bottle's axis, whose rotation "
            "about that axis is left to the posture engine. The bottle is "
            "bottle_with_cap.step (the project's generated data) standing 180 mm in from "
            "the table's front edge."),
    )
    layout.add_part(Part("table_top", "Table top", table_ref, node="table_top"))
    for i in range(1, 5):
        layout.add_part(Part(f"table_leg_{i}", f"Table leg {i}", table_ref,
                             node=f"table_leg_{i}"))
    layout.add_part(Part("bottle", "Bottle", bottle_ref, node="bottle"))
    layout.add_part(Part("cap", "Cap", bottle_ref, node="cap"))
    layout.add_point(InteractionPoint(
        "unscrew_cap", "Unscrew the cap: right hand on the cap, left hand on the bottle",
        cap, "cylindrical", hand="both", part="cap",
        task=Task("turn", angle_deg=90.0, direction=(0.0, 0.0, 1.0)),
        left=HandGrasp(body, "cylindrical", part="bottle")))
    for manikin in default_manikins("seated", TABLE_SEAT, 0.0):
        layout.add_manikin(manikin)
    return layout


CONSOLE_PART_NAMES = {
    "console_body": "Console desk",
    "throttle_quadrant": "Throttle quadrant",
    "display": "Display screen",
    "throttle_1": "Throttle 1",
    "throttle_2": "Throttle 2",
    "lever_trim": "Trim lever",
    "joystick": "Joystick",
    "grab_handle": "Grab handle",
    "button_1": "Lights button",
    "button_2": "Horn button",
    "button_3": "Stop button",
    "knob_mode": "Mode selector knob",
}


def build_seated_console(assets_dir: Path = ASSETS, layouts_dir: Path = LAYOUTS) -> Layout:
    mesh = _mesh_ref("seated_console.glb", "m", assets_dir, layouts_dir)
    parts = {p.name: p for p in load_mesh(assets_dir / "seated_console.glb").parts}
    c = A.CONSOLE_CONTROLS
    layout = Layout(
        name="Seated control console",
        description=(
            "A seated control desk (tools/make_assets.py): a flat palm rest at 720 mm and a "
            f"control surface sloping up at {A.SLOPE_DEG:.1f} deg. Throttles and a trim lever "
            "on a quadrant for the left hand, a joystick for the right, a grab handle on the "
            "left, three buttons and a mode knob on the slope. The 5F, 50M and 95M sit on a "
            "450 mm seat with their shoulders 280 mm behind the desk's front edge."),
    )
    for part in _parts(mesh, CONSOLE_PART_NAMES):
        layout.add_part(part)
    for name in ("throttle_1", "throttle_2"):
        g = A.throttle_grip(c[name])
        layout.add_point(InteractionPoint(
            name, f"Push {CONSOLE_PART_NAMES[name].lower()} forward",
            Box(_snap(g["centre"] * MM), g["rotation"], _snap(g["size"] * MM)), "cylindrical",
            hand="left", part=name,
            task=Task("push", distance_m=0.100, direction=(0.0, 1.0, 0.0))))
    rod = A.lever_rod(c["lever_trim"])
    # Pinched on the top 40 mm of the rod, under the ball.
    pinch_centre = rod["end"] - rod["axis"] * 25.0
    layout.add_point(InteractionPoint(
        "lever_trim", "Nudge the trim lever forward",
        cylinder_mm(pinch_centre, rod["axis"], rod["radius"], 40.0, cls=Rod), "pad_to_pad",
        hand="left", part="lever_trim",
        task=Task("push", distance_m=0.030, direction=(0.0, 1.0, 0.0))))
    g = A.joystick_grip(c["joystick"])
    layout.add_point(InteractionPoint(
        "joystick", "Hold the joystick and push it forward",
        cylinder_mm(g["centre"], g["axis"], g["radius"], g["length"]), "cylindrical",
        hand="right", part="joystick",
        task=Task("push", distance_m=0.030, direction=(0.0, 1.0, 0.0))))
    bar = A.grab_handle_bar(c["grab_handle"])
    layout.add_point(InteractionPoint(
        "grab_handle", "Hold on to the grab handle",
        cylinder_mm(bar["centre"], bar["axis"], bar["radius"], bar["length"]), "cylindrical",
        hand="left", part="grab_handle"))
    for name in ("button_1", "button_2", "button_3"):
        layout.add_point(InteractionPoint(
            name, f"Press the {CONSOLE_PART_NAMES[name].lower()}",
            fit_button(parts[name], A.slope_mount(c[name]) , A.SLOPE_NORMAL, c[name]),
            "fingertip_push", hand="either", part=name, task=Task("push", distance_m=0.005)))
    layout.add_point(InteractionPoint(
        "knob_mode", "Turn the mode selector one click (45 deg)",
        fit_knob(parts["knob_mode"], c["knob_mode"], axis=A.SLOPE_NORMAL,
                 mount=A.slope_mount(c["knob_mode"])), "pad_to_pad",
        hand="right", part="knob_mode", task=Task("turn", angle_deg=45.0)))
    for manikin in default_manikins("seated", CONSOLE_SEAT, 0.0):
        layout.add_manikin(manikin)
    return layout


BUILDERS = {
    "operation_panel.json": build_operation_panel,
    "bottle_cap.json": build_bottle_cap,
    "seated_console.json": build_seated_console,
}


# ---------------------------------------------------------------------------------------
# Reach
# ---------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Reach:
    """One hand of one manikin at one point."""

    point: str
    manikin: str
    side: str
    distance_m: float  # shoulder centre to the grasp point
    reach_m: float  # shoulder to wrist, elbow straight, plus the grasp's wrist-to-grasp offset
    converged: bool | None = None  # the posture engine's verdict (None: not run)
    shortfall_m: float = 0.0
    at_limit: tuple[str, ...] = ()
    q_deg: tuple[float, ...] = ()

    @property
    def within_reach(self) -> bool:
        return self.distance_m <= self.reach_m

    @property
    def ratio(self) -> float:
        return self.distance_m / self.reach_m


def _sides(hand: str) -> tuple[str, ...]:
    return {"right": ("right",), "left": ("left",), "either": ("right", "left"),
            "both": ("right", "left")}[hand]


def hand_reach(point, manikin, side: str, run_solver: bool = False) -> Reach:
    """Distance and reach of one hand of ``manikin`` to ``point`` (and the engine's posture)."""
    grasp = point.grasp(side)
    size = grasp_size_m(grasp.primitive, grasp.grasp_mode)
    arm = Arm.from_anthropometry(manikin.anthropometry, side, grasp.grasp_mode, size)
    constraint = grasp_constraint(grasp.primitive, grasp.grasp_mode)
    position = manikin.world_to_shoulder(side, constraint.position)
    reach = arm.reach_m + float(np.linalg.norm(arm.hand2grasp[:3, 3]))
    out = Reach(point.id, manikin.id, side, float(np.linalg.norm(position)), reach)
    if not run_solver:
        return out
    kwargs = {}
    if constraint.axis is not None:
        kwargs["axis"] = manikin.world_to_shoulder(side, constraint.axis, vectors=True)
    if constraint.perpendicular_to is not None:
        kwargs["perpendicular_to"] = manikin.world_to_shoulder(
            side, constraint.perpendicular_to, vectors=True)
    sol = solve(arm, Target(position, **kwargs))
    return Reach(out.point, out.manikin, side, out.distance_m, reach, sol.converged,
                 sol.shortfall_m, sol.joints_at_limit, tuple(float(q) for q in sol.q))


def point_reach(point, manikin, run_solver: bool = False) -> tuple[bool, list[Reach]]:
    """Whether ``manikin`` can do ``point`` (any allowed hand; both hands for ``"both"``)."""
    rows = [hand_reach(point, manikin, side, run_solver) for side in _sides(point.hand)]

    def ok(r: Reach) -> bool:
        return r.within_reach if r.converged is None else (r.within_reach and r.converged)

    verdict = all(ok(r) for r in rows) if point.hand == "both" else any(ok(r) for r in rows)
    return verdict, rows


def report(layout: Layout, run_solver: bool = True) -> tuple[str, dict[str, list[str]]]:
    """A table of who reaches what; and, per manikin, the points out of its reach."""
    lines = [f"== {layout.name} ==",
             "per manikin, the best allowed hand (R/L; both for two-handed points): distance "
             "shoulder-grasp / reach (mm), their ratio; the posture engine: ok, LIMIT <joints "
             "at a limit>, SHORT <shortfall mm>; w<wrist flexion>/<wrist abduction> (deg); "
             "* = out of reach"]
    header = f"{'point':<15}{'hand':<7}{'mode':<15}"
    for m in layout.manikins:
        header += f"{m.id:<42}"
    lines.append(header)
    out_of_reach: dict[str, list[str]] = {m.id: [] for m in layout.manikins}
    for point in layout.points:
        row = f"{point.id:<15}{point.hand:<7}{point.grasp_mode:<15}"
        for m in layout.manikins:
            verdict, rows = point_reach(point, m, run_solver)
            if not verdict:
                out_of_reach[m.id].append(point.id)
            best = rows if point.hand == "both" else [min(rows, key=lambda r: (
                not (r.within_reach and r.converged is not False), bool(r.at_limit), r.ratio))]
            cells = []
            for r in best:
                cell = (f"{r.side[0].upper()} {r.distance_m * 1000:.0f}/{r.reach_m * 1000:.0f} "
                        f"{r.ratio:.2f}")
                if r.converged is not None:
                    if not r.converged:
                        cell += f" SHORT {r.shortfall_m * 1000:.0f}"
                    elif r.at_limit:
                        cell += " LIMIT " + ",".join(n.split("_")[0][:4] + n.split("_")[1][:3]
                                                     for n in r.at_limit)
                    else:
                        cell += " ok"
                    i5, i6 = JOINT_NAMES.index("wrist_flexion"), JOINT_NAMES.index(
                        "wrist_abduction")
                    cell += f" w{r.q_deg[i5]:.0f}/{r.q_deg[i6]:.0f}"
                cells.append(cell)
            row += f"{'; '.join(cells) + ('' if verdict else ' *'):<40}  "
        lines.append(row)
    for mid, ids in out_of_reach.items():
        lines.append(f"out of reach for {mid}: {', '.join(ids) if ids else 'none'}")
    return "\n".join(lines), out_of_reach


# ---------------------------------------------------------------------------------------
# Main
# ---------------------------------------------------------------------------------------
def write_layouts(assets_dir: Path = ASSETS, layouts_dir: Path = LAYOUTS) -> dict[str, Path]:
    """Build, save, validate and reload every sample layout; return {file name: path}."""
    from workbench.io import layout_file

    layouts_dir.mkdir(parents=True, exist_ok=True)
    written = {}
    for filename, builder in BUILDERS.items():
        layout = builder(assets_dir, layouts_dir)
        path = layouts_dir / filename
        layout_file.save_layout(layout, path)
        problems = layout_file.validate_file(path)
        if problems:
            raise RuntimeError(f"{path}: does not validate: {problems}")
        loaded = layout_file.load_layout(path)
        if loaded.points != layout.points or loaded.manikins != layout.manikins:
            raise RuntimeError(f"{path}: the points or manikins did not survive the round trip")
        written[filename] = path
    return written


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--report", action="store_true",
                        help="print the reach table (distance vs reach, posture engine)")
    parser.add_argument("--no-write", action="store_true", help="do not write the files")
    parser.add_argument("--no-solver", action="store_true",
                        help="report distances only, without the posture engine")
    args = parser.parse_args(argv)
    if not args.no_write:
        for path in write_layouts().values():
            print(f"wrote {path} (validates, reloads)")
    if args.report:
        for builder in BUILDERS.values():
            text, _ = report(builder(), run_solver=not args.no_solver)
            print(text)
            print()
    return 0


if __name__ == "__main__":
    sys.exit(main())
