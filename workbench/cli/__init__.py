"""The ``workbench`` command: subcommands over the engine, and the GUI (imported lazily).

Bad input is a one-line message on stderr naming the file, field or value, and exit code 2;
never a traceback. Standard output carries only the results (tables, JSON, the files
written): what libraries print while meshes load and reports render goes to stderr. A
reader that closes the pipe early (``workbench analyze ... | head``) ends the command
quietly, after the files it was asked to write are written.

The subcommands: ``solve`` (:mod:`workbench.cli.solve`), ``analyze``
(:mod:`workbench.cli.analyze`), ``video`` (:mod:`workbench.cli.video`), ``validate`` and
``gui`` (here); what they share,
:mod:`workbench.cli._common`.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from workbench.cli._common import (
    EXIT_BAD_INPUT,
    EXIT_CLOSED_PIPE,
    EXIT_OK,
    UsageError,
    _readable_text_streams,
    _silence_stdout,
)
from workbench.cli.analyze import _cmd_analyze
from workbench.cli.solve import _cmd_solve
from workbench.cli.video import _cmd_video
from workbench.cli.video import add_parser as _add_video_parser

__all__ = ["EXIT_BAD_INPUT", "EXIT_CLOSED_PIPE", "EXIT_OK", "UsageError", "main"]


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
    _add_video_parser(sub)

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
             "video": _cmd_video, "gui": _cmd_gui}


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
