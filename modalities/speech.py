"""From a transcript to an :class:`Utterance`, using the cell's vocabulary; what cannot be
mapped onto it is refused, not guessed.

Phrases are matched greedily, longest first, on normalised words (lowercase, punctuation
dropped), so "pick up the big bolt" is the command ``pick`` (through the synonym "pick up")
and the class ``big_bolt``; class names are also heard in the plural ("the big bolts").
Filler words ("please", "the", "could you"...) are skipped.

What is refused (``refused`` says why; nothing in it means anything then):
- a word that is neither a phrase of the cell nor a filler, unless the unknown words are one
  run that is a near miss of a class, group or area name or a filler (by a phonetic
  distance: "big boat" for "big bolt", "good view" for "could you"; never of a command or a
  yes), which makes the utterance unsure (``doubt``),
  so that a motion is confirmed before the robot moves;
- a command that is not the first thing said ("I think we should pick ..."), or two
  commands without "and" or "then" between them.
"Pick the bolt and put it in the left area" is two commands, the second in ``then``.

When a stop word ("stop" or a synonym) is anywhere in the transcript the command is
``stop``, whatever else was said: a false stop is safe, a missed one is not. Otherwise a
transcript of more than ``MAX_WORDS`` words or ``MAX_CHARACTERS`` characters is refused
whole, before any matching: what it costs is bounded whatever comes in (a recogniser's
runaway, a 1 MB message on the ROS topic, "pick the screwdriver" a thousand times over).
"""

from __future__ import annotations

import functools
import re
from collections.abc import Iterator
from dataclasses import dataclass, replace

from modalities.cell import CellVocabulary

_WORD = re.compile(r"[a-z0-9']+")
CONJUNCTIONS = (("and", "then"), ("and",), ("then",))  # between the two commands of a compound one
MOTIONS = ("pick", "place", "give")  # the commands that move the robot (and take an object)
NEAR_MISS = 0.25  # at most this phonetic distance (edits per sound of the longer word) is a near miss
MIN_SOUNDS = 4  # a shorter unknown word is not snapped to anything
MAX_SNAPPED = 3  # words in the one run of unknown words that may be snapped
MAX_COMPOUND = 40  # a longer transcript is not split into two commands (and each "and" would cost a parse)
MAX_WORDS = 40  # a command is a sentence: a longer transcript is no command (a stop in it still stops)
MAX_CHARACTERS = 400  # ... nor one longer than this, however few its words (a 1 MB "word")
SNAPPED = ("object_class", "group", "area", "filler")  # what a near miss may be (fillers: of two words or more)


@dataclass(frozen=True)
class Utterance:
    """What the operator said, as the cell understands it.

    Attributes:
        text: the transcript as heard.
        command: ``pick``, ``place``, ``give``, ``stop``, ``repeat`` or None.
        object_class: a class id named ("big bolt" -> ``big_bolt``), or None.
        group: a group id named ("bolts" -> ``bolt``), or None.
        area: a place area id named, or None.
        answer: ``yes`` or ``no`` when the operator answered, else None.
        unknown: words that are neither phrases of the cell nor fillers.
        doubt: why the recognition is unsure ("heard 'boat' as 'bolt'", a low recogniser
            confidence), or None when it is sure; a motion on doubt is confirmed first.
        refused: why nothing of it was taken (words the cell does not know, a command in
            the middle of a sentence), or None.
        then: the second command of a compound one ("... and put it in the left area").
        direction: ``left``, ``right`` (the operator's), ``near`` or ``far`` when one was said
            ("the left one"), also where the word names an area too: it answers "the left or
            the right big bolt?".
    """

    text: str
    command: str | None = None
    object_class: str | None = None
    group: str | None = None
    area: str | None = None
    answer: str | None = None
    unknown: tuple[str, ...] = ()
    doubt: str | None = None
    refused: str | None = None
    then: Utterance | None = None
    direction: str | None = None

    @property
    def understood(self) -> bool:
        """True when anything in it means something to the cell."""
        return any(v is not None for v in (self.command, self.object_class, self.group, self.area, self.answer,
                                           self.direction))  # fmt: skip

    def doubted(self, why: str) -> Utterance:
        """The same, unsure for ``why`` (the compound's second command too)."""
        reason = why if self.doubt is None else f"{self.doubt}; {why}"
        return replace(self, doubt=reason, then=None if self.then is None else self.then.doubted(why))


class UtteranceParser:
    """Parses transcripts with one cell's vocabulary, class, group and area names."""

    def __init__(self, cell: CellVocabulary) -> None:
        table: dict[tuple[str, ...], tuple[str, str]] = {}
        v = cell.vocabulary
        for command, phrases in v.commands.items():
            table.update({_words(p): ("command", command) for p in phrases})
        table.update({_words(p): ("answer", "yes") for p in v.yes})
        table.update({_words(p): ("answer", "no") for p in v.no})
        for c in cell.classes.values():
            table.update({_plural(_words(n)): ("object_class", c.id) for n in c.names})  # "big bolts"
            table.update({_words(n): ("object_class", c.id) for n in c.names})
        for g in cell.groups.values():
            table.update({_words(n): ("group", g.id) for n in g.names})
        self._direction_of = {_words(p): d for d, phrases in v.directions.items() for p in phrases}
        table.update({k: ("direction", d) for k, d in self._direction_of.items()})
        for a in cell.areas.values():  # an area named "left" stays an area (a direction too, see _one)
            table.update({_words(n): ("area", a.id) for n in a.names})
        fillers = {_words(f): ("filler", "") for f in v.fillers}
        # a filler never hides a meaningful phrase ("it" as filler, "pick it" still a command)
        self._table = fillers | table
        self._longest = max((len(k) for k in self._table), default=1)
        self._stops = {k for k, (kind, value) in table.items() if (kind, value) == ("command", "stop")}
        self._stop_starts = tuple(stop[0] for stop in self._stops if len(stop) == 1 and len(stop[0]) >= 4)
        # near misses are snapped to the names of classes, groups and areas and to fillers only:
        # never to a command (a guessed "put" would move the robot) or an answer (a guessed
        # "yes" would confirm a motion)
        self._keys = {k: _sounds("".join(k)) for k, (kind, _) in self._table.items()
                      if kind in SNAPPED and (kind != "filler" or len(k) > 1)}  # not "one" for "phone"  # fmt: skip

    def parse(self, text: str) -> Utterance:
        words = _words(text)
        if self._has_stop(words):
            return Utterance(text, "stop")  # anywhere, whatever else was said
        if len(words) > MAX_WORDS or len(text) > MAX_CHARACTERS:
            size = f"{len(words)} words" if len(words) > MAX_WORDS else f"{len(text)} characters"
            return Utterance(text, refused=f"too long for a command ({size}; at most {MAX_WORDS} words, "
                                           f"{MAX_CHARACTERS} characters)")  # fmt: skip
        for conjunction in CONJUNCTIONS if len(words) <= MAX_COMPOUND else ():
            n = len(conjunction)
            for i in range(1, len(words) - n):
                if words[i : i + n] == conjunction:
                    first, second = self._snapped(text, words[:i]), self._snapped(text, words[i + n :])
                    if first.command is not None and second.command is not None:
                        return replace(first, then=replace(second, text=" ".join(words[i + n :])))
        return self._snapped(text, words)

    def heard(self, text: str, confidence: float | None, min_confidence: float) -> Utterance:
        """``text`` as a recogniser heard it: parsed, and a motion heard with a ``confidence``
        below ``min_confidence`` made unsure (None: typed text, or a simulated operator, sure).
        A stop is never unsure."""
        u = self.parse(text)
        if confidence is not None and confidence < min_confidence and u.command in MOTIONS:
            return u.doubted(f"heard {text!r} with confidence {confidence:.2f}")
        return u

    def _snapped(self, text: str, words: tuple[str, ...]) -> Utterance:
        """The utterance of ``words``; refused for unknown words unless they are one near miss."""
        u = self._one(text, words)
        if u.refused is None or not u.unknown or len(u.unknown) > MAX_SNAPPED:
            return u
        guess = self._snap(words)
        if guess is None:
            return u
        heard, meant, snapped_words = guess
        snapped = self._one(text, snapped_words)
        if snapped.refused is not None:
            return u
        return snapped.doubted(f"heard {heard!r} as {meant!r}")

    def _has_stop(self, words: tuple[str, ...]) -> bool:
        """A stop phrase anywhere, or a word that begins with a one-word stop ("stopwatch",
        "stopped": a false stop is safe)."""
        if any(words[i : i + len(stop)] == stop for stop in self._stops for i in range(len(words))):
            return True
        return bool(self._stop_starts) and any(w.startswith(self._stop_starts) for w in words)

    def _one(self, text: str, words: tuple[str, ...]) -> Utterance:
        found: dict[str, str] = {}
        commands: list[tuple[int, str]] = []  # (how many meaningful phrases came before, command)
        unknown: list[str] = []
        meaningful = 0
        for i, n, match in self._segments(words):
            if match is None:
                unknown.append(words[i])
                continue
            kind, value = match
            if words[i : i + n] in self._direction_of:
                found.setdefault("direction", self._direction_of[words[i : i + n]])
            if kind == "command":
                commands.append((meaningful + len(unknown), value))
            elif kind not in ("filler", "direction"):
                found.setdefault(kind, value)
            meaningful += kind != "filler"
        refused = None
        if unknown:
            refused = (
                f"{len(unknown)} word{'s' if len(unknown) > 1 else ''} the cell does not know: {' '.join(unknown)}"
            )
        elif len({c for _, c in commands}) > 1:
            refused = "two commands in one: " + " and ".join(c for _, c in commands)
        elif commands and commands[0][0] > 0 and "answer" not in found:
            refused = f"the command {commands[0][1]!r} is not the first thing said"  # "the bolt, pick it"
        if refused is not None:
            return Utterance(text, unknown=tuple(unknown), refused=refused)
        command = commands[0][1] if commands else None
        return Utterance(text, command, found.get("object_class"), found.get("group"), found.get("area"),
                         found.get("answer"), (), direction=found.get("direction"))  # fmt: skip

    def _snap(self, words: tuple[str, ...]) -> tuple[str, str, tuple[str, ...]] | None:
        """The one run of unknown words in ``words`` (at most ``MAX_SNAPPED``) that is a near miss of a
        phrase of the cell: (what was heard, the phrase, the words with it put in)."""
        known = self._covered(words)
        runs: list[tuple[int, int]] = []
        for i, ok in enumerate(known):
            if not ok:
                if runs and runs[-1][1] == i:
                    runs[-1] = (runs[-1][0], i + 1)
                else:
                    runs.append((i, i + 1))
        if len(runs) != 1 or runs[0][1] - runs[0][0] > MAX_SNAPPED:
            return None
        start, end = runs[0]
        best: tuple[float, str, str, tuple[str, ...]] | None = None
        key = _sounds("".join(words[start:end]))
        if len(key) < MIN_SOUNDS:
            return None  # "yet", "it": too short to say what they were meant to be
        for phrase, sounds in self._keys.items():
            d = _distance(key, sounds) / max(len(key), len(sounds))
            if d <= NEAR_MISS and (best is None or d < best[0]):
                best = (d, " ".join(words[start:end]), " ".join(phrase), (*words[:start], *phrase, *words[end:]))
        return None if best is None else best[1:]

    def _segments(self, words: tuple[str, ...]) -> Iterator[tuple[int, int, tuple[str, str] | None]]:
        """The parse's reading of ``words``, longest phrase first: (start, length, (kind,
        value)) for each phrase or filler, (start, 1, None) for each unknown word."""
        i = 0
        while i < len(words):
            for n in range(min(self._longest, len(words) - i), 0, -1):
                match = self._table.get(words[i : i + n])
                if match is not None:
                    yield i, n, match
                    i += n
                    break
            else:
                yield i, 1, None
                i += 1

    def _covered(self, words: tuple[str, ...]) -> list[bool]:
        """For each word, whether it belongs to a phrase of the cell or a filler."""
        covered = [False] * len(words)
        for i, n, match in self._segments(words):
            covered[i : i + n] = [match is not None] * n
        return covered


# -- phonetic distance ------------------------------------------------------------------------
_SOUND_RULES = [("ph", "f"), ("ck", "k"), ("sh", "S"), ("ch", "S"), ("th", "T"), ("qu", "kw"), ("wh", "w"),
                ("kn", "n"), ("wr", "r"), ("gh", ""), ("x", "ks"), ("c(?=[eiy])", "s"), ("c", "k"), ("q", "k"),
                ("z", "s"), ("y(?=[aeiou])", "j"), ("[aeiouy]+", "a"), ("(.)\\1+", "\\1")]  # fmt: skip


@functools.lru_cache(maxsize=4096)  # every session's parser spells the cell's names again
def _sounds(word: str) -> str:
    """A coarse sound spelling of an English word: letters that sound alike become one, vowel
    runs one vowel ("bolt" and "boat" differ by one sound)."""
    out = word.lower().replace("'", "")
    for pattern, sound in _SOUND_RULES:
        out = re.sub(pattern, sound, out)
    return out


def _distance(a: str, b: str) -> int:
    """Levenshtein distance."""
    row = list(range(len(b) + 1))
    for i, ca in enumerate(a, 1):
        prev, row[0] = row[0], i
        for j, cb in enumerate(b, 1):
            prev, row[j] = row[j], min(row[j] + 1, row[j - 1] + 1, prev + (ca != cb))
    return row[-1]


def _plural(words: tuple[str, ...]) -> tuple[str, ...]:
    last = words[-1]
    return (*words[:-1], last + ("es" if last.endswith(("s", "x", "ch", "sh")) else "s"))


def _words(text: str) -> tuple[str, ...]:
    return tuple(_WORD.findall(text.lower()))


def has_words(text: str) -> bool:
    """Whether ``text`` holds a letter or a digit, of any script: something was said (an
    empty transcript, one of punctuation, symbols or control characters, is none)."""
    return any(c.isalnum() for c in text)


class HeardUtterances:
    """What the cell heard, stored once (thread-safe: a speech recogniser or a ROS callback
    pushes): the decision layer consumes each utterance once (:meth:`pop`), and the speech
    strategies read what was said since their goal began (:meth:`since`).

    An utterance not yet consumed is kept however old it is; a consumed one for
    ``history_s`` after the newest was heard.
    """

    def __init__(self, history_s: float = 10.0) -> None:
        import threading
        from collections import deque

        self.history_s = history_s
        self._lock = threading.Lock()
        self._heard: deque[tuple[float, Utterance]] = deque()
        self._waiting = 0  # the newest this many of _heard are not yet consumed

    def push(self, stamp: float, utterance: Utterance) -> None:
        with self._lock:
            self._heard.append((stamp, utterance))
            self._waiting += 1
            while len(self._heard) > self._waiting and stamp - self._heard[0][0] > self.history_s:
                self._heard.popleft()

    def pop(self) -> tuple[float, Utterance] | None:
        """The next utterance for the decision layer; a "stop" waiting anywhere overtakes
        everything heard before it (those are consumed unread: the stop supersedes them), so
        a stop never waits behind a backlog. What was heard after the stop stays waiting."""
        with self._lock:
            first = len(self._heard) - self._waiting
            for i in range(first, len(self._heard)):
                if self._heard[i][1].command == "stop":
                    self._waiting = len(self._heard) - i - 1
                    return self._heard[i]
            if not self._waiting:
                return None
            self._waiting -= 1
            return self._heard[first]

    def since(self, stamp: float) -> list[tuple[float, Utterance]]:
        """Everything heard after ``stamp`` and still kept, consumed or not, oldest first."""
        with self._lock:
            return [(t, u) for t, u in self._heard if t > stamp]

    def clear(self) -> None:
        """Consume everything waiting (it stays readable by :meth:`since`)."""
        with self._lock:
            self._waiting = 0

    def __len__(self) -> int:
        """How many wait for the decision layer."""
        with self._lock:
            return self._waiting
