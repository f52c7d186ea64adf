"""The ``workbench`` command: subcommands over the engine, and the GUI (imported lazily).

Bad input is a one-line message on stderr naming the file, field or value, and exit code 2;
never a traceback. Standard output carries only the results (tables, JSON, the files
written): what libraries print while meshes load and reports render goes to stderr. A
reader that closes the pipe early (``workbench analyze ... | head``) ends the command
quietly, after the files it was asked to write are written.
"""

from __future__ import annotations

import argparse
import contextlib
import csv
import json
import math
import os
import stat
import sys
from collections.abc import Iterator
from pathlib import Path

EXIT_OK = 0
EXIT_BAD_INPUT = 2
#: A closed standard output (the shell's status of a process ended by SIGPIPE: 128 + 13).
EXIT_CLOSED_PIPE = 141

#: The biggest targets file ``solve --targets`` reads, and the most targets it solves in one
#: run (about 10 minutes at the engine's 1,600 axis targets a second, with progress).
MAX_TARGETS_FILE_BYTES = 256 * 1024 * 1024
MAX_TARGETS = 1_000_000
#: Targets solved (and printed) at a time: output streams and progress moves.
_SOLVE_CHUNK = 2_000


class UsageError(Exception):
    """Bad input from the user: printed as ``workbench: <message>``, exit 2."""


def _parser() -> argparse.ArgumentParser:
    from workbench import __version__

    p = argparse.ArgumentParser(
        prog="workbench",
        description="Ergonomics workbench: natural human arm postures at product controls.",
    )
    p.add_argument("--version", action="version", version=f"workbench {__version__}")
    sub = p.add_subparsers(dest="command", metavar="COMMAND")

    s = sub.add_parser(
        "solve",
        help="natural arm postures for targets in the shoulder frame",
        description=(
            "Solve the natural arm posture (Kondo's algorithm) for targets given in the arm's "
            "shoulder frame: x lateral (to the person's right), y forward, z up, metres. "
            "--axis gives a handle's axis (a cylindrical or hook grip) or a push's direction "
            "(fingertip_push), --perpendicular a knob's or rod's axis (a pinch); the hand then "
            "has the grasp's freedom (either way round, from any side, within the push's "
            "cone...), as in an analysis; --exact fixes the grasp x-axis to --axis, or "
            "perpendicular to --perpendicular, with only the spin free (the paper's literal "
            "reading). Without either the wrist stays in its functional position."
        ),
    )
    s.add_argument("--manikin", default="50M", help="5F, 50M, 95M, ... (default 50M)")
    s.add_argument("--arm", choices=("right", "left"), default="right")
    s.add_argument("--target", nargs=3, type=float, metavar=("X", "Y", "Z"))
    orient = s.add_mutually_exclusive_group()
    orient.add_argument("--axis", nargs=3, type=float, metavar=("AX", "AY", "AZ"),
                        help="a handle's axis, or the push's direction (with --exact: the "
                             "grasp x-axis)")
    orient.add_argument("--perpendicular", nargs=3, type=float, metavar=("AX", "AY", "AZ"),
                        help="a pinched knob's or rod's axis (with --exact: the grasp "
                             "x-axis perpendicular to it)")
    s.add_argument("--exact", action="store_true",
                   help="no grasp freedom: the grasp x-axis exactly as --axis / "
                        "--perpendicular say")
    s.add_argument("--length", type=float, default=0.0, metavar="MM",
                   help="a handle's length: the hand may slide along it (default: no slide)")
    s.add_argument("--targets", type=Path, metavar="FILE.csv",
                   help="many targets: one a line, x,y,z and optionally an axis ax,ay,az")
    s.add_argument("--units", choices=("m", "mm"), default="m",
                   help="units of the target positions (default m)")
    s.add_argument("--grasp", default="cylindrical",
                   help="grasp mode held (default cylindrical)")
    s.add_argument("--grasp-size", type=float, default=15.0, metavar="MM",
                   help="primitive size for the grasp: radius in mm (default 15)")
    s.add_argument("--stages", action="store_true", help="also print every stage's posture")
    s.add_argument("--json", action="store_true", help="print JSON instead of a table")

    v = sub.add_parser(
        "validate",
        help="check layout and session files",
        description=(
            "Check layout and session files: their structure, every field, the references "
            "between items and that the mesh files they name exist. Prints 'FILE: ok (...)' "
            "or every problem, one per line, prefixed by the file. Exit status 0 when every "
            "file is valid, 2 otherwise."
        ),
    )
    v.add_argument("files", nargs="+", type=Path, metavar="FILE")
    v.add_argument("--no-mesh-check", action="store_true",
                   help="do not check that the mesh files exist or are unchanged")
    v.add_argument("--strict", action="store_true",
                   help="count warnings (a mesh changed since it was recorded) as problems")
    a = sub.add_parser(
        "analyze",
        help="evaluate every interaction point of a layout for every manikin",
        description=(
            "Solve the natural posture at every interaction point of a layout (or session) "
            "for every manikin, judge reach, joint limits, RULA comfort and collisions, print "
            "a summary table and write the reports. Exit 0 when the analysis ran, whatever it "
            "found; 2 on bad input."
        ),
    )
    a.add_argument("file", type=Path, metavar="LAYOUT_OR_SESSION")
    a.add_argument("--manikins", metavar="5F,50M,95M",
                   help="presets to evaluate (default: the layout's manikins)")
    a.add_argument("--json", type=Path, metavar="FILE", help="write the results JSON")
    a.add_argument("--csv", type=Path, metavar="FILE", help="write the CSV report")
    a.add_argument("--pdf", type=Path, metavar="FILE", help="write the PDF report")
    a.add_argument("--no-collision", action="store_true",
                   help="skip the collision checks (no product meshes loaded)")
    a.add_argument("--quiet", action="store_true", help="no progress bar")

    g = sub.add_parser(
        "gui",
        help="open the workbench window",
        description=(
            "Open the workbench window, with a layout or session file if given. Window "
            "geometry and recent files are kept in the user's settings, or in --settings-dir "
            "(or $WORKBENCH_SETTINGS_DIR)."
        ),
    )
    g.add_argument("file", type=Path, nargs="?", metavar="LAYOUT_OR_SESSION")
    g.add_argument("--settings-dir", type=Path, metavar="DIR",
                   help="keep the GUI's settings in this folder")
    g.add_argument("--quit-after", type=float, metavar="SECONDS",
                   help="close the window after this many seconds (smoke tests)")
    g.add_argument("--screenshot", type=Path, metavar="PNG",
                   help="with --quit-after: save a picture of the window before closing")
    return p


# -- progress ---------------------------------------------------------------------------------
class _ProgressBar:
    """A one-line progress bar on stderr when it is a terminal (nothing otherwise)."""

    def __init__(self, enabled: bool):
        self.enabled = enabled and sys.stderr.isatty()

    def __call__(self, done: int, total: int, message: str = "") -> None:
        if not self.enabled or total <= 0:
            return
        width = 30
        filled = int(width * done / total)
        line = f"\r[{'#' * filled}{'.' * (width - filled)}] {done}/{total} {message[:40]:<40}"
        sys.stderr.write(line)
        if done >= total:
            sys.stderr.write("\n")
        sys.stderr.flush()


# -- standard output ----------------------------------------------------------------------------
@contextlib.contextmanager
def _library_output_to_stderr() -> Iterator[None]:
    """Send whatever is written to file descriptor 1 inside to stderr (OpenCASCADE, VTK and
    numba print from C, past ``sys.stdout``), so stdout holds only the results."""
    with contextlib.suppress(OSError, ValueError):
        sys.stdout.flush()  # what Python printed before goes where it was meant to
    try:
        saved = os.dup(1)  # C libraries write to descriptor 1, whatever sys.stdout is
    except OSError:  # no standard output at all
        yield
        return
    try:
        os.dup2(2, 1)
        yield
    finally:
        with contextlib.suppress(OSError, ValueError):
            sys.stdout.flush()
        os.dup2(saved, 1)
        os.close(saved)


def _silence_stdout() -> None:
    """After a closed pipe: point stdout at /dev/null, so the flush at exit cannot fail."""
    with contextlib.suppress(OSError, ValueError, AttributeError):
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        os.close(devnull)


def _readable_text_streams() -> None:
    """Text a stream cannot encode (a name under ``LC_ALL=C``) is escaped, not a crash."""
    for stream in (sys.stdout, sys.stderr):
        with contextlib.suppress(AttributeError, ValueError):
            stream.reconfigure(errors="backslashreplace")


# -- analyze ----------------------------------------------------------------------------------
def _manikins_for(layout, names: str | None):
    """The manikins to evaluate: the layout's, or presets placed where the layout's stand."""
    import dataclasses

    from workbench.core.anthropometry import PRESET_NAMES, preset
    from workbench.core.scene import default_manikins

    placed = layout.manikins or default_manikins()
    if not names:
        return placed
    wanted = [n.strip() for n in names.split(",") if n.strip()]
    bad = [n for n in wanted if n.upper() not in {p.upper() for p in PRESET_NAMES}]
    if bad or not wanted:
        raise UsageError(f"--manikins: unknown manikin {bad[0] if bad else names!r}; "
                         f"choose from {', '.join(PRESET_NAMES)}")
    out = []
    for name in wanted:
        match = [m for m in placed if m.anthropometry.name.upper() == name.upper()]
        template = match[0] if match else placed[0]
        out.append(dataclasses.replace(template, id=preset(name).name,
                                       anthropometry=preset(name)))
    return tuple(out)


def _print_summary(result, out) -> None:
    mids = [m.id for m in result.manikins]
    label_w = max([len("point"), *(len(p.label) for p in result.points)]) + 2
    label_w = min(label_w, 40)
    print(f"Layout: {result.layout_name}   ({len(result.points)} points x "
          f"{len(mids)} manikins)", file=out)
    head = f"{'point':<{label_w}}" + "".join(f"{m:>10}" for m in mids)
    print(head, file=out)
    print("-" * len(head), file=out)
    for p in result.points:
        row = f"{p.label[:label_w - 2]:<{label_w}}"
        for m in mids:
            row += f"{result.cell(p.id, m).status.upper():>10}"
        print(row, file=out)
    s = result.summary
    print(f"\n{s['ok']} ok, {s['warning']} warnings, {s['problem']} problems.", file=out)
    problems = [c for c in result.cells if c.status != "ok"]
    if problems:
        print("\nWhy:", file=out)
        labels = {p.id: p.label for p in result.points}
        for c in problems:
            print(f"  {labels[c.point]} / {c.manikin}: {c.status}: {c.reason}", file=out)


def _check_output(path: Path | None, flag: str) -> None:
    """Refuse an output the command could not write, before the long work, not after."""
    if path is None:
        return
    if path.is_dir():
        raise UsageError(f"{flag} {path}: is a folder; give a file name")
    folder = path.parent if str(path.parent) else Path(".")
    if not folder.exists():
        raise UsageError(f"{flag} {path}: the folder {folder} does not exist")
    if not folder.is_dir():
        raise UsageError(f"{flag} {path}: {folder} is not a folder")
    if not os.access(folder, os.W_OK | os.X_OK):
        raise UsageError(f"{flag} {path}: no permission to write in {folder}")


def _written(path: Path, write) -> Path:
    """Run ``write()``; a failure (a full disk, a vanished folder) is a message naming the
    file. Every writer replaces its file atomically, so the previous file stays whole."""
    try:
        write()
    except OSError as exc:
        raise UsageError(f"{path}: cannot be written ({exc.strerror or exc}); the previous "
                         "file, if any, is unchanged") from None
    return path


def _cmd_analyze(args) -> int:
    for path, flag in ((args.json, "--json"), (args.csv, "--csv"), (args.pdf, "--pdf")):
        _check_output(path, flag)
    with _library_output_to_stderr():
        result, written = _analyze_and_write(args)
    _print_summary(result, sys.stdout)
    for path in written:
        print(f"wrote {path}")
    return EXIT_OK


def _analyze_and_write(args):
    """Load, analyse and write the requested files (before anything is printed, so a reader
    that stops early cannot cost them)."""
    from workbench.core.analysis import analyze
    from workbench.io.layout_file import LayoutFileError, Session, load_document
    from workbench.io.meshes import MeshError

    try:
        doc = load_document(args.file, check_meshes=not args.no_collision)
    except LayoutFileError as exc:
        lines = [str(exc)] + [f"  {p}" for p in exc.problems[1:]]
        raise UsageError("\n".join(lines)) from None
    except OSError as exc:
        raise UsageError(f"{args.file}: cannot be read ({exc.strerror or exc})") from None
    layout = doc.layout if isinstance(doc, Session) else doc
    for w in getattr(layout, "warnings", ()):
        print(f"workbench: warning: {w}", file=sys.stderr)
    manikins = _manikins_for(layout, args.manikins)
    bar = _ProgressBar(not args.quiet)
    geometry = meshes = None
    if not args.no_collision or args.pdf:  # each mesh read once, for both
        from workbench.io.geometry import collision_geometry, load_part_meshes

        try:
            meshes = load_part_meshes(layout, progress=bar)
            if not args.no_collision:
                geometry = collision_geometry(meshes)
        except MeshError as exc:
            raise UsageError(str(exc)) from None
    result = analyze(layout, geometry, manikins, progress=bar, layout_file=str(args.file))
    results = result.to_dict()
    written = []
    if args.json:
        from workbench.io.atomic import write_atomic

        text = json.dumps(results, indent=1, allow_nan=False)
        written.append(_written(args.json, lambda: write_atomic(args.json,
                                                                (text + "\n").encode())))
    if args.csv:
        from workbench.io.report_csv import write_results_csv

        written.append(_written(args.csv, lambda: write_results_csv(results, args.csv)))
    if args.pdf:
        written.append(_written(args.pdf, lambda: _write_pdf(results, layout, args.pdf, bar,
                                                             meshes)))
    return result, written


def _write_pdf(results: dict, layout, path: Path, bar, meshes: dict) -> None:
    """The PDF report with an offscreen rendering of every cell (render -> pictures -> io),
    from the meshes the analysis read."""
    import os

    if not os.environ.get("DISPLAY"):  # headless: VTK's EGL window needs no X server
        os.environ.setdefault("VTK_DEFAULT_OPENGL_WINDOW", "vtkEGLRenderWindow")
    from workbench.io.report_pdf import write_report_pdf
    from workbench.render.scene_view import MeshCache
    from workbench.render.snapshot import report_pictures

    images, overview = report_pictures(layout, results, mesh_loader=MeshCache(meshes),
                                       progress=bar)
    write_report_pdf(results, path, images=images, overview_png=overview,
                     progress=lambda f, m="": bar(int(100 * f), 100, m))


# -- solve ------------------------------------------------------------------------------------
def _read_targets_text(path: Path) -> str:
    """The text of a targets file: a regular file (a FIFO nobody writes would block for
    ever) of at most :data:`MAX_TARGETS_FILE_BYTES`, in UTF-8."""
    try:
        info = path.stat()
    except FileNotFoundError:
        raise UsageError(f"{path}: no such file") from None
    except OSError as exc:
        raise UsageError(f"{path}: cannot be read ({exc.strerror or exc})") from None
    if not stat.S_ISREG(info.st_mode):
        raise UsageError(f"{path}: not a regular file (a folder, a pipe or a device); "
                         "give a CSV file")
    if info.st_size > MAX_TARGETS_FILE_BYTES:
        raise UsageError(f"{path}: {info.st_size / 2**20:.0f} MiB; a targets file may have "
                         f"at most {MAX_TARGETS_FILE_BYTES // 2**20} MiB ({MAX_TARGETS:,} "
                         "targets): split it")
    try:
        return path.read_text(encoding="utf-8-sig")
    except (OSError, UnicodeDecodeError) as exc:
        raise UsageError(f"{path}: cannot be read ({exc})") from None


def _read_targets_csv(path: Path, scale: float, perpendicular: bool):
    from workbench.core.posture import Target

    text = _read_targets_text(path)
    targets = []
    header_seen = False
    for lineno, row in enumerate(csv.reader(text.splitlines()), start=1):
        cells = [c.strip() for c in row]
        if not cells or not any(cells) or cells[0].startswith("#"):
            continue
        try:
            values = [float(c) for c in cells if c != ""]
        except ValueError:
            if not targets and not header_seen:  # a header line
                header_seen = True
                continue
            raise UsageError(f"{path}:{lineno}: expected numbers x,y,z[,ax,ay,az], got "
                             f"{','.join(cells)!r}") from None
        if len(values) not in (3, 6):
            raise UsageError(f"{path}:{lineno}: expected 3 numbers (x,y,z) or 6 "
                             f"(x,y,z,ax,ay,az), got {len(values)}")
        bad = [v for v in values if not math.isfinite(v)]
        if bad:
            raise UsageError(f"{path}:{lineno}: values must be finite, got {bad[0]}")
        if len(targets) == MAX_TARGETS:
            raise UsageError(f"{path}:{lineno}: more than {MAX_TARGETS:,} targets; split the "
                             "file")
        pos = [v * scale for v in values[:3]]
        vec = values[3:] or None
        try:
            if vec is None:
                targets.append(Target(pos))
            elif perpendicular:
                targets.append(Target(pos, perpendicular_to=vec))
            else:
                targets.append(Target(pos, axis=vec))
        except ValueError as exc:
            raise UsageError(f"{path}:{lineno}: {exc}") from None
    if not targets:
        raise UsageError(f"{path}: no targets in the file")
    return targets


def _solution_record(index: int, target, sol, stages: bool) -> dict:
    from workbench.core.arm import JOINT_NAMES

    rec = {
        "index": index,
        "target_m": [round(float(v), 6) for v in target.position],
        "constraint": target.kind,
        "converged": bool(sol.converged),
        "q_deg": {n: round(float(v), 3) for n, v in zip(JOINT_NAMES, sol.q, strict=True)},
        "elbow_m": [round(float(v), 6) for v in sol.elbow],
        "wrist_m": [round(float(v), 6) for v in sol.wrist],
        "swivel_deg": round(float(sol.swivel_deg), 3),
        "position_error_mm": round(float(sol.position_error_m) * 1000, 4),
        "orientation_error_deg": round(float(sol.orientation_error_deg), 4),
        "joints_at_limit": list(sol.joints_at_limit),
        "shortfall_mm": round(float(sol.shortfall_m) * 1000, 2),
        "message": sol.message,
        "grasp_choice": dict(sol.grasp_choice),
        "note": sol.note,
    }
    if stages:
        rec["stages"] = [
            {"stage": s.name, "q_deg": [round(float(v), 3) for v in s.q],
             "elbow_m": [round(float(v), 6) for v in s.elbow],
             "wrist_m": [round(float(v), 6) for v in s.wrist],
             "swivel_deg": round(float(s.swivel_deg), 3)}
            for s in sol.stages
        ]
    return rec


_SHORT_JOINT_NAMES = ("flex", "abd", "rot", "elbow", "pron", "wflex", "wdev")


def _print_table_head(arm, out) -> None:
    from workbench.core.arm import JOINT_NAMES

    legend = ", ".join(f"{s}={n}" for s, n in zip(_SHORT_JOINT_NAMES, JOINT_NAMES, strict=True))
    print(f"Manikin {arm.name}, {arm.side} arm (upper arm {arm.upper_arm_m * 1000:.0f} mm, "
          f"forearm {arm.forearm_m * 1000:.0f} mm); targets in the shoulder frame, mm; "
          f"joint angles in degrees ({legend})", file=out)
    head = (f"{'#':>3} {'target x,y,z (mm)':>22} {'kind':>6} "
            + " ".join(f"{s:>6}" for s in _SHORT_JOINT_NAMES) + f" {'swivel':>6}  status")
    print(head, file=out)
    print("-" * len(head), file=out)


def _print_table_rows(targets, batch, first: int, stages: bool, out) -> None:
    """One line a target (numbered from ``first``), with its grasp, note and stages."""
    for i, (t, sol) in enumerate(zip(targets, batch, strict=True), start=first):
        xyz = ",".join(f"{v * 1000:.0f}" for v in t.position)
        status = "ok" if sol.converged else f"NOT REACHED (short {sol.shortfall_m * 1000:.0f} mm)"
        if sol.converged and sol.joints_at_limit:
            status = "ok, at limit: " + ", ".join(sol.joints_at_limit)
        elif not sol.converged and sol.joints_at_limit:
            status += "; at limit: " + ", ".join(sol.joints_at_limit)
        print(f"{i:>3} {xyz:>22} {t.kind[:6]:>6} "
              + " ".join(f"{v:6.1f}" for v in sol.q) + f" {sol.swivel_deg:6.1f}  {status}",
              file=out)
        if sol.grasp_choice:
            g = sol.grasp_choice
            held = ", ".join(f"{k.removesuffix('_deg').removesuffix('_mm').replace('_', ' ')} "
                             f"{v:.0f}" for k, v in g.items()
                             if k != "flipped" and abs(v) >= 0.5)
            print(f"{'':>3} {'':>22} {'':>6} grasp: {held or 'as modelled'}"
                  + (", the other way round" if g.get("flipped") else ""), file=out)
        if sol.note:
            print(f"{'':>3} {'':>22} {'':>6} note: {sol.note}", file=out)
        if stages:
            for s in sol.stages:
                print(f"{'':>3} {'':>22} {'':>6} " + " ".join(f"{v:6.1f}" for v in s.q)
                      + f" {s.swivel_deg:6.1f}  ({s.name})", file=out)


def _with_grasp_freedom(target, mode: str, size_m: float, length_m: float, arm):
    """The target as the analysis gives a grasp: the primitive the axis describes, held with
    the mode's freedom (``grasps.grasp_constraint``); a target the mode takes no freedom
    from (a position, a pinch given --axis) stays as it is."""
    from workbench.core import grasps
    from workbench.core.posture import Target
    from workbench.core.primitives import Cylinder, PushPoint

    if target.kind == "axis" and mode == "fingertip_push":
        prim = PushPoint(target.position, -target.axis)
    elif target.kind == "axis" and mode in ("cylindrical", "hook"):
        prim = Cylinder(target.position, target.axis, size_m,
                        max(length_m, arm.hand_breadth_m))
    elif target.kind == "perpendicular" and mode in ("pad_to_pad", "lateral_pinch"):
        prim = Cylinder(target.position, target.perpendicular_to, size_m,
                        max(length_m, 0.02))
    else:
        return target
    c = grasps.grasp_constraint(prim, mode, hand_breadth_m=arm.hand_breadth_m,
                                hand_length_m=arm.hand_length_m)
    return Target(c.position, rotation=c.rotation, freedom=c.freedom)


def _cmd_solve(args) -> int:
    from workbench.core.anthropometry import PRESET_NAMES
    from workbench.core.arm import Arm
    from workbench.core.posture import Target

    if args.manikin not in PRESET_NAMES:
        raise UsageError(f"--manikin: unknown manikin {args.manikin!r}; "
                         f"choose one of {', '.join(PRESET_NAMES)}")
    if (args.target is None) == (args.targets is None):
        raise UsageError("solve: give either --target X Y Z or --targets FILE.csv")
    if not math.isfinite(args.grasp_size) or args.grasp_size <= 0:
        raise UsageError(f"--grasp-size: must be a positive number of mm, got {args.grasp_size}")
    scale = 0.001 if args.units == "mm" else 1.0
    try:
        arm = Arm.preset(args.manikin, side=args.arm, grasp_mode=args.grasp,
                         grasp_size_m=args.grasp_size / 1000.0)
    except ValueError as exc:
        raise UsageError(f"--grasp: {exc}") from None
    if args.targets is not None:
        if args.axis is not None:
            raise UsageError("--axis: with --targets, give the axis in the file's columns 4-6")
        targets = _read_targets_csv(args.targets, scale, args.perpendicular is not None)
    else:
        values = list(args.target) + list(args.axis or args.perpendicular or [])
        bad = [v for v in values if not math.isfinite(v)]
        if bad:
            raise UsageError(f"--target/--axis: values must be finite numbers, got {bad[0]}")
        try:
            targets = [Target([v * scale for v in args.target], axis=args.axis,
                              perpendicular_to=args.perpendicular)]
        except ValueError as exc:
            flag = str(exc).replace("perpendicular_to:", "perpendicular:")
            raise UsageError("--" + flag.replace("position:", "target:", 1)) from None
    if not args.exact:
        try:
            targets = [_with_grasp_freedom(t, args.grasp, args.grasp_size / 1000.0,
                                           args.length / 1000.0, arm) for t in targets]
        except ValueError as exc:
            raise UsageError(f"--grasp: {exc}") from None
    _solve_and_print(arm, targets, args.stages, args.json, sys.stdout)
    return EXIT_OK


def _solve_and_print(arm, targets, stages: bool, as_json: bool, out) -> None:
    """Solve in chunks and print each as it is done: a long run streams its output and
    shows its progress on stderr (a terminal's), instead of going quiet for minutes."""
    from workbench.core.posture import solve_many

    bar = _ProgressBar(len(targets) > _SOLVE_CHUNK)
    if as_json:
        head = {"manikin": arm.name, "arm": arm.side,
                "frame": "shoulder frame: x lateral, y forward, z up; metres"}
        out.write(json.dumps(head, indent=2)[:-2] + ',\n  "solutions": [')
    else:
        _print_table_head(arm, out)
    n_ok = 0
    for first in range(0, len(targets), _SOLVE_CHUNK):
        chunk = targets[first:first + _SOLVE_CHUNK]
        with _library_output_to_stderr():
            batch = solve_many(arm, chunk)
        n_ok += int(sum(s.converged for s in batch))
        if as_json:
            for i, (t, sol) in enumerate(zip(chunk, batch, strict=True), start=first):
                record = json.dumps(_solution_record(i, t, sol, stages), indent=2)
                out.write(("\n" if i == 0 else ",\n") + "    "
                          + record.replace("\n", "\n    "))
        else:
            _print_table_rows(chunk, batch, first, stages, out)
        out.flush()
        bar(first + len(chunk), len(targets), "targets solved")
    if as_json:
        out.write("\n  ]\n}\n")
    else:
        print(f"{n_ok} of {len(targets)} targets reached within the joint limits.", file=out)


# -- validate ---------------------------------------------------------------------------------
def _cmd_validate(args) -> int:
    from workbench.io.layout_file import Session, check_file

    all_ok = True
    for path in args.files:
        check = check_file(path, check_meshes=not args.no_mesh_check)
        for problem in check.problems:
            print(f"{path}: {problem}")
        for warning in check.warnings:
            print(f"{path}: warning: {warning}")
        ok = check.ok and not (args.strict and check.warnings)
        if ok:
            layout = check.layout
            what = "session: " if isinstance(check.document, Session) else ""
            print(f"{path}: ok ({what}{len(layout.parts)} parts, {len(layout.points)} points, "
                  f"{len(layout.manikins)} manikins)")
        all_ok = all_ok and ok
    return EXIT_OK if all_ok else EXIT_BAD_INPUT


# -- gui --------------------------------------------------------------------------------------
def _cmd_gui(args) -> int:
    from workbench.app import display_problem, run  # Qt and VTK load only for the GUI

    problem = display_problem()
    if problem is not None:
        print(f"workbench gui: {problem}", file=sys.stderr)
        return EXIT_BAD_INPUT
    if args.file is not None and not args.file.exists():
        print(f"workbench gui: {args.file}: no such file", file=sys.stderr)
        return EXIT_BAD_INPUT
    if args.screenshot is not None and args.quit_after is None:
        raise UsageError("--screenshot needs --quit-after")
    return run(args.file, settings_dir=args.settings_dir, quit_after_s=args.quit_after,
               screenshot=args.screenshot)


_COMMANDS = {"solve": _cmd_solve, "validate": _cmd_validate, "analyze": _cmd_analyze,
             "gui": _cmd_gui}


def main(argv: list[str] | None = None) -> int:
    parser = _parser()
    args = parser.parse_args(argv)
    if args.command is None:  # `workbench` alone opens the window, as a desktop app does
        args = parser.parse_args(["gui"])
    _readable_text_streams()
    try:
        code = _COMMANDS[args.command](args)
        sys.stdout.flush()  # a closed pipe shows here, not in the flush at the interpreter's exit
        return code
    except BrokenPipeError:  # the reader stopped (`| head`): nothing left to say
        _silence_stdout()
        return EXIT_CLOSED_PIPE
    except UsageError as exc:
        print(f"workbench: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        print("workbench: interrupted", file=sys.stderr)
        return 130
