"""The command line under hostile conditions: a reader that stops early, outputs that cannot
be written, absurd numbers, a pipe for a file, a terminal that cannot show a name. Each test
is a reproduction from the reliability issue: a message naming the problem and exit 2 (or a
quiet end), never a traceback, and never a lost file."""

from __future__ import annotations

import errno
import io
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from workbench import cli
from workbench.cli import main
from workbench.cli import solve as cli_solve

ROOT = Path(__file__).resolve().parents[1]
PANEL = ROOT / "layouts" / "operation_panel.json"
CONSOLE = ROOT / "layouts" / "seated_console.json"


def run(capsys, *argv):
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


#: A user's environment: stdout block-buffered into a pipe (a developer's PYTHONUNBUFFERED
#: would make every print meet the closed pipe at once and hide the final flush's).
_BUFFERED = {k: v for k, v in os.environ.items() if k != "PYTHONUNBUFFERED"}


def _no_analysis(monkeypatch):
    """Fail the test if the analysis starts: bad outputs must be refused before it."""
    from workbench.core import analysis

    def analyze(*args, **kwargs):
        raise AssertionError("the analysis ran before the outputs were checked")

    monkeypatch.setattr(analysis, "analyze", analyze)


@pytest.mark.parametrize("flag", ["--json", "--csv", "--pdf"])
def test_an_output_in_a_missing_folder_is_refused_before_the_analysis(
        capsys, monkeypatch, tmp_path, flag):
    _no_analysis(monkeypatch)
    target = tmp_path / "no_such_folder" / "report.out"
    code, out, err = run(capsys, "analyze", CONSOLE, "--quiet", flag, target)
    assert code == 2 and out == ""
    assert f"{flag} {target}" in err and "does not exist" in err and "Traceback" not in err


@pytest.mark.parametrize("flag", ["--json", "--csv", "--pdf"])
def test_an_output_onto_a_folder_is_refused_before_the_analysis(
        capsys, monkeypatch, tmp_path, flag):
    _no_analysis(monkeypatch)
    code, _, err = run(capsys, "analyze", CONSOLE, "--quiet", flag, tmp_path)
    assert code == 2 and "is a folder" in err and str(tmp_path) in err


def test_a_full_disk_is_a_message_and_the_previous_report_stays(capsys, monkeypatch, tmp_path):
    from workbench.io import atomic

    report = tmp_path / "report.csv"
    report.write_text("the previous report\n")
    real = atomic.write_atomic

    def full_disk(path, data):
        if Path(path).suffix == ".csv":  # what os.write says on a full file system
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC), str(path))
        real(path, data)

    monkeypatch.setattr("workbench.io.report_csv.write_atomic", full_disk)
    code, _, err = run(capsys, "analyze", CONSOLE, "--quiet", "--no-collision",
                         "--json", tmp_path / "r.json", "--csv", report)
    assert code == 2
    assert str(report) in err and "No space left on device" in err and "unchanged" in err
    assert report.read_text() == "the previous report\n"
    assert json.loads((tmp_path / "r.json").read_text())["cells"], "written before the CSV"


def test_what_libraries_print_goes_to_stderr_not_into_the_table(capfd, monkeypatch):
    """OpenCASCADE prints from C while a STEP loads; stdout must hold only the results."""
    from workbench.core import analysis

    real = analysis.analyze

    def chatty(*args, **kwargs):
        os.write(1, b"Statistics on Transfer (Write)\n")  # as a C library does: fd 1
        return real(*args, **kwargs)

    monkeypatch.setattr(analysis, "analyze", chatty)
    assert main(["analyze", str(CONSOLE), "--quiet", "--no-collision"]) == 0
    out, err = capfd.readouterr()
    assert "Statistics on Transfer" not in out and "Statistics on Transfer" in err
    assert out.startswith("Layout:")


@pytest.mark.slow
def test_a_reader_that_stops_early_ends_it_quietly_after_the_files_are_written(tmp_path):
    """``workbench analyze ... | head``: the files asked for are written, no traceback."""
    json_out, csv_out = tmp_path / "r.json", tmp_path / "r.csv"
    with subprocess.Popen(
            [sys.executable, "-m", "workbench", "analyze", str(PANEL), "--quiet",
             "--no-collision", "--json", str(json_out), "--csv", str(csv_out)],
            stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=_BUFFERED) as child:
        child.stdout.close()  # the reader is gone before the first line
        err = child.stderr.read().decode()
        code = child.wait(timeout=600)
    assert code == cli.EXIT_CLOSED_PIPE, err
    assert "Traceback" not in err and "BrokenPipe" not in err
    assert json.loads(json_out.read_text())["cells"]
    assert csv_out.read_text().count("\n") > 10


@pytest.mark.slow
def test_a_closed_pipe_and_output_that_fits_its_buffer_end_quietly_too():
    """A short table stays in stdout's buffer until the end: the closed pipe shows only
    in the last flush, which must be the command's, not the interpreter's (exit 120)."""
    with subprocess.Popen([sys.executable, "-m", "workbench", "analyze",
                           str(ROOT / "layouts" / "bottle_cap.json"), "--quiet",
                           "--no-collision"], stdout=subprocess.PIPE,
                          stderr=subprocess.PIPE, env=_BUFFERED) as child:
        child.stdout.close()
        err = child.stderr.read().decode()
        code = child.wait(timeout=600)
    assert code == cli.EXIT_CLOSED_PIPE, err
    assert err == ""


def test_a_name_the_terminal_cannot_show_is_escaped_not_a_crash(tmp_path, monkeypatch):
    """Under ``LC_ALL=C`` stdout is ASCII: a label like "Drehknopf für ..." is printed
    escaped (the files keep it exact)."""
    layout = json.loads(CONSOLE.read_text())
    layout["points"][0]["label"] = "Drehknopf für die Lüftung"
    (tmp_path / "console.json").write_text(json.dumps(layout, ensure_ascii=False),
                                           encoding="utf-8")
    raw = io.BytesIO()
    monkeypatch.setattr(sys, "stdout", io.TextIOWrapper(raw, encoding="ascii"))
    assert main(["analyze", str(tmp_path / "console.json"), "--quiet", "--no-collision"]) == 0
    sys.stdout.flush()
    assert "Drehknopf f\\xfcr die L\\xfcftung" in raw.getvalue().decode("ascii")


# -- solve ------------------------------------------------------------------------------------
@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--target", "1e300", "1e300", "1e300"], "--target: 1e+300 m from the shoulder"),
        (["--target", "0", "-1001", "0"], "within 1000 m"),
    ],
)
def test_absurd_targets_are_refused_with_the_limit(capsys, argv, message):
    code, _, err = run(capsys, "solve", *argv)
    assert code == 2 and message in err and "Traceback" not in err


def test_an_axis_of_huge_components_is_a_direction_like_any_other(capsys, tmp_path):
    """``1e308,1e308,0`` overflowed the norm; it is the direction (1, 1, 0)."""
    huge, plain = tmp_path / "huge.csv", tmp_path / "plain.csv"
    huge.write_text("0.1,0.4,-0.3,1e308,1e308,0\n")
    plain.write_text("0.1,0.4,-0.3,1,1,0\n")
    code, out_huge, err = run(capsys, "solve", "--targets", huge, "--json")
    assert code == 0, err
    _, out_plain, _ = run(capsys, "solve", "--targets", plain, "--json")
    assert json.loads(out_huge)["solutions"] == json.loads(out_plain)["solutions"]


def test_a_pipe_given_as_the_targets_file_is_refused_not_waited_on(capsys, tmp_path):
    fifo = tmp_path / "targets.csv"
    os.mkfifo(fifo)  # nobody writes to it: opening it would block for ever
    code, _, err = run(capsys, "solve", "--targets", fifo)
    assert code == 2 and str(fifo) in err and "not a regular file" in err


def test_too_many_targets_are_refused_with_the_limit(capsys, monkeypatch, tmp_path):
    monkeypatch.setattr(cli_solve, "MAX_TARGETS", 3)
    many = tmp_path / "many.csv"
    many.write_text("".join(f"0.1,0.4,{-0.01 * i}\n" for i in range(4)))
    code, _, err = run(capsys, "solve", "--targets", many)
    assert code == 2 and f"{many}:4" in err and "more than 3 targets" in err


def test_a_targets_file_over_the_size_limit_is_refused_before_it_is_read(
        capsys, monkeypatch, tmp_path):
    monkeypatch.setattr(cli_solve, "MAX_TARGETS_FILE_BYTES", 100)
    big = tmp_path / "big.csv"
    big.write_text("0.1,0.4,-0.3\n" * 20)
    code, _, err = run(capsys, "solve", "--targets", big)
    assert code == 2 and str(big) in err and "at most" in err and "split it" in err


@pytest.mark.parametrize("as_json", [True, False])
def test_solving_in_chunks_prints_what_solving_at_once_prints(
        capsys, monkeypatch, tmp_path, as_json):
    """A long targets file streams its output chunk by chunk; the output is the same."""
    targets = tmp_path / "t.csv"
    targets.write_text("".join(f"{0.05 * i},0.4,-0.3,1,0,0\n" for i in range(5)))
    argv = ["solve", "--targets", targets] + (["--json"] if as_json else [])
    _, at_once, _ = run(capsys, *argv)
    monkeypatch.setattr(cli_solve, "_SOLVE_CHUNK", 2)
    code, chunked, _ = run(capsys, *argv)
    assert code == 0
    if as_json:
        assert json.loads(chunked) == json.loads(at_once)
        assert len(json.loads(chunked)["solutions"]) == 5
    else:
        assert chunked == at_once
