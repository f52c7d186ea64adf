"""What every ``workbench`` subcommand shares: the exit codes, the one-line usage error, the
progress bar on stderr, keeping library output off stdout, and checking an output file
before the long work.
"""

from __future__ import annotations

import contextlib
import os
import sys
from collections.abc import Iterator
from pathlib import Path

EXIT_OK = 0


EXIT_BAD_INPUT = 2


#: A closed standard output (the shell's status of a process ended by SIGPIPE: 128 + 13).
EXIT_CLOSED_PIPE = 141


class UsageError(Exception):
    """Bad input from the user: printed as ``workbench: <message>``, exit 2."""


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


def _load_layout(path: Path, check_meshes: bool = True):
    """The layout of a layout or session file, its warnings on stderr; a bad file is a
    ``UsageError`` naming it and each problem."""
    from workbench.io.layout_file import LayoutFileError, Session, load_document

    try:
        doc = load_document(path, check_meshes=check_meshes)
    except LayoutFileError as exc:
        lines = [str(exc)] + [f"  {p}" for p in exc.problems[1:]]
        raise UsageError("\n".join(lines)) from None
    except OSError as exc:
        raise UsageError(f"{path}: cannot be read ({exc.strerror or exc})") from None
    layout = doc.layout if isinstance(doc, Session) else doc
    for w in getattr(layout, "warnings", ()):
        print(f"workbench: warning: {w}", file=sys.stderr)
    return layout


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
