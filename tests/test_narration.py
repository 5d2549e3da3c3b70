"""The demo's and the live run's lines: every event the cell records reads as words."""

from app.runtime.narration import describe
from skills.events import Event


def test_every_kind_of_event_reads_as_words_not_as_a_python_dict():
    events = [
        Event(1.0, "heard", {"text": "pick the big bolt"}),
        Event(1.0, "said", {"text": "Picking the big bolt."}),
        Event(2.0, "cut", {"text": "Point at the object."}),
        Event(38.0, "unsaid", {"text": "Snapped to object screwdriver.", "waited_s": 5.733}),
        Event(
            27.2,
            "question",
            {
                "text": "The big bolt?",
                "by": "confirm",
                "options": {"yes": "bb2", "big_bolt": "bb2"},
                "posterior": {"bb2": 0.977},
            },
        ),
        Event(28.2, "answer", {"text": "yes", "chosen": "bb2"}),
        Event(28.3, "answer", {"text": "no", "chosen": None}),
        Event(30.0, "error", {"message": "Sorry, that failed: the object slipped from the gripper."}),
        Event(31.0, "calibration", {"took": {"arm": "right", "spot": 3, "mean": [0.1, 0.2]}}),
    ]
    lines = [describe(e) for e in events]
    assert all(line is not None and "{" not in line and "'" not in line.split('"')[0] for line in lines), lines
    assert lines[3] == 'voice   dropped, 5.7 s late: "Snapped to object screwdriver."'
    assert lines[2] == 'voice   cut short: "Point at the object."'
    assert lines[4] == "waits   for an answer (confirm): yes -> bb2, big bolt -> bb2"
    assert lines[5] == 'answer  "yes" -> bb2' and lines[6] == 'answer  "no" -> nothing chosen'
    assert lines[8] == "calibration took arm right, spot 3, mean 0.1, 0.2"


def test_an_event_the_demo_does_not_print_still_reads_as_words_in_the_viewer_and_the_log():
    from app.runtime.narration import in_words

    done = Event(5.2, "decision", {"done": "pick", "ok": True})
    assert describe(done) is None  # not a line of the demo's
    assert in_words(done) == "decision done pick; ok True"
    assert in_words(Event(1.0, "heard", {"text": "pick"})) == 'heard   "pick"'
