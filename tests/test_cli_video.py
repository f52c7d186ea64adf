"""`workbench video`: an instruction video of a task, read back from the file it writes."""

from __future__ import annotations

import itertools
import json
from pathlib import Path

import imageio.v2 as imageio
import numpy as np
import pytest

from workbench.cli import main

ROOT = Path(__file__).resolve().parents[1]
BOTTLE = ROOT / "layouts" / "bottle_cap.json"
PANEL = ROOT / "layouts" / "operation_panel.json"

pytestmark = pytest.mark.slow  # offscreen rendering of every frame


def _frames(path: Path) -> list[np.ndarray]:
    with imageio.get_reader(path) as reader:
        return [np.asarray(f)[..., :3] for f in reader]


@pytest.fixture(scope="module")
def cap_video(tmp_path_factory):
    """The seed paper's bottle-cap task (the cap turned 90 deg) for the 50M, as MP4 and as
    GIF, with the analysis' own results beside them."""
    out = tmp_path_factory.mktemp("video")
    for name in ("cap.mp4", "cap.gif"):
        code = main(["video", str(BOTTLE), "--point", "unscrew_cap", "--manikin", "50M",
                     "-o", str(out / name), "--size", "320x240", "--quiet"])
        assert code == 0
    assert main(["analyze", str(BOTTLE), "--manikins", "50M", "--json", str(out / "r.json"),
                 "--quiet"]) == 0
    return out


def test_the_video_has_a_frame_a_step_of_the_task(cap_video):
    doc = json.loads((cap_video / "r.json").read_text())
    right = next(h for h in doc["cells"][0]["hands"] if h["hand"] == "right")
    steps = len(right["motion"]["progress"])
    assert steps == 90 // 5 + 1  # a frame every 5 deg of the 90 deg turn
    for name in ("cap.mp4", "cap.gif"):
        frames = _frames(cap_video / name)
        assert len(frames) == steps, name
        assert frames[0].shape == (240, 320, 3), name


def test_the_frames_show_the_arm_moving_against_a_still_product(cap_video):
    frames = _frames(cap_video / "cap.gif")  # lossless: differences are the scene's own
    first, last = frames[0].astype(int), frames[-1].astype(int)
    changed = np.any(np.abs(last - first) > 24, axis=-1)
    # The hand turns the cap: a part of the picture changes, most of it (the table, the
    # body, the background: the camera holds still) does not.
    assert 0.005 < changed.mean() < 0.25
    # Consecutive frames change a little each: a motion, not a cut; except where the hand
    # lets go and takes the cap again (a re-grasp is a cut), at the steps the results name.
    doc = json.loads((cap_video / "r.json").read_text())
    motion = next(h for h in doc["cells"][0]["hands"] if h["hand"] == "right")["motion"]
    regrasps = {motion["progress"].index(p) for p in motion["regrasps_at"]}
    steps = [np.any(np.abs(b.astype(int) - a.astype(int)) > 24, axis=-1).mean()
             for i, (a, b) in enumerate(itertools.pairwise(frames), start=1)
             if i not in regrasps]
    assert len(steps) >= len(frames) - 3
    assert all(s < changed.mean() for s in steps)


@pytest.mark.parametrize(("args", "message"), [
    (["--point", "nope"], "--point 'nope': no such point"),
    (["--point", "unscrew_cap", "-o", "x.avi"], "a video is written as .mp4 or .gif"),
    (["--point", "unscrew_cap", "--size", "big"], "--size 'big': expected WIDTHxHEIGHT"),
])  # fmt: skip
def test_bad_input_is_a_message_naming_it(tmp_path, capsys, args, message):
    argv = ["video", str(BOTTLE), "-o", str(tmp_path / "v.mp4"), "--quiet", *args]
    if "-o" in args:
        argv = ["video", str(BOTTLE), "--quiet", *[a if a != "x.avi" else str(tmp_path / a)
                                                   for a in args]]
    assert main(argv) == 2
    assert message in capsys.readouterr().err
    assert not list(tmp_path.iterdir())  # nothing half-written


def test_a_point_without_a_task_has_no_video(tmp_path, capsys):
    layout = json.loads(PANEL.read_text())
    for point in layout["points"]:
        point.pop("task", None)
    for mesh in layout["meshes"]:  # where the copy can find them
        mesh["path"] = str((PANEL.parent / mesh["path"]).resolve())
    path = tmp_path / "still.json"
    path.write_text(json.dumps(layout))
    code = main(["video", str(path), "--point", "button_start", "-o", str(tmp_path / "v.mp4"),
                 "--no-collision", "--quiet"])
    assert code == 2
    assert "has no task" in capsys.readouterr().err
    assert not (tmp_path / "v.mp4").exists()


def test_each_frame_holds_the_whole_person_and_a_close_up_of_the_hand(cap_video):
    """The right half frames the hand on the cap: the moving hand fills more of it than of
    the whole-body half, so more of its pixels change over the turn."""
    frames = _frames(cap_video / "cap.gif")
    first, last = frames[0].astype(int), frames[-1].astype(int)
    changed = np.any(np.abs(last - first) > 24, axis=-1)
    half = changed.shape[1] // 2
    assert changed[:, half:].mean() > 1.5 * changed[:, :half].mean()
