"""`python -m app samples [--out DIR] [--check]`: write the sample data (default
``config/samples/``) again, or check that the repository's copy is what the code makes."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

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
    if folder.exists():
        import shutil

        if not (folder / "session" / "frames.csv").is_file() and any(folder.iterdir()):
            from app.cli.errors import InputError

            raise InputError(f"--out {folder}: a folder with other files is there; expected a samples folder or "
                             "a new one")  # fmt: skip
        shutil.rmtree(folder)
    made = samples.generate(folder, progress=lambda what: print(f"writing {what}", file=sys.stderr, flush=True))
    size = sum(p.stat().st_size for p in made)
    print(f"{folder}: {len(made)} files, {size / 1e6:.1f} MB")
    return 0
