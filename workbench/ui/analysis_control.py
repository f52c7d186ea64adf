"""The analysis of the layout on show: runs off the GUI thread, re-analysis after edits, the
results shown, the summary in the status bar.

:class:`AnalysisController` owns the :class:`~workbench.ui.workers.AnalysisRunner`. After an
edit it waits :data:`RECOMPUTE_DELAY_MS` (edits in a burst, such as typing in a spin box,
are analysed once) and re-analyses only what the edits made stale
(``ResultsModel.to_recompute``), merging the cells into the results
(``core.analysis.merge_results``). Every view of the results follows the one results model
(``core.results_model.ResultsModel``), so putting results there is showing them.
"""

from __future__ import annotations

import logging
from collections.abc import Callable

from PySide6.QtCore import QObject, QSettings, QTimer, Signal
from PySide6.QtWidgets import QLabel, QProgressBar

from workbench.core.results import manikin_notes
from workbench.core.results_model import ResultsModel
from workbench.core.scene import Layout
from workbench.ui.messages import Messages
from workbench.ui.workers import AnalysisRunner

__all__ = ["RECOMPUTE_DELAY_MS", "AnalysisController"]

log = logging.getLogger(__name__)

#: Milliseconds between the last edit and the recomputation it causes.
RECOMPUTE_DELAY_MS = 300
_AUTO_KEY = "analysis/auto"


def _setting_bool(settings: QSettings, key: str, default: bool) -> bool:
    value = settings.value(key, default)
    if isinstance(value, str):  # INI files store booleans as text
        return value.strip().lower() in ("1", "true", "yes", "on")
    return bool(value)


class AnalysisController(QObject):
    """Analyses the layout of ``results`` and shows what comes back in it.

    Parameters
    ----------
    results : ResultsModel
        The results on show, for the layout on show (``results.layout``).
    messages : Messages
    settings : QSettings
        Where the automatic re-analysis is remembered as on or off.
    layout_file : callable
        The file the layout came from (its mesh paths are relative to it), or None.
    progress : QProgressBar
        Shown while a run goes, with its phase and count.
    summary : QLabel
        The counts of ok, warning and problem cells, and whether some are stale.
    auto : bool, optional
        Re-analyse after edits; by default as the settings say (on the first time).
    collisions : bool
        Load the product geometry for the collision checks.

    Signals
    -------
    running_changed(bool)
        A run began or ended (the Cancel action is offered meanwhile).
    results_shown()
        New results are on show (the selected cell is shown again with them).
    """

    running_changed = Signal(bool)
    results_shown = Signal()

    def __init__(self, results: ResultsModel, messages: Messages, settings: QSettings, *,
                 layout_file: Callable[[], str | None], progress: QProgressBar,
                 summary: QLabel, auto: bool | None = None, collisions: bool = True,
                 parent: QObject | None = None) -> None:
        super().__init__(parent)
        self.results, self.messages, self.settings = results, messages, settings
        self._layout_file = layout_file
        self.progress, self.summary = progress, summary
        self.auto = _setting_bool(settings, _AUTO_KEY, True) if auto is None else auto
        self.runner = AnalysisRunner(self, collisions=collisions)
        self._held = False  # a drag is going on: its cell is solved live
        self._closed = False
        self._timer = QTimer(self)
        self._timer.setSingleShot(True)
        self._timer.setInterval(RECOMPUTE_DELAY_MS)
        self._timer.timeout.connect(self._recompute_stale)
        self.runner.started.connect(self._on_started)
        self.runner.progress.connect(self._on_progress)
        self.runner.finished.connect(self._on_finished)
        self.runner.failed.connect(self._on_failed)
        self.runner.cancelled.connect(self._on_cancelled)
        results.changed.connect(self._on_results_changed)
        self._show_summary()

    @property
    def layout(self) -> Layout:
        return self.results.layout

    # -- running ------------------------------------------------------------------------
    def run(self) -> None:
        """Analyse the layout as it is now, off the GUI thread (Analysis > Run)."""
        if not self.layout.points:
            self.messages.status("nothing to analyse: the layout has no points", 8000)
            return
        self._timer.stop()  # this run covers whatever an edit made stale
        self.runner.start(self.layout, self._layout_file())

    def cancel(self) -> None:
        """Analysis > Cancel."""
        self.runner.cancel()

    def show_results(self, results: dict | None, analysed: Layout | None = None) -> None:
        """Show a results document in every view (``analysed``: the layout as the analysis
        saw it, so that what was edited since is shown stale)."""
        self.results.set_results(results, analysed)
        self.results_shown.emit()

    def reset(self) -> None:
        """Another document: what runs or waits is for the old one, and so is the geometry."""
        self.runner.cancel()
        self.runner.forget_geometry()
        self._timer.stop()

    def shutdown(self) -> None:
        """The window is closing: nothing more starts, and the running thread is stopped."""
        self._closed = True
        self._timer.stop()
        self.runner.shutdown()

    # -- re-analysing after edits -------------------------------------------------------
    def set_auto(self, on: bool) -> None:
        """Analysis > Recompute Automatically (remembered for the next start)."""
        self.auto = on
        self.settings.setValue(_AUTO_KEY, on)
        if on:
            self.schedule()

    def schedule(self) -> None:
        """An edit happened: re-analyse what it made stale once the burst is over (a layout
        never analysed has nothing stale: its edits ask for the first analysis)."""
        if not self._can_recompute():
            return
        if self.results.results is None or self.results.any_stale:
            self._timer.start()

    def catch_up(self) -> None:
        """Analyse at once what needs it (a document was just opened), not after the
        edits' delay."""
        self._timer.stop()
        self._recompute_stale()

    def hold(self) -> None:
        """A drag began: its cell is solved live, and re-analysing waits for the release."""
        self._held = True
        self._timer.stop()

    def release(self) -> None:
        """The drag ended (moved or cancelled): catch up with it."""
        self._held = False
        self.schedule()

    def _can_recompute(self) -> bool:
        return not self._closed and self.auto and not self._held and bool(self.layout.points)

    def _recompute_stale(self) -> None:
        """Analyse again what the edits made stale: only those points when the rest still
        holds, merged into the results when done."""
        if not self._can_recompute():
            return
        points, everything = self.results.to_recompute()
        if everything:
            self.run()
        elif points:
            self.runner.start(self.layout, self._layout_file(), points)

    def _on_results_changed(self) -> None:
        self._show_summary()
        self.schedule()

    # -- from the runner ----------------------------------------------------------------
    def _on_started(self) -> None:
        self.progress.setRange(0, 0)
        self.progress.show()
        self.running_changed.emit(True)
        self.messages.status("analysing...")

    def _on_progress(self, done: int, total: int, message: str) -> None:
        self.progress.setRange(0, max(total, 1))
        self.progress.setValue(done)
        self.progress.setFormat(f"{message.split(':')[0]} %v/%m")
        self.messages.status(message)

    def _ended(self) -> None:
        self.progress.hide()
        self.running_changed.emit(False)

    def _on_finished(self, results: dict, seconds: float, analysed: Layout,
                     partial: bool = False) -> None:
        self._ended()
        if partial and self.results.results is not None:
            from workbench.core.analysis import merge_results

            try:
                results = merge_results(self.results.results, results, analysed,
                                        missing="drop")
            except (ValueError, KeyError) as exc:  # results of other settings: start over
                log.info("incremental results not merged (%s): analysing everything", exc)
                self.run()
                return
        self.show_results(results, analysed)
        self.schedule()  # edits made while it ran
        s = self.results.summary() or {}
        notes = list(results.get("notes") or ()) + manikin_notes(results)
        self.messages.status(
            f"analysed {len(results.get('cells', []))} cells in {seconds:.1f} s: "
            f"{s.get('ok', 0)} ok, {s.get('warning', 0)} warnings, "
            f"{s.get('problem', 0)} problems" + "".join(f"; {n}" for n in notes), 15000)
        for note in notes:
            log.warning("%s", note)

    def _on_failed(self, title: str, message: str) -> None:
        self._ended()
        self.messages.critical(title, message)

    def _on_cancelled(self) -> None:
        self._ended()
        self.messages.status("analysis cancelled", 8000)

    def _show_summary(self) -> None:
        s = self.results.summary()
        if s is None:
            self.summary.setText("not analysed")
            return
        stale = "  (some stale: run again)" if self.results.any_stale else ""
        self.summary.setText(f"{s['ok']} ok, {s['warning']} warnings, "
                             f"{s['problem']} problems{stale}")
