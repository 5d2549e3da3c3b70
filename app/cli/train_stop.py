"""`python -m app train-stop [--out F] [--jobs N] [--windows F] [--json]`: train the stop-word network
(:mod:`app.training.stop_words` has the recipe) and say how it does on its validation voices."""

from __future__ import annotations

import argparse
import importlib.util
import sys
from pathlib import Path

from app.cli.commands import add_command
from app.cli.options import ROOT, Subparsers, print_json
from app.errors import InputError


def main(args: argparse.Namespace) -> int:
    out = Path(args.out)
    if not out.parent.is_dir():
        raise InputError(f"--out {out}: no folder {out.parent}")
    if args.jobs < 1:
        raise InputError(f"--jobs {args.jobs}: expected 1 or more")
    kept = Path(args.windows) if args.windows else None
    if kept is not None and not kept.parent.is_dir():
        raise InputError(f"--windows {kept}: no folder {kept.parent}")
    from app.training import stop_words

    if kept is not None and kept.is_file():
        try:
            stop_words.check_kept(kept)  # before anything is installed or trained
        except stop_words.KeptWindowsError as e:
            raise InputError(f"--windows {e}") from None
    if importlib.util.find_spec("sklearn") is None:
        raise InputError("train-stop needs scikit-learn: ./bootstrap.sh --bench installs it")

    def progress(line: str) -> None:
        if not args.json:
            print(line, file=sys.stderr, flush=True)

    result = stop_words.run(out, args.jobs, progress, kept)
    if args.json:
        print_json(result)
        return 0
    print(f"{result['weights']}: sha256 {result['sha256']} ({result['epochs']} epochs on "
          f"{result['training windows']} windows)")  # fmt: skip
    print(f"on the validation voices ({result['validation windows']} windows), handed on at each threshold:")
    for row in result["validation"]:
        print("  " + ", ".join(f"{k} {v}" for k, v in row.items()))
    return 0


def add_parser(sub: Subparsers) -> None:
    """This command's options (``python -m app train-stop --help``)."""
    train_stop = add_command(sub, "train-stop")
    train_stop.add_argument(
        "--out",
        default=str(ROOT / "modalities" / "asr" / "stop_words.npz"),
        help="where the weights go (then pin their sha256 in modalities/asr/stop_words.py)",
    )
    train_stop.add_argument("--jobs", type=int, default=2, help="voices synthesised at once")
    train_stop.add_argument(
        "--windows",
        metavar="F",
        help="keep the labelled windows in F, or train on those F kept (no synthesis; same recipe only)",
    )
    train_stop.add_argument("--json", action="store_true", help="the figures as JSON")
    train_stop.set_defaults(run=main)
