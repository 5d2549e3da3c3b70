"""The task's life: a heard command becomes the task, the flows run while it is theirs, the
task ends; "stop" ends everything."""

from __future__ import annotations

from py_trees.common import Status

from trees.base import CellBehaviour
from trees.commands import Action, CommandQueue
from trees.keys import (
    INPUTS_UTTERANCE,
    TASK_AREA,
    TASK_COMMAND,
    TASK_DIRECTION,
    TASK_DOUBT,
    TASK_GROUP,
    TASK_KEYS,
    TASK_NEXT,
    TASK_SELECTING,
    TASK_THEN,
)


class AcceptCommand(CellBehaviour):
    """Applies the :class:`~trees.commands.CommandQueue` to what was heard this tick: a
    command heard while idle becomes the task (with the class or area said with it, how
    sure the hearing was, and the second command of a compound one); one
    heard while a task runs waits in ``/task/next`` (said aloud; one waiting already is
    replaced, and that is said too) and starts when the task ends, except while the task
    still waits for its target (``/task/selecting``): then the selection ends the task and
    says so, once; anything else heard while idle is answered with "not understood".
    Always SUCCESS.

    Blackboard: reads ``/inputs/utterance``, ``/task/selecting``; writes ``/task/*`` and
    ``/task/next``.
    """

    reads = (INPUTS_UTTERANCE, TASK_SELECTING)
    writes = (*TASK_KEYS, TASK_NEXT)

    def update(self) -> Status:
        busy_with = self.read(TASK_COMMAND)
        waiting = self.read(TASK_NEXT)
        step = CommandQueue.step(self.read(INPUTS_UTTERANCE), busy_with, waiting)
        self.write(TASK_NEXT, step.pending)
        u = step.utterance
        if step.action is Action.QUEUED and self.read(TASK_SELECTING) is not None:
            assert u is not None and u.command is not None
            # the task still waits for its target: the new command ends it, which the
            # selection's NoNewerCommand says this tick ("I will place instead of the pick.")
            self.p.events.record("decision", replaces=busy_with, command=u.command)
            return self.done(f"{u.command} replaces the {busy_with}, said by the selection")
        if step.action is Action.QUEUED:
            assert u is not None and u.command is not None and busy_with is not None
            if waiting is not None:  # an announced command is replaced: never silently
                self.p.events.record("decision", queued=u.command, busy_with=busy_with, replaces=waiting.command)
                self.p.speaker.say(self.p.cell.phrase("queued_instead", command=u.command, previous=waiting.command,
                                                      current=busy_with))  # fmt: skip
                return self.done(f"{u.command} waits for the {busy_with}, instead of {waiting.command}")
            self.p.events.record("decision", queued=u.command, busy_with=busy_with)
            self.p.speaker.say(self.p.cell.phrase("queued", command=u.command, current=busy_with))
            return self.done(f"{u.command} waits for the {busy_with}")
        if step.action is Action.START:
            assert u is not None
            for key in TASK_KEYS:
                self.write(key, None)
            self.write(TASK_COMMAND, u.command)
            self.write(TASK_GROUP, u.object_class or u.group)
            self.write(TASK_AREA, u.area)
            self.write(TASK_DOUBT, u.doubt)
            self.write(TASK_THEN, u.then)
            self.write(TASK_DIRECTION, u.direction)  # "pick the left one": answers a question before it is asked
            self.p.events.record("decision", command=u.command, group=u.object_class or u.group, area=u.area,
                                 doubt=u.doubt, then=None if u.then is None else u.then.command)  # fmt: skip
            return self.done(f"task: {u.command}")
        if step.action is Action.NOT_UNDERSTOOD:
            assert u is not None
            self.p.speaker.say(self.p.cell.phrase("not_understood", text=shortened(u.text)))
            return self.done(f"not understood: {shortened(u.text)!r}")
        if step.action is Action.STOP:
            return self.done("stop: for the stop guard")
        return self.done(f"busy with {busy_with}" if busy_with else "idle")


class StopRequested(CellBehaviour):
    """SUCCESS when "stop" (or a synonym) was heard this tick, else FAILURE.

    Blackboard: reads ``/inputs/utterance``.
    """

    reads = (INPUTS_UTTERANCE,)

    def update(self) -> Status:
        u = self.read(INPUTS_UTTERANCE)
        if u is not None and u.command == "stop":
            return self.done(f"stop heard: {u.text!r}")
        return self.no("no stop")


class TaskUnderWay(CellBehaviour):
    """SUCCESS while a task is under way, else FAILURE.

    Blackboard: reads ``/task/command``.
    """

    reads = (TASK_COMMAND,)

    def update(self) -> Status:
        current = self.read(TASK_COMMAND)
        if current is not None:
            return self.done(f"task is {current}")
        return self.no("no task")


class CommandIs(CellBehaviour):
    """SUCCESS while the task is ``command``, else FAILURE.

    Blackboard: reads ``/task/command``.
    """

    reads = (TASK_COMMAND,)

    def __init__(self, command: str) -> None:
        self.command = command
        super().__init__(f"{command.capitalize()}?")

    def update(self) -> Status:
        current = self.read(TASK_COMMAND)
        if current == self.command:
            return self.done(f"task is {self.command}")
        return self.no(f"task is {current or 'none'}")


class EndTask(CellBehaviour):
    """Clears ``/task/*``: the tree is idle again; a task that ended well and had a second
    command ("pick the bolt and put it in the left area") leaves it waiting in
    ``/task/next``, unless a command heard since waits there already. Always SUCCESS.

    Blackboard: reads ``/task/command``, ``/task/then``; writes ``/task/*``, ``/task/next``.
    """

    writes = (*TASK_KEYS, TASK_NEXT)
    reads = (TASK_COMMAND, TASK_THEN)

    def __init__(self, name: str = "End task", *, ok: bool = True) -> None:
        self.ok = ok
        super().__init__(name)

    def update(self) -> Status:
        command, then = self.read(TASK_COMMAND), self.read(TASK_THEN)
        self.p.events.record("decision", done=command, ok=self.ok)
        for key in TASK_KEYS:
            self.write(key, None)
        if self.ok and then is not None and self.read(TASK_NEXT) is None:
            self.write(TASK_NEXT, then)
            return self.done(f"{command} done, {then.command} next")
        return self.done(f"{command} {'done' if self.ok else 'failed'}")


class StopEverything(CellBehaviour):
    """The stop guard's action: robot stop, every snap goal cancelled, the speaker silenced,
    the task (and a command waiting) dropped, then "Stop received. Task aborted."
    What was heard after the stop stays queued (what came before it the stop overtook, see
    :meth:`~modalities.speech.HeardUtterances.pop`). Always SUCCESS.

    Blackboard: writes ``/task/*`` and ``/task/next``.
    """

    writes = (*TASK_KEYS, TASK_NEXT)

    def update(self) -> Status:
        p = self.p
        p.robot.stop()
        for server in p.snap_servers.values():
            server.cancel()
        p.speaker.stop()
        for key in (*TASK_KEYS, TASK_NEXT):
            self.write(key, None)
        p.events.record("decision", stop=True)
        p.speaker.say(p.cell.phrase("stopped"))
        return self.done("robot stopped, selections cancelled")


ECHO_CHARACTERS = 60


def shortened(text: str, limit: int = ECHO_CHARACTERS) -> str:
    """What is echoed of a transcript: at most ``limit`` characters, cut at a word, with "..."
    (a 50 000-character transcript must not keep the voice busy for an hour)."""
    text = " ".join(text.split())
    if len(text) <= limit:
        return text
    cut = text[:limit].rsplit(" ", 1)[0] or text[:limit]
    return cut + "..."
