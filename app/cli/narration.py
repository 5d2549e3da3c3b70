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
    return f"{e.kind:7s} {f}"


def print_event(e: Event) -> None:
    line = describe(e)
    if line is not None:
        print(f"  {e.t:6.2f} s  {line}", flush=True)
