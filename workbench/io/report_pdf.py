"""The results document (``docs/results-format.md``) as a PDF report, with reportlab.

Structure of the report (A4 portrait, Helvetica, every page footed with the layout's name
and "Page n of N"):

1. **Cover**: the layout's name, its file, when it was analysed and by which workbench
   version, the manikins with their key dimensions (stature, upper arm, forearm, hand), the
   overview picture if one is given, and the summary: the counts of ok / warning / problem
   cells and a matrix of coloured status cells, a row per manikin and a column per point
   (numbered as in the table that follows), each with a letter (OK / W / P) for people who
   cannot tell the colours apart.
2. **Points**: a table of every point (number, label, grasp, hand) with, per manikin, the
   status in a coloured cell (green / amber / red, :data:`STATUS_RGB`) with its word and the
   cell's reason.
3. **One section per point**, each starting a page: the point's grasp and position, then
   per manikin the status and reason, the picture of the arm at the control (the
   ``images`` entry ``"<point id>/<manikin id>"``; a small "No rendering" note where there
   is none) and, for each hand used, a chart of the seven joint angles against their
   limits (a grey bar per joint's range, pale amber ends within the near-limit fraction,
   the angle as a marker: green inside, amber near a limit, red at it; a hollow diamond
   for the collision-free posture), whether the posture converged, the RULA scores with the
   action level's words (coloured by the document's ``rula_warning_score`` /
   ``rula_problem_score``), the clearance, the collision-free posture and how far it moved,
   and every finding's reason. A manikin's block is kept on one page (three to a page when
   the findings are short); a cell the analysis could not evaluate shows its picture and
   why.
4. **Method and sources**: the seed paper's algorithm (Kondo, "Inverse Kinematics of a
   Human Arm") and what the workbench made exact (``docs/posture-engine.md``), and the
   source of every figure (``docs/sources.md``): joint ranges, anthropometry, RULA, grasp
   offsets, and the analysis thresholds of the document's ``settings``.

The joint charts are drawn straight onto reportlab's canvas (vector, no raster): measured
on the 30 points x 3 manikins of the tests (90 pictures of 640 x 480), the whole report takes
about 3 s on a 2-core machine, most of it reportlab laying out paragraphs. The same chart as
a matplotlib figure rendered to PNG at 150 dpi, even reusing one Figure, cost 140-180 ms a
chart and 33 s for that report, so it was dropped. Pictures larger than
:data:`MAX_IMAGE_PX` are reduced by a whole factor before embedding; a full-HD frame costs
about 50 ms to decode, so render them near 640 x 480 (as ``workbench analyze`` does).

All text from the document is escaped for reportlab's paragraph markup, so labels with
``<`` or ``&`` print as they are. Text is set in the standard Type 1 fonts; reportlab
substitutes Symbol / ZapfDingbats glyphs where it can, and characters outside those
(CJK, for instance) print as boxes. The file is written atomically. No Qt and no VTK here:
the pictures arrive as PNG bytes, rendered offscreen by ``workbench.render.snapshot``.
"""

from __future__ import annotations

import io
import math
import os
from collections.abc import Callable, Mapping
from datetime import datetime
from xml.sax.saxutils import escape

from reportlab import rl_config
from reportlab.lib import colors
from reportlab.lib.enums import TA_CENTER
from reportlab.lib.pagesizes import A4
from reportlab.lib.styles import ParagraphStyle
from reportlab.lib.units import mm
from reportlab.lib.utils import ImageReader
from reportlab.pdfbase.pdfmetrics import stringWidth
from reportlab.pdfgen import canvas as rl_canvas
from reportlab.platypus import (
    BaseDocTemplate,
    Flowable,
    Frame,
    KeepTogether,
    PageBreak,
    PageTemplate,
    Paragraph,
    Spacer,
    Table,
    TableStyle,
)

from workbench.core.arm import JOINT_NAMES
from workbench.core.checks import SEVERITIES, rula_action, setting_meaning
from workbench.core.transforms import is_number
from workbench.io.atomic import write_atomic
from workbench.io.results_file import check_results

__all__ = ["MAX_IMAGE_PX", "STATUS_RGB", "STATUS_WORDS", "write_report_pdf"]

#: Background colours of the status cells (0-255 RGB): green, amber, red, light enough for
#: black text on them.
STATUS_RGB: dict[str, tuple[int, int, int]] = {
    "ok": (134, 201, 122),
    "warning": (245, 190, 65),
    "problem": (229, 107, 93),
}
#: The words that say the status without colour.
STATUS_WORDS = {"ok": "OK", "warning": "WARNING", "problem": "PROBLEM"}
_STATUS_LETTERS = {"ok": "OK", "warning": "W", "problem": "P"}
#: Darker tones of the same hues for words on white.
_STATUS_INK = {"ok": "#1e6b22", "warning": "#8a5a00", "problem": "#b3261e"}
#: Pictures of a cell wider or taller than this (pixels) are reduced before embedding: they
#: print at most 56 mm wide, about 300 dpi at this size. The overview, up to the page's width
#: (174 mm), is kept up to twice this.
MAX_IMAGE_PX = 700
_MAX_OVERVIEW_PX = 2 * MAX_IMAGE_PX

_PAGE_W, _PAGE_H = A4
_MARGIN = 18 * mm
_BODY_W = _PAGE_W - 2 * _MARGIN
_PICTURE_W = 56 * mm
_CHART_W = _BODY_W - _PICTURE_W - 4 * mm
_CHART_H = 41 * mm
_PICTURE_H = 38 * mm
_FINDINGS_IN_COLUMN = 7  # more findings than this go below, full width, free to split
_NEAR_LIMIT_DEFAULT = 0.10
#: RULA bands when the document's settings do not give them (docs/results-format.md: 3-4 a
#: warning, 5 and more a problem).
_RULA_WARNING_DEFAULT, _RULA_PROBLEM_DEFAULT = 3, 5
_AT_LIMIT_DEG = 0.5  # an angle this close to a bound is "at" it (the engine holds bounds)
_JPEG_SIGNATURE = b"\xff\xd8\xff"
_PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


def _rgb(status: str) -> colors.Color:
    r, g, b = STATUS_RGB[status]
    return colors.Color(r / 255, g / 255, b / 255)


def _esc(text) -> str:
    """Document text, safe inside reportlab's paragraph markup."""
    return escape("" if text is None else str(text))


def _sentence(text) -> str:
    """Document text as an escaped sentence: a capital first letter and a full stop."""
    text = str(text or "").strip()
    if not text:
        return ""
    text = text[0].upper() + text[1:]
    return _esc(text if text[-1] in ".!?" else text + ".")


def _num(value, digits: int = 0, unit: str = "") -> str:
    """``value`` rounded for reading, "-" for none; never "-0"."""
    if value is None:
        return "-"
    return f"{round(float(value), digits) + 0.0:.{digits}f}{unit}"


# ---------------------------------------------------------------------------------------------
# Styles

_BASE = ParagraphStyle("base", fontName="Helvetica", fontSize=8.5, leading=10.5)
_STYLES = {
    "body": _BASE,
    "para": ParagraphStyle("para", parent=_BASE, spaceAfter=3.5),
    "tiny": ParagraphStyle("tiny", parent=_BASE, fontSize=5.8, leading=7,
                           textColor=colors.Color(0.4, 0.4, 0.4)),
    "small": ParagraphStyle("small", parent=_BASE, fontSize=7, leading=8.5),
    "grey": ParagraphStyle("grey", parent=_BASE, fontSize=7, leading=8.5,
                           textColor=colors.Color(0.35, 0.35, 0.35)),
    "cell": ParagraphStyle("cell", parent=_BASE, fontSize=7.5, leading=9),
    "cellc": ParagraphStyle("cellc", parent=_BASE, fontSize=7.5, leading=9, alignment=TA_CENTER),
    "head": ParagraphStyle("head", parent=_BASE, fontName="Helvetica-Bold", fontSize=7.5,
                           leading=9),
    "kicker": ParagraphStyle("kicker", parent=_BASE, fontSize=11, leading=14,
                             textColor=colors.Color(0.35, 0.35, 0.35)),
    "title": ParagraphStyle("title", parent=_BASE, fontName="Helvetica-Bold", fontSize=22,
                            leading=26, spaceAfter=6),
    "h1": ParagraphStyle("h1", parent=_BASE, fontName="Helvetica-Bold", fontSize=14,
                         leading=17, spaceBefore=2, spaceAfter=5),
    "h2": ParagraphStyle("h2", parent=_BASE, fontName="Helvetica-Bold", fontSize=10.5,
                         leading=13, spaceBefore=8, spaceAfter=3),
    "finding": ParagraphStyle("finding", parent=_BASE, fontSize=7.5, leading=9, leftIndent=8,
                              firstLineIndent=-8),
}
_GRID = colors.Color(0.75, 0.75, 0.75)
_HEAD_BG = colors.Color(0.9, 0.9, 0.9)


def _p(text: str, style: str = "body") -> Paragraph:
    """A paragraph of markup (callers escape document text with :func:`_esc`)."""
    return Paragraph(text, _STYLES[style])


# ---------------------------------------------------------------------------------------------
# Page furniture: footer with the layout's name and "Page n of N"


def _canvas_maker(footer: str):
    """A canvas class that defers pages so that each can say "Page n of N"."""

    class NumberedCanvas(rl_canvas.Canvas):
        def __init__(self, *args, **kwargs):
            super().__init__(*args, **kwargs)
            self._pages: list[dict] = []

        def showPage(self):
            self._pages.append(dict(self.__dict__))
            self._startPage()

        def save(self):
            total = len(self._pages)
            for state in self._pages:
                self.__dict__.update(state)
                self._footer(total)
                super().showPage()
            super().save()

        def _footer(self, total: int) -> None:
            self.saveState()
            self.setStrokeColor(_GRID)
            self.setLineWidth(0.4)
            y = _MARGIN - 6 * mm
            self.line(_MARGIN, y + 3.5 * mm, _PAGE_W - _MARGIN, y + 3.5 * mm)
            self.setFont("Helvetica", 7.5)
            self.setFillColor(colors.Color(0.3, 0.3, 0.3))
            number = f"Page {self._pageNumber} of {total}"
            self.drawRightString(_PAGE_W - _MARGIN, y, number)
            room = _BODY_W - stringWidth(number, "Helvetica", 7.5) - 10 * mm
            self.drawString(_MARGIN, y, _fit(footer, "Helvetica", 7.5, room))
            self.restoreState()

    return NumberedCanvas


def _fit(text: str, font: str, size: float, width: float) -> str:
    """``text`` cut with an ellipsis to fit ``width`` points."""
    if stringWidth(text, font, size) <= width:
        return text
    lo, hi = 0, len(text)
    while lo < hi:
        mid = (lo + hi + 1) // 2
        if stringWidth(text[:mid] + "...", font, size) <= width:
            lo = mid
        else:
            hi = mid - 1
    return text[:lo].rstrip() + "..."


# ---------------------------------------------------------------------------------------------
# The joint chart

_JOINT_SHORT = {
    "shoulder_flexion": "Shoulder flexion",
    "shoulder_abduction": "Shoulder abduction",
    "humeral_rotation": "Humeral rotation",
    "elbow_flexion": "Elbow flexion",
    "forearm_pronation": "Forearm pronation",
    "wrist_flexion": "Wrist flexion",
    "wrist_abduction": "Wrist radial deviation",
}
_MARKER_RGB = {"ok": (52, 150, 60), "warning": (236, 160, 0), "problem": (210, 40, 30)}
_RESOLVED_INK = colors.Color(0.12, 0.3, 0.65)


def _chart_legend(near_fraction: float, resolved: bool) -> str:
    text = (f"Degrees. Grey: the range, pale within {near_fraction:.0%} of a limit. Square: "
            "the posture (green inside, amber near a limit, red at it).")
    return text + (" Diamond: the most natural posture, which would collide (the square is "
                   "the collision-free one reported)." if resolved else "")


def _joint_status(angle: float, lo: float, hi: float, near_fraction: float) -> str:
    """Where an angle is in its range: at (or past) a limit, near one, or inside."""
    margin = min(angle - lo, hi - angle)
    if margin <= _AT_LIMIT_DEG:
        return "problem"
    if margin < near_fraction * (hi - lo):
        return "warning"
    return "ok"


class _JointChart(Flowable):
    """The seven joint angles of a hand against their limits (degrees), drawn with canvas
    calls: a grey bar per joint's range with pale amber ends within ``near_fraction`` of a
    limit, the angle as a square (green inside, amber near a limit, red at it), and where
    the reported posture is a collision-free one, the colliding natural one as a hollow
    diamond."""

    _LABEL_W = 30 * mm
    _VALUE_W = 19 * mm
    _TOP, _BOTTOM = 3.0, 11.0

    def __init__(self, hand: Mapping, near_fraction: float, width: float = _CHART_W,
                 height: float = _CHART_H):
        super().__init__()
        self.width, self.height = width, height
        self.near_fraction = near_fraction
        self.q = {j: float(hand["q_deg"][j]) for j in JOINT_NAMES}
        self.limits = {j: tuple(map(float, hand["limits_deg"][j])) for j in JOINT_NAMES}
        # Where the hand's posture is a collision-free one, the natural posture it replaces
        # (results version 1 before the "natural" key: the resolved one, as then drawn).
        natural = hand.get("natural") or {}
        resolved = hand.get("resolved") or {}
        other = natural or (resolved if resolved.get("found") else {})
        self.q_res = ({j: float(other["q_deg"][j]) for j in JOINT_NAMES}
                      if other.get("q_deg") else None)
        values = [v for j in JOINT_NAMES for v in (*self.limits[j], self.q[j])]
        values += list(self.q_res.values()) if self.q_res else []
        self.axis_lo = 30.0 * math.floor(min(values) / 30.0)
        self.axis_hi = 30.0 * math.ceil(max(values) / 30.0)

    def wrap(self, avail_width, avail_height):
        return self.width, self.height

    def _x(self, deg: float) -> float:
        x0, x1 = self._LABEL_W, self.width - self._VALUE_W
        return x0 + (deg - self.axis_lo) / (self.axis_hi - self.axis_lo) * (x1 - x0)

    def draw(self) -> None:
        c = self.canv
        top, bottom = self._TOP, self._BOTTOM
        x0, x1 = self._LABEL_W, self.width - self._VALUE_W
        row_h = (self.height - top - bottom) / len(JOINT_NAMES)
        grey = colors.Color(0.4, 0.4, 0.4)
        c.saveState()
        c.setLineWidth(0.4)
        c.setFont("Helvetica", 6)
        tick = self.axis_lo
        while tick <= self.axis_hi + 1e-9:
            x = self._x(tick)
            c.setStrokeColor(colors.Color(0.2, 0.2, 0.2) if tick == 0
                             else colors.Color(0.86, 0.86, 0.86))
            c.line(x, bottom, x, self.height - top)
            c.setFillColor(grey)
            c.drawCentredString(x, bottom - 8, _num(tick))
            tick += 30.0
        bar_h = 0.46 * row_h
        for i, joint in enumerate(JOINT_NAMES):
            yc = self.height - top - (i + 0.5) * row_h
            lo, hi = self.limits[joint]
            q = self.q[joint]
            c.setFillColor(colors.Color(0.8, 0.8, 0.8))
            c.rect(self._x(lo), yc - bar_h / 2, self._x(hi) - self._x(lo), bar_h, stroke=0,
                   fill=1)
            near = self.near_fraction * (hi - lo)
            c.setFillColor(colors.Color(0.98, 0.86, 0.6))
            for a, b in ((lo, lo + near), (hi - near, hi)):
                c.rect(self._x(a), yc - bar_h / 2, self._x(b) - self._x(a), bar_h, stroke=0,
                       fill=1)
            c.setFillColor(colors.black)
            c.setFont("Helvetica", 6.5)
            c.drawRightString(x0 - 3, yc + 0.3, _JOINT_SHORT[joint])
            c.setFillColor(grey)
            c.setFont("Helvetica", 5.5)
            c.drawRightString(x0 - 3, yc - 5.6, f"{_num(lo)} to {_num(hi)}")
            if self.q_res:
                xr, s = self._x(self.q_res[joint]), 3.6
                path = c.beginPath()
                path.moveTo(xr - s, yc)
                path.lineTo(xr, yc + s)
                path.lineTo(xr + s, yc)
                path.lineTo(xr, yc - s)
                path.close()
                c.setStrokeColor(_RESOLVED_INK)
                c.setLineWidth(0.9)
                c.drawPath(path, stroke=1, fill=0)
            status = _joint_status(q, lo, hi, self.near_fraction)
            r, g, b = _MARKER_RGB[status]
            c.setFillColor(colors.Color(r / 255, g / 255, b / 255))
            c.setStrokeColor(colors.black)
            c.setLineWidth(0.5)
            s = 2.9
            c.rect(self._x(q) - s, yc - s, 2 * s, 2 * s, stroke=1, fill=1)
            c.setFillColor(colors.HexColor(_STATUS_INK[status]))
            c.setFont("Helvetica-Bold", 6.5)
            c.drawString(x1 + 4, yc + 0.3, _num(q))
            word = {"ok": "", "warning": "near limit", "problem": "AT LIMIT"}[status]
            if word:
                c.setFont("Helvetica", 5.5)
                c.drawString(x1 + 4, yc - 5.6, word)
        c.restoreState()


# ---------------------------------------------------------------------------------------------
# Pictures


class _Picture(Flowable):
    """A raster image drawn at a fixed size (reportlab decodes and compresses it once)."""

    def __init__(self, source: ImageReader, width: float, height: float):
        super().__init__()
        self.source, self.width, self.height = source, width, height

    def wrap(self, avail_width, avail_height):
        return self.width, self.height

    def draw(self) -> None:
        self.canv.drawImage(self.source, 0, 0, self.width, self.height, mask="auto")


def _picture(data: bytes, key: str, max_w: float, max_h: float,
             max_px: int = MAX_IMAGE_PX) -> _Picture:
    """A PNG or JPEG at most ``max_w`` x ``max_h`` points, aspect kept, reduced by a whole
    factor to at most ``max_px`` first if larger. A JPEG is embedded as it is (reportlab
    passes its DCT data through), which is several times faster than recompressing a PNG."""
    if not isinstance(data, bytes | bytearray | memoryview):
        raise ValueError(f"images[{key!r}]: expected PNG bytes, got {type(data).__name__}")
    data = bytes(data)
    if data.startswith(_JPEG_SIGNATURE):
        try:
            source = ImageReader(io.BytesIO(data))
            w_px, h_px = source.getSize()
        except (OSError, ValueError, SyntaxError) as exc:
            raise ValueError(f"images[{key!r}]: unreadable JPEG ({exc})") from None
        scale = min(max_w / w_px, max_h / h_px)
        return _Picture(source, w_px * scale, h_px * scale)
    if not data.startswith(_PNG_SIGNATURE):
        raise ValueError(f"images[{key!r}]: not a PNG (no PNG signature)")
    try:
        from PIL import Image as PILImage  # reportlab's own dependency for raster images

        with PILImage.open(io.BytesIO(data)) as pil:
            pil.verify()  # chunk CRCs, without decompressing
        pil = PILImage.open(io.BytesIO(data))
        w_px, h_px = pil.size
        if max(w_px, h_px) > max_px:
            if pil.mode not in ("RGB", "RGBA", "L"):
                pil = pil.convert("RGBA" if "A" in pil.getbands() else "RGB")
            # A box reduction by a whole factor: averaging, and several times faster than a
            # Lanczos resize of a full-HD frame (the decode then dominates).
            pil = pil.reduce(math.ceil(max(w_px, h_px) / max_px))
            source = ImageReader(pil)
        else:
            source = ImageReader(io.BytesIO(data))
    except (OSError, ValueError, SyntaxError) as exc:  # PIL raises SyntaxError for bad chunks
        raise ValueError(f"images[{key!r}]: unreadable PNG ({exc})") from None
    if not (w_px and h_px):
        raise ValueError(f"images[{key!r}]: an empty image")
    scale = min(max_w / w_px, max_h / h_px)
    return _Picture(source, w_px * scale, h_px * scale)


def _no_picture(width: float, height: float) -> Table:
    t = Table([[_p("No rendering", "grey")]], colWidths=[width], rowHeights=[height])
    t.setStyle(TableStyle([("BOX", (0, 0), (-1, -1), 0.4, _GRID),
                           ("ALIGN", (0, 0), (-1, -1), "CENTER"),
                           ("VALIGN", (0, 0), (-1, -1), "MIDDLE")]))
    return t


# ---------------------------------------------------------------------------------------------
# Building blocks


def _setting_int(settings: Mapping, key: str, default: int) -> int:
    value = settings.get(key)
    return value if isinstance(value, int) and not isinstance(value, bool) else default


def _manikin_name(m: Mapping) -> str:
    """The manikin as people read it: its label, and its id where that differs."""
    label, mid = _esc(m["label"]), _esc(m["id"])
    return label if m["label"] == m["id"] else f"{label} ({mid})"


class _Index:
    """The document's points, manikins and cells, indexed (after check_results)."""

    def __init__(self, results: Mapping):
        self.results = results
        self.points = list(results["points"])
        self.manikins = list(results["manikins"])
        self.cells = {(c["point"], c["manikin"]): c for c in results["cells"]}
        settings = results.get("settings") or {}
        near = settings.get("near_limit_fraction")
        self.near_fraction = float(near) if is_number(near) and 0 <= near < 0.5 \
            else _NEAR_LIMIT_DEFAULT
        self.rula_warning = _setting_int(settings, "rula_warning_score", _RULA_WARNING_DEFAULT)
        self.rula_problem = _setting_int(settings, "rula_problem_score", _RULA_PROBLEM_DEFAULT)
        self.counts = dict.fromkeys(SEVERITIES, 0)
        for cell in results["cells"]:
            self.counts[cell["status"]] += 1


def _status_chip(status: str, text: str | None = None, width: float = 20 * mm) -> Table:
    t = Table([[_p(f"<b>{text or STATUS_WORDS[status]}</b>", "cellc")]], colWidths=[width])
    t.setStyle(TableStyle([("BACKGROUND", (0, 0), (-1, -1), _rgb(status)),
                           ("TOPPADDING", (0, 0), (-1, -1), 1.5),
                           ("BOTTOMPADDING", (0, 0), (-1, -1), 2.5)]))
    return t


def _legend(ix: _Index) -> Table:
    cells, widths = [], []
    for status in SEVERITIES:
        letter, word = _STATUS_LETTERS[status], STATUS_WORDS[status]
        cells += [_status_chip(status, word if letter == word else f"{letter} = {word}",
                               24 * mm), ""]
        widths += [24 * mm, 3 * mm]
    w, p = ix.rula_warning, ix.rula_problem
    band = f"{w}-{p - 1}" if p - 1 > w else f"{w}"
    meaning = ("OK: nothing to act on; WARNING: near a joint limit, the edge of reach or a "
               f"part, or RULA {band}; PROBLEM: out of reach, at a joint limit, a collision, "
               f"RULA {p}+ or not evaluated")
    t = Table([[*cells, _p(_esc(meaning), "grey")]],
              colWidths=[*widths, _BODY_W - sum(widths)])
    t.setStyle(TableStyle([("VALIGN", (0, 0), (-1, -1), "MIDDLE"),
                           ("LEFTPADDING", (0, 0), (-1, -1), 0),
                           ("RIGHTPADDING", (0, 0), (-1, -1), 0)]))
    return t


def _date(created: str) -> str:
    try:
        when = datetime.fromisoformat(created.replace("Z", "+00:00"))
    except ValueError:
        raise ValueError(f"results: created: not an ISO 8601 date and time, got {created!r}") \
            from None
    zone = when.strftime("%Z") or "local time"
    return f"{when.day} {when:%B %Y, %H:%M} {zone}"


def _cover(ix: _Index, overview_png: bytes | None) -> list[Flowable]:
    r = ix.results
    story: list[Flowable] = [
        _p("Ergonomics report", "kicker"),
        _p(_esc(r["layout"]), "title"),
    ]
    meta = [
        ("Layout file", r.get("layout_file") or "(not saved to a file)"),
        ("Analysed", _date(r["created"])),
        ("Workbench version", r["workbench_version"]),
        ("Points x manikins", f"{len(ix.points)} x {len(ix.manikins)} = {len(r['cells'])} "
                              "cells"),
    ]
    t = Table([[_p(f"<b>{_esc(k)}</b>", "cell"), _p(_esc(v), "cell")] for k, v in meta],
              colWidths=[35 * mm, _BODY_W - 35 * mm])
    t.setStyle(TableStyle([("LEFTPADDING", (0, 0), (-1, -1), 0),
                           ("TOPPADDING", (0, 0), (-1, -1), 1),
                           ("BOTTOMPADDING", (0, 0), (-1, -1), 1)]))
    story += [t, _p("Manikins", "h2")]

    head = ["ID", "Manikin", "Posture", "Stature", "Upper arm", "Forearm", "Hand length"]
    rows = [[_p(h, "head") for h in head]]
    for m in ix.manikins:
        label = m["label"] + (f", {m['sex']}" if isinstance(m.get("sex"), str)
                              and m["sex"] not in m["label"].lower() else "")
        rows.append([_p(f"<b>{_esc(m['id'])}</b>", "cell"), _p(_esc(label), "cell"),
                     _p(_esc(m.get("posture") or "-"), "cell"),
                     *(_p(_num(m.get(k), 0 if k == "stature_mm" else 1, " mm"), "cell")
                       for k in ("stature_mm", "upper_arm_mm", "forearm_mm",
                                 "hand_length_mm"))])
    t = Table(rows, colWidths=[14 * mm, 52 * mm, 20 * mm] + [22 * mm] * 4, repeatRows=1)
    t.setStyle(TableStyle([("BACKGROUND", (0, 0), (-1, 0), _HEAD_BG),
                           ("GRID", (0, 0), (-1, -1), 0.4, _GRID),
                           ("VALIGN", (0, 0), (-1, -1), "MIDDLE")]))
    story += [t, _p("Dimensions: unweighted ANSUR II percentiles, each dimension on its own "
                    "(see Method and sources).", "grey")]

    if overview_png is not None:
        story += [Spacer(1, 4 * mm),
                  _picture(overview_png, "overview_png", _BODY_W, 80 * mm, _MAX_OVERVIEW_PX)]

    story += [_p("Summary", "h2")]
    counts = [[_status_chip(s, f"{ix.counts[s]} {STATUS_WORDS[s]}", 32 * mm) for s in SEVERITIES]]
    t = Table(counts, colWidths=[36 * mm] * 3, hAlign="LEFT")
    t.setStyle(TableStyle([("LEFTPADDING", (0, 0), (-1, -1), 0)]))
    story += [t, Spacer(1, 3 * mm), _matrix(ix), Spacer(1, 2 * mm), _legend(ix)]
    return story


def _matrix(ix: _Index) -> Flowable:
    """Manikins down, points across (numbered as in the points table), in blocks of 20."""
    per_block = 20
    head_w = 16 * mm
    cell_w = (_BODY_W - head_w) / per_block
    blocks: list[Flowable] = []
    for start in range(0, len(ix.points), per_block):
        block = ix.points[start:start + per_block]
        rows = [[_p("<b>Point</b>", "cell"),
                 *(_p(f"<b>{start + k + 1}</b>", "cellc") for k in range(len(block)))]]
        style = [("GRID", (0, 0), (-1, -1), 0.4, colors.white),
                 ("BACKGROUND", (0, 0), (-1, 0), _HEAD_BG),
                 ("VALIGN", (0, 0), (-1, -1), "MIDDLE"),
                 ("LEFTPADDING", (0, 0), (-1, -1), 1), ("RIGHTPADDING", (0, 0), (-1, -1), 1)]
        for r, m in enumerate(ix.manikins, start=1):
            row = [_p(f"<b>{_esc(m['id'])}</b>", "cell")]
            for c, point in enumerate(block, start=1):
                cell = ix.cells.get((point["id"], m["id"]))
                if cell is None:
                    row.append(_p("-", "cellc"))
                    continue
                row.append(_p(_STATUS_LETTERS[cell["status"]], "cellc"))
                style.append(("BACKGROUND", (c, r), (c, r), _rgb(cell["status"])))
            rows.append(row)
        t = Table(rows, colWidths=[head_w] + [cell_w] * len(block), hAlign="LEFT")
        t.setStyle(TableStyle(style))
        blocks += [t, Spacer(1, 2 * mm)]
    if not blocks:
        return _p("The layout has no points.", "body")
    return KeepTogether(blocks)


def _point_facts(point: Mapping) -> str:
    facts = []
    if point.get("primitive"):
        facts.append(_esc(point["primitive"]))
    if point.get("grasp_mode"):
        facts.append(f"{_esc(point['grasp_mode'].replace('_', ' '))} grasp")
    if point.get("hand"):
        facts.append(f"{_esc(point['hand'])} hand" if point["hand"] != "both"
                     else "both hands")
    if point.get("part"):
        facts.append(f"part {_esc(point['part'])}")
    if point.get("position_mm") is not None:
        x, y, z = point["position_mm"]
        facts.append(f"at ({x:.0f}, {y:.0f}, {z:.0f}) mm")
    return ", ".join(facts)


def _points_table(ix: _Index) -> list[Flowable]:
    story: list[Flowable] = [_p("Points", "h1"), _legend(ix), Spacer(1, 3 * mm)]
    n_m = max(1, len(ix.manikins))
    num_w, point_w = 8 * mm, 56 * mm if n_m <= 4 else 40 * mm
    m_w = (_BODY_W - num_w - point_w) / n_m
    rows = [[_p("<b>#</b>", "cell"), _p("<b>Point</b>", "cell"),
             *(_p(f"<b>{_esc(m['id'])}</b>" + ("" if m["label"] == m["id"]
                                                else f"<br/>{_esc(m['label'])}"), "cell")
               for m in ix.manikins)]]
    style = [("BACKGROUND", (0, 0), (-1, 0), _HEAD_BG),
             ("GRID", (0, 0), (-1, -1), 0.5, colors.white),
             ("LINEBELOW", (0, 0), (-1, -1), 0.4, _GRID),
             ("VALIGN", (0, 0), (-1, -1), "TOP")]
    for r, point in enumerate(ix.points, start=1):
        row = [_p(str(r), "cell"),
               _p(f"<b>{_esc(point['label'])}</b><br/><font size=6.5>{_esc(point['id'])}"
                  f"{'; ' if _point_facts(point) else ''}{_point_facts(point)}</font>", "cell")]
        for c, m in enumerate(ix.manikins, start=2):
            cell = ix.cells.get((point["id"], m["id"]))
            if cell is None:
                row.append(_p("not analysed", "grey"))
                continue
            row.append(_p(f"<b>{STATUS_WORDS[cell['status']]}</b><br/>"
                          f"<font size=6.5>{_esc(cell['reason'] or '')}</font>", "cell"))
            style.append(("BACKGROUND", (c, r), (c, r), _rgb(cell["status"])))
        rows.append(row)
    t = Table(rows, colWidths=[num_w, point_w] + [m_w] * n_m, repeatRows=1)
    t.setStyle(TableStyle(style))
    return [*story, t]


def _rula_grid(ix: _Index, rula: Mapping, width: float = _PICTURE_W) -> Table:
    """The RULA scores, compact, with the arm-and-wrist score's action level, coloured by
    the analysis's bands (the document's ``rula_warning_score`` / ``rula_problem_score``)."""
    score = rula["arm_wrist_score"]
    band = ("problem" if score >= ix.rula_problem else "warning" if score >= ix.rula_warning
            else "ok")
    pairs = [("Upper arm", rula["upper_arm"]), ("Lower arm", rula["lower_arm"]),
             ("Wrist", rula["wrist"]), ("Wrist twist", rula["wrist_twist"]),
             ("Score A", rula["posture_score_a"]),
             ("Muscle / force", f"{rula.get('muscle_use', 0)} / {rula.get('force_load', 0)}")]
    rows = [[_p("<b>RULA</b>", "small"), "", "", ""]]
    for k in range(0, len(pairs), 2):
        (l1, v1), (l2, v2) = pairs[k], pairs[k + 1]
        rows.append([_p(l1, "small"), _p(f"<b>{v1}</b>", "small"), _p(l2, "small"),
                     _p(f"<b>{v2}</b>", "small")])
    rows.append([_p(f"<b>Arm and wrist {score}: {_esc(rula_action(score))}</b>", "small"),
                 "", "", ""])
    value_w = 8 * mm
    label_w = (width - 2 * value_w) / 2
    t = Table(rows, colWidths=[label_w, value_w, label_w, value_w], hAlign="LEFT")
    t.setStyle(TableStyle([("SPAN", (0, 0), (-1, 0)), ("SPAN", (0, -1), (-1, -1)),
                           ("BACKGROUND", (0, 0), (-1, 0), _HEAD_BG),
                           ("BACKGROUND", (0, -1), (-1, -1), _rgb(band)),
                           ("BOX", (0, 0), (-1, -1), 0.4, _GRID),
                           ("LINEBELOW", (0, 0), (-1, -2), 0.3, _GRID),
                           ("TOPPADDING", (0, 0), (-1, -1), 1),
                           ("BOTTOMPADDING", (0, 0), (-1, -1), 1.5),
                           ("LEFTPADDING", (0, 0), (-1, -1), 2.5),
                           ("RIGHTPADDING", (0, 0), (-1, -1), 1)]))
    return t


def _clearance_text(clearance: Mapping | None) -> str:
    if clearance is None:
        return "<b>Clearance</b>: no parts to clear."
    where = f" ({_esc(clearance['segment'].replace('_', ' '))})" if clearance.get("segment") \
        else ""
    gap = clearance["min_clearance_mm"]
    if clearance["parts_hit"]:
        hit = ", ".join(_esc(p) for p in clearance["parts_hit"])
        depth = f", {_num(-gap, 1)} mm deep" if gap is not None and gap < 0 else ""
        return f"<b>Clearance</b>: the arm hits {hit}{where}{depth}."
    if gap is None:
        return "<b>Clearance</b>: not measured."
    part = f" from {_esc(clearance['nearest_part'])}" if clearance.get("nearest_part") else ""
    return f"<b>Clearance</b>: {_num(gap, 1)} mm{part}{where}."


def _resolved_text(resolved: Mapping | None) -> str | None:
    if resolved is None:
        return None
    reason = f" {_sentence(resolved['reason'])}" if resolved.get("reason") else ""
    if not resolved["found"]:
        return f"<b>Collision-free posture</b>: none found.{reason}"
    moved = [f"the elbow swivels {_num(resolved['swivel_change_deg'], 0)} deg"]
    if resolved.get("spin_change_deg"):
        moved.append(f"the hand spins {_num(resolved['spin_change_deg'], 0)} deg")
    if resolved.get("max_joint_change_deg") is not None:
        moved.append(f"no joint moves more than {_num(resolved['max_joint_change_deg'], 1)} deg")
    clear = (f"; clearance then {_num(resolved['min_clearance_mm'], 1)} mm"
             if resolved.get("min_clearance_mm") is not None else "")
    return (f"<b>Collision-free posture</b>: found and reported: {', '.join(moved)}{clear}; "
            f"the diamonds in the chart are the natural posture it replaces.{reason}")


def _posture_text(hand: Mapping) -> str:
    if hand["converged"]:
        state = "reaches the target"
    else:
        state = (f"does not reach the target: the closest posture within the limits, "
                 f"{_num(hand['shortfall_mm'])} mm short")
    errors = ""
    if (hand.get("position_error_mm") or 0) >= 0.05 or (
            hand.get("orientation_error_deg") or 0) >= 0.05:
        errors = (f"; error {_num(hand.get('position_error_mm'), 1)} mm, "
                  f"{_num(hand.get('orientation_error_deg'), 1)} deg")
    return f"<b>Posture</b>: {state}; swivel {_num(hand['swivel_deg'])} deg{errors}."


def _resolved_found(hand: Mapping) -> bool:
    return bool((hand.get("resolved") or {}).get("found"))


def _finding_line(finding: Mapping) -> Paragraph:
    sev = finding["severity"]
    return _p(f"<font color='{_STATUS_INK[sev]}'><b>{STATUS_WORDS[sev]}</b></font> "
              f"{_esc(finding['code'].replace('_', ' '))}: {_esc(finding['reason'])}",
              "finding")


def _hand_blocks(ix: _Index, cell: Mapping, hand: Mapping,
                 picture: Flowable | None) -> list[Flowable]:
    """One hand: the picture (first hand only) and RULA on the left; the chart, posture,
    clearance and findings on the right (many findings go below, full width). A hand the
    analysis could not evaluate shows the picture and its findings."""
    findings = [_finding_line(f) for f in hand["findings"]]
    if hand["hand"] == "none":
        return [picture or Spacer(1, 0), Spacer(1, 1.5 * mm), *findings]
    heading = f"<b>{_esc(hand['hand'].capitalize())} hand</b>"
    if cell.get("choice_reason"):
        heading += f" <font size=7 color='#555555'>({_esc(cell['choice_reason'])})</font>"
    left: list[Flowable] = []
    if picture is not None:
        left += [picture, Spacer(1, 2 * mm)]
    left.append(_rula_grid(ix, hand["rula"]))
    right: list[Flowable] = [_p(heading, "body"), Spacer(1, 1 * mm),
                             _JointChart(hand, ix.near_fraction),
                             _p(_esc(_chart_legend(ix.near_fraction, _resolved_found(hand))),
                                "tiny"),
                             Spacer(1, 1 * mm),
                             _p(_posture_text(hand), "small"),
                             _p(_clearance_text(hand["clearance"]), "small")]
    resolved = _resolved_text(hand["resolved"])
    if resolved:
        right.append(_p(resolved, "small"))
    below: list[Flowable] = []
    if len(findings) <= _FINDINGS_IN_COLUMN:
        right += [Spacer(1, 1 * mm), *findings]
    else:
        below = [Spacer(1, 1 * mm), *findings]
    row = Table([[left, right]], colWidths=[_PICTURE_W + 4 * mm, _CHART_W], hAlign="LEFT")
    row.setStyle(TableStyle([("VALIGN", (0, 0), (-1, -1), "TOP"),
                             ("LEFTPADDING", (0, 0), (-1, -1), 0),
                             ("RIGHTPADDING", (0, 0), (-1, -1), 0),
                             ("TOPPADDING", (0, 0), (-1, -1), 0),
                             ("BOTTOMPADDING", (0, 0), (-1, -1), 0)]))
    return [row, *below]


def _point_section(ix: _Index, number: int, point: Mapping,
                   images: Mapping[str, bytes]) -> list[Flowable]:
    facts = _point_facts(point)
    story: list[Flowable] = [PageBreak(),
                             _p(f"{number}. {_esc(point['label'])}", "h1"),
                             _p(f"<b>{_esc(point['id'])}</b>{': ' if facts else ''}{facts}",
                                "grey")]
    for m in ix.manikins:
        cell = ix.cells.get((point["id"], m["id"]))
        name = f"<b>{_manikin_name(m)}</b>"
        if cell is None:
            story += [Spacer(1, 3 * mm), _p(f"{name}: not analysed for this manikin.")]
            continue
        head = Table([[_status_chip(cell["status"]),
                       _p(f"{name}: {_esc(cell['reason'] or '')}", "body")]],
                     colWidths=[22 * mm, _BODY_W - 22 * mm], hAlign="LEFT")
        head.setStyle(TableStyle([("VALIGN", (0, 0), (-1, -1), "MIDDLE"),
                                  ("LEFTPADDING", (0, 0), (-1, -1), 0),
                                  ("LINEABOVE", (0, 0), (-1, 0), 0.6, _GRID),
                                  ("TOPPADDING", (0, 0), (-1, -1), 3)]))
        block: list[Flowable] = [Spacer(1, 2.5 * mm), head, Spacer(1, 1 * mm)]
        key = f"{point['id']}/{m['id']}"
        picture = (_picture(images[key], key, _PICTURE_W, _PICTURE_H) if key in images
                   else _no_picture(_PICTURE_W, 20 * mm))
        hands = cell["hands"]
        if not hands:  # the point could not be evaluated: the reason says why
            block += [picture, Spacer(1, 1.5 * mm),
                      _p(_esc(cell["reason"] or "The point could not be evaluated."))]
        for k, hand in enumerate(hands):
            if k:
                block.append(Spacer(1, 2.5 * mm))
            block += _hand_blocks(ix, cell, hand, picture if k == 0 else None)
        story.append(KeepTogether(block))
    return story


# ---------------------------------------------------------------------------------------------
# The method page

_METHOD = [
    ("The posture at each control is the natural arm posture of the seed paper, Kondo's "
     "<i>Inverse Kinematics of a Human Arm</i>, computed in its four stages. The workbench "
     "keeps the stages as its model of a natural posture and makes each exact where the "
     "paper leaves it vague."),
    ("<b>1. The sensorimotor estimate.</b> Soechting and Flanders' regression (the paper's "
     "Eqs. 1-2) gives the elevation and yaw of the upper arm and of the forearm from the "
     "target's distance, azimuth and elevation seen from the shoulder. The workbench applies "
     "it to the wrist centre, with the wrist in its functional position (20 deg extension, "
     "10 deg ulnar deviation, forearm neutral), uses atan2 for the angles and keeps the "
     "published coefficients (they are not rescaled to the manikin)."),
    ("<b>2. The humeral rotation repair by the elbow swivel.</b> Where the estimate needs a "
     "humeral rotation outside its range, the paper swivels the elbow about the "
     "shoulder-wrist axis. The workbench puts the elbow on the exact swivel circle of the "
     "target, at the estimate's swivel angle, computes every arm joint along that circle in "
     "closed form, and takes the swivel nearest the estimate, in whichever direction is "
     "nearer, at which all four arm joints (not only the humeral rotation) are within their "
     "limits."),
    ("<b>3. The functional wrist and its alignment.</b> The hand is aligned with the "
     "control's grasp frame: the whole pose, the grip axis of a handle, a pinch "
     "perpendicular to a rod, or the position alone. Each case is solved exactly; where the "
     "grip leaves the spin about the handle free, the workbench chooses, among the exact "
     "solutions, the one whose wrist is nearest the functional position (abduction least) "
     "and which swivels the elbow only when needed, as the paper orders its preferences. The "
     "weights of that choice are engineering choices, not measured values."),
    ("<b>4. The null-space minimum-norm final adjustment.</b> The paper's iteration "
     "(Eqs. 3-4) removes what error is left, with the minimum-norm joint step inside the "
     "limits. Because stages 1-3 are exact, the workbench runs it only where they find no "
     "posture within the joint limits; it then returns the closest posture within the "
     "limits, marks it not converged and reports the shortfall and the joints at their "
     "limits."),
    ("<b>Beyond the paper.</b> The checks of the analysis: reach, joint limits, RULA and "
     "clearance to the product's parts; where an arm segment hits a part, a search over the "
     "elbow swivel and the hand's spin for a collision-free posture (\"resolved\"), reported "
     "with how far it moved."),
]

_SOURCES = [
    ("Joint ranges",
     "The AAOS column of Norkin &amp; White, <i>Measurement of Joint Motion: A Guide to "
     "Goniometry</i>, Table A.1, applied as box limits on the engine's Euler angles. Shoulder "
     "abduction is capped at 90 deg by the shoulder's X-Y'-Z'' sequence; horizontal "
     "adduction, 45 deg past the sagittal plane, rests on secondary sources (unverified). "
     "The limits are the same for every manikin (range of motion barely depends on body "
     "size). The values used:"),
    ("Anthropometry",
     "ANSUR II, the 2012 survey of U.S. Army personnel (Gordon et al. 2014, NATICK/TR-15/007; "
     "4,082 men and 1,986 women): unweighted sample percentiles of the public data, each "
     "dimension taken on its own. Upper arm = acromion-radiale length, forearm = "
     "radiale-stylion length. The glenohumeral centre is placed after Reed, Manary &amp; "
     "Schneider (1999), with an estimated medial offset (unverified)."),
    ("RULA",
     "McAtamney, L., Corlett, E.N. (1993) RULA: a survey method for the investigation of "
     "work-related upper limb disorders, <i>Applied Ergonomics</i> 24(2):91-99. The "
     "workbench scores the arm and wrist only (posture score A, plus muscle use and "
     "force/load): the neck, trunk and legs are not scored, so RULA's action levels, meant "
     "for the grand score, are applied to the arm-and-wrist score: {levels}. The analysis "
     "raises a warning from a score of {warning} and a problem from {problem}."),
    ("Grasp offsets",
     "Hand-to-grasp transforms scaled by each manikin's hand length and breadth: the grip "
     "axis 0.32 hand lengths from the wrist crease and the palm length 0.60 (measured on "
     "ANSUR II), finger segment lengths and joint positions after Buchholz, Armstrong &amp; "
     "Goldstein (1992) and An et al. (1979), finger thicknesses after Sancho-Bru; the finger "
     "postures of each grasp and the palm contact are engineering estimates."),
]

def _setting_value(value) -> str:
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, float):
        return f"{value:g}"
    return "-" if value is None else str(value)


def _method(ix: _Index) -> list[Flowable]:
    story: list[Flowable] = [PageBreak(), _p("Method and sources", "h1"),
                             _p("The posture engine", "h2")]
    story += [_p(text, "para") for text in _METHOD]
    story.append(_p("Sources of the figures", "h2"))
    story.append(_p(f"<b>{_SOURCES[0][0]}.</b> {_SOURCES[0][1]}", "para"))
    limits = next((h["limits_deg"] for c in ix.results["cells"] for h in c["hands"]
                   if "limits_deg" in h), None)
    if limits is not None:
        rows = [[_p("<b>Joint</b>", "cell"), _p("<b>Lower (deg)</b>", "cell"),
                 _p("<b>Upper (deg)</b>", "cell")]]
        rows += [[_p(_JOINT_SHORT[j], "cell"), _p(f"{limits[j][0]:g}", "cell"),
                  _p(f"{limits[j][1]:g}", "cell")] for j in JOINT_NAMES]
        t = Table(rows, colWidths=[45 * mm, 25 * mm, 25 * mm], hAlign="LEFT")
        t.setStyle(TableStyle([("BACKGROUND", (0, 0), (-1, 0), _HEAD_BG),
                               ("GRID", (0, 0), (-1, -1), 0.4, _GRID),
                               ("TOPPADDING", (0, 0), (-1, -1), 1),
                               ("BOTTOMPADDING", (0, 0), (-1, -1), 1.5)]))
        story += [Spacer(1, 1.5 * mm), t, Spacer(1, 2 * mm)]
    levels = ", ".join(f"{band} {_esc(rula_action(low))}" for band, low in
                       (("1-2", 1), ("3-4", 3), ("5-6", 5), ("7 and more", 7)))
    for title, text in _SOURCES[1:]:
        text = text.format(levels=levels, warning=ix.rula_warning, problem=ix.rula_problem) \
            if title == "RULA" else text
        story.append(_p(f"<b>{title}.</b> {text}", "para"))
    story.append(_p("<b>Analysis thresholds</b> (the document's settings):", "para"))
    settings = ix.results["settings"]
    if settings:
        rows = [[_p("<b>Setting</b>", "cell"), _p("<b>Value</b>", "cell"),
                 _p("<b>Meaning</b>", "cell")]]
        rows += [[_p(_esc(k), "cell"), _p(_esc(_setting_value(v)), "cell"),
                  _p(_esc(setting_meaning(k)), "cell")] for k, v in settings.items()]
        t = Table(rows, colWidths=[48 * mm, 20 * mm, _BODY_W - 68 * mm], hAlign="LEFT")
        t.setStyle(TableStyle([("BACKGROUND", (0, 0), (-1, 0), _HEAD_BG),
                               ("VALIGN", (0, 0), (-1, -1), "TOP"),
                               ("GRID", (0, 0), (-1, -1), 0.4, _GRID),
                               ("TOPPADDING", (0, 0), (-1, -1), 1),
                               ("BOTTOMPADDING", (0, 0), (-1, -1), 1.5)]))
        story += [Spacer(1, 1.5 * mm), t]
    else:
        story.append(_p("The document lists none.", "grey"))
    story.append(_p("Every figure and its source in detail: docs/sources.md of the workbench; "
                    "the posture engine: docs/posture-engine.md.", "grey"))
    return story


# ---------------------------------------------------------------------------------------------
# The report


def _check_images(images, ix: _Index) -> dict[str, bytes]:
    if images is None:
        return {}
    if not isinstance(images, Mapping):
        raise ValueError(f"images: expected a dict of PNG bytes, got {type(images).__name__}")
    known = {f"{p}/{m}" for p, m in ix.cells}
    for key in images:
        if key not in known:
            raise ValueError(f"images[{key!r}]: no such cell; keys are "
                             "'<point id>/<manikin id>'")
    return dict(images)


def write_report_pdf(results: dict, path: os.PathLike | str,
                     images: dict[str, bytes] | None = None,
                     overview_png: bytes | None = None,
                     progress: Callable[[float, str], object] | None = None) -> int:
    """Write the PDF report of ``results`` (structure: this module's docstring).

    Parameters
    ----------
    results
        A results document (``docs/results-format.md``); checked by
        :func:`workbench.io.results_file.check_results`.
    path
        The PDF file; replaced atomically, so a failed write leaves an old file intact.
    images
        PNG bytes of the manikin's arm at each control, keyed ``"<point id>/<manikin id>"``;
        cells without one get a "No rendering" note.
    overview_png
        A PNG of the whole layout for the cover.
    progress
        Called as ``progress(fraction, message)`` with a fraction rising from 0 to 1 while
        the pages are built. An exception it raises (a cancel) aborts the write.

    Returns
    -------
    int
        The number of pages.

    Raises
    ------
    ValueError
        For a bad document (naming the field) or a bad picture (naming its key).
    """
    check_results(results)
    if progress is not None and not callable(progress):
        raise ValueError(f"progress: expected a callable, got {type(progress).__name__}")
    ix = _Index(results)
    pictures = _check_images(images, ix)
    if overview_png is not None and not isinstance(overview_png, bytes | bytearray):
        raise ValueError(f"overview_png: expected PNG bytes, got {type(overview_png).__name__}")

    done = [0.0]  # the fraction reported so far: never goes back (splits add flowables)

    def report(fraction: float, message: str) -> None:
        if progress is not None:
            done[0] = min(1.0, max(done[0], fraction))
            progress(done[0], message)

    story_share = 0.5  # building the story (charts, pictures) vs laying out the pages
    report(0.0, "cover")
    story = _cover(ix, overview_png)
    story += [PageBreak(), *_points_table(ix)]
    n = len(ix.points)
    for i, point in enumerate(ix.points, start=1):
        report(story_share * i / (n + 1), f"point {i} of {n}")
        story += _point_section(ix, i, point, pictures)
    story += _method(ix)
    report(story_share, "laying out the pages")

    total = len(story)

    def on_layout(kind: str, value: int) -> None:
        if kind == "PROGRESS" and total:
            report(story_share + (0.98 - story_share) * value / total, "laying out the pages")

    out = io.BytesIO()
    doc = BaseDocTemplate(
        out, pagesize=A4, leftMargin=_MARGIN, rightMargin=_MARGIN, topMargin=_MARGIN,
        bottomMargin=_MARGIN, title=f"Ergonomics report: {results['layout']}",
        author="Ergonomics Workbench", subject="Reach, joint limits, RULA and clearance",
        creator=f"Ergonomics Workbench {results['workbench_version']}", invariant=True)
    frame = Frame(_MARGIN, _MARGIN, _BODY_W, _PAGE_H - 2 * _MARGIN, id="body",
                  leftPadding=0, rightPadding=0, topPadding=0, bottomPadding=0)
    doc.addPageTemplates([PageTemplate(id="page", frames=[frame])])
    doc.setProgressCallBack(on_layout)
    # Binary streams, not ASCII85: a third smaller and, with reportlab's pure-Python
    # encoder, a second faster at 30 x 3. reportlab reads this global while it writes.
    a85, rl_config.useA85 = rl_config.useA85, 0
    try:
        doc.build(story, canvasmaker=_canvas_maker(f"Ergonomics report: {results['layout']}"))
    finally:
        rl_config.useA85 = a85
    report(0.99, "writing the file")
    write_atomic(path, out.getvalue())
    report(1.0, "done")
    return doc.page
