"""Undo and redo: every edit of the layout is a :class:`LayoutCommand` on a ``QUndoStack``.

A command holds a list of ``core.edits.Change`` s and nothing else: redo applies them, undo
applies their inverse (``core.edits``). Qt's stack gives what users expect of Edit > Undo:
the texts ("Undo Move Spindle speed knob"), the clean state that drives the window's
modified marker, and the stack's index for autosave.

An edit that was already carried out live (a control dragged in the 3D view: the layout
follows the mouse) is pushed with ``applied=True``: the stack records it without doing it a
second time.
"""

from __future__ import annotations

from collections.abc import Sequence

from PySide6.QtGui import QUndoCommand, QUndoStack

from workbench.core.edits import Change, apply_changes, inverted
from workbench.core.scene import Layout

__all__ = ["LayoutCommand", "push_changes"]


class LayoutCommand(QUndoCommand):
    """An undoable edit: ``changes`` done on ``layout`` by redo, undone by undo."""

    def __init__(self, layout: Layout, text: str, changes: Sequence[Change],
                 applied: bool = False) -> None:
        super().__init__(text)
        self.layout = layout
        self.changes = list(changes)
        self._skip_first_redo = applied

    def redo(self) -> None:
        if self._skip_first_redo:
            self._skip_first_redo = False
            return
        apply_changes(self.layout, self.changes)

    def undo(self) -> None:
        apply_changes(self.layout, inverted(self.changes))


def push_changes(stack: QUndoStack, layout: Layout, text: str, changes: Sequence[Change],
                 applied: bool = False) -> bool:
    """Push an edit unless it changes nothing; returns True when something was pushed.

    Raises what ``apply_changes`` raises (ValueError, KeyError) if the layout refuses the
    edit; the stack is then unchanged.
    """
    if not changes:
        return False
    if not applied:
        apply_changes(layout, changes)  # refused edits raise here, before the stack sees them
    stack.push(LayoutCommand(layout, text, changes, applied=True))
    return True
