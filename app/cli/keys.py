"""`python -m app keys [--write | --check]`: the cell file's key reference, generated from the
keys each section declares (:mod:`modalities.settings`); ``--write`` puts it into
``config/README.md``, ``--check`` says whether the copy there is current."""

from __future__ import annotations

import argparse

from app.cell import REFERENCE
from app.cli.commands import add_command
from app.cli.options import ROOT, Subparsers
from app.runtime.generated import read_block, write_block
from modalities.settings import reference

README = ROOT / "config" / "README.md"
BLOCK = "the key reference"


def main(args: argparse.Namespace) -> int:
    text = reference(REFERENCE)
    if args.check:
        current = read_block(README, BLOCK) == text
        state = "current" if current else "not current (python -m app keys --write)"
        print(f"{README.relative_to(ROOT)}: {BLOCK} is {state}")
        return 0 if current else 1
    if args.write:
        changed = write_block(README, BLOCK, text)
        print(f"{README.relative_to(ROOT)}: {BLOCK} {'written' if changed else 'already current'}")
        return 0
    print(text, end="")
    return 0


def add_parser(sub: Subparsers) -> None:
    """This command's options (``python -m app keys --help``)."""
    keys = add_command(sub, "keys")
    mode = keys.add_mutually_exclusive_group()
    mode.add_argument("--write", action="store_true", help=f"write it into {README.relative_to(ROOT)}")
    mode.add_argument("--check", action="store_true", help=f"exit 1 when {README.relative_to(ROOT)}'s copy differs")
    keys.set_defaults(run=main)
