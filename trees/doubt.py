"""When a selection is unsure: ask which one is meant, and take the answer, spoken or pointed.

A snap answer that is ``unsure`` (two candidates left close by the posterior) never reaches
the robot. With ``dialogue.confirm`` other than ``never`` the cell asks ("The left or the
right big bolt?", :mod:`skills.snap.question`) and takes either a spoken answer ("the left
one", "the big bolt") or a new gesture that is sure among the two; no answer within
``dialogue.confirm_timeout`` asks again; after ``MAX_QUESTIONS`` unanswered questions the cell
gives up and says so. With ``never`` an unsure selection is refused at once.
"""

from __future__ import annotations

from py_trees.common import Status

from modalities.speech import Utterance
from skills.snap.goal import SnapResult, TargetType
from skills.snap.posterior import Belief
from skills.snap.question import Question, answer, ask_which
from trees.base import CellBehaviour
from trees.dialogue import spoken_class

MAX_QUESTIONS = 2


class IsSure(CellBehaviour):
    """SUCCESS when ``/task/<into>`` is a sure selection, FAILURE when it is unsure.

    Blackboard: reads ``/task/object`` or ``/task/place``.
    """

    def __init__(self, into: str) -> None:
        self.into = into
        self.reads = (f"/task/{into}",)
        super().__init__(f"Sure of the {into}?")

    def update(self) -> Status:
        result: SnapResult | None = self.bb.get(f"/task/{self.into}")
        if result is not None and not result.unsure:
            return self.done(f"{result.target_id} ({result.confidence:.2f})")
        return self.no("unsure: " + _pair(result))


class RefuseDoubt(CellBehaviour):
    """An unsure selection refused (``dialogue.confirm: never``): FAILURE, saying so.

    Blackboard: reads ``/task/object`` or ``/task/place``; writes ``/task/failure``.
    """

    writes = ("/task/failure",)

    def __init__(self, into: str) -> None:
        self.into = into
        self.reads = (f"/task/{into}",)
        super().__init__(f"Refuse an unsure {into}")

    def update(self) -> Status:
        return self.fail(self.p.cell.phrase("unsure_target", object=_noun(self, self.bb.get(f"/task/{self.into}"))))


class AskWhich(CellBehaviour):
    """Asks which of the two most probable candidates is meant ("The left or the right big
    bolt?"), records the question as an event, and narrows the gesture servers to the two
    (``/snap/among``). Always SUCCESS.

    Blackboard: reads ``/task/object`` or ``/task/place``; writes ``/task/question``,
    ``/snap/target``, ``/snap/group``, ``/snap/area``, ``/snap/among``.
    """

    writes = ("/task/question", "/snap/target", "/snap/group", "/snap/area", "/snap/among")

    def __init__(self, into: str) -> None:
        self.into = into
        self.reads = (f"/task/{into}",)
        super().__init__(f"Ask which {into}")

    def update(self) -> Status:
        cell = self.p.cell
        result: SnapResult = self.bb.get(f"/task/{self.into}")
        centre = (cell.board.size[0] / 2, cell.board.size[1] / 2)
        question = ask_which(result.posterior, cell.operator.position, centre, lambda c: _kind_noun(self, result, c))
        self.bb.set("/task/question", question)
        self.bb.set("/snap/target", result.target)
        self.bb.set("/snap/group", None)
        self.bb.set("/snap/area", None)
        self.bb.set("/snap/among", question.ids)
        if question.kind == "class":
            text = cell.phrase("which_class", first=question.said[0], second=question.said[1])
        else:
            text = cell.phrase("which", first=question.said[0], second=question.said[1], object=question.noun)
        self.p.speaker.ask(text)
        self.p.events.record("question", text=text, kind=question.kind,
                             options={w: i for w, i in question.options}, posterior=_posterior(result))  # fmt: skip
        return self.done(text)


class ListenForChoice(CellBehaviour):
    """Waits for a spoken answer to ``/task/question``: SUCCESS when it chooses one of the
    options (``/task/<into>`` becomes that candidate, sure); FAILURE when no answer chooses
    one within ``dialogue.confirm_timeout`` ("no" chooses none); RUNNING meanwhile.

    Blackboard: reads ``/inputs/utterance``, ``/inputs/detections``, ``/task/question``;
    writes ``/task/object`` or ``/task/place``, ``/task/failure``.
    """

    def __init__(self, into: str) -> None:
        self.into = into
        self.reads = ("/inputs/utterance", "/inputs/detections", "/task/question", f"/task/{into}")
        self.writes: tuple[str, ...] = ("/task/failure", f"/task/{into}")
        super().__init__(f"Listen which {into}")
        self._until = 0.0

    def initialise(self) -> None:
        self._until = self.p.clock() + self.p.cell.dialogue.confirm_timeout_s

    def update(self) -> Status:
        question: Question = self.bb.get("/task/question")
        u: Utterance | None = self.bb.get("/inputs/utterance")
        chosen = answer(question, u) if u is not None else None
        if chosen is not None and u is not None:
            previous: SnapResult = self.bb.get(f"/task/{self.into}")
            self.bb.set(f"/task/{self.into}", self._result(previous, chosen, u.text))
            self.p.events.record("answer", text=u.text, chosen=chosen)
            return self.done(f"{chosen}: {u.text!r}")
        if self.p.clock() >= self._until:
            result = self.bb.get(f"/task/{self.into}")
            return self.fail(self.p.cell.phrase("unsure_target", object=_noun(self, result)))
        self.feedback_message = "waiting for " + " or ".join(question.said)
        return Status.RUNNING

    def _result(self, previous: SnapResult, chosen: str, text: str) -> SnapResult:
        """The chosen candidate as a sure selection (where it is, from the detections or the
        cell's areas)."""
        why = f"answered {text!r} to which of {', '.join(b.id for b in previous.posterior[:2])}"
        belief = next(b for b in previous.posterior if b.id == chosen)
        if previous.target is TargetType.OBJECT:
            det = next((d for d in self.bb.get("/inputs/detections") if d.instance_id == chosen), None)
            to_wp = self.p.cell.robot.base_from_workplane.inverse()
            if det is not None:
                x, y, z = (float(v) for v in to_wp.apply(det.p_base))
                sure = (Belief(chosen, 1.0, belief.xy, det.class_id),)
                return SnapResult(chosen, TargetType.OBJECT, det.class_id, det.p_base, (x, y, z), False, 1.0,
                                  "question", previous.samples, posterior=sure, reason=why)  # fmt: skip
        x, y = belief.xy
        to_base = self.p.cell.robot.base_from_workplane
        bx, by, bz = (float(v) for v in to_base.apply([x, y, 0.0]))
        return SnapResult(chosen, previous.target, belief.class_id, (bx, by, bz), (x, y, 0.0), False, 1.0, "question",
                          previous.samples, posterior=(Belief(chosen, 1.0, belief.xy, belief.class_id),),
                          reason=why)  # fmt: skip


def _pair(result: SnapResult | None) -> str:
    if result is None:
        return "nothing selected"
    return " or ".join(f"{b.id} {b.p:.2f}" for b in result.posterior[:2])


def _posterior(result: SnapResult) -> dict[str, float]:
    return {b.id: round(b.p, 3) for b in result.posterior}


def _kind_noun(b: CellBehaviour, result: SnapResult, class_id: str | None) -> str:
    if result.target is TargetType.AREA:
        return "area"
    return spoken_class(b.p, class_id)


def _noun(b: CellBehaviour, result: SnapResult | None) -> str:
    if result is None or result.target is TargetType.AREA:
        return "area" if result is not None else "object"
    return spoken_class(b.p, result.class_id)
