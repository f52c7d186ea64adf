"""The results table: one row per interaction point, one column per manikin.

Each cell shows the status word of that point for that manikin (``ok``, ``warning``,
``problem``) on the status colour the 3D markers use, with the reason as its tooltip. A cell
an edit has made stale is grey and says so. Clicking a column header sorts the points by
severity for that manikin (worst first on the second click); the row headers name the
points and follow the sort.

The model reads a :class:`~workbench.core.results_model.ResultsModel` and the layout's points
and manikins, and resets when either changes; the view only sorts and selects.
"""

from __future__ import annotations

from PySide6.QtCore import (
    QAbstractTableModel,
    QItemSelectionModel,
    QModelIndex,
    QPersistentModelIndex,
    QSortFilterProxyModel,
    Qt,
    Signal,
)
from PySide6.QtGui import QFont, QPen
from PySide6.QtWidgets import (
    QAbstractItemView,
    QHeaderView,
    QStyle,
    QStyledItemDelegate,
    QStyleOptionViewItem,
    QTableView,
    QWidget,
)

from workbench.core.results_model import ResultsModel
from workbench.core.scene import Layout, connect_all, disconnect_all
from workbench.render import colours
from workbench.ui.palette import qcolor, severity_colour, text_colour
from workbench.ui.throttle import Throttle

__all__ = [
    "MANIKIN_ID_ROLE",
    "POINT_ID_ROLE",
    "SEVERITY_RANK_ROLE",
    "ResultsTable",
    "ResultsTableModel",
]

#: The sort key of a cell: 0 ok, 1 warning, 2 problem; -1 no result, -0.5 stale.
SEVERITY_RANK_ROLE = Qt.ItemDataRole.UserRole + 1
#: The point id of a row and the manikin id of a column (any cell of them).
POINT_ID_ROLE = Qt.ItemDataRole.UserRole + 2
MANIKIN_ID_ROLE = Qt.ItemDataRole.UserRole + 3

_STALE_TEXT = "stale"
_NO_RESULT_TEXT = "-"

_Index = QModelIndex | QPersistentModelIndex


#: Milliseconds between redraws of the table while its cells keep changing.
REFRESH_INTERVAL_MS = 100


class ResultsTableModel(QAbstractTableModel):
    """Points x manikins of the current results (Qt's table model).

    Parameters
    ----------
    layout : Layout
    state : ResultsModel
    parent : QObject, optional
    """

    def __init__(self, layout: Layout, state: ResultsModel, parent=None) -> None:
        super().__init__(parent)
        self._state = state
        self._layout = layout
        self._points: tuple[str, ...] = ()
        self._manikins: tuple[str, ...] = ()
        self._connections: list[tuple] = []
        self._redraw_throttle = Throttle(self._redraw, REFRESH_INTERVAL_MS, self)
        state.changed.connect(self._refresh)
        self.set_layout(layout)

    def set_layout(self, layout: Layout) -> None:
        self.close_model()
        self._layout = layout
        ev = layout.events
        self._connections += connect_all(
            (signal, self._on_layout_change)
            for signal in (ev.point_added, ev.point_removed, ev.point_changed,
                           ev.manikin_added, ev.manikin_removed, ev.manikin_changed))
        self._reset()

    def close_model(self) -> None:
        disconnect_all(self._connections)

    def _on_layout_change(self, _item_id: str) -> None:
        self._refresh()

    def _refresh(self) -> None:
        """Redraw the cells; a reset only when rows or columns come or go (a reset drops
        the view's selection and scrolling, and costs a control's drag its frame rate).

        Redraws come at most every :data:`REFRESH_INTERVAL_MS` (the sorted view re-sorts
        at each one): a drag edits at every mouse move, a table is read at human speed.
        """
        if self._points != self._layout.point_ids or \
                self._manikins != self._state.manikin_ids:
            self._redraw_throttle.cancel()
            self._reset()
            return
        self._redraw_throttle()

    def _redraw(self) -> None:
        if self._points != self._layout.point_ids or \
                self._manikins != self._state.manikin_ids:
            self._reset()
            return
        if self._points and self._manikins:
            self.dataChanged.emit(self.index(0, 0),
                                  self.index(len(self._points) - 1, len(self._manikins) - 1))
            self.headerDataChanged.emit(Qt.Orientation.Vertical, 0, len(self._points) - 1)

    def _reset(self) -> None:
        self.beginResetModel()
        self._points = self._layout.point_ids
        self._manikins = self._state.manikin_ids
        self.endResetModel()

    # -- ids ------------------------------------------------------------------------------
    @property
    def point_ids(self) -> tuple[str, ...]:
        """The rows' point ids, in the layout's order."""
        return self._points

    @property
    def manikin_ids(self) -> tuple[str, ...]:
        """The columns' manikin ids."""
        return self._manikins

    def point_id(self, row: int) -> str:
        return self._points[row]

    def manikin_id(self, column: int) -> str:
        return self._manikins[column]

    def index_of(self, point_id: str, manikin_id: str) -> QModelIndex:
        """The model index of a cell (invalid if either id is not shown)."""
        try:
            return self.index(self._points.index(point_id), self._manikins.index(manikin_id))
        except ValueError:
            return QModelIndex()

    # -- Qt's model interface -------------------------------------------------------------
    def rowCount(self, parent: _Index = QModelIndex()) -> int:  # noqa: B008
        return 0 if parent.isValid() else len(self._points)

    def columnCount(self, parent: _Index = QModelIndex()) -> int:  # noqa: B008
        return 0 if parent.isValid() else len(self._manikins)

    def headerData(self, section: int, orientation: Qt.Orientation,
                   role: int = Qt.ItemDataRole.DisplayRole):
        if orientation == Qt.Orientation.Horizontal:
            if not 0 <= section < len(self._manikins):
                return None
            mid = self._manikins[section]
            if role == Qt.ItemDataRole.DisplayRole:
                return mid
            if role == Qt.ItemDataRole.ToolTipRole:
                return self._state.manikin_label(mid)
            return None
        if not 0 <= section < len(self._points):
            return None
        pid = self._points[section]
        if role == Qt.ItemDataRole.DisplayRole:
            try:
                return self._layout.point(pid).label or pid
            except KeyError:
                return pid
        if role == Qt.ItemDataRole.ToolTipRole:
            return pid
        return None

    def data(self, index: _Index, role: int = Qt.ItemDataRole.DisplayRole):
        if not index.isValid():
            return None
        pid, mid = self._points[index.row()], self._manikins[index.column()]
        if role == POINT_ID_ROLE:
            return pid
        if role == MANIKIN_ID_ROLE:
            return mid
        has = self._state.has_cell(pid, mid)  # typed: a drag's cell is not made a dict here
        stale = has and self._state.is_stale(pid, mid)
        status = self._state.status(pid, mid)
        if role == Qt.ItemDataRole.DisplayRole:
            if not has:
                return _NO_RESULT_TEXT
            return _STALE_TEXT if stale else status
        if role == SEVERITY_RANK_ROLE:
            if not has:
                return -1.0
            if stale:
                return -0.5
            return float(colours.SEVERITY_ORDER.index(status)) if status in \
                colours.SEVERITY_ORDER else -1.0
        if role == Qt.ItemDataRole.BackgroundRole:
            return None if not has else severity_colour(status)
        if role == Qt.ItemDataRole.ForegroundRole:
            return None if not has else text_colour(severity_colour(status))
        if role == Qt.ItemDataRole.ToolTipRole:
            if not has:
                return "not analysed yet: Analysis > Run"
            reason = self._state.reason(pid, mid)
            if stale:
                return f"changed since the analysis (run it again); it said: {reason}"
            return f"{status}: {reason}"
        if role == Qt.ItemDataRole.TextAlignmentRole:
            return Qt.AlignmentFlag.AlignCenter
        if role == Qt.ItemDataRole.FontRole and stale:
            font = QFont()
            font.setItalic(True)
            return font
        return None


class _StatusDelegate(QStyledItemDelegate):
    """Draws a selected cell in its status colour with a frame round it: the usual
    selection fill would hide the one thing the cell is there to show."""

    def paint(self, painter, option, index) -> None:
        opt = QStyleOptionViewItem(option)
        selected = bool(opt.state & QStyle.StateFlag.State_Selected)
        opt.state &= ~(QStyle.StateFlag.State_Selected | QStyle.StateFlag.State_HasFocus)
        super().paint(painter, opt, index)
        if selected:
            painter.save()
            pen = QPen(qcolor(colours.HIGHLIGHT_RGB).darker(115))  # the 3D view's selection
            pen.setWidth(3)
            painter.setPen(pen)
            painter.drawRect(opt.rect.adjusted(1, 1, -2, -2))
            painter.restore()


class ResultsTable(QTableView):
    """The sortable view of a :class:`ResultsTableModel` (through a ``QSortFilterProxyModel``).

    Emits :attr:`cell_selected` with ``(point id, manikin id)`` when the current cell
    changes, whatever the sort order.
    """

    cell_selected = Signal(str, str)

    def __init__(self, layout: Layout, state: ResultsModel,
                 parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.results_model = ResultsTableModel(layout, state, self)
        self.proxy = QSortFilterProxyModel(self)
        self.proxy.setSourceModel(self.results_model)
        self.proxy.setSortRole(SEVERITY_RANK_ROLE)
        self.setModel(self.proxy)
        self._delegate = _StatusDelegate(self)
        self.setItemDelegate(self._delegate)
        self.setSortingEnabled(True)
        self.sortByColumn(-1, Qt.SortOrder.AscendingOrder)  # layout order until a click
        self.horizontalHeader().setSortIndicatorShown(True)
        self.horizontalHeader().setSectionResizeMode(QHeaderView.ResizeMode.Stretch)
        self.verticalHeader().setSectionResizeMode(QHeaderView.ResizeMode.ResizeToContents)
        self.setSelectionMode(QAbstractItemView.SelectionMode.SingleSelection)
        self.setSelectionBehavior(QAbstractItemView.SelectionBehavior.SelectItems)
        self.setEditTriggers(QAbstractItemView.EditTrigger.NoEditTriggers)
        self.setMinimumHeight(120)
        self._emitting = True
        self.selectionModel().currentChanged.connect(self._on_current)
        self.results_model.modelReset.connect(self._on_reset)
        self._current: tuple[str, str] | None = None

    def set_layout(self, layout: Layout) -> None:
        self._current = None
        self.results_model.set_layout(layout)

    def close_model(self) -> None:
        self.results_model.close_model()

    # -- reading what is shown (in the view's order) -------------------------------------
    def shown_points(self) -> list[str]:
        """The point ids of the rows, top to bottom, as currently sorted."""
        return [self.proxy.index(r, 0).data(POINT_ID_ROLE) for r in range(self.proxy.rowCount())]

    def shown_cell(self, point_id: str, manikin_id: str, role=Qt.ItemDataRole.DisplayRole):
        """What the cell of a point and a manikin shows in ``role``."""
        return self.proxy.mapFromSource(
            self.results_model.index_of(point_id, manikin_id)).data(role)

    # -- selection ----------------------------------------------------------------------
    def select_cell(self, point_id: str, manikin_id: str, emit: bool = True) -> bool:
        """Make a cell current (and selected); False if it is not in the table."""
        index = self.proxy.mapFromSource(self.results_model.index_of(point_id, manikin_id))
        if not index.isValid():
            return False
        self._emitting = emit
        try:
            self.selectionModel().setCurrentIndex(
                index, QItemSelectionModel.SelectionFlag.ClearAndSelect)
            self.scrollTo(index)
        finally:
            self._emitting = True
        return True

    def _on_current(self, current: QModelIndex, _previous: QModelIndex) -> None:
        if not current.isValid():
            return
        ids = (current.data(POINT_ID_ROLE), current.data(MANIKIN_ID_ROLE))
        self._current = ids
        if self._emitting:
            self.cell_selected.emit(*ids)

    def _on_reset(self) -> None:
        # Keep the cell selected across a reset (new results, an edit) when it still exists.
        if self._current is not None:
            self.select_cell(*self._current, emit=False)
