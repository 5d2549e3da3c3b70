"""`python -m app listen --wav F [F ...] [--json] [--engine NAME]`: what the recogniser hears
in each file, and what the cell makes of it. The stop detector listens too: a stop word
anywhere in a file makes its command ``stop``, heard by the recogniser (the parser takes a
stop word anywhere) or spotted by the detector (unless the recogniser understood something
else in the file, which the cell would do after stopping)."""

from __future__ import annotations

import argparse
import json
import sys

from app.cell import CellConfig
from app.cli.commands import add_command
from app.cli.options import DEFAULT_CELL, Subparsers
from modalities.asr.audio import read_wav
from modalities.asr.engines import recogniser
from modalities.asr.settings import ENGINES
from modalities.asr.stop import StopSpotter, with_spotted_stop
from modalities.speech import UtteranceParser


def main(args: argparse.Namespace) -> int:
    cell = CellConfig.load(args.cell)
    audio = {path: read_wav(path) for path in args.wav}  # every file read before anything is heard
    engine = recogniser(cell, args.engine or cell.speech.engine, cell.speech.model)
    stops = StopSpotter(cell)
    parser = UtteranceParser(cell)
    for path, samples in audio.items():
        heard = engine.recognise(samples)
        spotted = stops.spot(samples)
        u = with_spotted_stop(parser.parse(heard.text), spotted)
        row = {"file": path, "text": heard.text, "command": u.command or u.answer, "group": u.object_class or u.group,
               "area": u.area, "stop_spotted": bool(spotted)}  # fmt: skip
        if args.json:
            print(json.dumps(row), flush=True)
        else:
            said = f"{heard.text!r}" if heard.text else ("(not the cell's words)" if heard.rejected else "(silence)")
            why = f" ({u.refused})" if u.refused else (f" (unsure: {u.doubt})" if u.doubt else "")
            stop = f"; stop word {spotted[0].word!r} spotted at {spotted[0].at_s:.2f} s" if spotted else ""
            print(f"{path}: {said} -> command {row['command']}, group {row['group']}, area {row['area']}{why}{stop}")
    sys.stdout.flush()
    return 0


def add_parser(sub: Subparsers) -> None:
    """This command's options (``python -m app listen --help``)."""
    listen = add_command(sub, "listen")
    listen.add_argument("--wav", nargs="+", required=True, metavar="F", help="WAV files, one utterance each")
    listen.add_argument("--json", action="store_true", help="one JSON line per file")
    listen.add_argument("--engine", choices=ENGINES, help="the recogniser (default: the cell's speech.engine)")
    listen.add_argument("--cell", default=str(DEFAULT_CELL), help="cell file (its phrases and speech settings)")
    listen.set_defaults(run=main)
