"""The speaker port's implementations and the simulated detector (the simulated robot: tests/test_sim_robot.py)."""

import shutil
import wave

import numpy as np
import pytest

from app.sim.detector import DetectorErrors, SimulatedDetector
from app.sim.world import World
from skills.clock import ManualClock
from skills.events import EventLog
from skills.speaker import ConsoleVoice, EspeakVoice, Speaker


def test_speaker_queues_without_blocking_and_stop_silences():
    clock = ManualClock()
    events = EventLog(clock)
    speaker = Speaker(ConsoleVoice(clock), events)
    speaker.say("Point at the object.")
    speaker.say("Snapped to object big bolt.")
    assert [e.fields["text"] for e in events.of("said")] == ["Point at the object.", "Snapped to object big bolt."]
    assert speaker.busy and len(speaker.queue) == 1  # the second waits for the first
    clock.advance(5.0)
    speaker.poll()
    assert len(speaker.queue) == 0 and speaker.busy
    speaker.say("one more")
    speaker.stop()
    assert not speaker.busy and not speaker.queue


class RecordingVoice(ConsoleVoice):
    """A console voice that keeps ``(time, line)`` of each line it starts."""

    def __init__(self, clock):
        super().__init__(clock)
        self.started = []

    def start(self, text):
        self.started.append((self.clock(), text))
        super().start(text)


def test_a_backlog_of_speech_drops_stale_lines_and_always_says_the_newest():
    clock = ManualClock()
    events = EventLog(clock)
    voice = RecordingVoice(clock)
    started = voice.started

    speaker = Speaker(voice, events, stale_after_s=4.0)
    speaker.say("x" * 100)  # 6.5 s of speaking
    for i, at in enumerate((0.5, 1.0, 3.0, 4.0, 5.0)):
        clock.advance(at - clock())
        speaker.say(f"line {i}")
    while speaker.busy:
        clock.advance(0.1)
        speaker.poll()
    unsaid = [e.fields["text"] for e in events.of("unsaid")]
    assert unsaid == ["line 0", "line 1"]  # over 4 s old when the voice came free at 6.5 s
    assert [line for _, line in started] == ["x" * 100, "line 2", "line 3", "line 4"]
    assert started[1][0] == pytest.approx(6.5, abs=0.11)
    assert all(e.fields["waited_s"] > 4.0 for e in events.of("unsaid"))
    assert [e.fields["text"] for e in events.of("said")] == ["x" * 100] + [f"line {i}" for i in range(5)]


def test_the_newest_line_is_spoken_however_long_it_waited():
    clock = ManualClock()
    events = EventLog(clock)
    speaker = Speaker(ConsoleVoice(clock), events, stale_after_s=1.0)
    speaker.say("y" * 200)  # 13 s
    speaker.say("the answer")
    clock.advance(13.1)
    speaker.poll()
    assert not speaker.queue and events.of("unsaid") == [] and speaker.voice.speaking()


@pytest.mark.skipif(shutil.which("espeak-ng") is None, reason="espeak-ng is not installed")
def test_espeak_voice_writes_wav_files(tmp_path):
    voice = EspeakVoice(wav_dir=tmp_path)
    speaker = Speaker(voice, EventLog(ManualClock()))
    speaker.say("Picked the big bolt.")
    assert voice._process is not None
    voice._process.wait(timeout=30)
    with wave.open(str(tmp_path / "001.wav")) as w:
        assert w.getnframes() / w.getframerate() > 0.5  # about a second of speech
    assert (tmp_path / "index.tsv").read_text() == "file\tsays\n001.wav\tPicked the big bolt.\n"


def test_pyttsx3_voice_speaks_lines_on_its_own_thread_into_wav_files(tmp_path):
    import time

    from skills.speaker import Pyttsx3Voice

    voice = Pyttsx3Voice(wav_dir=tmp_path)
    speaker = Speaker(voice, EventLog(ManualClock()))
    speaker.say("Picked the big bolt.")
    speaker.say("Where should I place it?")
    deadline = time.monotonic() + 30
    while speaker.busy and time.monotonic() < deadline:
        speaker.poll()  # what the tree does once a tick; it never waits
        time.sleep(0.01)
    assert not speaker.busy
    for name in ("001.wav", "002.wav"):
        with wave.open(str(tmp_path / name)) as w:
            assert w.getnframes() / w.getframerate() > 0.5
    index = (tmp_path / "index.tsv").read_text().splitlines()
    assert index == ["file\tsays", "001.wav\tPicked the big bolt.", "002.wav\tWhere should I place it?"]


def test_simulated_detector_rates_are_seeded(cell):
    world = World(cell.objects, cell.areas)

    def detections(seed, errors):
        d = SimulatedDetector(world, cell.board.size, list(cell.classes), errors,
                              np.random.default_rng(seed))  # fmt: skip
        return [d.detect(float(t)) for t in range(200)]

    exact = detections(0, DetectorErrors())
    assert all(len(frame) == len(cell.objects) for frame in exact)
    noisy = DetectorErrors(noise_m=0.005, miss_rate=0.2, ghost_rate=0.3, misclass_rate=0.1)
    a, b = detections(3, noisy), detections(3, noisy)
    assert a == b  # seeded
    seen = np.mean([sum(d.instance_id != "ghost" for d in f) for f in a]) / len(cell.objects)
    ghosts = np.mean([any(d.instance_id == "ghost" for d in f) for f in a])
    assert 0.7 < seen < 0.9 and 0.2 < ghosts < 0.4
    truth = {o.id: o.class_id for o in cell.objects}
    wrong = np.mean([d.class_id != truth[d.instance_id] for f in a for d in f if d.instance_id != "ghost"])
    assert 0.03 < wrong < 0.2


def test_a_live_event_log_keeps_only_the_newest():
    clock = ManualClock()
    log = EventLog(clock, keep=3)
    for i in range(10):
        log.record("heard", text=str(i))
    assert [e.fields["text"] for e in log.events] == ["7", "8", "9"]
    assert len(EventLog(clock).events) == 0 and EventLog(clock).events.maxlen is None
    with pytest.raises(ValueError, match="0"):
        EventLog(clock, keep=0)


def test_a_question_is_said_next_and_never_dropped_the_lines_before_it_are():
    clock = ManualClock()
    events = EventLog(clock)
    voice = RecordingVoice(clock)
    started = voice.started

    speaker = Speaker(voice, events, stale_after_s=1.0)
    speaker.say("x" * 100)  # 6.5 s of speaking
    speaker.say("Snapped to object big bolt.")
    speaker.ask("The left or the right big bolt?")
    speaker.say("I will give after the pick.")  # said after the question, it is newer
    assert [e.fields["text"] for e in events.of("unsaid")] == ["Snapped to object big bolt."]
    while speaker.busy:
        clock.advance(0.1)
        speaker.poll()
    said = ["x" * 100, "The left or the right big bolt?", "I will give after the pick."]
    assert [line for _, line in started] == said
    assert len(events.of("unsaid")) == 1  # the question waited 6.5 s, over stale_after_s, and was said


def test_a_prompt_still_spoken_is_cut_short_by_the_next_line_a_question_or_a_line_is_not():
    """Found by the soak (seed 31337, sessions 134, 1501, 1695): "I cannot pick the elbow
    target." spoken 10.5 s after it was said, behind the list of what is seen ("I see: ...
    Which item should be picked?") that the operator had answered by pointing at once."""
    clock = ManualClock()
    events = EventLog(clock)
    voice = RecordingVoice(clock)
    started = voice.started

    speaker = Speaker(voice, events)
    listing = "I see: allen key, big bolt, cover target, elbow target and pipe. Which item should be picked?"
    speaker.prompt(listing)
    clock.advance(0.2)
    speaker.poll()
    assert speaker.voice.speaking()
    speaker.say("I cannot pick the elbow target.")  # the operator pointed: the answer comes now
    assert started == [(0.0, listing), (0.2, "I cannot pick the elbow target.")]
    assert [e.fields["text"] for e in events.of("cut")] == [listing]
    speaker.ask("The left or the right big bolt?")  # a line is not cut, and a question waits for it
    assert len(started) == 2 and events.of("cut") != [] and len(events.of("cut")) == 1
    speaker.prompt("Point at the object.")
    speaker.prompt("Point at the place area.")  # still waiting when the next line is said: dropped
    assert [e.fields["text"] for e in events.of("unsaid")] == ["Point at the object."]
    while started[-1][1] != "The left or the right big bolt?":
        clock.advance(0.1)
        speaker.poll()
    speaker.say("I will give after the pick.")  # said while the question is spoken: it waits
    assert len(events.of("cut")) == 1 and started[-1][1] == "The left or the right big bolt?"
    assert [text for _, text, _ in speaker.queue] == ["I will give after the pick."]


def test_an_announced_motion_is_said_at_once_never_after_it_and_a_question_is_left_alone():
    """On ROS, "Picking the screwdriver." came out after the pick had ended, behind the lines
    queued before it: an announcement cuts a plain line being spoken, drops those waiting."""
    clock = ManualClock()
    events = EventLog(clock)
    voice = RecordingVoice(clock)
    started = voice.started

    speaker = Speaker(voice, events)
    speaker.say("Snapped to object big bolt.")  # 1.8 s of speaking
    speaker.say("x" * 40)  # waits behind it
    clock.advance(0.3)
    speaker.poll()
    speaker.announce("Picking the big bolt.")  # the pick starts now
    assert started == [(0.0, "Snapped to object big bolt."), (0.3, "Picking the big bolt.")]
    assert [e.fields["text"] for e in events.of("cut")] == ["Snapped to object big bolt."]
    assert [e.fields["text"] for e in events.of("unsaid")] == ["x" * 40]
    speaker.ask("The left or the right big bolt?")  # a question waits for the announcement ...
    while started[-1][1] != "The left or the right big bolt?":
        clock.advance(0.1)
        speaker.poll()
    speaker.announce("Handing over the big bolt.")  # ... and one being spoken is never cut
    assert len(events.of("cut")) == 1 and started[-1][1] == "The left or the right big bolt?"
    assert [text for _, text, _ in speaker.queue] == ["Handing over the big bolt."]


def test_the_speaker_says_when_an_answer_is_expected_from_a_question_or_prompt_to_the_next_line():
    clock = ManualClock()
    speaker = Speaker(ConsoleVoice(clock), EventLog(clock))
    assert not speaker.expects_answer
    speaker.ask("The left or the right big bolt?")
    assert speaker.expects_answer
    speaker.say("Picking the big bolt.")
    assert not speaker.expects_answer
    speaker.prompt("I see: pipe and cover. Which item should be picked?")
    assert speaker.expects_answer
    speaker.stop()
    assert not speaker.expects_answer
