"""Tests of workbench.io.report_pdf, reading the report back: its text (pdftotext), its
pages rendered (pdftoppm) and the status colours in their pixels.

poppler-utils is required: without ``pdftotext`` / ``pdftoppm`` these tests fail (they are not
skipped), saying what to install.
"""

from __future__ import annotations

import copy
import re
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest
from PIL import Image
from results_fixture import (
    LAYOUT_NAME,
    LONG_LABEL,
    build_results,
    cell_keys,
    fake_png,
    make_unsolved,
)

from workbench.core.checks import DEFAULT_SETTINGS, rula_action, setting_meaning
from workbench.io import report_pdf
from workbench.io.report_pdf import STATUS_RGB, STATUS_WORDS, write_report_pdf

#: The fixture's report: cover, points table, one page per point (the "both" point, with
#: two hands per manikin, takes three), the method page.
EXPECTED_PAGES = 9
NO_IMAGE = ("knob/5F", "start/95M")


def _tool(name: str) -> str:
    path = shutil.which(name)
    if path is None:
        pytest.fail(f"{name} not found: the PDF report tests read the report back with "
                    "poppler's tools; apt-get install poppler-utils")
    return path


def _text(pdf: Path, first: int | None = None, last: int | None = None) -> str:
    args = [_tool("pdftotext"), "-enc", "UTF-8"]
    if first is not None:
        args += ["-f", str(first), "-l", str(last or first)]
    done = subprocess.run([*args, str(pdf), "-"], capture_output=True, check=True, timeout=600)
    return done.stdout.decode("utf-8")


def _flat(text: str) -> str:
    return re.sub(r"\s+", " ", text)


def _pages(pdf: Path) -> int:
    done = subprocess.run([_tool("pdfinfo"), str(pdf)], capture_output=True, text=True,
                          check=True, timeout=600)
    return int(re.search(r"^Pages:\s+(\d+)", done.stdout, re.M).group(1))


def _render(pdf: Path, out: Path, dpi: int = 50) -> list[Path]:
    subprocess.run([_tool("pdftoppm"), "-r", str(dpi), "-png", str(pdf), str(out / "page")],
                   check=True, timeout=600)
    pngs = list(out.glob("page-*.png"))
    return sorted(pngs, key=lambda p: int(p.stem.rsplit("-", 1)[1]))


@pytest.fixture(scope="module")
def results():
    return build_results()


@pytest.fixture(scope="module")
def images(results):
    return {k: fake_png(i) for i, k in enumerate(cell_keys(results)) if k not in NO_IMAGE}


@pytest.fixture(scope="module")
def report(results, images, tmp_path_factory):
    path = tmp_path_factory.mktemp("report") / "report.pdf"
    calls = []
    pages = write_report_pdf(results, path, images=images,
                             overview_png=fake_png(7, 1200, 500),
                             progress=lambda f, m: calls.append((f, m)))
    return path, pages, calls


def test_text_has_the_layout_points_manikins_and_words(report, results):
    path, _, _ = report
    text = _flat(_text(path))
    assert LAYOUT_NAME in text  # "<" and "&" printed as they are
    for point in results["points"]:
        assert _flat(point["label"]) in text, point["label"]
    assert "Türöffner" in text and _flat(LONG_LABEL) in text
    for manikin in results["manikins"]:
        assert manikin["label"] in text and f"({manikin['id']})" in text
    for word in STATUS_WORDS.values():
        assert word in text
    scores = {h["rula"]["arm_wrist_score"] for c in results["cells"] for h in c["hands"]}
    for score in scores:
        assert f"Arm and wrist {score}: {rula_action(score)}" in text
    for cell in results["cells"]:
        assert _flat(cell["reason"]) in text
        for hand in cell["hands"]:
            for finding in hand["findings"]:
                assert _flat(finding["reason"]) in text
    assert text.count("No rendering") == len(NO_IMAGE)
    assert "the elbow swivels 35 deg" in text  # the resolved posture, how far it moved
    assert "Collision-free posture: none found" in text
    for key in ("near_limit_fraction", "clearance_warning_mm"):  # the thresholds used
        assert key in text
    for source in ("Norkin", "ANSUR II", "McAtamney", "Corlett", "Buchholz", "Kondo",
                   "Soechting"):
        assert source in text


def test_every_setting_of_the_analysis_is_explained(results, tmp_path):
    """The method page gives each threshold the analysis writes its meaning: a setting added
    to core.checks.Settings cannot show up with an empty cell."""
    doc = copy.deepcopy(results)
    doc["settings"] = DEFAULT_SETTINGS.to_dict()
    write_report_pdf(doc, tmp_path / "report.pdf")
    text = _flat(_text(tmp_path / "report.pdf"))
    for name in doc["settings"]:
        meaning = setting_meaning(name)
        assert meaning and _flat(meaning) in text, name


def test_pages_render_and_are_as_expected(report, results, tmp_path):
    path, pages, _ = report
    assert pages == _pages(path) == EXPECTED_PAGES
    pngs = _render(path, tmp_path)
    assert len(pngs) == EXPECTED_PAGES
    for png in pngs:
        with Image.open(png) as im:
            w, h = im.size  # A4 at 50 dpi: 413.4 x 584.6 pixels
            assert abs(w - 413) <= 1 and abs(h - 585) <= 1
            assert np.asarray(im.convert("L")).std() > 1  # not blank
    texts = [_text(path, i) for i in range(1, pages + 1)]
    assert texts[0].lstrip().startswith("Ergonomics report")
    assert texts[1].lstrip().startswith("Points")
    assert texts[-1].lstrip().startswith("Method and sources")
    starts = [i for i, t in enumerate(texts) if re.match(r"\s*\d+\. ", t)]
    assert [re.match(r"\s*(\d+)\.", texts[i]).group(1) for i in starts] == ["1", "2", "3", "4"]
    for i, t in enumerate(texts, start=1):
        assert f"Page {i} of {pages}" in t
        assert "Ergonomics report: Operation panel <rev. B> & guard" in t


def _has_colour(pixels: np.ndarray, rgb, tolerance: int = 8, at_least: int = 100) -> bool:
    near = np.all(np.abs(pixels[..., :3].astype(int) - np.array(rgb)) <= tolerance, axis=-1)
    return int(near.sum()) >= at_least


def test_status_colours_are_in_the_table_page(report, tmp_path):
    path, _, _ = report
    pngs = _render(path, tmp_path)
    assert "Points" in _text(path, 2)
    with Image.open(pngs[1]) as im:
        pixels = np.asarray(im.convert("RGB"))
    for status, rgb in STATUS_RGB.items():
        assert _has_colour(pixels, rgb), status
    with Image.open(pngs[-1]) as im:  # the method page has no status cells
        method = np.asarray(im.convert("RGB"))
    assert not any(_has_colour(method, rgb) for rgb in STATUS_RGB.values())


def test_progress_rises_to_one(report, results):
    _, _, calls = report
    fractions = [f for f, _ in calls]
    assert len(calls) >= len(results["points"]) + 2
    assert fractions == sorted(fractions) and fractions[0] == 0.0 and fractions[-1] == 1.0
    assert all(isinstance(m, str) and m for _, m in calls)
    assert any("point 4 of 4" in m for _, m in calls)


def test_same_input_same_bytes(results, tmp_path):
    a, b = tmp_path / "a.pdf", tmp_path / "b.pdf"
    write_report_pdf(results, a)
    write_report_pdf(results, b)
    assert a.read_bytes() == b.read_bytes()


def test_without_pictures_every_cell_says_so(results, tmp_path):
    path = tmp_path / "bare.pdf"
    write_report_pdf(results, path)
    assert _flat(_text(path)).count("No rendering") == len(results["cells"])


@pytest.mark.parametrize("stub", [True, False])
def test_an_unsolved_cell_is_reported(results, tmp_path, stub):
    doc = make_unsolved(copy.deepcopy(results), 1, "the grasp does not fit the primitive",
                        stub=stub)
    path = tmp_path / "unsolved.pdf"
    write_report_pdf(doc, path)
    text = _flat(_text(path))
    assert "not evaluated: the grasp does not fit the primitive" in text
    assert ("PROBLEM unsolved: not evaluated" in text) is stub


def test_failed_write_leaves_the_old_report(results, tmp_path, monkeypatch):
    path = tmp_path / "report.pdf"
    path.write_bytes(b"%PDF-1.4 the old report")
    drawn = {"n": 0}
    real = report_pdf._JointChart.draw

    def failing(self):
        drawn["n"] += 1
        if drawn["n"] == 4:  # mid-way through laying out the pages
            raise RuntimeError("disk on fire")
        real(self)

    monkeypatch.setattr(report_pdf._JointChart, "draw", failing)
    with pytest.raises(RuntimeError, match="disk on fire"):
        write_report_pdf(results, path)
    assert drawn["n"] == 4
    monkeypatch.undo()

    def cancel(fraction, message):
        if fraction > 0.5:
            raise KeyboardInterrupt("cancelled")

    with pytest.raises(KeyboardInterrupt):
        write_report_pdf(results, path, progress=cancel)
    assert path.read_bytes() == b"%PDF-1.4 the old report"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["report.pdf"]  # no temp file left


@pytest.mark.parametrize(
    ("edit", "named"),
    [
        (lambda r: r.update(format="ergonomics-workbench-layout"), "format"),
        (lambda r: r["manikins"][0].pop("label"), r"manikins\[0\]\.label"),
        (lambda r: r["cells"][2]["hands"][0].pop("rula"), r"hands\[0\]\.rula: missing"),
        (lambda r: r["cells"][2]["hands"][0]["q_deg"].pop("wrist_abduction"),
         "q_deg.wrist_abduction"),
        (lambda r: r.update(created="yesterday"), "created"),
    ],
)
def test_bad_documents_name_the_field(results, tmp_path, edit, named):
    bad = copy.deepcopy(results)
    edit(bad)
    with pytest.raises(ValueError, match=named):
        write_report_pdf(bad, tmp_path / "report.pdf")
    assert not (tmp_path / "report.pdf").exists()


@pytest.mark.parametrize(
    ("images", "named"),
    [
        ({"knob/5F": b"GIF89a..."}, r"images\['knob/5F'\]: not a PNG"),
        ({"knob/5F": fake_png()[:300]}, r"images\['knob/5F'\]: unreadable PNG"),
        ({"knob/5F": "a path.png"}, r"images\['knob/5F'\]: expected PNG bytes"),
        ({"knob/77X": fake_png()}, r"images\['knob/77X'\]: no such cell"),
    ],
)
def test_bad_pictures_name_their_key(results, tmp_path, images, named):
    with pytest.raises(ValueError, match=named):
        write_report_pdf(results, tmp_path / "report.pdf", images=images)


def test_large_pictures_are_downscaled(results, tmp_path):
    path = tmp_path / "big.pdf"
    write_report_pdf(results, path, images={"knob/5F": fake_png(1, 2400, 1800)})
    done = subprocess.run([_tool("pdfimages"), "-list", str(path)], capture_output=True,
                          text=True, check=True, timeout=600)
    widths = [int(line.split()[3]) for line in done.stdout.splitlines()[2:]]
    assert widths and max(widths) <= report_pdf.MAX_IMAGE_PX


@pytest.mark.slow
def test_thirty_points_by_three_manikins_make_a_whole_report(tmp_path):
    """Every one of the 90 cells has its picture in the report, and every point its page.
    (How long it takes is measured by tests/bench/bench_aims.py, not asserted here.)"""
    results = build_results(30)
    images = {k: fake_png(i) for i, k in enumerate(cell_keys(results))}
    pages = write_report_pdf(results, tmp_path / "big.pdf", images=images,
                             overview_png=fake_png(7, 1200, 500))
    assert pages == _pages(tmp_path / "big.pdf")
    listed = subprocess.run([_tool("pdfimages"), "-list", str(tmp_path / "big.pdf")],
                            capture_output=True, text=True, check=True, timeout=600)
    assert len(listed.stdout.splitlines()[2:]) == len(images) + 1  # and the overview
    text = _text(tmp_path / "big.pdf")
    for point in results["points"]:
        assert point["id"] in text or point["label"][:20] in text
