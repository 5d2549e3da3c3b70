"""Asking which of two close candidates the operator means, and reading the answer.

The two most probable candidates of an unsure selection are told apart the way the
operator sees them: by class when their classes differ ("The big bolt or the small
bolt?"), else left and right (the operator's own, who faces the camera across the board) or
near and far, whichever separates them more. The answer is a direction ("the left one"),
a class, or an area's name; anything else answers nothing.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

from modalities.speech import Utterance
from skills.snap.posterior import Belief

XY = tuple[float, float]
OPPOSITE = {"left": "right", "right": "left", "near": "far", "far": "near"}


@dataclass(frozen=True)
class Question:
    """Which of ``options`` is meant: (what answers it, candidate id), in the order asked.

    Attributes:
        kind: ``side`` (options answered by left, right), ``depth`` (near, far) or ``class``
            (by the class ids).
        said: how each option is said ("left", "big bolt").
        noun: what both are ("big bolt", "area"), for ``side`` and ``depth``.
    """

    kind: str
    options: tuple[tuple[str, str], ...]
    said: tuple[str, ...]
    noun: str = ""

    @property
    def ids(self) -> tuple[str, ...]:
        return tuple(i for _, i in self.options)


def ask_which(
    beliefs: Sequence[Belief], operator_xy: XY, board_centre: XY, noun: Callable[[str | None], str]
) -> Question:
    """The question telling the two most probable of ``beliefs`` apart.

    Args:
        operator_xy: where the operator stands (workplane x, y): their forward is towards
            ``board_centre``, their right is that turned clockwise.
        noun: the spoken name of a class id (None: of the candidates' kind, e.g. "area").

    Raises:
        ValueError: fewer than two candidates.
    """
    if len(beliefs) < 2:
        raise ValueError(f"a question needs two candidates, got {len(beliefs)}")
    a, b = beliefs[0], beliefs[1]
    if a.class_id != b.class_id and a.class_id is not None and b.class_id is not None:
        return Question("class", ((a.class_id, a.id), (b.class_id, b.id)), (noun(a.class_id), noun(b.class_id)))
    fx, fy = board_centre[0] - operator_xy[0], board_centre[1] - operator_xy[1]
    norm = math.hypot(fx, fy) or 1.0
    forward = (fx / norm, fy / norm)
    right = (forward[1], -forward[0])
    dx, dy = b.xy[0] - a.xy[0], b.xy[1] - a.xy[1]
    along_right = dx * right[0] + dy * right[1]  # b is this far to the operator's right of a
    along_forward = dx * forward[0] + dy * forward[1]  # ... and this far away from them
    if abs(along_right) >= abs(along_forward):
        first, second = (a, b) if along_right > 0 else (b, a)  # the left one first
        return Question("side", (("left", first.id), ("right", second.id)), ("left", "right"), noun(a.class_id))
    first, second = (a, b) if along_forward > 0 else (b, a)  # the near one first
    return Question("depth", (("near", first.id), ("far", second.id)), ("near", "far"), noun(a.class_id))


def answer(question: Question, u: Utterance) -> str | None:
    """The candidate id ``u`` chooses, or None when it chooses none of the options."""
    chosen = dict(question.options)
    if question.kind == "class":
        return chosen.get(u.object_class or "")
    if u.direction in chosen:
        return chosen[u.direction]
    if u.area is not None and u.area in question.ids:  # an area answered by its name
        return u.area
    return None
