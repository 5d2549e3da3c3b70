import pytest

from modalities.speech import UtteranceParser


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
        ("pick the big bolt no wait stop", "stop", "big_bolt", None, None, "no"),  # stop always wins
        ("STOP", "stop", None, None, None, None),
    ],
)
def test_parses_the_vocabulary(parse, text, command, object_class, group, area, answer):
    u = parse(text)
    assert (u.command, u.object_class, u.group, u.area, u.answer) == (command, object_class, group, area, answer)
    assert u.text == text and u.understood


def test_fillers_are_silent_and_unknown_words_are_kept(parse):
    assert parse("please robot now").unknown == ()
    u = parse("hello there")
    assert not u.understood and u.unknown == ("hello", "there")
    u = parse("could you pick the wobbly big bolt")
    assert (u.command, u.object_class, u.unknown) == ("pick", "big_bolt", ("wobbly",))


def test_the_longest_phrase_wins(parse):
    # "pick up" is one command phrase, "metal box" beats "box" alone
    assert parse("pick up the metal box").object_class == "metallic_box"
    assert parse("pick up the metal box").unknown == ()
