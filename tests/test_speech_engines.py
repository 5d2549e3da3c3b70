"""Speech you can trust: the Silero VAD, Whisper (tiny.en on CTranslate2), the stop detector
on every block of audio, the microphone path, and `listen --engine`. Synthetic speech from
espeak-ng and, where installed, flite (a voice nothing was tuned on)."""

import json
import math
import shutil
import subprocess
import sys
import threading
import types

import numpy as np
import pytest

from app.bench.asr_bench import speech_end_s
from app.runtime import speech_sources
from app.sim.voices import Voice, condition, synthesise, with_noise
from modalities.asr import SAMPLE_RATE, AudioError, Transcript
from modalities.asr.audio import write_wav
from modalities.asr.stop import BLOCK, StopParams, StopSpotter, with_spotted_stop
from modalities.asr.vad import CHUNK, Segmenter, SileroVad, VadParams, utterances
from modalities.speech import UtteranceParser

from .conftest import ROOT

HELD_OUT = Voice("flite", "awb") if shutil.which("flite") else Voice("espeak", "en-029")


@pytest.fixture(scope="module")
def vad():
    return SileroVad()


@pytest.fixture(scope="module")
def whisper(cell):
    from modalities.asr.whisper import WhisperRecogniser

    return WhisperRecogniser(cell)


@pytest.fixture(scope="module")
def stops(cell):
    return StopSpotter(cell)


def test_whispers_features_and_tokens_are_faster_whispers(tmp_path):
    """The cell computes Whisper's log-Mel features and its tokenizer's special and
    suppressed tokens itself (modalities/asr/whisper_io.py); faster-whisper, the reference
    (the dev extra), gives the same on speech, noise, silence and odd lengths."""
    from faster_whisper.feature_extractor import FeatureExtractor
    from faster_whisper.tokenizer import Tokenizer
    from faster_whisper.transcribe import get_suppressed_tokens
    from tokenizers import Tokenizer as HfTokenizer

    from modalities.asr.models import whisper_folder
    from modalities.asr.whisper_io import LogMel, WhisperTokens

    reference, ours = FeatureExtractor(), LogMel()
    speech = synthesise("put it in the left area", "en-us", None, tmp_path).astype(np.float32) / 32768.0
    noise = np.random.default_rng(3).normal(0, 0.05, 12345).astype(np.float32)
    for audio in (speech, noise, np.zeros(4000, np.float32), noise[:401]):
        expected, got = reference(audio), ours(audio)
        assert got.shape == expected.shape and got.dtype == np.float32
        np.testing.assert_allclose(got, expected, rtol=0, atol=2e-5)
    assert (ours.hop_length, ours.max_frames) == (reference.hop_length, reference.nb_max_frames)

    path = whisper_folder() / "tokenizer.json"
    theirs = Tokenizer(HfTokenizer.from_file(str(path)), False, task="transcribe", language="en")
    mine = WhisperTokens(path)
    assert (mine.sot, mine.sot_prev, mine.eot, mine.no_timestamps) == (theirs.sot, theirs.sot_prev, theirs.eot,
                                                                       theirs.no_timestamps)  # fmt: skip
    assert mine.sot_sequence == theirs.sot_sequence
    assert mine.suppressed == list(get_suppressed_tokens(theirs, [-1]))
    for text in (" Pick up the big bolt.", " Halt! ♪ (music) [DAVID]", " the screwdriver's"):
        assert mine.encode(text) == theirs.encode(text)
        assert mine.decode([*mine.encode(text), mine.eot, mine.no_timestamps]) == theirs.decode(theirs.encode(text))
    with pytest.raises(OSError, match="not a tokenizer file"):
        WhisperTokens(tmp_path / "missing.json")


def test_the_vad_finds_speech_keeps_its_onset_and_ignores_noise(vad, tmp_path):
    rng = np.random.default_rng(0)
    speech = synthesise("pick the big bolt", "en-us", None, tmp_path)
    gap = np.zeros(SAMPLE_RATE, np.int16)
    audio = np.concatenate([gap, speech, gap, speech, gap])
    found = utterances(vad, audio)
    assert len(found) == 2
    onset = np.flatnonzero(np.abs(speech) > 500)[0]  # the first loud sample of the speech
    assert len(found[0]) >= len(speech) - onset  # nothing of the words is cut off
    for level in (300, 3000):
        assert utterances(vad, rng.normal(0, level, 2 * SAMPLE_RATE).astype(np.int16)) == []


def test_the_segmenter_cuts_a_stream_fed_in_odd_sized_pieces(vad, tmp_path):
    speech = synthesise("hand me the screwdriver", "en-us", None, tmp_path)
    audio = np.concatenate([np.zeros(SAMPLE_RATE, np.int16), speech, np.zeros(SAMPLE_RATE, np.int16)])
    cut = Segmenter(vad)
    vad.reset()
    cuts = [c for i in range(0, len(audio), 777) for c in cut.feed(audio[i : i + 777])]
    assert [c.final for c in cuts] == [True]  # no drafts unless asked for
    assert len(cuts[0].audio) % CHUNK == 0


@pytest.mark.slow
@pytest.mark.parametrize(("said", "command", "thing", "area"), [
    ("pick up the small bolt", "pick", "small_bolt", None), ("give me the screwdriver", "give", "screwdriver", None),
    ("put it in the left area", "place", None, "left_area"), ("stop", "stop", None, None)])  # fmt: skip
def test_whisper_understands_a_voice_nothing_was_tuned_on(cell, whisper, tmp_path, said, command, thing, area):
    audio = with_noise(synthesise(said, HELD_OUT, None, tmp_path), np.random.default_rng(1), 20.0)
    heard = whisper.recognise(audio)
    u = UtteranceParser(cell).parse(heard.text)
    assert (u.command, u.object_class, u.area) == (command, thing, area), heard
    assert 0.0 < heard.confidence <= 1.0


def test_whisper_hears_nothing_in_noise_typing_or_silence(whisper):
    rng = np.random.default_rng(2)
    clicks = np.zeros(2 * SAMPLE_RATE)
    clicks[rng.integers(0, len(clicks) - 100, 12)] = 8000
    for audio in (np.zeros(SAMPLE_RATE, np.int16), rng.normal(0, 2000, 2 * SAMPLE_RATE).astype(np.int16),
                  clicks.astype(np.int16)):  # fmt: skip
        assert whisper.recognise(audio).text == ""


def test_the_stop_detector_spots_a_stop_at_the_end_of_a_sentence_soon_after_the_word(stops, tmp_path):
    clean = synthesise("no no stop", "en-us", None, tmp_path)
    audio = with_noise(clean, np.random.default_rng(3), 20.0)
    spotted = stops.spot(audio)
    assert [s.word for s in spotted][-1:] == ["stop"]
    end = 0.3 + speech_end_s(clean)  # with_noise pads 0.3 s before the speech
    assert -0.2 <= spotted[-1].at_s - end <= 0.3
    assert spotted[-1].at_s < spotted[-1].confirmed_s <= end + 0.3  # handed on once quiet follows the word


def test_a_stop_word_that_more_speech_follows_is_left_to_the_recogniser(cell, stops, tmp_path):
    """Only a stop word that ends what was said is handed on at once: "stop" alone is, "stop
    the robot" is not (its pause comes after "robot"); the recogniser's transcript, with "stop"
    in it, stops the cell."""
    rng = np.random.default_rng(7)
    alone, followed = (
        with_noise(synthesise(text, "en-us", None, tmp_path), rng, 20.0) for text in ("stop", "stop the robot")
    )
    assert [s.word for s in stops.spot(alone)] == ["stop"]
    assert stops.spot(followed) == []
    assert UtteranceParser(cell).parse("stop the robot").command == "stop"


def test_each_pause_is_judged_on_the_last_second_of_its_utterance_only(stops, tmp_path):
    """The window ends with the quiet that confirmed the pause and starts ``before_s`` before
    the utterance's first speech: zeros before that."""
    speech = synthesise("the pipe", "en-us", None, tmp_path)
    stream = np.concatenate([np.zeros(SAMPLE_RATE, np.int16), speech, np.zeros(SAMPLE_RATE // 2, np.int16)])
    stream[stream == 0] = 3  # a quiet room: no sample of the stream is zero
    pauses = stops.finder.pauses(stream)
    assert len(pauses) == 1
    p = pauses[0]
    assert len(p.window) == SAMPLE_RATE and p.speech_end_s < p.confirmed_s <= p.speech_end_s + 0.2
    end = round(p.confirmed_s * SAMPLE_RATE)
    heard = stream[end - SAMPLE_RATE : end]
    first = int(np.flatnonzero(p.window)[0])  # where the utterance starts in the window
    assert first > 0 and (p.window[:first] == 0).all() and np.array_equal(p.window[first:], heard[first:])
    onset = SAMPLE_RATE + int(np.flatnonzero(np.abs(speech) > 500)[0])  # the first loud sample, in the stream
    start = end - SAMPLE_RATE + first
    assert onset - 0.2 * SAMPLE_RATE - 2 * BLOCK <= start <= onset  # before_s of the room kept, no more


def test_an_utterance_is_spotted_the_same_whatever_was_said_before_it(stops, tmp_path):
    """Each pause is judged on its own utterance, zeros before it."""
    rng = np.random.default_rng(8)
    stop = with_noise(synthesise("no no stop", "en-us", None, tmp_path), rng, 20.0)
    before = [
        with_noise(synthesise(text, voice, None, tmp_path), rng, snr)
        for text, voice, snr in [("put it in the left area", "en-gb-x-rp", 10.0), ("the shop", "en-us", None)]
    ]
    alone = stops.spot(stop)
    assert alone
    for speech in before:  # the quiet after it ends on a block's edge: the stop's blocks are the same
        stream = np.concatenate([speech, np.zeros(SAMPLE_RATE + (-len(speech) - SAMPLE_RATE) % BLOCK, np.int16)])
        stops.reset()
        stops.feed(stream)
        after = stops.feed(np.concatenate([stop, np.zeros(SAMPLE_RATE // 2, np.int16)]))
        offset = len(stream) / SAMPLE_RATE
        assert [(s.word, round(s.at_s - offset, 3)) for s in after] == [(s.word, round(s.at_s, 3)) for s in alone]
    stops.reset()


@pytest.mark.slow
def test_a_thing_said_to_a_question_is_heard_as_an_answer_not_a_command(cell, whisper, tmp_path):
    parser = UtteranceParser(cell)
    for said, thing in [("the pipe", "pipe"), ("the big bolt", "big_bolt"), ("the screwdriver", "screwdriver")]:
        audio = with_noise(synthesise(said, HELD_OUT, None, tmp_path), np.random.default_rng(9), 20.0)
        u = parser.parse(whisper.recognise(audio, answering=True).text)
        assert (u.command, u.object_class) == (None, thing), u


def test_the_stop_detector_leaves_halt_to_the_recogniser(stops):
    assert set(stops.words) == {"stop", "cancel", "abort"}  # "halt" is heard by the recogniser only


@pytest.mark.parametrize("said", ["stop", "cancel", "abort", "no no abort"])
def test_each_stop_word_of_the_network_is_handed_on_for_itself(stops, tmp_path, said):
    spotted = stops.spot(with_noise(synthesise(said, "en-us", None, tmp_path), np.random.default_rng(4), 20.0))
    assert [s.word for s in spotted] == [said.split()[-1]]


def test_a_command_ending_in_bolt_is_no_abort(stops, tmp_path):
    rng = np.random.default_rng(4)
    assert stops.spot(with_noise(synthesise("pick up a bolt", "en-us", None, tmp_path), rng, 20.0)) == []


def test_a_spotted_stop_is_the_command_unless_something_else_was_understood(cell, stops, tmp_path):
    parser = UtteranceParser(cell)
    spotted = stops.spot(with_noise(synthesise("stop", "en-us", None, tmp_path), np.random.default_rng(4), 20.0))
    assert spotted
    assert with_spotted_stop(parser.parse("top"), spotted).command == "stop"
    assert with_spotted_stop(parser.parse("pick the big bolt"), spotted).command == "pick"  # a false stop eats nothing
    assert with_spotted_stop(parser.parse("pick the big bolt"), []).command == "pick"


class _Recogniser:
    """A recogniser that hears ``text`` and counts how often it was asked."""

    def __init__(self, text: str) -> None:
        self.text, self.asked = text, 0

    def recognise(self, audio, answering=False):
        self.asked += 1
        return Transcript(self.text, 0.9)


_NO_DEVICE = types.SimpleNamespace(check_input_settings=lambda **settings: None)  # a stand-in for sounddevice


def test_the_microphone_path_hands_a_stop_on_before_the_recogniser_has_started(stops, tmp_path):
    heard: list[tuple[str, float | None]] = []
    recogniser = _Recogniser("stop")
    mic = speech_sources.MicSource(lambda text, confidence: heard.append((text, confidence)), recogniser, stops=stops,
                                   sounddevice=_NO_DEVICE)  # fmt: skip
    audio = with_noise(synthesise("stop", "en-us", None, tmp_path), np.random.default_rng(5), 20.0)
    stream = np.concatenate([audio, np.zeros(SAMPLE_RATE, np.int16)])
    for i in range(0, len(stream), CHUNK):
        mic.take(stream[i : i + CHUNK])
    assert heard == [("stop", None)] and recogniser.asked == 0  # spotted; the utterance not even recognised yet
    mic.recognise_next()
    assert recogniser.asked == 1 and heard == [("stop", None)]  # its transcript says the same stop: not twice


def test_the_microphone_decodes_an_utterance_as_an_answer_when_the_cell_had_asked_by_its_end(stops, tmp_path):
    asked: list[bool] = []

    class Answering(_Recogniser):
        def recognise(self, audio, answering=False):
            asked.append(answering)
            return super().recognise(audio, answering)

    waiting = [False]
    mic = speech_sources.MicSource(lambda text, confidence: None, Answering("the pipe"), stops=stops,
                                   sounddevice=_NO_DEVICE, answering=lambda: waiting[0])  # fmt: skip
    speech = with_noise(synthesise("the pipe", "en-us", None, tmp_path), np.random.default_rng(10), 20.0)
    stream = np.concatenate([speech, np.zeros(SAMPLE_RATE, np.int16)])
    for answering in (False, True):
        waiting[0] = answering
        for i in range(0, len(stream), CHUNK):
            mic.take(stream[i : i + CHUNK])
        waiting[0] = not answering  # what is asked after the utterance ended does not matter
        mic.recognise_next()
    assert asked == [False, True]


def test_a_false_stop_does_not_eat_the_command_heard_with_it(stops, tmp_path):
    heard: list[str] = []
    mic = speech_sources.MicSource(lambda text, confidence: heard.append(text), _Recogniser("pick the big bolt"),
                                   stops=stops, sounddevice=_NO_DEVICE)  # fmt: skip
    audio = with_noise(synthesise("stop", "en-us", None, tmp_path), np.random.default_rng(5), 20.0)
    stream = np.concatenate([audio, np.zeros(SAMPLE_RATE, np.int16)])
    for i in range(0, len(stream), CHUNK):
        mic.take(stream[i : i + CHUNK])
    mic.recognise_next()
    assert heard == ["stop", "pick the big bolt"]


@pytest.mark.slow
def test_listen_picks_the_engine_and_a_stop_word_anywhere_gives_stop(tmp_path):
    files = {"pick": "pick up the big bolt", "stop": "no no stop", "chatter": "could you take a break"}
    for name, text in files.items():
        write_wav(tmp_path / f"{name}.wav", condition(synthesise(text, "en-us", None, tmp_path), "20 dB",
                                                      np.random.default_rng(6)))  # fmt: skip
    for engine in ("whisper", "sphinx"):
        result = subprocess.run(
            [sys.executable, "-m", "app", "listen", "--engine", engine, "--json", "--wav",
             *(str(tmp_path / f"{n}.wav") for n in files)], cwd=ROOT, capture_output=True, text=True, timeout=300,
        )  # fmt: skip
        assert result.returncode == 0, result.stderr
        rows = {json.loads(line)["file"].rsplit("/", 1)[1]: json.loads(line) for line in result.stdout.splitlines()}
        assert rows["pick.wav"]["command"] == "pick" and rows["pick.wav"]["group"] == "big_bolt", (engine, rows)
        if engine == "whisper":  # pocketsphinx's grammar cannot say "no no stop", and makes commands of chit-chat
            assert rows["stop.wav"]["command"] == "stop", rows
            assert rows["chatter.wav"]["command"] in (None, "stop"), rows  # never a motion; a false stop is safe
    bad = subprocess.run([sys.executable, "-m", "app", "listen", "--engine", "vosk", "--wav", "x.wav"], cwd=ROOT,
                         capture_output=True, text=True)  # fmt: skip
    assert bad.returncode == 2 and "--engine" in bad.stderr and "Traceback" not in bad.stderr


class _Numbering:
    """A recogniser that waits to be released, then numbers the utterances it was given."""

    def __init__(self) -> None:
        self.release, self.count = threading.Event(), 0

    def recognise(self, audio, answering=False):
        self.release.wait(30)
        self.count += 1
        return Transcript(f"utterance {self.count}", 0.9)


def test_a_burst_the_recogniser_falls_behind_on_is_recognised_whole_and_in_order(tmp_path, capsys):
    """None is dropped: an utterance waiting may hold the only stop (the detector misses some)."""
    heard: list[str] = []
    recogniser = _Numbering()
    mic = speech_sources.MicSource(lambda text, confidence: heard.append(text), recogniser, sounddevice=_NO_DEVICE)
    threading.Thread(target=mic._recognise, daemon=True).start()
    speech = synthesise("pick the big bolt", "en-us", None, tmp_path)
    gap = np.zeros(SAMPLE_RATE, np.int16)
    stream = np.concatenate([gap, *(np.concatenate([speech, gap]) for _ in range(6))])
    for i in range(0, len(stream), CHUNK):
        mic.take(stream[i : i + CHUNK])
    recogniser.release.set()
    for _ in range(200):
        if len(heard) == 6:
            break
        threading.Event().wait(0.05)
    assert heard == [f"utterance {n}" for n in range(1, 7)]
    assert "utterances behind" in capsys.readouterr().err  # said while it waited


def test_a_model_folder_that_is_not_a_whisper_model_is_one_line_and_exit_2(tmp_path):
    (tmp_path / "mine").mkdir()
    (tmp_path / "mine" / "model.bin").write_bytes(b"not a model")
    cell = (
        (ROOT / "config" / "cell.yaml").read_text().replace("  engine: whisper ", "  engine: whisper\n  model: mine\n")
    )
    (tmp_path / "cell.yaml").write_text(cell)
    write_wav(tmp_path / "a.wav", np.zeros(SAMPLE_RATE, np.int16))
    command = [
        sys.executable,
        "-m",
        "app",
        "listen",
        "--cell",
        str(tmp_path / "cell.yaml"),
        "--wav",
        str(tmp_path / "a.wav"),
    ]
    result = subprocess.run(command, cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert result.returncode == 2 and "not a CTranslate2 Whisper model" in result.stderr, result.stderr
    assert len(result.stderr.strip().splitlines()) == 1 and str(tmp_path / "mine") in result.stderr


def test_a_stop_word_the_network_does_not_know_is_refused_naming_it(cell):
    import dataclasses
    from types import MappingProxyType

    from modalities.asr import RecogniserError

    commands = dict(cell.vocabulary.commands, stop=("stop", "freeze"))
    odd = dataclasses.replace(
        cell, vocabulary=dataclasses.replace(cell.vocabulary, commands=MappingProxyType(commands))
    )
    with pytest.raises(RecogniserError, match="does not know freeze"):
        StopSpotter(odd, StopParams({"stop": 0.1, "freeze": 0.1}))
    assert StopSpotter(odd).words == ("stop",)  # a word without a threshold is the recogniser's, not refused


def test_weights_that_are_not_the_pinned_ones_are_refused_naming_the_file(tmp_path):
    from modalities.asr import RecogniserError
    from modalities.asr.stop_words import WEIGHTS, StopWordNet

    changed = tmp_path / "stop_words.npz"
    changed.write_bytes(WEIGHTS.read_bytes()[:-1] + b"x")
    with pytest.raises(RecogniserError, match=f"{changed}: sha256 .*, expected"):
        StopWordNet(changed)
    with pytest.raises(RecogniserError, match="weights are missing"):
        StopWordNet(tmp_path / "none.npz")


@pytest.mark.parametrize("field", ["confirm_quiet_s", "reset_quiet_s", "before_s", "speech"])
def test_stop_params_refuse_a_nonsense_value_naming_it(field):
    with pytest.raises(ValueError, match=f"StopParams.{field} .* got -1"):
        StopParams(**{field: -1})


@pytest.mark.parametrize("p", [0.0, 1.0, -0.5, math.nan])
def test_stop_params_refuse_a_threshold_that_is_not_a_probability(p):
    with pytest.raises(ValueError, match=r"StopParams.thresholds\['stop'\] must be in \(0, 1\)"):
        StopParams({"stop": p})


def test_the_stop_network_never_trains_on_a_voice_the_bench_holds_out():
    from app.sim.voices import HELD_OUT
    from app.training.stop_words import is_validation, voices

    def parts(name: str) -> set[str]:
        accent, _, variant = name.partition("+")
        return {accent, f"+{variant}"} if variant else {accent}

    held = {(v.engine, part) for v in HELD_OUT for part in parts(v.name)}
    trained = voices()
    assert trained and not any((v.engine, part) in held for v in trained for part in parts(v.name))
    assert not {"festival", "piper"} & {v.engine for v in trained}
    assert 0 < sum(map(is_validation, trained)) < len(trained)  # some voices choose the thresholds only
    validating = {part for v in trained if is_validation(v) and v.engine == "kokoro" for part in v.name.split("+")}
    assert validating and not any(
        validating & set(v.name.split("+")) for v in trained if v.engine == "kokoro" and not is_validation(v)
    )  # no Kokoro style that validates is blended into a training voice


def test_the_network_learns_the_word_a_sentence_ends_in():
    from app.training.stop_words import label

    assert [label(t) for t in ("no no stop", "cancel", "wait abort", "stop the robot", "the shop", "abort it")] == [
        1, 2, 3, 0, 0, 0]  # fmt: skip


@pytest.mark.parametrize(("option", "named"), [
    (["--jobs", "0"], "--jobs 0: expected 1 or more"),
    (["--out", "/nonexistent/w.npz"], "--out /nonexistent/w.npz: no folder /nonexistent"),
    (["--windows", "/nonexistent/windows.npz"], "--windows /nonexistent/windows.npz: no folder /nonexistent"),
])  # fmt: skip
def test_train_stop_refuses_a_bad_option_in_one_line_before_it_trains(tmp_path, option, named):
    out = tmp_path / "w.npz"
    result = subprocess.run([sys.executable, "-m", "app", "train-stop", "--out", str(out), *option], cwd=ROOT,
                            capture_output=True, text=True, timeout=120)  # fmt: skip
    assert result.returncode == 2 and result.stderr.strip() == f"error: {named}"
    assert not out.exists()


@pytest.mark.slow
def test_train_stop_refuses_kept_windows_it_cannot_train_on_in_one_line_before_it_trains(tmp_path):
    stale = tmp_path / "stale.npz"
    with stale.open("wb") as f:
        np.savez_compressed(f, x=np.zeros((1, 2)), y=np.zeros(1), validation=np.zeros(1, bool), recipe=np.array("0"))
    garbage = tmp_path / "garbage.npz"
    garbage.write_text("not numpy")
    out = tmp_path / "w.npz"
    for kept, why in [(stale, "collected by another recipe"), (garbage, "not windows kept by train-stop --windows")]:
        result = subprocess.run([sys.executable, "-m", "app", "train-stop", "--out", str(out), "--windows", str(kept)],
                                cwd=ROOT, capture_output=True, text=True, timeout=120)  # fmt: skip
        assert result.returncode == 2 and result.stderr.startswith(f"error: --windows {kept}: {why}"), result.stderr
        assert len(result.stderr.strip().splitlines()) == 1
    assert not out.exists() and stale.stat().st_size > 0  # nothing written, the file given kept


def test_kept_windows_train_again_only_under_the_recipe_that_collected_them(tmp_path, monkeypatch):
    from app.training import stop_words
    from app.training.stop_words import Windows

    kept = tmp_path / "windows.npz"
    w = Windows(np.arange(6, dtype=np.float32).reshape(3, 2), np.array([0, 1, 3]), np.array([False, True, False]))
    w.save(kept)
    assert kept.is_file() and not (tmp_path / "windows.npz.npz").exists()  # the name given, nothing added
    back = Windows.load(kept)
    assert back.x.tolist() == [[0, 1], [2, 3], [4, 5]] and back.y.tolist() == [0, 1, 3]
    assert back.validation.tolist() == [False, True, False]
    monkeypatch.setattr(stop_words, "SENTENCES_PER_VOICE", {**stop_words.SENTENCES_PER_VOICE, "espeak": (1, 1)})
    with pytest.raises(ValueError, match=r"windows\.npz: collected by another recipe"):
        Windows.load(kept)
    (tmp_path / "other.npz").write_text("not numpy")
    with pytest.raises(ValueError, match=r"other\.npz: not windows kept by train-stop --windows"):
        Windows.load(tmp_path / "other.npz")


class _LoudIsSpeech:
    """A VAD stand-in: a chunk is speech when it is loud, so that a test says exactly where
    speech is."""

    def probability(self, chunk):
        return 1.0 if np.abs(np.asarray(chunk, np.int32)).max() > 1000 else 0.0

    def reset(self):
        pass


def _chunks(seconds: float) -> int:
    return round(seconds * SAMPLE_RATE / CHUNK)


def _stream(*parts: tuple[str, float]) -> np.ndarray:
    """Loud noise for ("speech", seconds), zeros for ("quiet", seconds), each in whole chunks."""
    rng = np.random.default_rng(12)
    chunks = [rng.integers(-8000, 8000, _chunks(s) * CHUNK) if kind == "speech" else np.zeros(_chunks(s) * CHUNK)
              for kind, s in parts]  # fmt: skip
    return np.concatenate(chunks).astype(np.int16)


def _cuts(segmenter: Segmenter, stream: np.ndarray) -> list[tuple[int, object]]:
    """Each cut with the chunks fed when it came."""
    return [(i // CHUNK + 1, c) for i in range(0, len(stream), CHUNK) for c in segmenter.feed(stream[i : i + CHUNK])]


def test_the_segmenter_drafts_an_utterance_once_after_s_of_quiet_follows_with_its_final_samples():
    params = VadParams()
    cuts = _cuts(
        Segmenter(_LoudIsSpeech(), params, drafts=True), _stream(("quiet", 1.0), ("speech", 1.0), ("quiet", 1.0))
    )
    assert [c.final for _, c in cuts] == [False, True]
    (drafted, draft), (ended, final) = cuts
    speech_end = _chunks(1.0) * 2  # chunks fed when the speech ended
    assert drafted == speech_end + _chunks(params.after_s)  # as soon as after_s of quiet is heard
    assert ended == speech_end + math.ceil(params.quiet_s * SAMPLE_RATE / CHUNK)  # the end: quiet_s of it
    assert np.array_equal(draft.audio, final.audio)  # the very samples the final cut holds
    assert len(final.audio) == (_chunks(params.before_s) + _chunks(1.0) + _chunks(params.after_s)) * CHUNK


def test_speech_that_resumes_after_a_draft_makes_a_new_draft_and_a_longer_final_cut():
    params = VadParams()
    gap = (params.after_s + params.quiet_s) / 2  # long enough for a draft, too short to end the utterance
    cuts = [c for _, c in _cuts(Segmenter(_LoudIsSpeech(), params, drafts=True), _stream(
        ("quiet", 1.0), ("speech", 0.5), ("quiet", gap), ("speech", 0.5), ("quiet", 1.0)))]  # fmt: skip
    assert [c.final for c in cuts] == [False, False, True]
    first, second, final = cuts
    assert len(first.audio) < len(final.audio) and np.array_equal(first.audio, final.audio[: len(first.audio)])
    assert np.array_equal(second.audio, final.audio)


class _Counting:
    """A recogniser that says how many samples it was given, and signals each call."""

    def __init__(self) -> None:
        self.called, self.calls = threading.Event(), 0

    def recognise(self, audio, answering=False):
        self.calls += 1
        self.called.set()
        return Transcript(f"{len(audio)} samples", 0.9)


def _mic_decoding_drafts(recogniser, stream: np.ndarray, drafts: bool = True) -> list[str]:
    """Feeds ``stream`` block by block; the recogniser runs on its thread and, once it was
    given a draft, the rest of the stream follows (as a live microphone goes on while the
    recogniser works). Returns what was heard."""
    heard: list[str] = []
    mic = speech_sources.MicSource(lambda text, confidence: heard.append(text), recogniser, sounddevice=_NO_DEVICE,
                                   drafts=drafts)  # fmt: skip
    mic.segmenter = Segmenter(_LoudIsSpeech(), VadParams(), drafts=drafts)
    worker = threading.Thread(target=mic.recognise_next, daemon=True)
    worker.start()
    for i in range(0, len(stream), CHUNK):
        mic.take(stream[i : i + CHUNK])
        if mic._segments and not mic._segments[-1][0].final:
            assert recogniser.called.wait(30)  # the draft is being decoded while the quiet goes on
    worker.join(30)
    assert not worker.is_alive()
    return heard


def test_the_microphone_hands_on_the_drafts_transcript_when_no_speech_followed_it():
    stream = _stream(("quiet", 1.0), ("speech", 1.0), ("quiet", 1.0))
    drafted, waited = _Counting(), _Counting()
    assert _mic_decoding_drafts(drafted, stream) == _mic_decoding_drafts(waited, stream, drafts=False)
    assert drafted.calls == 1 and waited.calls == 1  # decoded once, on the draft


def test_the_microphone_decodes_the_final_cut_anew_when_speech_resumed_after_the_draft():
    gap = (VadParams().after_s + VadParams().quiet_s) / 2
    stream = _stream(("quiet", 1.0), ("speech", 0.5), ("quiet", gap), ("speech", 0.5), ("quiet", 1.0))
    recogniser = _Counting()
    p = VadParams()
    whole = (_chunks(p.before_s) + 2 * _chunks(0.5) + _chunks(gap) + _chunks(p.after_s)) * CHUNK
    assert _mic_decoding_drafts(recogniser, stream) == [f"{whole} samples"]
    assert recogniser.calls == 2  # the draft, then the whole utterance


def test_the_microphone_path_runs_whole_on_a_recorded_microphone(stops, tmp_path):
    """Its threads, the stop detector and the recogniser, from a stream opened as on a device:
    the spotted stop first, then the recogniser's transcript (here another command: a false
    stop must not eat it)."""
    from app.sim.microphone import RecordedMicrophone

    heard: list[tuple[str, float | None]] = []
    done = threading.Event()

    def hear(text, confidence):
        heard.append((text, confidence))
        if confidence is not None:
            done.set()

    stop = with_noise(synthesise("stop", "en-us", None, tmp_path), np.random.default_rng(6), 20.0)
    source = speech_sources.MicSource(hear, _Recogniser("pick the big bolt"), stops=stops,
                                      sounddevice=RecordedMicrophone(stop))  # fmt: skip
    source.start()
    assert done.wait(60)
    assert source.close(30)
    assert heard == [("stop", None), ("pick the big bolt", 0.9)]
    with pytest.raises(AudioError, match="'hw:1'"):
        speech_sources.MicSource(hear, _Recogniser(""), device="hw:1", sounddevice=RecordedMicrophone(stop))


@pytest.mark.parametrize(("field", "value", "named"), [
    ("context_s", 0.0, "context_s"), ("context_s", 31.0, "context_s"), ("rescue_margin", -0.1, "rescue_margin"),
    ("beam", 0, "beam"), ("threads", 0, "threads")])  # fmt: skip
def test_whisper_params_refuse_a_nonsense_value_naming_it(field, value, named):
    from modalities.asr.whisper import WhisperParams

    with pytest.raises(ValueError, match=named):
        WhisperParams(**{field: value})
