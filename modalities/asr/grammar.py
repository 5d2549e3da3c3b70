"""A JSGF grammar of everything the cell understands, generated from its configuration:
commands and their synonyms, class names (and plurals), group and area names, yes and no,
filler words. Out-of-grammar speech then cannot come out as a wrong command."""

from __future__ import annotations

import re

from modalities.cell import CellConfig

_WORD = re.compile(r"[a-z']+")


def _plural(phrase: str) -> str:
    head, _, last = phrase.rpartition(" ")
    last = last + ("es" if last.endswith(("s", "x", "ch", "sh")) else "s")
    return f"{head} {last}".strip()


def _alternatives(phrases: set[str]) -> str:
    return "(" + " | ".join(sorted(phrases)) + ")"


def _clean(phrase: str) -> str:
    return " ".join(_WORD.findall(phrase.lower()))


def phrases(cell: CellConfig) -> dict[str, set[str]]:
    """The cell's phrases by rule: command, thing (classes, plurals, groups, areas), answer,
    filler."""
    v = cell.vocabulary
    things = set()
    for c in cell.classes.values():
        things |= {_clean(n) for n in c.names} | {_plural(_clean(n)) for n in c.names}
    for g in cell.groups.values():
        things |= {_clean(n) for n in g.names}
    for a in cell.areas.values():
        things |= {_clean(n) for n in a.names}
    return {
        "command": {_clean(p) for ps in v.commands.values() for p in ps},
        "thing": things,
        "answer": {_clean(p) for p in (*v.yes, *v.no)},
        "filler": {_clean(p) for p in v.fillers},
    }


def words(cell: CellConfig) -> set[str]:
    """Every word the grammar uses (each must have a pronunciation)."""
    return {w for ps in phrases(cell).values() for p in ps for w in p.split()}


SILENCE = "sil_pause"  # a word whose pronunciation is the silence phone (the recogniser adds it)
LEADS = ("robot", "can you", "could you")  # said before a command; the other fillers go inside it
TAILS = ("please", "now")


def jsgf(cell: CellConfig) -> str:
    """The grammar: an optional lead ("could you"), then a command with an optional object
    (up to three filler words, then a thing: "put it in the left area"), a thing alone
    (answering "which one?"), or yes/no; an optional "please" or "now" at the end.

    Fillers are kept out of the start of an utterance: there they mostly match the breath
    before the first word. The silence before and after the words is the :data:`SILENCE`
    word, so that it is not taken for a short word."""
    p = phrases(cell)
    det = p["filler"] - set(LEADS)
    return "\n".join([
        "#JSGF V1.0;",
        "grammar cell;",
        f"<command> = {_alternatives(p['command'])};",
        f"<thing> = {_alternatives(p['thing'])};",
        f"<answer> = {_alternatives(p['answer'])};",
        f"<lead> = {_alternatives(set(LEADS))};",
        f"<det> = {_alternatives(det)};",
        f"<tail> = {_alternatives(set(TAILS))};",
        "<object> = [<det>] [<det>] [<det>] <thing> | it;",
        f"public <utterance> = [{SILENCE}] [<lead>] (<command> [<object>] | [<det>] <thing> | <answer>) [<tail>] "
        f"[{SILENCE}];",
        "",
    ])  # fmt: skip
