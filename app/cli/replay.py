"""`python -m app replay FILE.mcap [--cell C] [--json] [--viewer PORT]` and
`python -m app record-info FILE.mcap`: a session recording, replayed or summarised
(:mod:`app.sim.replay`). Replay exits 0 when every decision is reproduced, 1 when one
differs, 2 for a file that is not a recording."""

from __future__ import annotations

import argparse
import sys
from typing import Any

from app.cli.commands import add_command
from app.cli.options import Subparsers, add_viewer_options
from app.sim.replay import cell_of, read_recording, replay

SHOWN = 20  # differences printed (all of them with --json)


def main(args: argparse.Namespace) -> int:
    from app.cli.options import print_json

    recording = read_recording(args.file)
    cell = cell_of(recording, args.cell)
    with viewer_for(args, cell) as shown:
        result = replay(recording, cell, sinks=shown.sinks)
    if args.json:
        print_json(result.as_dict())
    else:
        print(f"replayed {args.file}: {result.ticks} ticks, {recording.duration:.1f} s of "
              f"{recording.session.get('kind', 'session')} {recording.session.get('name', '')}".rstrip())  # fmt: skip
        for d in result.differences[:SHOWN]:
            said = (
                f"; said {d.said['recorded']} -> {d.said['replayed']}"
                if d.said["recorded"] != d.said["replayed"]
                else ""
            )
            print(
                f"  tick {d.tick} ({d.t:.2f} s) {d.node or 'said'}: recorded {d.recorded}, replayed {d.replayed}{said}"
            )
        if len(result.differences) > SHOWN:
            print(f"  ... and {len(result.differences) - SHOWN} more (--json lists all)")
        print("every decision reproduced" if not result.differences else
              f"{len(result.differences)} differences; the first at tick {result.differences[0].tick}")  # fmt: skip
    return 1 if result.differences else 0


def viewer_for(args: argparse.Namespace, cell: Any) -> Any:
    from app.viewer.server import serving

    return serving(args.viewer, cell, f"replay of {args.file}", linger=args.linger)


def info(args: argparse.Namespace) -> int:
    from app.cli.options import print_json

    recording = read_recording(args.file)
    summary: dict[str, Any] = {
        "file": str(recording.path),
        "session": recording.session,
        "duration_s": round(recording.duration, 3),
        "files": {name: len(data) for name, data in recording.files.items()},
        "channels": {
            topic: {"schema": recording.schemas[topic], "messages": n} for topic, n in sorted(recording.counts.items())
        },
        "ticks": recording.counts.get("/tree/tick", 0),
        "said": [line for m in recording.of("/tree/tick") for line in m["said"]],
    }
    if args.json:
        print_json(summary)
        return 0
    print(f"{recording.path}: {recording.session.get('kind', 'session')} {recording.session.get('name', '')}, "
          f"{summary['duration_s']:.1f} s, {summary['ticks']} ticks")  # fmt: skip
    for key in ("cell", "scenario"):
        if key in recording.session:
            print(f"  {key}: {recording.session[key]}")
    for topic, c in summary["channels"].items():
        print(f"  {topic:22s} {c['messages']:7d}  {c['schema']}")
    print(f"  said: {len(summary['said'])} lines", file=sys.stdout)
    return 0


def add_parser(sub: Subparsers) -> None:
    """This command's options (``python -m app replay --help``)."""
    replay = add_command(sub, "replay")
    replay.add_argument("file", help="a session recording (.mcap, from --record)")
    replay.add_argument("--cell", help="replay on this cell file instead of the recorded one")
    replay.add_argument("--json", action="store_true", help='print {"ticks": N, "differences": [...]}')
    add_viewer_options(replay)
    replay.set_defaults(run=main)

    record_info = add_command(sub, "record-info")
    record_info.add_argument("file", help="a session recording (.mcap)")
    record_info.add_argument("--json", action="store_true", help="print JSON")
    record_info.set_defaults(run=info)
