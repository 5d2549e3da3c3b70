"""One line per event, as the demo and live runs print them: heard, said, selections, robot
skills and decisions."""

from __future__ import annotations

from skills.events import Event


def describe(e: Event) -> str | None:
    """The event as a line (without its time), or None for events not worth a line."""
    f = e.fields
    if e.kind == "heard":
        return f'heard   "{f["text"]}"'
    if e.kind == "said":
        return f'says    "{f["text"]}"'
    if e.kind == "snap":
        return f"selects {f['target']} ({f['cls'] or 'area'}) by {f['server']}, confidence {f['confidence']:.2f}"
    if e.kind == "skill":
        return f"robot   {f['skill']} {'done' if f['ok'] else 'FAILED: ' + str(f.get('reason'))}"
    if e.kind == "decision":
        if "command" in f:
            return f"decides {f['command']}" + (f" (the {f['group'].replace('_', ' ')})" if f.get("group") else "")
        return "decides stop" if f.get("stop") else None
    if e.kind == "notice":
        return f"notice  {f['text']}"
    if e.kind == "cut":  # the voice stopped it for a newer line
        return f'voice   cut short: "{f["text"]}"'
    if e.kind == "unsaid":  # dropped from the voice's queue, never spoken
        return f'voice   dropped, {f["waited_s"]:.1f} s late: "{f["text"]}"'
    if e.kind == "question":
        options = ", ".join(f"{said.replace('_', ' ')} -> {meant}" for said, meant in f.get("options", {}).items())
        return f"waits   for an answer ({f.get('by')}): {options}"
    if e.kind == "answer":
        return f'answer  "{f["text"]}" -> {f.get("chosen") or "nothing chosen"}'
    if e.kind == "error":
        return f"error   {f.get('message') or f.get('what')}"
    return _as_fields(e)


def in_words(e: Event) -> str:
    """The event as words, always (a viewer's or a recording's log): :func:`describe`'s line,
    or the kind and its fields as key value pairs for the events the demo does not print."""
    return describe(e) or _as_fields(e)


def _as_fields(e: Event) -> str:
    """The kind, then each field as ``key value``."""
    return f"{e.kind:7s} " + "; ".join(f"{k} {_plain(v)}" for k, v in e.fields.items())


def _plain(value: object) -> str:
    """A field's value as words: a mapping as ``key value`` pairs, a list comma-separated."""
    if isinstance(value, dict):
        return ", ".join(f"{k} {_plain(v)}" for k, v in value.items())
    if isinstance(value, list | tuple):
        return ", ".join(_plain(v) for v in value)
    return str(value)


def print_event(e: Event) -> None:
    line = describe(e)
    if line is not None:
        print(f"  {e.t:6.2f} s  {line}", flush=True)
