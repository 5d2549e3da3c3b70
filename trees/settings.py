"""``dialogue:`` and ``feedback:`` in the cell file: how the decision layer talks (this
layer's settings, read and validated here)."""

from __future__ import annotations

import string
from dataclasses import dataclass

from modalities.schema import Section
from modalities.settings import REQUIRED, Choice, Keys, Number, Numbers, Text

# Feedback phrase keys and the placeholders each may use.
FEEDBACK_FIELDS: dict[str, frozenset[str]] = {
    "stopped": frozenset(),
    "no_object_seen": frozenset(),
    "point_at_object": frozenset(),
    "i_see": frozenset({"objects"}),
    "point_at_area": frozenset(),
    "snapped_object": frozenset({"object"}),
    "snapped_group": frozenset({"group"}),
    "snapped_area": frozenset({"area"}),
    "confirm": frozenset(),
    "picking": frozenset({"object"}),
    "picked": frozenset({"object"}),
    "placing": frozenset({"object", "area"}),
    "placed": frozenset({"object", "area"}),
    "giving": frozenset({"object"}),
    "given": frozenset({"object"}),
    "holding_already": frozenset({"object"}),
    "nothing_held": frozenset(),
    "failed": frozenset({"reason"}),
    "not_understood": frozenset({"text"}),
    "queued": frozenset({"command", "current"}),
    "queued_instead": frozenset({"command", "previous", "current"}),
    "nothing_to_repeat": frozenset(),
    "cannot_grasp": frozenset({"object"}),
    "confirm_command": frozenset({"command"}),
    "unsure_refused": frozenset({"text"}),
    "which": frozenset({"first", "second", "object"}),
    "which_class": frozenset({"first", "second"}),
    "unsure_target": frozenset({"object"}),
    "confirm_target": frozenset({"object"}),
    "declined": frozenset(),
    "no_object_seen_because": frozenset({"reason"}),
    "replaced": frozenset({"command", "current"}),
    "out_of_reach": frozenset({"object"}),
}
# Phrases a cell file may leave out (added after cell files were written): their default.
FEEDBACK_DEFAULTS = {
    "cannot_grasp": "I cannot pick the {object}.",
    "queued_instead": "I will {command} instead of {previous} after the {current}.",
    "confirm_command": "{command}?",
    "unsure_refused": "Sorry, I am not sure I heard that right: {text}.",
    "which": "The {first} or the {second} {object}?",
    "which_class": "The {first} or the {second}?",
    "unsure_target": "I am not sure which {object} you mean, so I do nothing",
    "confirm_target": "The {object}?",
    "declined": "All right, I do nothing.",
    "no_object_seen_because": "No object seen: {reason}.",
    "replaced": "I will {command} instead of the {current}.",
    "out_of_reach": "The {object} is out of my reach.",
}
CONFIRM = ("always", "when_unsure", "never")
PROMPTS = ("list_objects", "point")

DIALOGUE = Keys(
    "dialogue", "How the decision layer talks: prompts, questions, reminders.",
    Choice("prompt", "list_objects", "`list_objects`: \"I see: A, B and C. Which item should be picked?\"; "
           "`point`: \"Point at the object.\"", choices=PROMPTS),
    Choice("confirm", "when_unsure", "`when_unsure`: an unsure motion command or selection is asked back and "
           "nothing moves before a yes; `always`: that, and \"Confirm?\" after each selection; `never`: nothing "
           "is asked, the unsure is refused (`true`, `false`: the older `always`, `never`)", choices=CONFIRM),
    Number("confirm_timeout", 10.0, "no answer by then counts as no", "s", min=0.0, exclusive_min=True),
    Numbers("default_place", (0.4, 0.5), "where a held object goes when a pick needs the hand free (workplane "
            "x, y; on the board)", "m", n=2),
    Number("tick_hz", 10.0, "the tree's rate", "Hz", min=1.0, max=100.0),
    Number("remind_after", 6.0, "a selection with no pointing this long says its prompt again (twice at most; "
           "0: never)", "s", min=0.0, max=3600.0),
)  # fmt: skip


def _placeholders(key: str) -> str:
    allowed = sorted(FEEDBACK_FIELDS[key])
    return ", ".join(f"`{{{a}}}`" for a in allowed) if allowed else "none"


FEEDBACK = Keys(
    "feedback", "What the cell says; each phrase may use only its own `{placeholders}` (the what column).",
    *(Text(key, FEEDBACK_DEFAULTS.get(key, REQUIRED), f"placeholders: {_placeholders(key)}",
           shown=f"\"{FEEDBACK_DEFAULTS[key]}\"" if key in FEEDBACK_DEFAULTS else "")
      for key in FEEDBACK_FIELDS),
)  # fmt: skip


@dataclass(frozen=True)
class DialogueParams:
    """Attributes:
    prompt: ``list_objects`` ("I see: A, B and C. Which item...") or ``point``.
    confirm: ``when_unsure`` (the default): a motion command whose recognition is unsure
        (``Utterance.doubt``) is asked back ("Pick the big bolt?") and waits for yes or no
        before anything moves; ``always``: that, and "Confirm?" after every selection too;
        ``never``: nothing is asked, and an unsure motion command is refused with what was
        heard. ``true`` and ``false`` are read as ``always`` and ``never``. The same holds for
        a selection left unsure by the posterior (two close candidates): asked about ("The
        left or the right big bolt?", :mod:`trees.doubt`) unless ``never``, which refuses it.
    confirm_timeout_s: no answer by then counts as no.
    default_place: where a held object goes when a pick needs the hand free (board x, y).
    tick_hz: how often the tree ticks.
    remind_after_s: a selection with no pointing for this long says the prompt again (twice
        at most; 0: never).
    """

    prompt: str = DIALOGUE.default("prompt")
    confirm: str = DIALOGUE.default("confirm")
    confirm_timeout_s: float = DIALOGUE.default("confirm_timeout")
    default_place: tuple[float, float] = DIALOGUE.default("default_place")
    tick_hz: float = DIALOGUE.default("tick_hz")
    remind_after_s: float = DIALOGUE.default("remind_after")

    @staticmethod
    def from_section(s: Section, board_size: tuple[float, float]) -> DialogueParams:
        """Raises: ConfigError naming the file and the key (``default_place`` must lie on
        the board)."""
        s.known(*DIALOGUE.names())
        x, y = DIALOGUE.read(s, "default_place")
        if not (0 <= x <= board_size[0] and 0 <= y <= board_size[1]):
            raise s.error("default_place", f"a point on the {board_size[0]} x {board_size[1]} m board", [x, y])
        return DialogueParams(
            DIALOGUE.read(s, "prompt"),
            _confirm(s),
            DIALOGUE.read(s, "confirm_timeout"),
            (x, y),
            DIALOGUE.read(s, "tick_hz"),
            DIALOGUE.read(s, "remind_after"),
        )


def _confirm(s: Section) -> str:
    value = s.raw("confirm", DIALOGUE.default("confirm"))
    if isinstance(value, bool):  # the older form: true asked after every selection
        return "always" if value else "never"
    return str(DIALOGUE.read(s, "confirm"))


def read_feedback(s: Section) -> dict[str, str]:
    """The phrases of ``feedback:``, each using only its own placeholders."""
    s.known(*FEEDBACK.names())
    out = {}
    for key, allowed in FEEDBACK_FIELDS.items():
        text = FEEDBACK.read(s, key)
        try:
            used = {f for _, f, _, _ in string.Formatter().parse(text) if f is not None}
        except ValueError as exc:
            raise s.error(key, f"a phrase with valid {{placeholders}} ({exc})", text) from exc
        bad = sorted(used - allowed)
        if bad:
            allowed_txt = ", ".join("{" + a + "}" for a in sorted(allowed)) or "no placeholders"
            raise s.error(key, f"a phrase using only {allowed_txt}", text)
        try:  # filled now with words, as it will be: "{text:d}" fails here, not the first time it is said
            text.format(**dict.fromkeys(allowed, "words"))
        except (ValueError, IndexError, KeyError) as exc:
            raise s.error(key, f"a phrase whose placeholders take words ({exc})", text) from exc
        out[key] = text
    return out
