"""Speech in: audio helpers, the grammar generated from the cell, pocketsphinx on synthetic
speech (espeak-ng), the listen command."""

import json
import subprocess
import sys

import numpy as np
import pytest

from app.sim.voices import synthesise, with_noise
from modalities.asr import SAMPLE_RATE, AudioError
from modalities.asr.audio import read_wav, resample, speech_segment, write_wav
from modalities.asr.grammar import jsgf, phrases, words
from modalities.speech import UtteranceParser

from .conftest import ROOT


def test_wav_files_come_in_as_16_khz_mono(tmp_path):
    t = np.arange(44100) / 44100
    stereo = np.stack([np.sin(2 * np.pi * 440 * t), np.sin(2 * np.pi * 440 * t)], axis=1) * 8000
    import wave

    with wave.open(str(tmp_path / "a.wav"), "wb") as w:
        w.setnchannels(2)
        w.setsampwidth(2)
        w.setframerate(44100)
        w.writeframes(stereo.astype("<i2").tobytes())
    audio = read_wav(tmp_path / "a.wav")
    assert audio.dtype == np.int16 and abs(len(audio) - SAMPLE_RATE) <= 1
    spectrum = np.abs(np.fft.rfft(audio))
    assert abs(np.argmax(spectrum) - 440) <= 1  # 1 Hz bins: the tone survived resampling
    with pytest.raises(AudioError, match="no such audio file"):
        read_wav(tmp_path / "missing.wav")
    (tmp_path / "b.wav").write_bytes(b"RIFF junk")
    with pytest.raises(AudioError, match="not a PCM WAV"):
        read_wav(tmp_path / "b.wav")


@pytest.mark.parametrize(("rate", "target", "n"), [(44100, 16000, 44100), (48000, 16000, 4801), (8000, 16000, 999),
                                                 (16000, 8000, 1601), (22050, 16000, 3), (16000, 17600, 16000),
                                                 (24000, 16000, 1), (16000, 14545, 5000)])  # fmt: skip
def test_resampling_gives_what_scipys_resample_poly_gives(rate, target, n):
    """The cell resamples without scipy; scipy's resample_poly, the reference, agrees sample
    for sample (lengths included) on rates a microphone or a WAV file has, and on odd ones."""
    from math import gcd

    from scipy.signal import resample_poly

    x = np.random.default_rng(n).normal(scale=3000.0, size=n)
    g = gcd(rate, target)
    expected = resample_poly(x, target // g, rate // g)
    got = resample(x, rate, target)
    assert got.shape == expected.shape
    np.testing.assert_allclose(got, expected, rtol=0, atol=1e-9)
    assert np.array_equal(resample(x, 16000, 16000), x)


def test_speech_segment_cuts_silence_and_ignores_steady_noise():
    rng = np.random.default_rng(0)
    quiet = rng.normal(0, 50, SAMPLE_RATE)
    tone = 6000 * np.sin(2 * np.pi * 300 * np.arange(SAMPLE_RATE // 2) / SAMPLE_RATE)
    audio = np.concatenate([quiet, tone, quiet]).astype(np.int16)
    cut = speech_segment(audio, margin_s=0.05)
    assert cut is not None and abs(len(cut) - (SAMPLE_RATE // 2 + 1600)) <= 320
    assert speech_segment(quiet.astype(np.int16)) is None
    assert speech_segment(rng.normal(0, 3000, SAMPLE_RATE).astype(np.int16)) is None  # noise, no speech


def test_grammar_holds_every_phrase_of_the_cell(cell):
    grammar = jsgf(cell)
    p = phrases(cell)
    assert "big bolts" in p["thing"] and "pick up" in p["motion"] and "left area" in p["thing"]
    assert "halt" in p["bare"] and "halt" not in p["motion"]
    for phrase in ("pick up", "big bolt", "hand over", "excuse me", "nope"):
        assert phrase in grammar
    assert "public <utterance>" in grammar and {"stop", "screwdriver", "please"} <= words(cell)


def test_grammar_accepts_what_an_operator_says_and_nothing_else(cell, tmp_path):
    import pocketsphinx

    path = tmp_path / "cell.gram"
    path.write_text(jsgf(cell))
    grammar = pocketsphinx.Jsgf(str(path))
    fsg = grammar.build_fsg(grammar.get_rule("cell.utterance"), pocketsphinx.Decoder(logfn="/dev/null").logmath, 7.5)
    for said in ("pick", "place it in the left area", "could you give me the screwdriver please", "the big bolts",
                 "yes", "stop now", "sil_pause pick up the allen key sil_pause"):  # fmt: skip
        assert fsg.accept(said), said
    for said in ("pick pick", "the", "hello", "big bolt pick", "stop the lid"):
        assert not fsg.accept(said), said


@pytest.fixture(scope="module")
def recogniser(cell):
    from modalities.asr.sphinx import SphinxRecogniser

    return SphinxRecogniser(cell)


@pytest.mark.parametrize(
    "said, command, thing, area",
    [("give me the screwdriver please", "give", "screwdriver", None), ("pick the big bolt", "pick", "big_bolt", None),
     ("stop", "stop", None, None), ("place it in the left area", "place", None, "left_area")],
)  # fmt: skip
def test_synthetic_commands_are_understood(cell, recogniser, tmp_path, said, command, thing, area):
    audio = with_noise(synthesise(said, "en-us", 150, tmp_path), np.random.default_rng(0), 25.0)
    heard = recogniser.recognise(audio)
    u = UtteranceParser(cell).parse(heard.text)
    assert (u.command, u.object_class, u.area) == (command, thing, area), heard


def test_silence_and_noise_give_no_command(cell, recogniser):
    rng = np.random.default_rng(1)
    parser = UtteranceParser(cell)
    silence = recogniser.recognise(np.zeros(SAMPLE_RATE, np.int16))
    assert silence.text == "" and not silence.rejected
    for level in (500, 3000, 12000):
        heard = recogniser.recognise(rng.normal(0, level, SAMPLE_RATE).astype(np.int16))
        assert parser.parse(heard.text).command is None, heard


@pytest.mark.slow
def test_listen_command_prints_one_json_line_per_file(tmp_path):
    write_wav(tmp_path / "silence.wav", np.zeros(8000, np.int16))
    audio = synthesise("pick the big bolt", "en-us", 150, tmp_path)
    write_wav(tmp_path / "pick.wav", audio)
    result = subprocess.run(
        [sys.executable, "-m", "app", "listen", "--wav", str(tmp_path / "pick.wav"), str(tmp_path / "silence.wav"),
         "--json"], cwd=ROOT, capture_output=True, text=True, timeout=120,
    )  # fmt: skip
    assert result.returncode == 0, result.stderr
    rows = [json.loads(line) for line in result.stdout.splitlines()]
    assert [r["command"] for r in rows] == ["pick", None]
    assert rows[0]["group"] == "big_bolt"
    assert set(rows[0]) == {"file", "text", "command", "group", "area", "stop_spotted"}
    assert [r["stop_spotted"] for r in rows] == [False, False]


def test_a_truncated_or_empty_wav_is_read_to_the_cut_or_refused(tmp_path):
    path = tmp_path / "a.wav"
    write_wav(path, np.arange(1000, dtype=np.int16))
    whole = path.read_bytes()
    path.write_bytes(whole[: 44 + 2 * 600 + 1])  # cut mid-sample, after 600 samples
    assert np.array_equal(read_wav(path), np.arange(600, dtype=np.int16))
    path.write_bytes(whole[:44])  # a header and nothing else
    with pytest.raises(AudioError, match="no samples"):
        read_wav(path)
