"""Rescoring the n-best list against the cell's language (modalities.asr.nbest): what may be
taken from a lower hypothesis, and what never is."""

import pytest

from modalities.asr.nbest import Hypothesis, choose
from modalities.speech import UtteranceParser


@pytest.fixture(scope="module")
def parser(cell):
    return UtteranceParser(cell)


def _beam(*texts_and_means: tuple[str, float]) -> list[Hypothesis]:
    return [Hypothesis(t, m * (len(t.split()) + 1), m) for t, m in texts_and_means]


def test_a_first_hypothesis_the_cell_understands_stays_whatever_lies_below(parser):
    beam = _beam(("pick the big bolt", -0.5), ("stop", -0.5), ("pick the small bolt", -0.51))
    c = choose(beam, parser, 0.1, answering=False)
    assert c.first and c.hypothesis.text == "pick the big bolt"
    assert c.confidence(0.8) == 0.8


def test_a_motion_nearly_as_likely_replaces_a_first_that_is_not_the_cells_language_and_is_asked_back(parser):
    beam = _beam(("the cupboard bolt", -0.43), ("pick a big bolt", -0.47), ("the cup bolt", -0.6))
    c = choose(beam, parser, 0.1, answering=False)
    assert not c.first and c.hypothesis.text == "pick a big bolt"
    assert c.confidence(0.9) <= 0.5  # unsure: the cell asks "Pick the big bolt?" first
    u = parser.heard(c.hypothesis.text, c.confidence(0.9), min_confidence=0.6)
    assert u.command == "pick" and u.doubt is not None


def test_a_lower_hypothesis_beyond_the_margin_is_not_taken(parser):
    beam = _beam(("the cupboard bolt", -0.43), ("pick a big bolt", -0.6))
    c = choose(beam, parser, 0.1, answering=False)
    assert c.first and c.hypothesis.text == "the cupboard bolt"


def test_while_answering_a_lower_hypothesis_never_becomes_a_new_command_but_a_stop_does(parser):
    beam = _beam(("the pipe pick the pipe", -0.51), ("pick the pipe", -0.56))
    assert choose(beam, parser, 0.1, answering=True).hypothesis.text == "the pipe pick the pipe"
    assert choose(beam, parser, 0.1, answering=False).hypothesis.text == "pick the pipe"
    stop = _beam(("alt now", -0.55), ("halt now", -0.6))
    c = choose(stop, parser, 0.1, answering=True)
    assert not c.first and parser.heard(c.hypothesis.text, c.confidence(0.9), 0.6).command == "stop"


@pytest.mark.parametrize("lower", ["yes", "no", "the big bolt", "the left area", "say again"])
def test_an_answer_a_thing_an_area_or_a_repeat_is_never_taken_from_a_lower_hypothesis(parser, lower):
    """They act without being asked back: only the recogniser's first choice may say them."""
    assert parser.parse(lower).understood  # each means something to the cell ...
    beam = _beam(("the other", -1.87), (lower, -1.88))
    for answering in (False, True):
        assert choose(beam, parser, 0.1, answering).first  # ... yet stays unsaid


def test_chit_chat_with_nothing_of_the_cell_below_it_stays_chit_chat(parser):
    beam = _beam(("the weather is nice today", -0.3), ("the weather is nice to day", -0.35))
    c = choose(beam, parser, 0.1, answering=False)
    assert c.first and not parser.parse(c.hypothesis.text).understood


def test_choose_refuses_an_empty_beam_or_a_negative_margin(parser):
    with pytest.raises(ValueError, match="no hypotheses"):
        choose([], parser, 0.1, answering=False)
    with pytest.raises(ValueError, match=r"-0\.1"):
        choose(_beam(("stop", -0.1)), parser, -0.1, answering=False)
