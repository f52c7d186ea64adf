"""Offscreen frames of a task's motion: the arm following the control step by step, with a
caption naming the task and the step (the seed paper's instruction videos, issue 13).

The frames come from one offscreen window and one scene (:mod:`workbench.render.snapshot`),
only the arm changing between them; the camera is set once, on the first step's posture
widened to hold every step's, so the motion shows against a still product. Written to a
file by :mod:`workbench.io.video`.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator

import numpy as np

# Text needs the FreeType back end registered.
import vtkmodules.vtkRenderingFreeType  # noqa: F401
from vtkmodules.vtkRenderingCore import vtkTextActor

from workbench.core.hand_pose import step_poses
from workbench.core.results import MotionError, motion_captions, step_hands
from workbench.render import cameras
from workbench.render.scene_view import SceneView
from workbench.render.snapshot import POSTURE_MARKER_RADIUS_M, OffscreenRenderer

__all__ = ["MotionError", "motion_frames"]


def _set_camera(camera, pose) -> None:
    position, focal, up = pose
    camera.SetPosition(*position)
    camera.SetFocalPoint(*focal)
    camera.SetViewUp(*up)


def _cell(results: dict, point_id: str, manikin_id: str) -> dict:
    for cell in results.get("cells", []):
        if cell.get("point") == point_id and cell.get("manikin") == manikin_id:
            return cell
    raise MotionError(f"no results for point {point_id!r} and manikin {manikin_id!r}")


#: The close-up's half-width about the moving hand's grasp points (m): the hand and the
#: control, large enough to judge the grasp (a 30 mm knob fills a fifth of it).
CLOSE_UP_HALF_M = 0.09


def _close_up_bounds(steps: list[list[dict]]) -> np.ndarray:
    """The box a close-up frames: every step's moving grasp point and wrist, plus a margin."""
    pts = np.array([h[key] for hands in steps for h in hands if h.get("motion")
                    for key in ("grasp_mm", "wrist_mm")], dtype=float) / 1000.0
    return np.stack([pts.min(axis=0) - CLOSE_UP_HALF_M, pts.max(axis=0) + CLOSE_UP_HALF_M])


def motion_frames(layout, results: dict, point_id: str, manikin_id: str,
                  size=(960, 720), mesh_loader=None,
                  progress: Callable[[int, int, str], None] | None = None,
                  close_up: bool = True) -> Iterator[np.ndarray]:
    """``(height, width, 3) uint8`` pictures of the cell's motion, one a step.

    With ``close_up`` (the default) each picture is two side by side, each half the width:
    the whole person at the product and, from the same direction, the hand on the control
    (the grasp is what a small knob's picture must show).

    Raises
    ------
    MotionError
        If the results have no such cell or it has no motion.
    """
    cell = _cell(results, point_id, manikin_id)
    steps = step_hands(cell)
    poses = step_poses(cell)
    captions = motion_captions(cell, layout.point(point_id).label or point_id)
    width, height = (int(v) for v in size)
    if close_up:
        width //= 2
    with OffscreenRenderer((width, height)) as off:
        view = SceneView(layout, off.renderer, mesh_loader=mesh_loader, subscribe=False,
                         marker_radius_m=POSTURE_MARKER_RADIUS_M)
        caption = vtkTextActor()
        style = caption.GetTextProperty()
        style.SetFontSize(max(10, min(size[1] // 30, size[0] // 45)))
        style.SetColor(0.1, 0.1, 0.1)
        caption.SetDisplayPosition(12, 10)
        off.renderer.AddViewProp(caption)
        try:
            view.set_results(results)
            view.highlight(point_id)
            # The camera framed once on every step's joints: the product stays still.
            view.show_hands(point_id, manikin_id, [h for hs in poses for h in hs],
                            cell.get("status"))
            view.view("posture")
            camera = off.renderer.GetActiveCamera()
            whole = (camera.GetPosition(), camera.GetFocalPoint(), camera.GetViewUp())
            near = None
            if close_up:
                direction = np.subtract(camera.GetPosition(), camera.GetFocalPoint())
                cameras.fit_camera(off.renderer, direction, camera.GetViewUp(),
                                   _close_up_bounds(steps))
                near = (camera.GetPosition(), camera.GetFocalPoint(), camera.GetViewUp())
            for i, (hands, text) in enumerate(zip(poses, captions, strict=True)):
                view.show_hands(point_id, manikin_id, hands, cell.get("status"))
                caption.SetInput(text)
                _set_camera(camera, whole)
                picture = off.image()
                if near is not None:
                    caption.SetInput("the hand on the control")
                    _set_camera(camera, near)
                    picture = np.hstack([picture, off.image()])
                yield picture
                if progress is not None:
                    progress(i + 1, len(steps), f"frame {i + 1} of {len(steps)}")
        finally:
            off.renderer.RemoveViewProp(caption)
            view.close()
