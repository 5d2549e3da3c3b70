"""When a selection is unsure: ask which one is meant, and take the answer, spoken or pointed.

A snap answer that is ``unsure`` (two candidates left close by the posterior) never reaches
the robot. A command that already said which ("pick the left big bolt") settles it; else,
with ``dialogue.confirm`` other than ``never``, the cell asks ("The left or the right big
bolt?", :mod:`skills.snap.question`) and takes either a spoken answer ("the left one", "the
big bolt") or a new gesture that is sure among the two; no answer within
``dialogue.confirm_timeout`` asks again; after ``MAX_QUESTIONS`` unanswered questions the cell
gives up and says so. With ``never`` an unsure selection is refused at once.
"""

from __future__ import annotations

from py_trees.common import Status

from modalities.speech import Utterance
from skills.snap.goal import SnapResult, TargetType
from skills.snap.posterior import Belief
from skills.snap.question import Question, answer, ask_which, declines
from trees.base import CellBehaviour
from trees.dialogue import AwaitingAnswer, spoken_class
from trees.keys import (
    INPUTS_DETECTIONS,
    INPUTS_UTTERANCE,
    SNAP_AMONG,
    SNAP_AREA,
    SNAP_GROUP,
    SNAP_TARGET,
    TASK_DECLINED,
    TASK_DIRECTION,
    TASK_FAILURE,
    TASK_QUESTION,
    TASK_SELECTED,
)

MAX_QUESTIONS = 2


class IsSure(CellBehaviour):
    """SUCCESS when ``/task/<into>`` is a sure selection, FAILURE when it is unsure.

    Blackboard: reads ``/task/object`` or ``/task/place``.
    """

    def __init__(self, into: str) -> None:
        self.into = into
        self.reads = (TASK_SELECTED[into],)
        super().__init__(f"Sure of the {into}?")

    def update(self) -> Status:
        result: SnapResult | None = self.read(TASK_SELECTED[self.into])
        if result is not None and not result.unsure:
            return self.done(f"{result.target_id} ({result.confidence:.2f})")
        return self.no("unsure: " + _pair(result))


class RefuseDoubt(CellBehaviour):
    """An unsure selection refused (``dialogue.confirm: never``): FAILURE, saying so.

    Blackboard: reads ``/task/object`` or ``/task/place``; writes ``/task/failure``.
    """

    writes = (TASK_FAILURE,)

    def __init__(self, into: str) -> None:
        self.into = into
        self.reads = (TASK_SELECTED[into],)
        super().__init__(f"Refuse an unsure {into}")

    def update(self) -> Status:
        return self.fail(self.p.cell.phrase("unsure_target", object=_noun(self, self.read(TASK_SELECTED[self.into]))))


class AskWhich(CellBehaviour):
    """Asks about the candidates that could be meant: which of the two most probable ("The
    left or the right big bolt?"), or, with only one against pointing at nothing, whether it
    is that one ("The big bolt?"); records the question as an event and narrows the gesture
    servers to what was asked about (``/snap/among``). SUCCESS once asked; FAILURE, saying
    why, when the operator declined an earlier question of this task ("no") or there is
    nothing to ask about.

    Blackboard: reads ``/task/object`` or ``/task/place``, ``/task/declined``; writes
    ``/task/question``, ``/task/failure``, ``/snap/target``, ``/snap/group``, ``/snap/area``,
    ``/snap/among``.
    """

    writes = (TASK_QUESTION, TASK_FAILURE, SNAP_TARGET, SNAP_GROUP, SNAP_AREA, SNAP_AMONG)

    def __init__(self, into: str) -> None:
        self.into = into
        self.reads = (TASK_SELECTED[into], TASK_DECLINED)
        super().__init__(f"Ask which {into}")

    def update(self) -> Status:
        cell = self.p.cell
        result: SnapResult | None = self.read(TASK_SELECTED[self.into])
        if self.read(TASK_DECLINED):
            return self.fail(cell.phrase("declined"))
        if result is None or not result.posterior:
            return self.fail(cell.phrase("unsure_target", object=_noun(self, result)))
        question = ask_which(result.posterior, cell.operator.position, _centre(self),
                             lambda c: _kind_noun(self, result, c))  # fmt: skip
        self.write(TASK_QUESTION, question)
        self.write(SNAP_TARGET, result.target)
        self.write(SNAP_GROUP, None)
        self.write(SNAP_AREA, None)
        self.write(SNAP_AMONG, question.ids)
        if question.kind == "class":
            text = cell.phrase("which_class", first=question.said[0], second=question.said[1])
        elif question.kind == "confirm":
            text = cell.phrase("confirm_target", object=_candidate_name(self, result, question.ids[0]))
        else:
            text = cell.phrase("which", first=question.said[0], second=question.said[1], object=question.noun)
        self.p.speaker.ask(text)
        self.p.events.record("question", text=text, by=question.kind,
                             options={w: i for w, i in question.options}, posterior=_posterior(result))  # fmt: skip
        return self.done(text)


class SaidWhich(CellBehaviour):
    """SUCCESS when the command already said which of the two is meant ("pick the left big
    bolt": ``/task/direction``): ``/task/<into>`` becomes that candidate, sure, and nothing
    is asked; FAILURE when it did not say, or what it said tells neither apart.

    Blackboard: reads ``/task/direction``, ``/inputs/detections``, ``/task/object`` or
    ``/task/place``; writes ``/task/object`` or ``/task/place``.
    """

    def __init__(self, into: str) -> None:
        self.into = into
        self.reads = (TASK_DIRECTION, INPUTS_DETECTIONS, TASK_SELECTED[into])
        self.writes: tuple[str, ...] = (TASK_SELECTED[into],)
        super().__init__(f"Said which {into}?")

    def update(self) -> Status:
        direction = self.read(TASK_DIRECTION)
        result: SnapResult | None = self.read(TASK_SELECTED[self.into])
        if direction is None:
            return self.no("the command said no direction")
        if result is None or not result.posterior:
            return self.no("no candidate to tell apart")
        question = ask_which(result.posterior, self.p.cell.operator.position, _centre(self), lambda c: c or "")
        chosen = answer(question, Utterance(direction, direction=direction))
        if chosen is None:
            return self.no(f"{direction!r} tells neither apart ({' or '.join(question.said)})")
        self.write(
            TASK_SELECTED[self.into], chosen_result(self, result, chosen, f"said {direction!r} with the command")
        )
        self.p.events.record("answer", text=direction, chosen=chosen)
        return self.done(f"{chosen}: said {direction!r}")


class ListenForChoice(AwaitingAnswer):
    """Waits for a spoken answer to ``/task/question``: SUCCESS when it chooses one of the
    options (``/task/<into>`` becomes that candidate, sure); FAILURE, saying so, on "no"
    (none of them is meant: ``/task/declined``, and nothing is asked again) or when no answer
    chooses one within ``dialogue.confirm_timeout``; RUNNING meanwhile.

    Blackboard: reads ``/inputs/utterance``, ``/inputs/detections``, ``/task/question``;
    writes ``/task/object`` or ``/task/place``, ``/task/failure``, ``/task/declined``.
    """

    def __init__(self, into: str) -> None:
        self.into = into
        self.reads = (INPUTS_UTTERANCE, INPUTS_DETECTIONS, TASK_QUESTION, TASK_SELECTED[into])
        self.writes: tuple[str, ...] = (TASK_FAILURE, TASK_DECLINED, TASK_SELECTED[into])
        super().__init__(f"Listen which {into}")

    def update(self) -> Status:
        question: Question = self.read(TASK_QUESTION)
        u = self.answer_heard()  # heard before the question: no answer
        chosen = answer(question, u) if u is not None else None
        if chosen is not None and u is not None:
            previous: SnapResult = self.read(TASK_SELECTED[self.into])
            why = f"answered {u.text!r} to which of {', '.join(question.ids)}"
            self.write(TASK_SELECTED[self.into], chosen_result(self, previous, chosen, why))
            self.p.events.record("answer", text=u.text, chosen=chosen)
            return self.done(f"{chosen}: {u.text!r}")
        if u is not None and declines(u):
            self.write(TASK_DECLINED, True)
            self.p.events.record("answer", text=u.text, chosen=None)
            return self.fail(self.p.cell.phrase("declined"))
        if self.timed_out():
            result = self.read(TASK_SELECTED[self.into])
            return self.fail(self.p.cell.phrase("unsure_target", object=_noun(self, result)))
        self.feedback_message = "waiting for " + " or ".join(question.said)
        return Status.RUNNING


def chosen_result(b: CellBehaviour, previous: SnapResult, chosen: str, why: str) -> SnapResult:
    """The chosen candidate of ``previous`` as a sure selection (where it is: from the
    detections, else where the posterior saw it)."""
    belief = next(c for c in previous.posterior if c.id == chosen)
    sure = (Belief(chosen, 1.0, belief.xy, belief.class_id),)
    if previous.target is TargetType.OBJECT:
        det = next((d for d in b.read(INPUTS_DETECTIONS) if d.instance_id == chosen), None)
        if det is not None:
            return SnapResult(chosen, TargetType.OBJECT, det.class_id, det.p_workplane, False, 1.0, "question",
                              previous.samples, posterior=sure, reason=why, arm=previous.arm,
                              gestured=previous.gestured)  # fmt: skip
    x, y = belief.xy
    return SnapResult(chosen, previous.target, belief.class_id, (x, y, 0.0), False, 1.0, "question",
                      previous.samples, posterior=sure, reason=why, arm=previous.arm,
                      gestured=previous.gestured)  # fmt: skip


def _centre(b: CellBehaviour) -> tuple[float, float]:
    return b.p.cell.board.size[0] / 2, b.p.cell.board.size[1] / 2


def _pair(result: SnapResult | None) -> str:
    if result is None:
        return "nothing selected"
    return " or ".join(f"{b.id} {b.p:.2f}" for b in result.posterior[:2])


def _posterior(result: SnapResult) -> dict[str, float]:
    return {b.id: round(b.p, 3) for b in result.posterior}


def _kind_noun(b: CellBehaviour, result: SnapResult | None, class_id: str | None) -> str:
    """How a candidate of ``result`` is said: "area" for areas, else its class ("big bolt")."""
    if result is not None and result.target is TargetType.AREA:
        return "area"
    return spoken_class(b.p, class_id)


def _candidate_name(b: CellBehaviour, result: SnapResult, candidate: str) -> str:
    """How one candidate of ``result`` is said: an area by its name ("left area"), an object
    by its class ("big bolt")."""
    if result.target is TargetType.AREA:
        area = b.p.cell.areas.get(candidate)
        return area.names[0] if area is not None else candidate.replace("_", " ")
    return spoken_class(b.p, next((c.class_id for c in result.posterior if c.id == candidate), result.class_id))


def _noun(b: CellBehaviour, result: SnapResult | None) -> str:
    return _kind_noun(b, result, result.class_id if result is not None else None)
