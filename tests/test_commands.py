"""The command queue: what a heard utterance does to the task."""

import pytest

from modalities.speech import Utterance
from trees.commands import Action, CommandQueue

PICK, PLACE, STOP = Utterance("pick", "pick"), Utterance("place", "place"), Utterance("stop", "stop")
NOISE = Utterance("what time is it", unknown=("what", "time", "is", "it"))


@pytest.mark.parametrize(
    ("heard", "busy", "pending", "action", "utterance", "after"),
    [
        (None, None, None, Action.NOTHING, None, None),
        (PICK, None, None, Action.START, PICK, None),
        (NOISE, None, None, Action.NOT_UNDERSTOOD, NOISE, None),
        (STOP, "pick", PLACE, Action.STOP, STOP, PLACE),  # the stop guard acts; the queue is its to clear
        (PLACE, "pick", None, Action.QUEUED, PLACE, PLACE),
        (PICK, "pick", PLACE, Action.QUEUED, PICK, PICK),  # the latest command waits
        (NOISE, "pick", PLACE, Action.NOT_UNDERSTOOD, NOISE, PLACE),  # answered, and the place still waits
        (Utterance("the big bolt", object_class="big_bolt"), "pick", None, Action.NOTHING, None, None),
        (None, "pick", PLACE, Action.NOTHING, None, PLACE),
        (None, None, PLACE, Action.START, PLACE, None),  # idle again: the waiting one starts
        (NOISE, None, PLACE, Action.START, PLACE, None),
        (PICK, None, PLACE, Action.START, PICK, None),  # a new command said while idle wins
    ],
)
def test_each_case(heard, busy, pending, action, utterance, after):
    step = CommandQueue.step(heard, busy, pending)
    assert (step.action, step.utterance, step.pending) == (action, utterance, after)


def test_a_session_of_steps():
    """pick; place heard while picking (queued); the pick ends; the place starts when idle."""
    first = CommandQueue.step(PICK, None, None)
    assert (first.action, first.utterance, first.pending) == (Action.START, PICK, None)
    heard_while_busy = CommandQueue.step(PLACE, "pick", first.pending)
    assert (heard_while_busy.action, heard_while_busy.pending) == (Action.QUEUED, PLACE)
    still_busy = CommandQueue.step(None, "pick", heard_while_busy.pending)
    assert (still_busy.action, still_busy.pending) == (Action.NOTHING, PLACE)
    idle_again = CommandQueue.step(None, None, still_busy.pending)  # the pick ended
    assert (idle_again.action, idle_again.utterance, idle_again.pending) == (Action.START, PLACE, None)


def test_echoes_are_cut_at_a_word():
    from trees.task import shortened

    assert shortened("hello   robot,\n dance") == "hello robot, dance"  # whitespace collapsed, short: whole
    long = "word " * 100
    cut = shortened(long, limit=22)
    assert cut == "word word word word..." and len(cut) <= 25
    assert shortened("x" * 80, limit=10) == "x" * 10 + "..."  # one long word: cut inside it
