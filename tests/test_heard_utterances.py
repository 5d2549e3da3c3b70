"""What the cell heard is stored once: the decision layer consumes it, the speech strategies
read it, a stop overtakes a backlog, and nothing waiting is forgotten however old it is."""

from __future__ import annotations

import pytest

from modalities.speech import HeardUtterances, UtteranceParser
from skills.events import EventLog
from skills.hearing import Hearing
from skills.snap.inputs import SnapInputs


@pytest.fixture
def parse(cell):
    return UtteranceParser(cell).parse


def test_one_transcript_is_one_entry_both_readers_see(cell):
    inputs = SnapInputs()
    hearing = Hearing(cell, lambda: 1.0, EventLog(lambda: 1.0), inputs)
    heard = hearing.hear("pick the big bolt")
    assert inputs.utterances.since(0.0) == [(1.0, heard)]  # what a speech strategy reads
    assert len(inputs.utterances) == 1
    assert inputs.utterances.pop() == (1.0, heard)  # what the tree consumes: the same object
    assert inputs.utterances.pop() is None and len(inputs.utterances) == 0
    assert inputs.utterances.since(0.0) == [(1.0, heard)]  # consumed, still readable


def test_a_stop_overtakes_what_waits_before_it_and_keeps_what_follows(parse):
    heard = HeardUtterances()
    for t, text in enumerate(("pick", "place", "stop", "give me the screwdriver")):
        heard.push(float(t), parse(text))
    stamp, stop = heard.pop()
    assert (stamp, stop.command) == (2.0, "stop")
    assert len(heard) == 1
    stamp, then = heard.pop()
    assert (stamp, then.command) == (3.0, "give")
    assert heard.pop() is None
    assert [u.command for _, u in heard.since(-1.0)] == ["pick", "place", "stop", "give"]


def test_consumed_utterances_age_out_waiting_ones_never(parse):
    heard = HeardUtterances(history_s=10.0)
    heard.push(0.0, parse("pick"))
    heard.push(1.0, parse("place"))
    assert heard.pop()[0] == 0.0
    heard.push(30.0, parse("give"))  # 'pick' was consumed and is 30 s old: forgotten
    assert [t for t, _ in heard.since(-1.0)] == [1.0, 30.0]  # 'place' still waits: kept
    assert [heard.pop()[0], heard.pop()[0]] == [1.0, 30.0]
    heard.push(45.0, parse("stop"))
    assert [t for t, _ in heard.since(-1.0)] == [45.0]


def test_clear_consumes_everything_waiting(parse):
    heard = HeardUtterances()
    heard.push(0.0, parse("pick"))
    heard.push(0.5, parse("place"))
    heard.clear()
    assert len(heard) == 0 and heard.pop() is None
    assert len(heard.since(-1.0)) == 2
