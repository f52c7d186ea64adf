"""Video files of a task's motion: MP4 (H.264 through the ffmpeg that imageio-ffmpeg's wheel
carries) or GIF (imageio's Pillow plugin), written atomically.

The frames are ``(height, width, 3) uint8`` pictures (:mod:`workbench.render.motion_frames`);
an MP4's frame sides are made multiples of 16 (the codec's macroblock) by padding the
picture with its own edge colour, never by scaling it.
"""

from __future__ import annotations

import os
import tempfile
from collections.abc import Iterable
from pathlib import Path

import numpy as np

__all__ = ["VIDEO_SUFFIXES", "VideoError", "write_video"]

#: What ``write_video`` writes, by the file's suffix.
VIDEO_SUFFIXES = {".mp4": "MP4 (H.264)", ".gif": "GIF"}
#: Frames a second of an instruction video: a 5 deg step a frame, a 90 deg turn in 2 s.
DEFAULT_FPS = 10


class VideoError(ValueError):
    """A video could not be written; the message names the file and the problem."""


def _padded(frame: np.ndarray, block: int = 16) -> np.ndarray:
    h, w = frame.shape[:2]
    ph, pw = -h % block, -w % block
    if not (ph or pw):
        return frame
    return np.pad(frame, ((0, ph), (0, pw), (0, 0)), mode="edge")


def write_video(path: os.PathLike | str, frames: Iterable[np.ndarray],
                fps: float = DEFAULT_FPS) -> int:
    """Write ``frames`` to ``path`` (``.mp4`` or ``.gif``); returns how many were written.

    The file appears complete or not at all: the frames go to a temporary file beside it,
    renamed over it at the end.

    Raises
    ------
    VideoError
        For an unknown suffix, no frames, frames of different sizes, or a file that cannot
        be written (the message names it).
    """
    import imageio.v2 as imageio

    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in VIDEO_SUFFIXES:
        raise VideoError(f"{path}: a video is written as "
                         f"{' or '.join(VIDEO_SUFFIXES)}, not {suffix or 'no suffix'!r}")
    if not (0.5 <= float(fps) <= 60.0):
        raise VideoError(f"{path}: fps must lie between 0.5 and 60, got {fps!r}")
    folder = path.parent if str(path.parent) else Path(".")
    if not folder.is_dir():
        raise VideoError(f"{path}: the folder {folder} does not exist")
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=suffix, dir=folder)
    os.close(fd)
    count, shape = 0, None
    try:
        if suffix == ".mp4":
            writer = imageio.get_writer(tmp, format="FFMPEG", mode="I", fps=fps,
                                        codec="libx264", pixelformat="yuv420p",
                                        macro_block_size=1, quality=7,
                                        ffmpeg_log_level="error")
        else:
            writer = imageio.get_writer(tmp, format="GIF", mode="I", duration=1000.0 / fps,
                                        loop=0)
        with writer:
            for frame in frames:
                frame = np.asarray(frame, dtype=np.uint8)
                if shape is None:
                    shape = frame.shape
                elif frame.shape != shape:
                    raise VideoError(f"{path}: frame {count} is {frame.shape}, the first "
                                     f"{shape}: a video's frames have one size")
                writer.append_data(_padded(frame) if suffix == ".mp4" else frame)
                count += 1
        if count == 0:
            raise VideoError(f"{path}: no frames to write")
        os.replace(tmp, path)
    except OSError as exc:
        raise VideoError(f"{path}: cannot be written ({exc.strerror or exc})") from None
    except RuntimeError as exc:  # the encoder failed (imageio-ffmpeg reports ffmpeg's exit)
        raise VideoError(f"{path}: the video encoder failed: {exc}") from None
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)
    return count
