"""`python -m app listen --wav F [F ...] [--json]`: what the recogniser hears in each file,
and what the cell makes of it."""

from __future__ import annotations

import argparse
import json
import sys

from app.cell import CellConfig
from modalities.asr.audio import read_wav
from modalities.asr.sphinx import SphinxRecogniser
from modalities.speech import UtteranceParser


def main(args: argparse.Namespace) -> int:
    cell = CellConfig.load(args.cell)
    recogniser = SphinxRecogniser(cell)
    parser = UtteranceParser(cell)
    for path in args.wav:
        heard = recogniser.recognise(read_wav(path))
        u = parser.parse(heard.text)
        row = {"file": path, "text": heard.text, "command": u.command or u.answer,
               "group": u.object_class or u.group, "area": u.area}  # fmt: skip
        if args.json:
            print(json.dumps(row), flush=True)
        else:
            said = f"{heard.text!r}" if heard.text else ("(not the cell's words)" if heard.rejected else "(silence)")
            print(f"{path}: {said} -> command {row['command']}, group {row['group']}, area {row['area']}")
    sys.stdout.flush()
    return 0
