"""`workbench analyze` on the sample layouts: what a designer relies on, read back from files."""

import json
import shutil
from pathlib import Path

import pytest

from workbench.cli import main
from workbench.io.report_csv import read_results_csv

ROOT = Path(__file__).resolve().parents[1]
PANEL = ROOT / "layouts" / "operation_panel.json"


@pytest.fixture(scope="module")
def panel(tmp_path_factory):
    out = tmp_path_factory.mktemp("analyze")
    code = main(["analyze", str(PANEL), "--json", str(out / "r.json"), "--csv",
                 str(out / "r.csv"), "--quiet"])
    assert code == 0
    return json.loads((out / "r.json").read_text()), read_results_csv(out / "r.csv")


def cell(doc, point, manikin):
    return next(c for c in doc["cells"] if c["point"] == point and c["manikin"] == manikin)


def codes(c, severity):
    return {f["code"] for h in c["hands"] for f in h["findings"] if f["severity"] == severity}


def test_the_out_of_reach_controls_are_flagged_for_the_5f_not_the_95m(panel):
    doc, _ = panel
    for point in ("knob_high", "button_reset"):  # placed beyond the small woman's reach
        small, large = cell(doc, point, "5F"), cell(doc, point, "95M")
        assert "reach" in codes(small, "problem")
        assert "reach" not in codes(large, "problem")


def test_an_obstacle_gives_a_collision_and_a_posture_that_clears_it(panel):
    """Where the natural posture would hit the product and a clear one exists, the clear one
    is the hand's posture (its collision finding not a problem) and the natural one is kept
    with what it hits; where none exists the cell says so."""
    doc, _ = panel
    cleared = [h for c in doc["cells"] for h in c["hands"] if h["natural"] is not None]
    assert cleared, "no colliding natural posture had a collision-free alternative"
    for h in cleared:
        assert h["natural"]["clearance"]["parts_hit"]
        assert h["clearance"]["parts_hit"] == [] and h["clearance"]["min_clearance_mm"] >= 0
        collision = next(f for f in h["findings"] if f["code"] == "collision")
        assert collision["severity"] != "problem" and "natural posture" in collision["reason"]
        assert h["resolved"]["found"]
    # The guarded knob: the hood is in the way of the arm as it takes the knob or turns it
    # (named as the layout names it).
    guarded = cell(doc, "knob_guarded", "5F")
    assert guarded["status"] == "problem"
    assert any("Guard hood over the override knob" in f["reason"] for h in guarded["hands"]
               for f in h["findings"]
               if f["code"] in ("collision", "task") and f["severity"] == "problem")


def test_the_low_handle_under_the_ledge_is_a_collision_for_the_tall(panel):
    """The low pull-out handle sits under the writing ledge: the 50M's and the 95M's
    forearms cannot reach it without going through the ledge; the 5F's can."""
    doc, _ = panel
    for manikin in ("50M", "95M"):
        low = cell(doc, "handle_low", manikin)
        hits = [f for h in low["hands"] for f in h["findings"]
                if f["code"] == "collision" and f["severity"] == "problem"]
        assert hits and "Writing ledge" in hits[0]["reason"], manikin
    assert cell(doc, "handle_low", "5F")["status"] != "problem"


def test_csv_agrees_with_the_json(panel):
    doc, rows = panel
    assert len(rows) == sum(len(c["hands"]) for c in doc["cells"])
    by_key = {(r["point"], r["manikin"], r["hand"]): r for r in rows}
    for c in doc["cells"]:
        for h in c["hands"]:
            r = by_key[(c["point"], c["manikin"], h["hand"])]
            assert r["status"] == c["status"]
            for joint, angle in h["q_deg"].items():
                assert r[f"{joint}_deg"] == pytest.approx(angle, abs=0.01)
            assert r["rula_arm_wrist_score"] == h["rula"]["arm_wrist_score"]


def test_summary_table_on_stdout(capsys):
    assert main(["analyze", str(ROOT / "layouts" / "seated_console.json"), "--quiet",
                 "--manikins", "5F,95M"]) == 0
    out = capsys.readouterr().out
    assert "Layout:" in out and "5F" in out and "95M" in out and "50M" not in out.split(
        "\n")[1]


def test_where_the_manikins_are_is_printed_when_it_is_not_ok(capsys):
    """Seated at 450 mm, the 5F's feet hang (her 350 mm popliteal height and 25 mm shoes):
    the summary says so for her, and not for the 95M."""
    assert main(["analyze", str(ROOT / "layouts" / "bottle_cap.json"), "--quiet"]) == 0
    out = capsys.readouterr().out
    section = out.split("Where the manikins are:")[1].split("Why:")[0]
    assert "5F: warning: the feet do not reach the floor (75 mm short" in section
    assert "95M" not in section


@pytest.mark.parametrize(
    ("content", "message"),
    [
        ("{ not json", "not valid JSON"),
        ('{"format": "ergonomics-workbench-layout", "version": 99}', "newer"),
        ('{"format": "something-else", "version": 1}', "format"),
    ],
)
def test_bad_layouts_exit_2_with_their_message(tmp_path, capsys, content, message):
    bad = tmp_path / "bad.json"
    bad.write_text(content)
    assert main(["analyze", str(bad), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert str(bad) in err and message in err and "Traceback" not in err


def test_a_missing_mesh_is_named(tmp_path, capsys):
    shutil.copy(PANEL, tmp_path / "panel.json")  # the meshes are not beside the copy
    assert main(["analyze", str(tmp_path / "panel.json"), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert "operation_panel.glb" in err


def test_unknown_manikin(capsys):
    assert main(["analyze", str(PANEL), "--manikins", "5F,7Z", "--quiet"]) == 2
    assert "7Z" in capsys.readouterr().err


@pytest.mark.slow
def test_pdf_report_of_a_real_analysis(tmp_path, monkeypatch):
    """The bottle-cap task (the paper's Fig. 6): the PDF is written, its text names the task
    and every manikin, and its pages render (pdftoppm) with the posture pictures in them.
    Each mesh file is read once, for the collision checks and the pictures both."""
    import subprocess

    from workbench.io import meshes

    reads = []
    real_load = meshes.load_mesh
    monkeypatch.setattr(meshes, "load_mesh",
                        lambda path, **kw: reads.append(path) or real_load(path, **kw))
    pdf = tmp_path / "cap.pdf"
    assert main(["analyze", str(ROOT / "layouts" / "bottle_cap.json"), "--pdf", str(pdf),
                 "--quiet"]) == 0
    assert reads and len(reads) == len(set(reads))
    text = subprocess.run(["pdftotext", "-layout", str(pdf), "-"], capture_output=True,
                          text=True, check=True).stdout
    doc_layout = json.loads((ROOT / "layouts" / "bottle_cap.json").read_text())
    assert doc_layout["name"] in text
    for manikin in ("5F", "50M", "95M"):
        assert manikin in text
    assert "Right hand" in text and "Left hand" in text  # both hands of the two-handed task
    # The 5F's feet do not reach the floor from the 450 mm seat: said once, on the cover.
    assert "Where the manikins are" in text
    assert "5F: the feet do not reach the floor" in " ".join(text.split())
    subprocess.run(["pdftoppm", "-r", "40", "-png", str(pdf), str(tmp_path / "page")],
                   check=True)
    pages = sorted(tmp_path.glob("page-*.png"))
    assert len(pages) >= 3
    # every cell's whole view and the close-up of its hand (3 manikins x the points), and
    # the overview
    listed = subprocess.run(["pdfimages", "-list", str(pdf)], capture_output=True, text=True,
                            check=True).stdout.splitlines()[2:]
    assert len(listed) == 2 * 3 * len(doc_layout["points"]) + 1
    import matplotlib.image

    cover = matplotlib.image.imread(pages[0])
    assert cover[..., :3].std() > 0.05  # not a blank page: the overview picture is there


def test_a_mesh_moved_in_the_file_away_from_its_points_is_said(tmp_path, capsys):
    """The bottle moved 200 mm along the table in the layout file, its points left where
    they were: the analysis warns, naming the points and the parts they are off."""
    doc = json.loads((ROOT / "layouts" / "bottle_cap.json").read_text())
    for mesh in doc["meshes"]:
        mesh["path"] = str((ROOT / "layouts" / mesh["path"]).resolve())
        if mesh["id"] == "bottle_with_cap":
            mesh["placement"]["position_mm"][0] += 200
    moved = tmp_path / "moved.json"
    moved.write_text(json.dumps(doc))
    assert main(["analyze", str(moved), "--quiet"]) == 0
    err = capsys.readouterr().err
    # 200 mm less the half widths of the cap (16 mm) and the bottle (35 mm): the centres
    # are that far outside the moved parts' boxes.
    assert "lies 184 mm from its part 'Cap'" in err
    assert "lies 165 mm from its part 'Bottle'" in err
    assert main(["analyze", str(ROOT / "layouts" / "bottle_cap.json"), "--quiet"]) == 0
    assert "from its part" not in capsys.readouterr().err
