"""`python -m app bench asr`: intent accuracy and real-time factor of the recogniser on a
test set synthesised with espeak-ng over the cell's whole vocabulary (several voices and
speeds, noise added), and the false commands it gives on noise, silence and speech that is
not the cell's.

An utterance's intent is what the parser makes of it: command, class or group, area, yes/no.
It is right when the recognised transcript parses to the same intent as the text spoken.
"""

from __future__ import annotations

import subprocess
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from app.cell import CellConfig
from modalities.asr import SAMPLE_RATE, Recogniser
from modalities.asr.audio import read_wav
from modalities.speech import Utterance, UtteranceParser

VOICES = ("en-us", "en-gb", "en-gb-x-rp")
SPEEDS = (140, 175)
SNR_DB = 20.0
OUT_OF_GRAMMAR = ("what time is it", "hello there how are you", "the weather is nice today",
                  "I think we should have lunch", "turn on the lights", "see you tomorrow morning")  # fmt: skip


def phrases(cell: CellConfig, rng: np.random.Generator, combos: int = 24) -> list[tuple[str, str]]:
    """(text, kind): every command synonym alone, every class, group and area name alone, yes/no
    words, and ``combos`` command + filler + thing (or area) phrases drawn at random."""
    v = cell.vocabulary
    commands = [p for ps in v.commands.values() for p in ps]
    things = [n for c in cell.classes.values() for n in c.names] + [n for g in cell.groups.values() for n in g.names]
    areas = [n for a in cell.areas.values() for n in a.names]
    out = [(c, "command") for c in commands] + [(f"the {t}", "thing") for t in things]
    out += [(a, "area") for a in areas] + [(a, "answer") for a in (*v.yes, *v.no)]
    for _ in range(combos):
        command = str(rng.choice([ps[0] for c, ps in v.commands.items() if c in ("pick", "place", "give")]))
        if command == v.commands["place"][0]:
            out.append((f"{command} {rng.choice(['it in the', 'it on the'])} {rng.choice(areas)}", "command + area"))
        else:
            out.append((f"{command} {rng.choice(['the', 'me the'])} {rng.choice(things)}", "command + thing"))
    return out


def synthesise(text: str, voice: str, speed: int, folder: Path) -> NDArray[np.int16]:
    path = folder / "say.wav"
    subprocess.run(["espeak-ng", "-v", voice, "-s", str(speed), "-w", str(path), text], check=True,
                   capture_output=True)  # fmt: skip
    return read_wav(path)


def with_noise(
    audio: NDArray[np.int16], rng: np.random.Generator, snr_db: float, pad_s: float = 0.3
) -> NDArray[np.int16]:
    """Half-second-ish silence around the speech, then white noise at ``snr_db`` below it."""
    pad = np.zeros(int(pad_s * SAMPLE_RATE))
    signal = np.concatenate([pad, audio.astype(np.float64), pad])
    power = float(np.mean(audio.astype(np.float64) ** 2)) or 1.0
    noise = rng.normal(0.0, np.sqrt(power / 10 ** (snr_db / 10)), len(signal))
    return np.clip(np.rint(signal + noise), -32768, 32767).astype(np.int16)


def intent(u: Utterance) -> tuple[str | None, ...]:
    return (u.command, u.object_class or u.group, u.area, u.answer)


def run(cell: CellConfig, recogniser: Recogniser, seed: int = 0, quick: bool = False,
        progress: Callable[[str], None] | None = None) -> dict[str, Any]:  # fmt: skip
    rng = np.random.default_rng(seed)
    parser = UtteranceParser(cell)
    texts = phrases(cell, rng, combos=8 if quick else 24)
    voices, speeds = (VOICES[:2], SPEEDS[:1]) if quick else (VOICES, SPEEDS)
    right = total = 0
    by_kind: dict[str, list[int]] = {}
    decode_s = audio_s = 0.0
    errors: list[dict[str, Any]] = []
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        for voice in voices:
            for speed in speeds:
                if progress:
                    progress(f"{voice} at {speed} words/min, {len(texts)} phrases")
                for text, kind in texts:
                    audio = with_noise(synthesise(text, voice, speed, folder), rng, SNR_DB)
                    start = time.perf_counter()
                    heard = recogniser.recognise(audio)
                    decode_s += time.perf_counter() - start
                    audio_s += len(audio) / SAMPLE_RATE
                    ok = intent(parser.parse(heard.text)) == intent(parser.parse(text))
                    right += ok
                    total += 1
                    counts = by_kind.setdefault(kind, [0, 0])
                    counts[0] += ok
                    counts[1] += 1
                    if not ok and len(errors) < 40:
                        errors.append({"said": text, "heard": heard.text, "voice": voice, "speed": speed,
                                       "rejected": heard.rejected})  # fmt: skip
        if progress:
            progress("noise, silence and speech that is not the cell's")
        false_commands: list[dict[str, str]] = []
        trials = 0
        others: list[tuple[str, NDArray[np.int16]]] = []
        for k in range(10):
            others.append(("silence", rng.normal(0, 20, SAMPLE_RATE).astype(np.int16)))  # a quiet room
            others.append(("noise", rng.normal(0, 1500 * (k + 1), SAMPLE_RATE).astype(np.int16)))
        for text in OUT_OF_GRAMMAR:
            for voice in voices:
                others.append((text, with_noise(synthesise(text, voice, speeds[0], folder), rng, SNR_DB)))
        for label, audio in others:
            heard = recogniser.recognise(audio)
            trials += 1
            command = parser.parse(heard.text).command
            if command is not None:
                false_commands.append({"input": label, "heard": heard.text, "command": command})
    return {
        "utterances": total,
        "intent_accuracy": round(right / total, 4),
        "intent_accuracy_by_kind": {k: round(v[0] / v[1], 4) for k, v in by_kind.items()},
        "real_time_factor": round(decode_s / audio_s, 4),
        "false_commands": len(false_commands),
        "false_command_trials": trials,
        "false_command_examples": false_commands[:10],
        "errors": errors,
        "voices": list(voices),
        "speeds_wpm": list(speeds),
        "snr_db": SNR_DB,
        "goal": {"intent_accuracy": 0.95, "false_commands": 0, "real_time_factor": 0.1},
    }
