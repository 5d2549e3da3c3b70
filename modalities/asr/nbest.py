"""Rescoring a recogniser's n-best list against the cell's language: when the recogniser's
first choice is not something the cell understands, a lower hypothesis nearly as likely that
is a stop, or a motion command, is taken instead; otherwise the first stays (the
out-of-grammar alternative: chit-chat stays chit-chat).

Only what is safe to take from a lower hypothesis is taken:
- a stop, acted on at once (a false stop is safe);
- a motion command (not while the cell waits for an answer: an answer is never turned into a
  new command), which the recogniser then gives a confidence of one half at most (it
  preferred another hypothesis), so that the cell asks it back before anything moves
  (``speech.min_confidence`` 0.6, ``dialogue.confirm: when_unsure``);
- never a yes, a no, a thing or an area said alone: those act without being asked back.

Measured on 300 clips of each split (``margin`` 0.1 chosen on the tuning voices): intents
right 261 instead of 255 on tuning voices, 254 instead of 246 on held-out ones; on the
held-out ones 6 motions taken this way (each asked back) and 3 more false stops, no motion
that is not asked back ("halt now" heard as "alt now", "hold hold" for "halt halt", "pick a
big bolt" as "the cupboard bolt" are the lower hypotheses' catches).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

from modalities.speech import MOTIONS, UtteranceParser


@dataclass(frozen=True)
class Hypothesis:
    """One of a recogniser's n best for an utterance.

    Attributes:
        text: its words, lowercase.
        logprob: the log-probability of the whole hypothesis.
        mean_logprob: per token (the recogniser's own ranking is by it).
    """

    text: str
    logprob: float
    mean_logprob: float


@dataclass(frozen=True)
class Choice:
    """The hypothesis taken, and whether it was the recogniser's first.

    Attributes:
        hypothesis: the one taken.
        first: True when it is the recogniser's own first choice.
        share: its share of the n-best's probability (in (0, 1]).
    """

    hypothesis: Hypothesis
    first: bool
    share: float

    def confidence(self, recognised: float) -> float:
        """The confidence to hand on with the hypothesis taken, from the recogniser's own
        (``recognised``, in [0, 1]): that for its first choice; for a lower one at most its
        share and one half (the recogniser preferred another), so that a motion taken from
        it is asked back."""
        return recognised if self.first else min(recognised, self.share, 0.5)


def choose(hypotheses: Sequence[Hypothesis], parser: UtteranceParser, margin: float, answering: bool) -> Choice:
    """The hypothesis of ``hypotheses`` (best first) the cell takes: the first, unless the
    parser does not understand it (or refuses it) and a lower one within ``margin`` of its
    ``mean_logprob`` is a stop, or (not ``answering``) a motion command.

    Raises:
        ValueError: no hypotheses, or a negative ``margin``.
    """
    if not hypotheses:
        raise ValueError("choose: no hypotheses")
    if margin < 0:
        raise ValueError(f"choose: margin must be >= 0, got {margin}")
    top = max(h.logprob for h in hypotheses)
    total = sum(math.exp(h.logprob - top) for h in hypotheses)

    def share(h: Hypothesis) -> float:
        return math.exp(h.logprob - top) / total

    first = hypotheses[0]
    u = parser.parse(first.text)
    if u.command == "stop" or (u.understood and u.refused is None):
        return Choice(first, True, share(first))
    for h in hypotheses[1:]:
        if h.mean_logprob < first.mean_logprob - margin:
            continue
        u = parser.parse(h.text)
        if u.refused is None and (u.command == "stop" or (u.command in MOTIONS and not answering)):
            return Choice(h, False, share(h))
    return Choice(first, True, share(first))
