"""`python -m app samples [--out DIR] [--check]`: write the sample data (default
``config/samples/``) again, or check that the repository's copy is what the code makes."""

from __future__ import annotations

import argparse
import shutil
import sys
from pathlib import Path

from app.cli.commands import add_command
from app.cli.options import Subparsers, output_folder
from app.errors import InputError
from app.sim import samples


def main(args: argparse.Namespace) -> int:
    folder = Path(args.out) if args.out else samples.FOLDER
    if args.check:
        print(f"regenerating the samples to compare with {folder} ...", file=sys.stderr, flush=True)
        stale = samples.differences(folder)
        for line in stale:
            print(f"{folder}/{line}")
        print(f"{folder}: {'current' if not stale else f'{len(stale)} files not current (python -m app samples)'}")
        return 1 if stale else 0
    if folder.is_dir():  # nothing the user put there is lost
        known = samples.expected_files()
        others = sorted(p.relative_to(folder).as_posix() for p in folder.rglob("*")
                        if p.is_file() and p.relative_to(folder).as_posix() not in known)  # fmt: skip
        if others:
            listed = ", ".join(others[:3]) + (" ..." if len(others) > 3 else "")
            raise InputError(f"--out {folder}: holds files the samples do not ({listed}); expected a samples "
                             "folder or a new one, nothing written")  # fmt: skip
        shutil.rmtree(folder)
    made = samples.generate(folder, progress=lambda what: print(f"writing {what}", file=sys.stderr, flush=True))
    size = sum(p.stat().st_size for p in made)
    print(f"{folder}: {len(made)} files, {size / 1e6:.1f} MB")
    return 0


def add_parser(sub: Subparsers) -> None:
    """This command's options (``python -m app samples --help``)."""
    samples = add_command(sub, "samples")
    samples.add_argument("--out", type=output_folder, help="write here instead (default: config/samples)")
    samples.add_argument("--check", action="store_true",
                         help="regenerate into a scratch folder and name each file that differs (exit 1)")  # fmt: skip
    samples.set_defaults(run=main)
