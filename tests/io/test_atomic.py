"""Atomic writes: a private file is never copied world-readable, and what a killed writer
leaves behind is cleaned by the next save (the reliability issue's kill -9 test left 281
temporaries)."""

from __future__ import annotations

import os
import signal
import stat
import subprocess
import sys
import textwrap
import time

import pytest

from workbench.io import atomic
from workbench.io.atomic import write_atomic


def _temporaries(folder):
    return sorted(p.name for p in folder.iterdir() if p.name.endswith(".tmp"))


def test_the_temporary_has_the_private_files_mode_from_the_start(tmp_path, monkeypatch):
    target = tmp_path / "session.json"
    target.write_text("old")
    target.chmod(0o600)
    seen = []
    real_replace = os.replace

    def replace(src, dst):
        seen.append(stat.S_IMODE(os.stat(src).st_mode))
        real_replace(src, dst)

    real_open = os.open

    def open_(path, flags, mode=0o777, *args, **kwargs):
        seen.append(mode)
        return real_open(path, flags, mode, *args, **kwargs)

    monkeypatch.setattr(os, "replace", replace)
    monkeypatch.setattr(os, "open", open_)
    write_atomic(target, b"new")
    assert seen[0] == 0o600, "created 0600, not 0666 and fixed afterwards"
    assert seen[1] == 0o600
    assert target.read_bytes() == b"new" and stat.S_IMODE(target.stat().st_mode) == 0o600


def test_stale_temporaries_of_the_same_file_are_removed_and_nothing_else(tmp_path):
    target = tmp_path / "layout.json"
    old = tmp_path / ".layout.json.0123456789ab.tmp"  # a killed writer's, an hour ago
    fresh = tmp_path / ".layout.json.ba9876543210.tmp"  # a writer still at work
    other = tmp_path / ".other.json.0123456789ab.tmp"  # another file's
    stranger = tmp_path / ".layout.json.notours.tmp"  # not our pattern
    for path in (old, fresh, other, stranger):
        path.write_text("partial")
    an_hour_ago = time.time() - atomic.STALE_TEMPORARY_S - 60
    for path in (old, other, stranger):
        os.utime(path, (an_hour_ago, an_hour_ago))
    write_atomic(target, b"{}")
    assert _temporaries(tmp_path) == sorted([fresh.name, other.name, stranger.name])
    assert target.read_bytes() == b"{}"


_WRITER = textwrap.dedent("""
    import sys
    from workbench.io.atomic import write_atomic
    payload = b"x" * (8 << 20)
    print("ready", flush=True)
    i = 0
    while True:
        i += 1
        write_atomic(sys.argv[1], str(i).encode() + payload)
""")


@pytest.mark.slow
def test_a_writer_killed_mid_save_leaves_the_old_file_whole_and_the_next_save_cleans(
        tmp_path, monkeypatch):
    target = tmp_path / "report.csv"
    target.write_bytes(b"0" + b"x" * (8 << 20))
    for _ in range(3):
        with subprocess.Popen([sys.executable, "-c", _WRITER, str(target)],
                              stdout=subprocess.PIPE) as child:
            assert child.stdout.readline() == b"ready\n"
            time.sleep(0.3)  # somewhere in a write: any moment must do
            child.send_signal(signal.SIGKILL)
            child.wait(timeout=60)
        data = target.read_bytes()
        assert data.lstrip(b"0123456789") == b"x" * (8 << 20), "the old or the new, whole"
    monkeypatch.setattr(atomic, "STALE_TEMPORARY_S", 0.0)  # as if an hour had passed
    write_atomic(target, b"saved")
    assert _temporaries(tmp_path) == []
    assert target.read_bytes() == b"saved"
