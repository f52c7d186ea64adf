"""``workbench video``: an instruction video of one point's task for one manikin, the arm
following the control step by step (the seed paper's purpose), rendered offscreen.
"""

from __future__ import annotations

import os
from pathlib import Path

from workbench.cli._common import (
    EXIT_OK,
    UsageError,
    _check_output,
    _library_output_to_stderr,
    _load_layout,
    _manikins_for,
    _ProgressBar,
)


def add_parser(sub) -> None:
    v = sub.add_parser(
        "video",
        help="an instruction video of one point's task (MP4 or GIF)",
        description=(
            "Follow one interaction point's task (a turn, a push, a pull) for one manikin, "
            "as the analysis does, and write a video of the arm doing it: one frame a step "
            "(5 deg of a turn, 5 mm of a push or pull), a caption naming the task and the "
            "step. Rendered offscreen; needs no display. Exit 0 when written; 2 on bad input."
        ),
    )
    v.add_argument("file", type=Path, metavar="LAYOUT_OR_SESSION")
    v.add_argument("--point", required=True, metavar="ID", help="the point's id")
    v.add_argument("--manikin", default="50M", help="5F, 50M, 95M, ... (default 50M)")
    v.add_argument("-o", "--output", required=True, type=Path, metavar="FILE",
                   help="the video to write: .mp4 or .gif")
    v.add_argument("--size", default="960x720", metavar="WxH",
                   help="frame size in pixels (default 960x720)")
    v.add_argument("--fps", type=float, default=10.0, help="frames a second (default 10)")
    v.add_argument("--no-collision", action="store_true",
                   help="skip the collision checks (the product is still drawn)")
    v.add_argument("--quiet", action="store_true", help="no progress bar")


def _size(text: str) -> tuple[int, int]:
    try:
        w, h = (int(v) for v in text.lower().split("x"))
    except ValueError:
        raise UsageError(f"--size {text!r}: expected WIDTHxHEIGHT in pixels, e.g. 960x720") \
            from None
    if not (64 <= w <= 3840 and 64 <= h <= 2160):
        raise UsageError(f"--size {text!r}: width and height must lie in 64-3840 x 64-2160")
    return w, h


def _cmd_video(args) -> int:
    from workbench.io.video import VIDEO_SUFFIXES

    _check_output(args.output, "-o")
    if args.output.suffix.lower() not in VIDEO_SUFFIXES:
        raise UsageError(f"-o {args.output}: a video is written as "
                         f"{' or '.join(VIDEO_SUFFIXES)}")
    size = _size(args.size)
    with _library_output_to_stderr():
        count = _render_and_write(args, size)
    print(f"wrote {args.output} ({count} frames)")
    return EXIT_OK


def _render_and_write(args, size) -> int:
    from workbench.core.analysis import analyze
    from workbench.io.meshes import MeshError
    from workbench.io.video import VideoError, write_video

    layout = _load_layout(args.file)
    if args.point not in {p.id for p in layout.points}:
        raise UsageError(f"--point {args.point!r}: no such point in {args.file}; the points "
                         f"are {', '.join(p.id for p in layout.points)}")
    manikins = _manikins_for(layout, args.manikin)
    bar = _ProgressBar(not args.quiet)
    from workbench.io.geometry import collision_geometry, load_part_meshes

    try:
        meshes = load_part_meshes(layout, progress=bar)
    except MeshError as exc:
        raise UsageError(str(exc)) from None
    geometry = None if args.no_collision else collision_geometry(meshes)
    result = analyze(layout, geometry, manikins, progress=bar, points=[args.point])
    if not os.environ.get("DISPLAY"):  # headless: VTK's EGL window needs no X server
        os.environ.setdefault("VTK_DEFAULT_OPENGL_WINDOW", "vtkEGLRenderWindow")
    from workbench.render.motion_frames import MotionError, motion_frames
    from workbench.render.scene_view import MeshCache

    frames = motion_frames(layout, result.to_dict(), args.point, manikins[0].id, size,
                           mesh_loader=MeshCache(meshes), progress=bar)
    try:
        return write_video(args.output, frames, fps=args.fps)
    except (MotionError, VideoError) as exc:
        raise UsageError(str(exc)) from None
