import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

from modalities.speech import UtteranceParser, _words

from .conftest import ROOT


@pytest.fixture(scope="module")
def parse(cell):
    return UtteranceParser(cell).parse


@pytest.mark.parametrize(
    ("text", "command", "object_class", "group", "area", "answer"),
    [
        ("pick", "pick", None, None, None, None),
        ("Pick up the big bolt, please!", "pick", "big_bolt", None, None, None),
        ("big up", "pick", None, None, None, None),  # the reference's mis-transcription synonym
        ("grab it", "pick", None, None, None, None),
        ("give me the screwdriver", "give", "screwdriver", None, None, None),
        ("hand over the large bolt", "give", "big_bolt", None, None, None),
        ("put it in the left area", "place", None, None, "left_area", None),
        ("place it on the right side", "place", None, None, "right_area", None),
        ("the small bolts", None, "small_bolt", None, None, None),
        ("bolts", None, None, "bolt", None, None),
        ("yes", None, None, None, None, "yes"),
        ("no", None, None, None, None, "no"),
        ("excuse me", "repeat", None, None, None, None),
        ("pick the big bolt no wait stop", "stop", None, None, None, None),  # stop always wins, alone
        ("STOP", "stop", None, None, None, None),
        # phrasings operators use beyond the cell's own (issue 23: refused even as typed text)
        ("grab one of the bolts", "pick", None, "bolt", None, None),
        ("can you take one of the bolts", "pick", None, "bolt", None, None),
        ("that's wrong", None, None, None, None, "no"),
        ("no that is incorrect", None, None, None, None, "no"),
    ],
)
def test_parses_the_vocabulary(parse, text, command, object_class, group, area, answer):
    u = parse(text)
    assert (u.command, u.object_class, u.group, u.area, u.answer) == (command, object_class, group, area, answer)
    assert u.text == text and u.understood


def test_fillers_are_silent_and_unknown_words_refuse_the_utterance(parse):
    assert parse("please robot now").unknown == ()
    u = parse("hello there")
    assert not u.understood and u.unknown == ("hello",) and "hello" in u.refused
    u = parse("could you pick the wobbly big bolt")  # not a guess: refused, with the word named
    assert (u.command, u.object_class, u.unknown) == (None, None, ("wobbly",)) and "wobbly" in u.refused


@pytest.mark.parametrize(
    "text",
    ["could you take a break", "I think we should pick a restaurant", "did you hand in the report",
     "don't pick the bolt", "put on some music", "give him a call later", "what should I pick", "the bolt, pick it",
     "pick place", "I dropped my pen", "pick up the phone", "take it easy", "yet", "pig up the lid"],
)  # fmt: skip
def test_chit_chat_and_half_commands_are_refused_not_guessed(parse, text):
    u = parse(text)
    assert not u.understood and u.refused, u


@pytest.mark.parametrize(
    ("text", "command", "thing", "area", "doubt"),
    [("pick the big boat", "pick", "big_bolt", None, "heard 'big boat' as 'big bolt'"),
     ("give me the screw drover", "give", "screwdriver", None, "heard 'screw drover' as 'screwdriver'"),
     ("put it in the lift area", "place", None, "left_area", "heard 'lift area' as 'left area'")],
)  # fmt: skip
def test_a_near_miss_of_a_name_is_snapped_and_unsure(parse, text, command, thing, area, doubt):
    u = parse(text)
    assert (u.command, u.object_class, u.area, u.doubt, u.refused) == (command, thing, area, doubt, None)


def test_a_near_miss_is_never_snapped_to_a_command_or_a_yes(parse):
    for text in ("pig the big bolt", "yet", "yeas", "pluck the big bolt"):
        u = parse(text)
        assert u.command is None and u.answer is None, u


@pytest.mark.parametrize("text", ["stopwatch", "the robot stopped", "no no stop", "cancelled", "halt it now",
                                  "blah blah blah abort"])  # fmt: skip
def test_a_stop_word_anywhere_even_inside_a_word_is_a_stop(parse, text):
    assert parse(text).command == "stop"


def test_a_compound_command_carries_its_second_command(parse):
    u = parse("pick the bolt and put it in the left area")
    assert (u.command, u.group, u.area, u.refused) == ("pick", "bolt", None, None)
    assert u.then is not None and (u.then.command, u.then.area) == ("place", "left_area")
    u = parse("pick up the big bolt and then give it to me")
    assert (u.command, u.object_class, u.then.command if u.then else None) == ("pick", "big_bolt", "give")
    assert parse("pick the bolt and the lid").refused  # "and" without a second command: not a phrase here


def test_each_command_of_a_compound_one_is_sure_or_not_on_its_own(parse):
    u = parse("pick the big boat and put it in the left area")
    assert u.object_class == "big_bolt" and u.doubt and u.then is not None and u.then.doubt is None
    assert u.doubted("a low confidence").then.doubt == "a low confidence"  # the whole transcript unsure


def test_the_longest_phrase_wins(parse):
    # "pick up" is one command phrase, "metal box" beats "box" alone
    assert parse("pick up the metal box").object_class == "metallic_box"
    assert parse("pick up the metal box").unknown == ()


def test_a_motion_heard_with_a_low_confidence_is_unsure_a_stop_never(cell):
    from skills.events import EventLog
    from skills.hearing import Hearing
    from skills.snap.inputs import SnapInputs

    inputs = SnapInputs()
    queue = inputs.utterances
    hearing = Hearing(cell, lambda: 0.0, EventLog(lambda: 0.0), inputs)
    low = cell.speech.min_confidence - 0.1
    assert hearing.hear("pick the big bolt", low).doubt == f"heard 'pick the big bolt' with confidence {low:.2f}"
    assert hearing.hear("pick the big bolt", cell.speech.min_confidence).doubt is None
    assert hearing.hear("pick the big bolt").doubt is None  # typed: sure
    stop = hearing.hear("stop", 0.05)
    assert stop.command == "stop" and stop.doubt is None  # a stop is never asked back
    assert len(queue) == 4


def test_the_older_boolean_confirm_is_read_as_always_or_never(tmp_path):
    from app.cell import CellConfig

    text = (ROOT / "config" / "cell.yaml").read_text()
    for value, meant in (("true", "always"), ("false", "never")):
        path = tmp_path / f"{value}.yaml"
        path.write_text(text.replace("  confirm: when_unsure ", f"  confirm: {value} "))
        assert CellConfig.load(path).dialogue.confirm == meant


_WORDS = ["pick", "up", "the", "big", "bolt", "put", "it", "in", "left", "area", "give", "me", "a", "tool", "and",
          "then", "stop", "take", "break", "please", "could", "you", "don't", "boat", "lunch", "yes", "no", "halt",
          "screwdriver", "hand", "phone", "over", "there", "stopwatch", "i", "think"]  # fmt: skip


@pytest.mark.slow
@settings(max_examples=400, deadline=None)
@example(["pick", "and", "give"])
@example(["could", "you", "take", "a", "break"])
@given(st.lists(st.sampled_from(_WORDS) | st.text(min_size=1, max_size=8), max_size=14))
def test_no_sure_motion_from_words_the_cell_does_not_know(cell, words):
    """Whatever is said: a stop word anywhere is a stop; a motion taken for sure comes only
    from words that are all phrases of the cell or fillers; a guessed one is unsure."""
    parser = UtteranceParser(cell)
    text = " ".join(words)
    u = parser.parse(text)
    said = set(_words(text))
    if said & {"stop", "halt", "cancel", "abort"} or any(
        w.startswith(("stop", "halt", "cancel", "abort")) for w in said
    ):
        assert u.command == "stop"
        return
    spoken = _words(text)
    known = [
        k or (u.then is not None and w in ("and", "then")) for w, k in zip(spoken, parser._covered(spoken), strict=True)
    ]
    if u.command in ("pick", "place", "give") and u.doubt is None:
        assert all(known), (text, u)
    if u.refused:
        assert not u.understood and u.then is None


@pytest.mark.parametrize(
    ("text", "direction", "area"),
    [("the left one", "left", None), ("left", "left", "left_area"), ("the nearer one", "near", None),
     ("further", "far", None), ("pick the right big bolt", "right", "right_area"),  # an area is for a place only
     ("put it in the left area", None, "left_area"), ("pick the big bolt", None, None)],
)  # fmt: skip
def test_a_direction_answers_which_one_and_an_area_named_left_stays_an_area(cell, text, direction, area):
    u = UtteranceParser(cell).parse(text)
    assert (u.direction, u.area, u.refused) == (direction, area, None) and u.understood


def test_a_transcript_too_long_for_a_command_is_refused_whole_and_a_stop_in_it_still_stops(parse, monkeypatch):
    """Bounded whatever comes in: "pick the screwdriver" a hundred thousand times over is no
    pick, a 1 MB word never reaches the near-miss matching, and a stop anywhere still stops."""
    import modalities.speech as speech

    def no_matching(*args):
        raise AssertionError("a near miss was computed for a transcript refused by its size")

    monkeypatch.setattr(speech, "_distance", no_matching)
    monkeypatch.setattr(speech, "_sounds", no_matching)
    repeated = parse("pick the screwdriver " * 100_000)
    assert repeated.command is None and repeated.refused.startswith("too long for a command (300000 words")
    word = parse("x" * 1_000_000)
    assert word.command is None and word.refused.startswith("too long for a command (1000000 characters")
    assert parse("blah " * 50_000 + "stop " + "blah " * 50_000).command == "stop"
    assert parse(" ".join(["please"] * speech.MAX_WORDS)).refused is None  # at the bound: parsed


def test_an_empty_or_wordless_transcript_is_ignored_and_what_is_spoken_is_printable(cell):
    from skills.clock import ManualClock
    from skills.events import EventLog
    from skills.hearing import Hearing
    from skills.snap.inputs import SnapInputs
    from skills.speaker import ConsoleVoice, Speaker

    clock = ManualClock()
    events = EventLog(clock)
    inputs = SnapInputs()
    hearing = Hearing(cell, clock, events, inputs)
    for text in ("", "   ", "\x00\x01\x1b\x07", "...?!", "🙂🙂"):
        hearing.hear(text)
    assert len(inputs.utterances) == 0  # nothing was said to the cell: nothing to answer
    assert [e.fields.get("ignored") for e in events.of("heard")] == ["no words"] * 5
    hearing.hear("機械はどこ")  # words the cell does not know: answered ("Sorry, I did not understand")
    assert len(inputs.utterances) == 1
    speaker = Speaker(ConsoleVoice(clock), events)
    speaker.say("Sorry, I did not understand: \x00pick\x1b[2J the\nbolt.")
    assert events.of("said")[-1].fields["text"] == "Sorry, I did not understand: pick [2J the bolt."
