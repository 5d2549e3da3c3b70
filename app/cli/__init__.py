"""The command line: `python -m app <command> ...`. Each command lives in its own module,
which owns its parser (``add_parser``) and its ``main``; this module puts them together and
is the one error path every command goes through."""

from __future__ import annotations

import argparse
import importlib
import sys
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from app import PACKAGES
from app.cli.commands import COMMANDS
from app.cli.options import OneLineParser, VersionAction
from app.errors import USER_ERRORS


def build_parser(argv: Sequence[str] | None = None) -> argparse.ArgumentParser:
    """The command line's parser. With ``argv``, only the command it names gets its own
    options (its module imported); the others are listed by their line, which is all that
    ``--help`` shows of them. Without, every command's options (what documents and tests
    read)."""
    parser = OneLineParser(
        prog="python -m app",
        description="Voice-and-gesture target selection for a collaborative robot cell.",
    )
    parser.add_argument("--version", action=VersionAction, help="print the version and exit")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    named = None if argv is None else next((a for a in argv if not a.startswith("-")), "")
    chosen = {c.module for c in COMMANDS if argv is None or c.name == named}
    added: set[str] = set()
    for command in COMMANDS:
        if command.module not in chosen:
            sub.add_parser(command.name, help=command.help)  # listed; never run (another command was named)
        elif command.module not in added:
            importlib.import_module(command.module).add_parser(sub)  # every command it owns
            added.add(command.module)
    return parser


class _CtrlC:
    """Python's own SIGINT handler, remembering that Ctrl-C came: a native module being
    initialised when it comes (onnxruntime's, at a model's first load) turns the
    KeyboardInterrupt into "ImportError: initialization failed", which is still Ctrl-C."""

    def __init__(self) -> None:
        self.pressed = False

    def __call__(self, signum: int, frame: Any) -> None:
        self.pressed = True
        raise KeyboardInterrupt


def parse(argv: Sequence[str] | None = None) -> argparse.Namespace:
    """The command line as the commands take it. ``ros NODE`` also takes ROS remappings
    (``name:=value``, ``__name:=...``, ``_param:=...``): they stay in ``sys.argv`` for rospy,
    which reads them there, and are listed in ``args.remaps``; any other command refuses one.

    Raises:
        SystemExit: 2, with one line, on a bad command line.
    """
    argv = sys.argv[1:] if argv is None else list(argv)
    parser = build_parser(argv)
    args, unknown = parser.parse_known_args(argv)
    remaps = [a for a in unknown if ":=" in a and not a.startswith("-")]
    others = [a for a in unknown if a not in remaps]
    if others:
        parser.error(f"unrecognized arguments: {' '.join(others)}")
    if remaps and args.command != "ros":
        parser.error(f"{remaps[0]}: a ROS remapping; only 'ros NODE' takes one")
    args.remaps = remaps
    return args


def main(argv: Sequence[str] | None = None) -> int:
    import signal
    import threading

    ctrl_c = _CtrlC()
    installed = threading.current_thread() is threading.main_thread() and \
        signal.getsignal(signal.SIGINT) is signal.default_int_handler  # fmt: skip
    if installed:
        signal.signal(signal.SIGINT, ctrl_c)
    args = sys.argv[1:] if argv is None else list(argv)
    named = next((a for a in args if not a.startswith("-")), "")  # the command, before its module is imported

    def parse_and_run() -> int:
        parsed = parse(args)
        code: int = parsed.run(parsed)
        return code

    try:
        return _one_error_path(parse_and_run, ctrl_c, named)
    finally:
        if installed:
            signal.signal(signal.SIGINT, signal.default_int_handler)


def _command(args: argparse.Namespace, ctrl_c: _CtrlC) -> int:
    """The command, through the one error path."""
    return _one_error_path(lambda: args.run(args), ctrl_c, getattr(args, "command", ""))


def _one_error_path(run: Callable[[], int], ctrl_c: _CtrlC, named: str) -> int:
    """``run`` (reading the command line imports the named command's module, so a Ctrl-C or
    a missing package can come then too): a user's error in one line, exit 2; Ctrl-C, 130;
    a bug, one line and the traceback saved, 70."""
    try:
        return run()
    except KeyboardInterrupt:  # Ctrl-C: one line, the shell's convention (a live run stops its robot first)
        print("interrupted (Ctrl-C)", file=sys.stderr)
        return 130
    except USER_ERRORS as exc:
        if ctrl_c.pressed:  # a Ctrl-C in a native module's start reads as its ImportError ("LiteRT is missing")
            print("interrupted (Ctrl-C)", file=sys.stderr)
            return 130
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except ModuleNotFoundError as exc:
        if (exc.name or "").split(".")[0] in PACKAGES:
            return _internal_error(exc, ctrl_c)  # a module of this project missing is a bug
        print(f"error: python -m app {named} needs the Python module {exc.name!r}, which a cell's run-time "
              "install leaves out: ./bootstrap.sh --test installs the developers' packages (--bench also the bench's)",
              file=sys.stderr)  # fmt: skip
        return 2
    except BrokenPipeError:  # the output went to `head` or a closed pager: stop quietly
        import os

        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0
    except Exception as exc:  # a bug, not the user's input: a short message, the traceback kept in a file
        return _internal_error(exc, ctrl_c)


def _internal_error(exc: Exception, ctrl_c: _CtrlC) -> int:
    if ctrl_c.pressed:  # what a Ctrl-C became inside a native module: still Ctrl-C
        print("interrupted (Ctrl-C)", file=sys.stderr)
        return 130
    print(f"internal error: {type(exc).__name__}: {_short(str(exc))} (a bug, not your input; "
          f"{_save_traceback(exc)})", file=sys.stderr)  # fmt: skip
    return INTERNAL_ERROR


INTERNAL_ERROR = 70  # sysexits' EX_SOFTWARE
CRASH_DIR = Path.home() / ".cache" / "pointing-cell" / "crashes"


def _short(text: str, limit: int = 200) -> str:
    line = " ".join(text.split())
    return line if len(line) <= limit else line[: limit - 3] + "..."


def _save_traceback(exc: BaseException) -> str:
    """Writes the traceback to a file of ``$POINTING_CELL_CRASHES`` (default CRASH_DIR) and says
    where; when no file can be written, the traceback goes to stderr instead (never lost)."""
    import os
    import time
    import traceback

    text = "".join(traceback.format_exception(exc))
    folder = Path(os.environ.get("POINTING_CELL_CRASHES", CRASH_DIR))
    try:
        folder.mkdir(parents=True, exist_ok=True)
        path = folder / f"{time.strftime('%Y%m%d-%H%M%S')}-{os.getpid()}.txt"
        path.write_text(f"python -m app {' '.join(sys.argv[1:])}\n\n{text}", encoding="utf-8")
    except OSError as e:
        sys.stderr.write(text)
        return f"the traceback is above: it could not be saved in {folder} ({e.strerror})"
    return f"the traceback is saved in {path}"
