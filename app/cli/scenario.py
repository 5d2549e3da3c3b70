"""`python -m app scenario FILE [--json] [--snapshots] [--record OUT.mcap] [--viewer [HOST:]PORT
[--linger S]] [--speed fast|realtime]`: a scripted session on simulated time (the file format
is in tests/scenarios/README.md; loading and running in :mod:`app.sim.scenario`), recorded, watched."""

from __future__ import annotations

import argparse
import sys

from app.cli.commands import add_command
from app.cli.options import Subparsers, add_viewer_options, output_file
from app.sim.scenario import load_scenario, recorder_for, run
from app.sim.session import SimulatedSession
from app.viewer.server import serving
from modalities.schema import ConfigError


def main(args: argparse.Namespace) -> int:
    from app.cli.options import print_json

    try:
        scenario = load_scenario(args.file)
    except ConfigError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    recorder = recorder_for(scenario, args.record) if args.record else None
    with serving(args.viewer, scenario.cell, f"scenario {scenario.name}", linger=args.linger) as shown:

        def prepare(session: SimulatedSession) -> None:
            session.observer.sinks.extend(shown.sinks)
            if args.speed == "realtime":
                session.in_real_time()

        result = run(scenario, snapshots=args.snapshots, out=sys.stderr if args.json else sys.stdout,
                     recorder=recorder, prepare=prepare)  # fmt: skip
    if args.json:
        print_json(result)
    else:
        print(f"scenario: {scenario.name} ({scenario.source})")
        for e in result["events"]:
            if e["kind"] in ("heard", "said", "snap", "skill", "error"):
                fields = {k: v for k, v in e.items() if k not in ("t", "kind")}
                print(f"  {e['t']:7.2f} s  {e['kind']:6s} {fields}")
        for e in result["expectations"]:
            what = {
                k: v for k, v in e.items() if k not in ("ok", "detail") and not (k in ("target", "area") and v is None)
            }
            print(f"  [{'ok' if e['ok'] else 'FAIL'}] {what}: {e['detail']}")
        print("passed" if result["passed"] else "FAILED")
    return 0 if result["passed"] else 1


def add_parser(sub: Subparsers) -> None:
    """This command's options (``python -m app scenario --help``)."""
    scenario = add_command(sub, "scenario")
    scenario.add_argument("file", help="scenario YAML (the format: tests/scenarios/README.md)")
    scenario.add_argument("--json", action="store_true", help="print the JSON report")
    scenario.add_argument("--snapshots", action="store_true", help="print the tree whenever a decision changes")
    scenario.add_argument("--record", type=output_file(".mcap"), metavar="OUT.mcap",
                          help="record the session (MCAP, opens in Foxglove; replay it: app replay)")  # fmt: skip
    scenario.add_argument("--speed", choices=["fast", "realtime"], default="fast",
                          help="simulated time: as fast as possible or real time (default: %(default)s)")  # fmt: skip
    add_viewer_options(scenario)
    scenario.set_defaults(run=main)
