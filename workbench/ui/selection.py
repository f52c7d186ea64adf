"""The selection the panels share: which results cell (point x manikin) is selected, shown
alike in the details, the table, the scene tree, the properties and the 3D view, with the
seed paper's stages of its hand to step through.

A click anywhere (a table cell, a point in the tree, a marker in the view, a manikin in its
panel) ends here, and every panel is told from here without re-emitting: no panel knows
another.
"""

from __future__ import annotations

import logging

from workbench.core.hand_pose import HandPose, step_poses
from workbench.core.results_model import ResultsModel
from workbench.core.scene import Layout, ManikinPlacement
from workbench.ui.details_panel import DetailsPanel
from workbench.ui.editing import item_label
from workbench.ui.manikin_panel import ManikinPanel
from workbench.ui.messages import Messages
from workbench.ui.properties_panel import PropertiesPanel
from workbench.ui.results_table import ResultsTable
from workbench.ui.scene_tree import SceneTree
from workbench.ui.viewport import Viewport

__all__ = ["SelectionController"]

log = logging.getLogger(__name__)


class SelectionController:
    """The selected cell and what every panel shows of it.

    Parameters
    ----------
    results : ResultsModel
        The results on show, for the layout on show.
    tree, table, details, properties, manikins, viewport
        The panels that show the selection.
    messages : Messages
    """

    def __init__(self, results: ResultsModel, *, tree: SceneTree, table: ResultsTable,
                 details: DetailsPanel, properties: PropertiesPanel, manikins: ManikinPanel,
                 viewport: Viewport, messages: Messages) -> None:
        self.results, self.tree, self.table, self.details = results, tree, table, details
        self.properties, self.manikins, self.viewport = properties, manikins, viewport
        self.messages = messages
        details.part_name = lambda part_id: item_label(self.layout, "part", part_id)
        #: ``(point id, manikin id)`` of the selected cell, or None.
        self.selected_cell: tuple[str, str] | None = None
        #: (point, manikin, side) -> ((the point, the manikin), its stage postures)
        self._stage_cache: dict[tuple, tuple] = {}
        results.changed.connect(self._on_results_changed)

    @property
    def layout(self) -> Layout:
        return self.results.layout

    # -- the selected cell --------------------------------------------------------------
    def select_cell(self, point_id: str, manikin_id: str, frame: bool = True) -> None:
        """Select a results cell: its details, its point in the tree and the 3D view, and
        the manikin's posture there, framed (``frame``: the camera moves to it; not when
        the same cell is only refreshed by new results)."""
        self.selected_cell = (point_id, manikin_id)
        self.viewport.legend.follow_manikin(manikin_id)
        cell = self.results.cell(point_id, manikin_id)
        stale = self.results.is_stale(point_id, manikin_id)
        self.details.show_cell(cell, item_label(self.layout, "point", point_id),
                               self.results.manikin_label(manikin_id), stale)
        self.tree.select("point", point_id)
        self.properties.show_item("point", point_id)
        self._offer_stages()
        self.table.select_cell(point_id, manikin_id, emit=False)
        try:
            self.viewport.highlight(point_id)
            if cell is not None and not stale:
                self.viewport.show_posture(point_id, manikin_id, frame=frame)
            else:
                self.viewport.clear_posture()
        except (KeyError, ValueError) as exc:  # a manikin the layout does not have (the
            # default family), a posture the results do not give as three numbers
            self.messages.status(f"posture not shown: {exc}", 8000)

    def _on_results_changed(self) -> None:
        """An edit (an undo, a redo) made the selected cell stale: the details say so at
        once and its old posture goes, not when the next analysis arrives. A live cell (a
        drag) is drawn by the drag itself."""
        sel = self.selected_cell
        if sel is None or self.results.is_live(*sel) or self.details.showing_stale:
            return
        if self.results.is_stale(*sel):
            self.select_cell(*sel, frame=False)

    def refresh(self) -> None:
        """New results: the selected cell shows them, where it is (not framed again)."""
        if self.selected_cell is not None:
            self.select_cell(*self.selected_cell, frame=False)

    def note(self, point_id: str, manikin_id: str) -> None:
        """Make a cell the selected one and show its point in the tree, drawing nothing
        else (a drag draws the posture itself, at every move)."""
        self.selected_cell = (point_id, manikin_id)
        self.tree.select("point", point_id)

    def clear(self) -> None:
        """Another document: nothing is selected, and no stages are known."""
        self.selected_cell = None
        self._stage_cache.clear()
        self.details.show_cell(None)
        self.viewport.legend.follow_manikin(None)

    def current_manikin(self) -> str | None:
        """The manikin whose posture is on show (the selected cell's, else the manikin
        panel's, else the first)."""
        ids = self.results.manikin_ids
        if self.selected_cell is not None and self.selected_cell[1] in ids:
            return self.selected_cell[1]
        chosen = self.manikins.selected_id()
        if chosen in ids:
            return chosen
        return ids[0] if ids else None

    # -- what a session keeps of it -----------------------------------------------------
    def view_state(self) -> dict:
        """The camera and the selected cell, as a session file keeps them."""
        view: dict = {"camera": self.viewport.camera_state()}
        if self.selected_cell is not None:
            view["selected"] = list(self.selected_cell)
        return view

    def restore_view(self, view: dict) -> None:
        """A session's selected cell (if its results have it), then its camera: the saved
        camera wins over the framing of the selection."""
        selected = view.get("selected")
        if isinstance(selected, list) and len(selected) == 2 \
                and self.results.cell(*map(str, selected)) is not None:
            self.select_cell(str(selected[0]), str(selected[1]))
        camera = view.get("camera")
        if camera:
            self.viewport.set_camera_state(camera)

    # -- clicks in the panels -----------------------------------------------------------
    def show_point(self, point_id: str) -> None:
        """A point without a cell (no results yet, or just tagged): the tree, the
        properties and the 3D view show it."""
        self.tree.select("point", point_id)
        self.properties.show_item("point", point_id)
        self.viewport.highlight(point_id)

    def on_tree_selected(self, kind: str, item_id: str) -> None:
        self.properties.show_item(kind, item_id)
        if kind == "manikin":
            self.manikins.select(item_id)
        if kind != "point":
            return
        if self.results.results is not None and self.results.manikin_ids:
            manikin = self.selected_cell[1] if self.selected_cell else None
            if manikin not in self.results.manikin_ids:
                manikin = self.results.manikin_ids[0]
            self.select_cell(item_id, manikin)
        else:
            self.viewport.highlight(item_id)

    def on_point_clicked(self, point_id: str) -> None:
        manikin = self.current_manikin()
        if self.results.results is not None and manikin is not None:
            self.select_cell(point_id, manikin)
        else:
            self.show_point(point_id)

    def on_manikin_selected(self, manikin_id: str) -> None:
        self.properties.show_item("manikin", manikin_id)
        self.viewport.legend.follow_manikin(manikin_id)
        if self.selected_cell is not None and manikin_id in self.results.manikin_ids:
            self.select_cell(self.selected_cell[0], manikin_id)

    # -- the algorithm's stages for the selected cell -----------------------------------
    def _offer_stages(self) -> None:
        """The stages of the selected cell's hand, for the details panel to step through;
        computed once per point and manikin as they are (a stale cell has none)."""
        from workbench.core.stages import stage_postures

        side = self.details.shown_hand.get("hand")
        if self.details.cell is None or self.selected_cell is None \
                or self.results.is_stale(*self.selected_cell) or side not in ("right", "left"):
            self.details.set_stages([])
            return
        point_id, manikin_id = self.selected_cell
        key = (point_id, manikin_id, side)
        stamp = (self.layout.point(point_id), self._manikin_item(manikin_id))
        cached = self._stage_cache.get(key)
        if cached is None or cached[0] != stamp:
            try:
                stages = stage_postures(self.layout, point_id, manikin_id, side)
            except (KeyError, ValueError) as exc:
                log.info("no stages for %s/%s: %s", point_id, manikin_id, exc)
                stages = []
            cached = (stamp, stages)
            self._stage_cache[key] = cached
        self.details.set_stages(cached[1])

    def _manikin_item(self, manikin_id: str) -> ManikinPlacement | str:
        try:
            return self.layout.manikin(manikin_id)
        except KeyError:
            return manikin_id

    def show_motion_step(self, index: int) -> None:
        """Draw the selected cell's arm(s) at step ``index`` of its task (the details
        panel's player), or the analysed posture (-1)."""
        if self.selected_cell is None:
            return
        point_id, manikin_id = self.selected_cell
        cell = self.results.cell(point_id, manikin_id)
        scene = self.viewport.scene
        try:
            if index < 0 or cell is None:
                scene.show_posture(point_id, manikin_id)
            else:
                steps = step_poses(cell)
                scene.show_hands(point_id, manikin_id, steps[min(index, len(steps) - 1)],
                                 cell.get("status"))
        except (KeyError, ValueError) as exc:  # MotionError is a ValueError
            self.messages.status(f"task step not shown: {exc}", 8000)
            return
        self.viewport.request_render()

    def show_stage(self, index: int) -> None:
        """Draw the posture after stage ``index`` (0-3) of the seed paper's algorithm, or
        the analysed result (-1), for the selected cell's hand on show."""
        if self.selected_cell is None:
            return
        point_id, manikin_id = self.selected_cell
        side = self.details.shown_hand.get("hand")
        scene = self.viewport.scene
        try:
            if index < 0:
                scene.show_posture(point_id, manikin_id,
                                   side if side in ("right", "left") else None)
            else:
                cell = self.results.cell(point_id, manikin_id) or {}
                scene.show_hands(point_id, manikin_id,
                                 [HandPose.of_dict(self.details.stages[index])],
                                 cell.get("status"))
        except (KeyError, IndexError, ValueError) as exc:
            self.messages.status(f"stage not shown: {exc}", 8000)
            return
        self.viewport.request_render()
