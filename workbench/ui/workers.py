"""The analysis off the GUI thread: a worker object in a ``QThread``, talking only by signals.

The worker gets a *copy* of the layout (its items are immutable, so the copy is cheap and
the GUI may go on editing the original), loads the product geometry unless the runner
already holds it for the same parts, runs :func:`workbench.core.analysis.analyze` and sends
the results document back. It never touches a widget: every signal it emits crosses to the
GUI thread as a queued call, where :class:`AnalysisRunner` turns it into its own signals.

Geometry is loaded once per set of parts: the runner keeps the last geometry with the parts
it was loaded for (``Layout.parts``, a tuple of immutable, comparable items) and hands it to
the next run when they are the same, so moving a control and running again does not read
the CAD files again.

Cancelling sets a flag the progress callbacks check (the analysis reports progress after
each mesh and each cell), so a cancel takes effect within one cell; a run started while
another is going cancels that one and starts when it has stopped. Results of a cancelled or
superseded run are dropped, never shown.
"""

from __future__ import annotations

import logging
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass

from PySide6.QtCore import QObject, Qt, QThread, Signal, Slot

from workbench.core.analysis import analyze
from workbench.core.scene import Layout
from workbench.io.geometry import GeometryCache
from workbench.io.meshes import MeshError

__all__ = ["AnalysisRunner", "AnalysisWorker", "BackgroundCall", "BackgroundCalls"]

log = logging.getLogger(__name__)


class _Cancelled(Exception):
    """Raised from a progress callback to stop the analysis."""


@dataclass(frozen=True)
class _Job:
    generation: int
    layout: Layout  # the worker's own copy
    layout_file: str | None
    geometry: dict | None  # from the runner's cache, or None to load
    collisions: bool
    points: tuple[str, ...] | None = None  # analyse only these (an incremental run)
    cache: GeometryCache | None = None  # where the meshes come from when loading


class AnalysisWorker(QObject):
    """Runs one analysis in the thread it has been moved to (see the module's doc).

    Signals carry the job's generation so the runner can drop superseded runs.
    """

    #: ``(generation, done, total, message)``.
    progress = Signal(int, int, int, str)
    #: ``(generation, results document, (parts, geometry) when this run loaded the meshes
    #: or None, seconds)``.
    done = Signal(int, object, object, float)
    #: ``(generation, title, message)``: bad meshes, or a bug in the analysis.
    failed = Signal(int, str, str)
    #: ``(generation, (parts, geometry) when this run loaded the meshes or None)``.
    cancelled = Signal(int, object)
    #: Emitted last, whatever happened.
    ended = Signal()

    def __init__(self, job: _Job) -> None:
        super().__init__()
        self._job = job
        self._cancel = threading.Event()

    @property
    def layout(self) -> Layout:
        """The layout as this run analyses it (its own copy)."""
        return self._job.layout

    def cancel(self) -> None:
        """Ask the run to stop at its next progress report (thread-safe)."""
        self._cancel.set()

    def _report(self, phase: str):
        gen = self._job.generation

        def report(done: int, total: int, message: str = "") -> None:
            if self._cancel.is_set():
                raise _Cancelled
            self.progress.emit(gen, int(done), int(total), f"{phase}: {message}")

        return report

    @Slot()
    def run(self) -> None:
        job = self._job
        t0 = time.perf_counter()
        loaded = None
        try:
            geometry = job.geometry
            if job.collisions and geometry is None and job.layout.parts:
                cache = job.cache if job.cache is not None else GeometryCache()
                geometry = cache.geometry(job.layout, progress=self._report("Meshes"))
                loaded = (job.layout.parts, geometry)
            if self._cancel.is_set():
                raise _Cancelled
            result = analyze(job.layout, geometry, progress=self._report("Analysis"),
                             layout_file=job.layout_file, points=job.points)
            results = result.to_dict()
            self.done.emit(job.generation, results, loaded, time.perf_counter() - t0)
        except _Cancelled:
            self.cancelled.emit(job.generation, loaded)
        except MeshError as exc:
            self.failed.emit(job.generation, "The product's meshes could not be loaded",
                             str(exc))
        except Exception as exc:  # a bug must reach the user as a message, not kill the GUI
            log.exception("the analysis failed")
            self.failed.emit(job.generation, "The analysis failed",
                             f"{type(exc).__name__}: {exc}")
        finally:
            self.ended.emit()


def _warm_up_layout() -> tuple[Layout, dict]:
    """A small layout touching every path of the analysis: each primitive kind, either hand,
    both hands, a control out of reach and one inside a panel (a collision to resolve)."""
    import numpy as np

    from workbench.core.primitives import Box, Cylinder, PushPoint, Rod, Sphere
    from workbench.core.scene import InteractionPoint, MeshRef, Part, default_manikins

    lo, hi = np.array([-0.5, 0.45, 0.6]), np.array([0.5, 0.5, 1.8])  # a panel, metres
    corners = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1])
                        for z in (lo[2], hi[2])])
    faces = np.array([[0, 1, 3], [0, 3, 2], [4, 6, 7], [4, 7, 5], [0, 4, 5], [0, 5, 1],
                      [2, 3, 7], [2, 7, 6], [0, 2, 6], [0, 6, 4], [1, 5, 7], [1, 7, 3]])
    into = (0.0, 1.0, 0.0)
    points = [
        InteractionPoint("knob", "knob", Cylinder((0.1, 0.41, 1.2), into, 0.02, 0.03),
                         "cylindrical", "either", "panel"),
        InteractionPoint("rod", "rod", Rod((0.2, 0.42, 1.3), (1.0, 0.0, 0.0), 0.004, 0.05),
                         "pad_to_pad", "right", "panel"),
        InteractionPoint("ball", "ball", Sphere((-0.2, 0.4, 1.0), 0.02), "spherical", "left",
                         "panel"),
        InteractionPoint("button", "button", PushPoint((0.25, 0.45, 1.1), (0.0, -1.0, 0.0)),
                         "fingertip_push", "right", "panel"),
        InteractionPoint("bar", "bar", Box((0.0, 0.4, 0.9), np.eye(3), (0.3, 0.02, 0.03)),
                         "cylindrical", "both", "panel"),
        InteractionPoint("far", "far", Sphere((0.3, 0.4, 2.4), 0.02), "spherical", "right",
                         "panel"),
        InteractionPoint("inside", "inside",
                         Cylinder((0.1, 0.47, 1.25), (0.0, 0.0, 1.0), 0.015, 0.1),
                         "cylindrical", "right", None),
    ]
    part = Part("panel", "panel", MeshRef("warm-up.stl", units="m"))
    layout = Layout("warm-up", "", [part], points, default_manikins()[1:2])
    return layout, {"panel": (corners, faces)}


class AnalysisRunner(QObject):
    """Starts analyses in worker threads and reports on the GUI thread.

    Parameters
    ----------
    parent : QObject, optional
    collisions : bool
        Load the product geometry and check collisions (the default).
    """

    #: A run began.
    started = Signal()
    #: ``(done, total, message)`` of the current run.
    progress = Signal(int, int, str)
    #: ``(results document, seconds, the layout as analysed, partial)``: the current run
    #: finished; ``partial``: only some points were analysed (``start(points=...)``).
    finished = Signal(dict, float, object, bool)
    #: ``(title, message)``: the current run failed.
    failed = Signal(str, str)
    #: The current run was cancelled (and no other is waiting).
    cancelled = Signal()

    def __init__(self, parent: QObject | None = None, collisions: bool = True) -> None:
        super().__init__(parent)
        self.collisions = collisions
        self._generation = 0
        self._thread: QThread | None = None
        self._worker: AnalysisWorker | None = None
        self._pending: tuple[Layout, str | None] | None = None
        self._geometry: tuple[tuple, dict] | None = None  # (parts, geometry)
        # Meshes by file, so that a moved part is placed anew, not read again (io.geometry).
        self.meshes = GeometryCache()
        self.geometry_loads = 0  # how many runs loaded the meshes (the tests read it)
        self._warming: threading.Thread | None = None

    def warm_up(self) -> None:
        """Run a tiny analysis in the background, before the user's first run.

        The first call of each compiled kernel (numba loads its cached machine code) and of
        python-fcl holds the GIL for up to a few hundred milliseconds, which the GUI thread
        feels as a stall. A throw-away analysis of :func:`_warm_up_layout` takes those
        stalls while the window is being looked at, so the first real run does not.
        """
        if self._warming is not None:
            return

        def run() -> None:
            try:
                layout, geometry = _warm_up_layout()
                analyze(layout, geometry)
            except Exception:  # pragma: no cover - a real run will report any problem
                log.exception("warming up the analysis failed")

        self._warming = threading.Thread(target=run, name="posture-warm-up")
        self._warming.start()

    def wait_for_warm_up(self, timeout_s: float = 60.0) -> bool:
        """Block until :meth:`warm_up` has finished (True) or the timeout passed."""
        if self._warming is None:
            return True
        self._warming.join(timeout_s)
        return not self._warming.is_alive()

    @property
    def busy(self) -> bool:
        """True while a run is going (or stopping)."""
        return self._thread is not None

    def forget_geometry(self) -> None:
        """Drop the cached geometry (another layout, or a mesh file changed on disk)."""
        self._geometry = None
        self.meshes.clear()

    def geometry_for(self, layout: Layout) -> dict | None:
        """The geometry the last run used, if it was for these very parts (else None)."""
        if self._geometry is not None and self._geometry[0] == layout.parts:
            return self._geometry[1]
        return None

    def start(self, layout: Layout, layout_file: str | None = None,
              points: tuple[str, ...] | None = None) -> None:
        """Analyse ``layout`` as it is now (only ``points``, when given: the caller merges
        the cells with ``core.analysis.merge_results``); a run already going is cancelled
        first, and a waiting one replaced."""
        job = (layout.copy(), layout_file, None if points is None else tuple(points))
        if self.busy:
            self._pending = job
            self._worker.cancel()
            return
        self._launch(*job)

    def _launch(self, layout: Layout, layout_file: str | None,
                points: tuple[str, ...] | None = None) -> None:
        self._generation += 1
        geometry = self.geometry_for(layout)
        job = _Job(self._generation, layout, layout_file, geometry, self.collisions, points,
                   self.meshes)
        thread = QThread(self)
        thread.setObjectName(f"analysis-{self._generation}")
        worker = AnalysisWorker(job)
        worker.moveToThread(thread)
        thread.started.connect(worker.run)
        worker.progress.connect(self._on_progress)
        worker.done.connect(self._on_done)
        worker.failed.connect(self._on_failed)
        worker.cancelled.connect(self._on_cancelled)
        # Direct: QThread.quit is thread-safe, and a queued call would never arrive while the
        # GUI thread is blocked in shutdown()'s wait.
        worker.ended.connect(thread.quit, Qt.ConnectionType.DirectConnection)
        thread.finished.connect(self._on_thread_finished)
        self._thread, self._worker = thread, worker
        self.started.emit()
        thread.start()

    def cancel(self) -> None:
        """Stop the current run (and forget any waiting one)."""
        self._pending = None
        if self._worker is not None:
            self._worker.cancel()

    def wait(self, timeout_s: float = 30.0) -> bool:
        """Block until the current run's thread has ended (teardown); False on timeout."""
        if self._thread is None:
            return True
        return self._thread.wait(int(timeout_s * 1000))

    def shutdown(self, timeout_s: float = 30.0) -> None:
        """Cancel, wait for the thread and drop it: the window is closing."""
        self.cancel()
        if self._warming is not None:
            self._warming.join(timeout_s)
        thread = self._thread
        if thread is not None:
            if not thread.wait(int(timeout_s * 1000)):  # pragma: no cover - a hung analysis
                log.error("the analysis thread did not stop within %.0f s", timeout_s)
                return
            self._release()

    # -- from the worker (queued onto the GUI thread) -----------------------------------
    def _current(self, generation: int) -> bool:
        return generation == self._generation and self._pending is None

    def _on_progress(self, generation: int, done: int, total: int, message: str) -> None:
        if self._current(generation):
            self.progress.emit(done, total, message)

    def _keep_geometry(self, loaded) -> None:
        if loaded is not None:  # kept even from a superseded run: the meshes are the same
            self.geometry_loads += 1
            self._geometry = loaded

    def _on_done(self, generation: int, results: dict, loaded, seconds: float) -> None:
        self._keep_geometry(loaded)
        # A run that ended as the window closed (shutdown released its worker before this
        # queued call arrived) has no one left to show its results to.
        if self._current(generation) and self._worker is not None:
            self.finished.emit(results, seconds, self._worker.layout,
                               self._worker._job.points is not None)

    def _on_failed(self, generation: int, title: str, message: str) -> None:
        if self._current(generation):
            self.failed.emit(title, message)

    def _on_cancelled(self, generation: int, loaded) -> None:
        self._keep_geometry(loaded)
        if self._current(generation):
            self.cancelled.emit()

    def _on_thread_finished(self) -> None:
        self._release()
        if self._pending is not None:
            job = self._pending
            self._pending = None
            self._launch(*job)

    def _release(self) -> None:
        if self._thread is None:
            return
        self._worker.deleteLater()
        self._thread.deleteLater()
        self._thread = self._worker = None


class BackgroundCall(QObject):
    """One function run in a Python thread, its outcome delivered on the GUI thread.

    For short jobs that must not freeze the window (reading an imported mesh file): the
    signals are emitted from the worker thread and, since this object lives in the GUI
    thread, reach slots of GUI objects as queued calls. Keep a reference until
    ``finished``.
    """

    #: The function's return value.
    done = Signal(object)
    #: A message for the user: a ``MeshError``'s text, or the type and text of a bug.
    failed = Signal(str)
    #: After ``done`` or ``failed``.
    finished = Signal()

    def __init__(self, fn, parent: QObject | None = None) -> None:
        super().__init__(parent)
        self._fn = fn
        self._thread: threading.Thread | None = None

    def start(self) -> None:
        self._thread = threading.Thread(target=self._run, name="background-call", daemon=True)
        self._thread.start()

    def wait(self, timeout_s: float = 30.0) -> bool:
        """Block until the function has returned (the window is closing); False on
        timeout."""
        if self._thread is not None:
            self._thread.join(timeout_s)
            return not self._thread.is_alive()
        return True

    def _run(self) -> None:
        try:
            result = self._fn()
        except (MeshError, OSError, ValueError) as exc:
            self.failed.emit(str(exc))
        except Exception as exc:  # a bug: a message, not a dead thread nobody hears of
            log.exception("a background job failed")
            self.failed.emit(f"{type(exc).__name__}: {exc}")
        else:
            self.done.emit(result)
        self.finished.emit()


class BackgroundCalls(QObject):
    """The background calls a window has going (a mesh read, a reach envelope), each kept
    alive until it ends.

    When the window closes, :meth:`shutdown` waits for them and from then on drops what
    they still deliver: the queued results would otherwise reach panels that are gone.
    """

    def __init__(self, parent: QObject | None = None) -> None:
        super().__init__(parent)
        self._running: set[BackgroundCall] = set()
        self.closed = False

    def start(self, fn: Callable[[], object], *, done: Callable[[object], None] | None = None,
              failed: Callable[[str], None] | None = None,
              finished: Callable[[], None] | None = None) -> BackgroundCall:
        """Run ``fn`` in a thread; ``done(result)``, ``failed(message)`` and ``finished()``
        are called on the GUI thread (connected before it starts, so none is missed).
        After :meth:`shutdown` only ``finished`` still is: a caller may be waiting for it."""
        call = BackgroundCall(fn, self)
        for signal, slot in ((call.done, done), (call.failed, failed)):
            if slot is not None:
                signal.connect(lambda arg, slot=slot: None if self.closed else slot(arg))
        if finished is not None:
            call.finished.connect(finished)
        self._running.add(call)
        call.finished.connect(lambda: self._running.discard(call))
        call.start()
        return call

    def shutdown(self) -> None:
        """Wait for every call still running and ignore what they deliver (closing)."""
        self.closed = True
        for call in list(self._running):
            call.wait()
