"""``workbench solve``: the natural posture for targets in the shoulder frame, one from the
command line or a CSV of up to a million, printed as a table or streamed JSON.
"""

from __future__ import annotations

import csv
import json
import math
import stat
import sys
from pathlib import Path

from workbench.cli._common import EXIT_OK, UsageError, _library_output_to_stderr, _ProgressBar

#: The biggest targets file ``solve --targets`` reads, and the most targets it solves in one
#: run (about 10 minutes at the engine's 1,600 axis targets a second, with progress).
MAX_TARGETS_FILE_BYTES = 256 * 1024 * 1024


MAX_TARGETS = 1_000_000


#: Targets solved (and printed) at a time: output streams and progress moves.
_SOLVE_CHUNK = 2_000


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
