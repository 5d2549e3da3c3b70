"""`python -m app train-stop`: trains the stop-word network (:mod:`modalities.asr.stop_words`).

The recipe, all of it here and seeded:

- **Voices** (:func:`voices`): espeak-ng in six accents times 13 voice variants, four flite
  voices, and Kokoro-82M (a neural synthesiser, :mod:`app.sim.voices`) with the styles of
  four Japanese speakers speaking English, alone and blended in pairs (10 voices). Never a
  voice of the bench's ``HELD_OUT`` set (espeak-ng en-029 and en-gb-scotland, the +m3
  variant, flite awb, festival, Piper): a test checks it. ``VALIDATION`` voices (espeak-ng
  en-us-nyc in every variant, flite kal, Kokoro's fifth speaker, jf_tebukuro, never blended)
  are kept out of the training and choose the thresholds.
- **Sentences** (:func:`sentences`): a stop word ("stop", "cancel", "abort") at the end, after
  nothing or a lead-in ("no no", "robot please", "wait wait"); and sentences that end in
  anything else: commands of the cell's kind, chit-chat, answers, and words that sound near a
  stop word ("top", "shop", "laptop", "stock", "candle", "council", "the port", "a board",
  "halt", "salt").
- **Conditions**: each clip in two of the bench's seven (clean, fast, slow, telephone band,
  reverb, 20 dB and 10 dB white noise; a Kokoro clip, slow to synthesise, in three), espeak-ng
  and Kokoro at a random pace (130-210 words a minute).
- **Windows**: the stop detector's own :class:`~modalities.asr.stop.PauseFinder` cuts each
  clip, so the network learns on exactly what it judges live. The last pause of a clip is
  labelled with the word the sentence ends in; an earlier pause is "other" when the sentence
  holds no stop word (and is left out when it does). Each window is used twice: as heard,
  and with its mel bands warped by 0.9-1.1 (another vocal tract length).
- **Network**: scikit-learn's ``MLPClassifier``, one hidden layer of 128 ReLUs, L2 1e-3,
  Adam, early stopping on a tenth of the training windows, ``random_state`` 0.

It prints its progress and, on the validation voices, each threshold's recall per word and
false stops, then writes the weights and their sha256 (pinned in
:data:`modalities.asr.stop_words.WEIGHTS_SHA256`). It needs ``./bootstrap.sh --bench``
(flite, Kokoro, scikit-learn) and takes about an hour on two cores; ``--windows F`` keeps the
labelled windows in F, and a later run with the same recipe (:func:`recipe`) trains on them
in minutes.
"""

from __future__ import annotations

import hashlib
import tempfile
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from app.sim.voices import CONDITIONS, HELD_OUT, Voice, available, condition, synthesise
from modalities.asr.stop import THRESHOLDS, PauseFinder, StopParams
from modalities.asr.stop_words import CLASSES, WINDOW, features, save
from modalities.asr.vad import SileroVad

ACCENTS = ("en-us", "en", "en-gb-x-rp", "en-gb-x-gbclan", "en-gb-x-gbcwmd", "en-us-nyc")
VARIANTS = ("", "+m1", "+m2", "+m4", "+m5", "+m6", "+m7", "+f1", "+f2", "+f3", "+f4", "+klatt", "+klatt4")
FLITE = ("slt", "rms", "kal16", "kal")
KOKORO = ("jf_alpha", "jf_gongitsune", "jf_nezumi", "jm_kumo", "jf_tebukuro")  # the last only validates
WARPS = (0.9, 0.95, 1.05, 1.1)
STOP_WORDS = CLASSES[1:]
# sentences ending in a stop word, and in anything else
SENTENCES_PER_VOICE = {"espeak": (40, 80), "flite": (40, 80), "kokoro": (30, 60)}
CONDITIONS_PER_CLIP = {"espeak": 2, "flite": 2, "kokoro": 3}  # Kokoro is slow to synthesise, conditions are cheap


def voices() -> list[Voice]:
    kokoro = [*KOKORO, *(f"{a}+{b}" for i, a in enumerate(KOKORO[:-1]) for b in KOKORO[i + 1 : -1])]
    return (
        [Voice("espeak", a + v) for a in ACCENTS for v in VARIANTS]
        + [Voice("flite", n) for n in FLITE]
        + [Voice("kokoro", n) for n in kokoro]
    )


def is_validation(voice: Voice) -> bool:
    return voice.name.startswith("en-us-nyc") or voice in (Voice("flite", "kal"), Voice("kokoro", KOKORO[-1]))


LEAD_INS = ("", "", "", "no", "no no", "hey", "robot", "please", "now", "wait", "okay", "oh", "I said", "you must",
            "emergency", "robot please", "hey robot", "stop", "cancel", "abort", "wait wait", "no no no", "just",
            "then")  # fmt: skip
VERBS = ("pick", "pick up", "grab", "take", "give me", "hand me", "bring me", "place", "put", "drop", "move")
THINGS = (
    "the big bolt", "the small bolt", "a bolt", "the pipe", "the screwdriver", "the allen key", "the wrench",
    "a tool", "the medium bolt", "the nut", "one of the bolts", "the red one", "that one", "it", "this",
)  # fmt: skip
AREAS = ("in the left area", "in the right area", "over there", "here", "on the table", "in the box", "there")
CHAT = (
    "good morning", "how are you", "thank you", "thanks a lot", "let me see", "I am not sure", "maybe later",
    "what is that", "this is fine", "we need more coffee", "the printer is broken", "call me back",
    "I like this song", "where is my phone", "it is getting late", "the train was late", "look at this",
    "turn left", "turn right", "go ahead", "carry on", "continue", "keep going", "that is right", "correct",
    "wrong", "that is wrong", "no that is incorrect", "yes please", "sure", "okay", "right", "left", "up",
    "down", "again", "repeat that", "what", "sorry", "never mind", "hello", "bye", "see you", "wait a second",
    "one moment", "hold on a second", "help", "hold", "all", "call", "ball", "salt", "bolt", "about", "boat",
)  # fmt: skip
NEAR_STOP_WORDS = (
    "top", "shop", "laptop", "desktop", "stock", "spot", "stuff", "stomp", "step", "stamp", "stack", "stuck",
    "start", "star", "store", "storm", "story", "strap", "strip", "drop", "crop", "mop", "cop", "hop", "pop",
    "chop", "flop", "stoop", "stop sign", "scot", "slot", "snap", "soap", "sob", "sock", "spa",
    "candle", "council", "can sell", "handle", "cancer", "cannon", "castle", "canvas", "tassel", "parcel",
    "the port", "a port", "the board", "aboard", "abroad", "a bought one", "a bolt", "the bolt", "report",
    "support", "sport", "import", "a sort", "a door", "afford", "reward", "adore", "ignore", "the fort",
    "halt", "hold", "fault", "malt", "vault", "salt", "halls", "help", "hall",
)  # fmt: skip
NEAR_LEAD_INS = ("", "the ", "my ", "a ", "on ", "put it on ", "it is a ", "I want the ")


def sentences(rng: np.random.Generator) -> tuple[list[str], list[str]]:
    """Sentences ending in a stop word, and sentences that do not."""
    stops = [f"{lead} {w}".strip() for lead in LEAD_INS for w in STOP_WORDS]
    others: list[str] = []
    for _ in range(60):
        v, t, a = str(rng.choice(VERBS)), str(rng.choice(THINGS)), str(rng.choice(AREAS))
        others.append(str(rng.choice([f"{v} {t}", f"{v} {t} {a}", f"please {v} {t}", t, f"could you {v} {t}"])))
    others += CHAT
    others += [str(rng.choice(NEAR_LEAD_INS)) + w for w in NEAR_STOP_WORDS]
    return stops, others


def label(text: str) -> int:
    """The class of the word ``text`` ends in."""
    last = text.split()[-1]
    return CLASSES.index(last) if last in STOP_WORDS else 0


class KeptWindowsError(ValueError):
    """A ``--windows`` file that cannot be trained on (naming it, and why)."""


@dataclass
class Windows:
    """Feature rows, their classes, and whether each came from a validation voice."""

    x: NDArray[np.float32]
    y: NDArray[np.int64]
    validation: NDArray[np.bool_]

    def save(self, path: Path) -> None:
        """Keep the windows (``train-stop --windows``), with the recipe they were collected by."""
        with path.open("wb") as f:  # a file, so that numpy adds no suffix to the name given
            np.savez_compressed(f, x=self.x, y=self.y, validation=self.validation, recipe=np.array(recipe()))

    @classmethod
    def load(cls, path: Path) -> Windows:
        """Windows :meth:`save` kept.

        Raises:
            KeptWindowsError: see :func:`check_kept`.
        """
        check_kept(path)
        with np.load(path) as f:
            return cls(f["x"], f["y"], f["validation"])


def check_kept(path: Path) -> None:
    """Refuse a ``--windows`` file that is not windows :meth:`Windows.save` kept, or that
    another recipe than this module's collected; reads only the recipe, not the windows.

    Raises:
        KeptWindowsError: naming the file, and why.
    """
    try:
        with np.load(path) as f:
            kept = str(f["recipe"])
    except (OSError, ValueError, KeyError) as e:
        raise KeptWindowsError(f"{path}: not windows kept by train-stop --windows ({e})") from None
    if kept != recipe():
        raise KeptWindowsError(f"{path}: collected by another recipe (voices, sentences or conditions changed): "
                               "delete it or name another file")  # fmt: skip


def recipe() -> str:
    """A digest of what the windows are collected from: voices, sentences, conditions, warps,
    the pause finder's settings and the features' window."""
    pauses = replace(StopParams(), thresholds={})  # how pauses are found: thresholds judge windows, make none
    parts = (voices(), SENTENCES_PER_VOICE, CONDITIONS_PER_CLIP, CONDITIONS, WARPS, LEAD_INS, VERBS, THINGS, AREAS,
             CHAT, NEAR_STOP_WORDS, NEAR_LEAD_INS, pauses, CLASSES, WINDOW)  # fmt: skip
    return hashlib.sha256(repr(parts).encode()).hexdigest()[:16]


def _voice_windows(task: tuple[int, Voice]) -> tuple[list[NDArray[np.float32]], list[int]]:
    """One voice's sentences, synthesised, conditioned, cut into pauses and labelled."""
    seed, voice = task
    rng = np.random.default_rng(seed)
    finder = PauseFinder(StopParams(), SileroVad())
    stops, others = sentences(rng)
    n_stops, n_others = SENTENCES_PER_VOICE[voice.engine]
    chosen = [*rng.choice(stops, n_stops, replace=False), *rng.choice(others, n_others, replace=False)]
    xs: list[NDArray[np.float32]] = []
    ys: list[int] = []
    with tempfile.TemporaryDirectory() as tmp:
        for text in map(str, chosen):
            speed = int(rng.integers(130, 210)) if voice.engine in ("espeak", "kokoro") else None
            clean = synthesise(text, voice, speed, Path(tmp))
            holds_stop = any(w in STOP_WORDS for w in text.split())
            for name in rng.choice(CONDITIONS, CONDITIONS_PER_CLIP[voice.engine], replace=False):
                pauses = finder.pauses(condition(clean, str(name), rng))
                for k, pause in enumerate(pauses):
                    last = k == len(pauses) - 1
                    if not last and holds_stop:
                        continue
                    y = label(text) if last else 0
                    xs += [features(pause.window), features(pause.window, float(rng.choice(WARPS)))]
                    ys += [y, y]
    return xs, ys


def collect(jobs: int, progress: Callable[[str], None]) -> Windows:
    vs = [v for v in voices() if available(v)]
    if not vs:
        raise RuntimeError("no training voice can be synthesised (espeak-ng missing?)")
    xs: list[NDArray[np.float32]] = []
    ys: list[int] = []
    val: list[bool] = []
    with ProcessPoolExecutor(max_workers=jobs) as pool:
        for n, (voice, (x, y)) in enumerate(zip(vs, pool.map(_voice_windows, enumerate(vs, start=1000)), strict=True)):
            xs += x
            ys += y
            val += [is_validation(voice)] * len(y)
            progress(f"voice {n + 1} of {len(vs)}: {voice.label}, {len(y)} windows")
    return Windows(np.array(xs), np.array(ys), np.array(val))


def train(w: Windows) -> Any:
    from sklearn.neural_network import MLPClassifier

    x, y = w.x[~w.validation], w.y[~w.validation]
    mean, scale = x.mean(axis=0), x.std(axis=0) + 1e-3
    net = MLPClassifier(hidden_layer_sizes=(128,), alpha=1e-3, max_iter=200, early_stopping=True,
                        n_iter_no_change=10, random_state=0)  # fmt: skip
    net.fit((x - mean) / scale, y)
    return net, mean, scale


def validation_table(probabilities: NDArray[np.float64], y: NDArray[np.int64]) -> list[dict[str, Any]]:
    """For each threshold: the windows ending in each stop word the detector hands on
    (:data:`~modalities.asr.stop.THRESHOLDS`), handed on, and the others handed on."""
    handed_on = {CLASSES.index(w): w for w in STOP_WORDS if w in THRESHOLDS}
    best = probabilities[:, list(handed_on)].max(axis=1)
    rows = []
    for threshold in (0.5, 0.2, 0.1, 0.05, 0.02, 0.01):
        fire = best >= threshold
        row: dict[str, Any] = {
            "threshold": threshold,
            "false stops": f"{int(fire[y == 0].sum())}/{int((y == 0).sum())}",
        }
        for c, word in handed_on.items():
            row[word] = f"{int(fire[y == c].sum())}/{int((y == c).sum())}"
        rows.append(row)
    return rows


def run(out: Path, jobs: int, progress: Callable[[str], None], kept: Path | None = None) -> dict[str, Any]:
    """Collect the windows (or read those ``kept`` holds; collected, they are kept there), train,
    validate, and write the weights to ``out``."""
    held = set(HELD_OUT)
    assert not held & set(voices()), "a held-out voice among the training voices"
    if kept is not None and kept.is_file():
        windows = Windows.load(kept)
        progress(f"{kept}: {len(windows.y)} windows kept by an earlier run")
    else:
        progress(f"synthesising the training voices' sentences, cutting and labelling their pauses ({jobs} jobs) ...")
        windows = collect(jobs, progress)
        if kept is not None:
            windows.save(kept)
            progress(f"{kept}: the windows kept")
    progress(f"training on {int((~windows.validation).sum())} windows ...")
    net, mean, scale = train(windows)
    x, y = windows.x[windows.validation], windows.y[windows.validation]
    table = validation_table(net.predict_proba((x - mean) / scale), y)
    digest = save(out, mean, scale, list(net.coefs_), list(net.intercepts_))
    return {"weights": str(out), "sha256": digest, "epochs": int(net.n_iter_),
            "training windows": int((~windows.validation).sum()), "validation windows": len(y),
            "validation": table}  # fmt: skip
