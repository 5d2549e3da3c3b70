"""``dialogue:`` and ``feedback:`` in the cell file: how the decision layer talks (this
layer's settings, read and validated here)."""

from __future__ import annotations

import string
from dataclasses import dataclass

from modalities.schema import Section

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
}
CONFIRM = ("always", "when_unsure", "never")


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

    prompt: str = "list_objects"
    confirm: str = "when_unsure"
    confirm_timeout_s: float = 10.0
    default_place: tuple[float, float] = (0.4, 0.5)
    tick_hz: float = 10.0
    remind_after_s: float = 6.0

    @staticmethod
    def from_section(s: Section, board_size: tuple[float, float]) -> DialogueParams:
        """Raises: ConfigError naming the file and the key (``default_place`` must lie on
        the board)."""
        x, y = s.numbers("default_place", 2, [0.4, 0.5])
        if not (0 <= x <= board_size[0] and 0 <= y <= board_size[1]):
            raise s.error("default_place", f"a point on the {board_size[0]} x {board_size[1]} m board", [x, y])
        params = DialogueParams(
            s.text("prompt", "list_objects", choices=("list_objects", "point")),
            _confirm(s),
            s.number("confirm_timeout", 10.0, min=0.0, exclusive_min=True),
            (x, y),
            s.number("tick_hz", 10.0, min=1.0, max=100.0),
            s.number("remind_after", 6.0, min=0.0, max=3600.0),
        )
        s.done()
        return params


def _confirm(s: Section) -> str:
    value = s.raw("confirm", "when_unsure")
    if isinstance(value, bool):  # the older form: true asked after every selection
        return "always" if value else "never"
    return s.text("confirm", "when_unsure", choices=CONFIRM)


def read_feedback(s: Section) -> dict[str, str]:
    """The phrases of ``feedback:``, each using only its own placeholders."""
    out = {}
    for key, allowed in FEEDBACK_FIELDS.items():
        text = s.text(key, FEEDBACK_DEFAULTS[key]) if key in FEEDBACK_DEFAULTS else s.text(key)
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
    s.done()
    return out
