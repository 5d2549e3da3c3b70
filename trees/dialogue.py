"""What the cell says and asks: feedback phrases, prompts, failures, the yes/no answer.

Every phrase comes from ``feedback:`` in the cell file; the speaker queues it (never waits
for the voice).
"""

from __future__ import annotations

from collections.abc import Callable

from py_trees.common import Status

from modalities.cell import classes_of
from modalities.speech import Utterance
from skills.snap.goal import SnapResult, TargetType
from trees.base import CellBehaviour
from trees.keys import (
    INPUTS_DETECTIONS,
    INPUTS_GESTURES,
    INPUTS_ROBOT,
    INPUTS_UTTERANCE,
    TASK_AREA,
    TASK_CARRIED,
    TASK_COMMAND,
    TASK_DOUBT,
    TASK_FAILURE,
    TASK_GROUP,
    TASK_OBJECT,
    TASK_PLACE,
)
from trees.ports import CellPorts


class Say(CellBehaviour):
    """Queues a feedback phrase. Always SUCCESS.

    Blackboard: reads ``/task/object``, ``/task/place``, ``/task/group``, ``/task/carried``,
    ``/task/failure``, ``/inputs/detections``, ``/inputs/robot`` (for the placeholders).

    Args:
        phrase: the key of the cell's feedback phrase.
        fields: reads the blackboard (a function of this behaviour) for the placeholders.
    """

    reads = (TASK_OBJECT, TASK_PLACE, TASK_GROUP, TASK_CARRIED, TASK_FAILURE, INPUTS_DETECTIONS,
             INPUTS_ROBOT)  # fmt: skip

    def __init__(self, phrase: str, fields: Callable[[CellBehaviour], dict[str, str]] | None = None,
                 announce: bool = False) -> None:  # fmt: skip
        """``announce``: the phrase describes the motion that starts next ("Picking the big
        bolt."): said at once, never after the motion (``Speaker.announce``)."""
        self.phrase = phrase
        self.fields = fields
        self.announce = announce
        super().__init__(f'Announce "{phrase}"' if announce else f'Say "{phrase}"')

    def update(self) -> Status:
        text = self.p.cell.phrase(self.phrase, **(self.fields(self) if self.fields else {}))
        (self.p.speaker.announce if self.announce else self.p.speaker.say)(text)
        return self.done(text)


class Prompt(CellBehaviour):
    """Asks for a target unless speech already named it.

    Objects: with a class named ("pick the big bolt"): "Point at the object." unless exactly
    one such object is seen; else by the cell's ``dialogue.prompt``: the list of what is
    seen, or "Point at the object.".
    Areas: "Point at the place area." unless an area was named. Always SUCCESS.

    Blackboard: reads ``/task/group``, ``/task/area``, ``/inputs/detections``.
    """

    reads = (TASK_GROUP, TASK_AREA, INPUTS_DETECTIONS)

    def __init__(self, target: TargetType) -> None:
        self.target = target
        super().__init__(f"Prompt for {target.value}")

    def update(self) -> Status:
        cell = self.p.cell
        group = self.read(TASK_GROUP)
        if self.target is TargetType.AREA:
            if self.read(TASK_AREA) is not None:
                return self.done("area named: no prompt")
            text = cell.phrase("point_at_area")
        elif group is not None:
            wanted = classes_of(cell.classes, group)
            if sum(d.class_id in wanted for d in self.read(INPUTS_DETECTIONS)) == 1:
                return self.done("one such object: speech decides")
            text = cell.phrase("point_at_object")
        elif cell.dialogue.prompt == "list_objects":
            text = cell.phrase("i_see", **seen_objects(self))
        else:
            text = cell.phrase("point_at_object")
        self.p.speaker.prompt(text)
        return self.done(text)


class RemindToPoint(CellBehaviour):
    """While a selection waits, says "Point at the object." (or "... the place area.") when
    the operator has not pointed for ``dialogue.remind_after`` seconds, at most
    ``MAX_REMINDERS`` times: pointing that stops mid-selection is not met with silence until
    the timeout. Always RUNNING (its parallel ends it with the selection).

    Blackboard: reads ``/inputs/gestures``.
    """

    reads = (INPUTS_GESTURES,)
    MAX_REMINDERS = 2

    def __init__(self, target: TargetType) -> None:
        self.target = target
        super().__init__(f"Remind to point at the {target.value}")
        self._since = 0.0
        self._reminded = 0

    def initialise(self) -> None:
        self._since, self._reminded = self.p.clock(), 0

    def update(self) -> Status:
        after = self.p.cell.dialogue.remind_after_s
        now = self.p.clock()
        if self.read(INPUTS_GESTURES):
            self._since = now
            self.feedback_message = "the operator points"
        elif after <= 0 or self._reminded >= self.MAX_REMINDERS:
            self.feedback_message = "no more reminders" if after > 0 else "reminders off"
        elif now - self._since >= after:
            self.p.speaker.prompt(self.p.cell.phrase("point_at_area" if self.target is TargetType.AREA
                                                     else "point_at_object"))  # fmt: skip
            self._since, self._reminded = now, self._reminded + 1
            self.feedback_message = f"reminded ({self._reminded})"
        else:
            self.feedback_message = f"no pointing for {now - self._since:.1f} s"
        return Status.RUNNING


class SayFailure(CellBehaviour):
    """Says ``/task/failure`` (or a generic sentence) and logs it as an error. Always SUCCESS.

    Blackboard: reads ``/task/failure``.
    """

    reads = (TASK_FAILURE,)

    def update(self) -> Status:
        sentence = self.read(TASK_FAILURE) or self.p.cell.phrase("failed", reason="unknown")
        self.p.speaker.say(sentence)
        self.p.events.record("error", message=sentence)
        return self.done(sentence)


class RepeatLast(CellBehaviour):
    """Says the last line again, or that there is none. Always SUCCESS. Blackboard: none."""

    def update(self) -> Status:
        last = self.p.speaker.last
        text = last if last is not None else self.p.cell.phrase("nothing_to_repeat")
        self.p.speaker.say(text)
        return self.done(text)


class AwaitingAnswer(CellBehaviour):
    """A behaviour that waits for an answer to what was just asked: :meth:`answer_heard` is an
    utterance heard after :meth:`initialise` (the one that was already there, in the same
    tick, answered something else), :meth:`timed_out` says when ``dialogue.confirm_timeout``
    has passed since.

    Blackboard: reads ``/inputs/utterance``.
    """

    def __init__(self, name: str) -> None:
        super().__init__(name)
        self._until = 0.0
        self._heard_before: Utterance | None = None

    def initialise(self) -> None:
        self._until = self.p.clock() + self.p.cell.dialogue.confirm_timeout_s
        self._heard_before = self.read(INPUTS_UTTERANCE)

    def answer_heard(self) -> Utterance | None:
        u: Utterance | None = self.read(INPUTS_UTTERANCE)
        return None if u is self._heard_before else u

    def timed_out(self) -> bool:
        return self.p.clock() >= self._until


class WaitForAnswer(AwaitingAnswer):
    """SUCCESS on "yes"; FAILURE on "no" or when no answer comes within the timeout; RUNNING
    meanwhile. Only what is heard after the question answers it (the "yes" that answered
    the question before, in the same tick, does not).

    Blackboard: reads ``/inputs/utterance``; writes ``/task/failure``.

    Args:
        asked: what was asked, for the failure said ("the selection", "the command").
    """

    reads = (INPUTS_UTTERANCE,)
    writes = (TASK_FAILURE,)

    def __init__(self, name: str, asked: str = "the selection") -> None:
        self.asked = asked
        super().__init__(name)

    def update(self) -> Status:
        u = self.answer_heard()
        if u is not None and u.answer == "yes":
            return self.done("confirmed")
        if u is not None and u.answer == "no":
            return self.fail(self.p.cell.phrase("failed", reason=f"{self.asked} was not confirmed"))
        if self.timed_out():
            return self.fail(self.p.cell.phrase("failed", reason="no answer"))
        self.feedback_message = "waiting for yes or no"
        return Status.RUNNING


class HeardSure(CellBehaviour):
    """SUCCESS when the task's command was heard for sure, else FAILURE (why in the message).

    Blackboard: reads ``/task/doubt``.
    """

    reads = (TASK_DOUBT,)

    def update(self) -> Status:
        doubt = self.read(TASK_DOUBT)
        return self.done("heard for sure") if doubt is None else self.no(f"unsure: {doubt}")


class AskBack(CellBehaviour):
    """Asks the task's command back as it was understood ("Pick the big bolt?"). Always
    SUCCESS.

    Blackboard: reads ``/task/command``, ``/task/group``, ``/task/area``.
    """

    reads = (TASK_COMMAND, TASK_GROUP, TASK_AREA)

    def update(self) -> Status:
        text = self.p.cell.phrase("confirm_command", command=command_sentence(self))
        self.p.speaker.ask(text)
        return self.done(text)


class RefuseUnsure(CellBehaviour):
    """An unsure command refused with what was heard (``dialogue.confirm: never``): FAILURE.

    Blackboard: reads ``/task/doubt``; writes ``/task/failure``.
    """

    reads = (TASK_DOUBT,)
    writes = (TASK_FAILURE,)

    def update(self) -> Status:
        doubt = self.read(TASK_DOUBT) or "unsure"
        return self.fail(self.p.cell.phrase("unsure_refused", text=doubt))


def command_sentence(b: CellBehaviour) -> str:
    """The task as a sentence: "Pick the big bolt", "Place it in the left area", "Give a tool"."""
    command, group, area = b.read(TASK_COMMAND), b.read(TASK_GROUP), b.read(TASK_AREA)
    words = [command or "do that"]
    if group in b.p.cell.classes:
        words.append(f"the {spoken_class(b.p, group)}")
    elif group in b.p.cell.groups:
        words.append(f"a {b.p.cell.groups[group].names[0]}")
    if area in b.p.cell.areas:
        words.append(f"{'it ' if command == 'place' else ''}in the {b.p.cell.areas[area].names[0]}")
    sentence = " ".join(words)
    return sentence[0].upper() + sentence[1:]


# -- phrase fields -----------------------------------------------------------------------------
def spoken_class(p: CellPorts, class_id: str | None) -> str:
    c = p.cell.classes.get(class_id or "")
    return c.names[0] if c else (class_id or "object").replace("_", " ")


def object_name(b: CellBehaviour) -> dict[str, str]:
    obj: SnapResult | None = b.read(TASK_OBJECT)
    return {"object": spoken_class(b.p, obj.class_id if obj else None)}


def held_class(b: CellBehaviour) -> str | None:
    """The class of the object in the gripper, as the robot reports it."""
    state = b.read(INPUTS_ROBOT)
    return state.holding_class if state is not None and state.holding is not None else None


def held_name(b: CellBehaviour) -> dict[str, str]:
    class_id = held_class(b) or b.read(TASK_CARRIED)
    return {"object": spoken_class(b.p, class_id) if class_id else "object"}


def given_name(b: CellBehaviour) -> dict[str, str]:
    """What was handed over: the carried object's class, else the selected object's."""
    carried = b.read(TASK_CARRIED)
    return {"object": spoken_class(b.p, carried)} if carried else object_name(b)


def area_name(b: CellBehaviour) -> dict[str, str]:
    place: SnapResult | None = b.read(TASK_PLACE)
    area = b.p.cell.areas.get(place.target_id) if place else None
    name = area.names[0] if area else (place.target_id.replace("_", " ") if place else "area")
    return {"area": name, **held_name(b)}


def seen_objects(b: CellBehaviour) -> dict[str, str]:
    classes = sorted({d.class_id for d in b.read(INPUTS_DETECTIONS)})
    names = [spoken_class(b.p, c) for c in classes]
    text = names[0] if len(names) == 1 else ", ".join(names[:-1]) + " and " + names[-1] if names else "nothing"
    return {"objects": text}
