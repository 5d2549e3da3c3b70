"""Small composites the flows need that py_trees does not have."""

from __future__ import annotations

from collections.abc import Iterator

import py_trees
from py_trees.behaviour import Behaviour
from py_trees.common import Status


class IfThenElse(py_trees.composites.Composite):
    """Ticks ``condition`` once when started, then only the branch it chose: ``then`` on
    SUCCESS, ``otherwise`` on FAILURE; returns the branch's status.

    Unlike a selector over ``[Sequence(condition, then), otherwise]``, a failure inside
    ``then`` does not fall through to ``otherwise``.
    """

    def __init__(self, name: str, condition: Behaviour, then: Behaviour, otherwise: Behaviour) -> None:
        super().__init__(name=name, children=[condition, then, otherwise])
        self._chosen: Behaviour | None = None

    def tick(self) -> Iterator[Behaviour]:
        condition, then, otherwise = self.children
        if self.status is not Status.RUNNING:
            for child in self.children:
                if child.status is not Status.INVALID:
                    child.stop(Status.INVALID)
            self._chosen = None
            self.initialise()
        if self._chosen is None:
            yield from condition.tick()
            if condition.status is Status.RUNNING:
                self.current_child = condition
                self.status = Status.RUNNING
                yield self
                return
            self._chosen = then if condition.status is Status.SUCCESS else otherwise
        self.current_child = self._chosen
        yield from self._chosen.tick()
        new_status = self._chosen.status
        if new_status is not Status.RUNNING:
            self.stop(new_status)
        self.status = new_status
        yield self
