"""A JSGF grammar of everything the cell understands, generated from its configuration:
commands and their synonyms, class names (and plurals), group and area names, yes and no,
filler words. A grammar cannot say "none of these": out-of-grammar speech comes out as the
nearest phrase in it, often a command (`python -m app bench asr` counts how often), which is
why pocketsphinx is not the cell's default engine."""

from __future__ import annotations

import re

from modalities.cell import CellVocabulary
from modalities.speech import MOTIONS

_WORD = re.compile(r"[a-z']+")


def _plural(phrase: str) -> str:
    head, _, last = phrase.rpartition(" ")
    last = last + ("es" if last.endswith(("s", "x", "ch", "sh")) else "s")
    return f"{head} {last}".strip()


def _alternatives(phrases: set[str]) -> str:
    return "(" + " | ".join(sorted(phrases)) + ")"


def _clean(phrase: str) -> str:
    return " ".join(_WORD.findall(phrase.lower()))


def phrases(cell: CellVocabulary) -> dict[str, set[str]]:
    """The cell's phrases by rule: command (``motion``: pick, place and give, which take an
    object; ``bare``: stop and repeat, which do not), thing (classes, plurals, groups, areas),
    answer, filler."""
    v = cell.vocabulary
    things = set()
    for c in cell.classes.values():
        things |= {_clean(n) for n in c.names} | {_plural(_clean(n)) for n in c.names}
    for g in cell.groups.values():
        things |= {_clean(n) for n in g.names}
    for a in cell.areas.values():
        things |= {_clean(n) for n in a.names}
    things |= {_clean(p) for ps in v.directions.values() for p in ps}  # "the left one", answering a question
    return {
        "motion": {_clean(p) for c, ps in v.commands.items() if c in MOTIONS for p in ps},
        "bare": {_clean(p) for c, ps in v.commands.items() if c not in MOTIONS for p in ps},
        "thing": things,
        "answer": {_clean(p) for p in (*v.yes, *v.no)},
        "filler": {_clean(p) for p in v.fillers},
    }


def words(cell: CellVocabulary) -> set[str]:
    """Every word the grammar uses (each must have a pronunciation)."""
    return {w for ps in phrases(cell).values() for p in ps for w in p.split()}


SILENCE = "sil_pause"  # a word whose pronunciation is the silence phone (the recogniser adds it)
LEADS = ("robot", "can you", "could you")  # said before a command; the other fillers go inside it
TAILS = ("please", "now")
# English roles of common filler words, so that fillers come in the order people say them
# ("put it in the left area", not "put one it me pipes"); other fillers of the cell: one at most.
PRONOUNS = ("it", "me")
PREPOSITIONS = ("in", "on", "to", "into", "onto", "at")
ARTICLES = ("the", "a", "an", "that", "this", "those", "these")


def _role(fillers: set[str], role: tuple[str, ...], name: str) -> tuple[str, str]:
    """A rule of the cell's fillers in ``role`` (its definition, and ``[<name>]`` or "")."""
    words = fillers & set(role)
    return (f"<{name}> = {_alternatives(words)};", f"[<{name}>]") if words else ("", "")


def jsgf(cell: CellVocabulary) -> str:
    """The grammar: an optional lead ("could you"), then pick, place or give with an optional object
    (a pronoun, a preposition, an article and one other filler, each optional and in this
    order, then a thing: "put it in the left area"), a thing alone (answering "which one?"),
    stop or repeat alone, or yes/no; an optional "please" or "now" at the end.

    Fillers are kept out of the start of an utterance: there they mostly match the breath
    before the first word. The silence before and after the words is the :data:`SILENCE`
    word, so that it is not taken for a short word."""
    p = phrases(cell)
    fillers = p["filler"] - set(LEADS) - set(TAILS)
    roles = [_role(fillers, PRONOUNS, "pronoun"), _role(fillers, PREPOSITIONS, "preposition"),
             _role(fillers, ARTICLES, "article"),
             _role(fillers, tuple(fillers - set(PRONOUNS) - set(PREPOSITIONS) - set(ARTICLES)), "other")]  # fmt: skip
    before = " ".join(use for _, use in roles if use)
    article = roles[2][1]
    return "\n".join([
        "#JSGF V1.0;",
        "grammar cell;",
        f"<motion> = {_alternatives(p['motion'])};",
        f"<bare> = {_alternatives(p['bare'])};",
        f"<thing> = {_alternatives(p['thing'])};",
        f"<answer> = {_alternatives(p['answer'])};",
        f"<lead> = {_alternatives(set(LEADS))};",
        *(rule for rule, _ in roles if rule),
        f"<tail> = {_alternatives(set(TAILS))};",
        f"<object> = {before} <thing> | it;",
        f"<core> = <motion> [<object>] | <bare> | {article} <thing> | <answer>;",
        f"public <utterance> = [{SILENCE}] [<lead>] <core> [<tail>] [{SILENCE}];",
        "",
    ])  # fmt: skip
