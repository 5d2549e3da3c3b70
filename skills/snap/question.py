"""Asking which of two close candidates the operator means, and reading the answer.

Only candidates that could be meant are offered (posterior at least ``COULD_BE_MEANT``; the
most probable always). Two or more: the two most probable are told apart the way the
operator sees them: by class when their classes differ ("The big bolt or the small
bolt?"), else left and right (the operator's own, who faces the camera across the board) or
near and far, whichever separates them more. One (the rest of the doubt is "nothing": the
operator may point at none of them): a yes/no question ("The big bolt?"). The answer is a
direction ("the left one"), a class, an area's name, or for the yes/no question "yes";
anything else answers nothing ("no" declines, see :func:`declines`).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

from modalities.speech import Utterance
from skills.snap.posterior import Belief

XY = tuple[float, float]
OPPOSITE = {"left": "right", "right": "left", "near": "far", "far": "near"}
COULD_BE_MEANT = 0.01  # a candidate less probable than this is not offered in a question


@dataclass(frozen=True)
class Question:
    """Which of ``options`` is meant: (what answers it, candidate id), in the order asked.

    Attributes:
        kind: ``side`` (options answered by left, right), ``depth`` (near, far), ``class``
            (by the class ids) or ``confirm`` (one candidate, answered by yes, its class or
            its area's name).
        said: how each option is said ("left", "big bolt").
        noun: what both are ("big bolt", "area"), for ``side`` and ``depth``; the
            candidate's class for ``confirm``.
    """

    kind: str
    options: tuple[tuple[str, str], ...]
    said: tuple[str, ...]
    noun: str = ""

    @property
    def ids(self) -> tuple[str, ...]:
        """The candidates asked about, each once, in the order asked."""
        return tuple(dict.fromkeys(i for _, i in self.options))


def ask_which(
    beliefs: Sequence[Belief], operator_xy: XY, board_centre: XY, noun: Callable[[str | None], str]
) -> Question:
    """The question about the candidates of ``beliefs`` that could be meant (most probable
    first): which of the two most probable, or, with one, whether it is that one.

    Args:
        operator_xy: where the operator stands (workplane x, y): their forward is towards
            ``board_centre``, their right is that turned clockwise.
        noun: the spoken name of a class id (None: of the candidates' kind, e.g. "area").

    Raises:
        ValueError: no candidate at all (nothing to ask about).
    """
    offered = could_be_meant(beliefs)
    if not offered:
        raise ValueError("a question needs a candidate, got none")
    if len(offered) == 1:
        a = offered[0]
        by_class = ((a.class_id, a.id),) if a.class_id is not None else ()
        return Question("confirm", (("yes", a.id), *by_class), (noun(a.class_id),), noun(a.class_id))
    a, b = offered[0], offered[1]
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


def could_be_meant(beliefs: Sequence[Belief]) -> tuple[Belief, ...]:
    """The most probable of ``beliefs`` (sorted, most probable first) and every other one at
    least ``COULD_BE_MEANT``."""
    return tuple(b for k, b in enumerate(beliefs) if k == 0 or b.p >= COULD_BE_MEANT)


def declines(u: Utterance) -> bool:
    """True when ``u`` answers a question with "no": none of what was offered is meant."""
    return u.answer == "no"


def answer(question: Question, u: Utterance) -> str | None:
    """The candidate id ``u`` chooses, or None when it chooses none of the options."""
    chosen = dict(question.options)
    if question.kind == "confirm":
        only = question.ids[0]
        if u.answer == "yes" or (u.object_class is not None and u.object_class in chosen) or u.area == only:
            return only
        return None
    if question.kind == "class":
        return chosen.get(u.object_class or "")
    if u.direction in chosen:
        return chosen[u.direction]
    if u.area is not None and u.area in question.ids:  # an area answered by its name
        return u.area
    return None
