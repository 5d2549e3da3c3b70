"""What every command's parser shares: argparse's types for this project's options (each
refusal names the option and what was expected), the shared option groups (``--viewer``,
``--calibration``), the one-line parser, and the cell and JSON helpers the commands use."""

from __future__ import annotations

import argparse
import json
import math
import sys
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any, NoReturn

ROOT = Path(__file__).resolve().parents[2]
DEFAULT_CELL = ROOT / "config" / "cell.yaml"
Subparsers = Any  # argparse's _SubParsersAction (private): what each command's add_parser is given


class DefaultsHelpFormatter(argparse.HelpFormatter):
    """``--help`` names each option's default: a help text that does not say it itself gets
    ``(default: X)``; options without one (None, a flag's False) get nothing."""

    def _get_help_string(self, action: argparse.Action) -> str:
        text = action.help or ""
        default = action.default
        if "default" in text.lower() or default is None or default is False or default == argparse.SUPPRESS:
            return text
        if not action.option_strings:
            return text
        return f"{text} (default: %(default)s)".strip()

    def _expand_help(self, action: argparse.Action) -> str:
        """A default as one would type it: a list space-separated, a path in the repository
        relative to it."""
        default = action.default
        if isinstance(default, list | tuple):
            default = " ".join(str(v) for v in default)
        elif isinstance(default, str) and Path(default).is_absolute():
            default = _relative(default)
        if default is not action.default:
            import copy

            action = copy.copy(action)
            action.default = default
        return super()._expand_help(action)


def _relative(path: str) -> str:
    """A path inside the repository as the README writes it (``config/cell.yaml``)."""
    try:
        return str(Path(path).relative_to(ROOT))
    except ValueError:
        return path


def version() -> str:
    """The project's version (``pyproject.toml``), and the commit when run from a git checkout."""
    import subprocess
    import tomllib

    number = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))["project"]["version"]
    try:
        commit = subprocess.run(["git", "-C", str(ROOT), "describe", "--always", "--dirty"], capture_output=True,
                                text=True, timeout=5, check=True).stdout.strip()  # fmt: skip
    except (OSError, subprocess.SubprocessError):
        commit = ""
    return f"pointing-cell {number}" + (f" (git {commit})" if commit else "")


class VersionAction(argparse.Action):
    """``--version``: :func:`version`, worked out only when asked for (it runs git)."""

    def __init__(self, option_strings: Sequence[str], dest: str, help: str | None = None) -> None:
        super().__init__(option_strings, dest, nargs=0, default=argparse.SUPPRESS, help=help)

    def __call__(self, parser: argparse.ArgumentParser, *_: Any) -> None:
        print(version())  # on stdout, as argparse's own version action does
        parser.exit(0)


class OneLineParser(argparse.ArgumentParser):
    """argparse, with a mistake reported in one line (``python -m app run: error: argument
    --gap: ...``) and exit 2, without the usage block (``--help`` shows it); ``--help``
    names every option's default (:class:`DefaultsHelpFormatter`)."""

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        kwargs.setdefault("formatter_class", DefaultsHelpFormatter)
        super().__init__(*args, **kwargs)

    def error(self, message: str) -> NoReturn:
        self.exit(2, f"{self.prog}: error: {message} (see --help)\n")


def pointing_spec(text: str) -> str:
    """An argparse type: ``exact``, ``paper`` or a pointing file that reads as one."""
    if text in ("exact", "paper"):
        return text
    from app.sim.operator import load_pointing
    from modalities.schema import ConfigError

    if not Path(text).is_file():
        raise argparse.ArgumentTypeError(f"expected exact, paper or a pointing file (evaluate fit --save FILE), "
                                         f"got {text!r}")  # fmt: skip
    try:
        load_pointing(text)
    except ConfigError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None
    return text


def features_list(text: str) -> frozenset[str]:
    """An argparse type: ``none``, ``all`` or a comma-separated list of the evaluation's
    features (``calibration``, ``activation``, ``posterior``)."""
    from app.evaluation.protocols import FEATURES

    words = [w.strip() for w in text.split(",") if w.strip()]
    if words == ["none"]:
        return frozenset()
    if words == ["all"]:
        return frozenset(FEATURES)
    unknown = [w for w in words if w not in FEATURES]
    if not words or unknown:
        raise argparse.ArgumentTypeError(f"expected none, all or a comma-separated list of {', '.join(FEATURES)}, "
                                         f"got {text!r}")  # fmt: skip
    return frozenset(words)


def at_least(low: int) -> Callable[[str], int]:
    """An argparse type: a whole number >= ``low`` (argparse then names the option)."""

    def whole(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected a whole number >= {low}, got {text!r}") from None
        if value < low:
            raise argparse.ArgumentTypeError(f"expected a whole number >= {low}, got {value}")
        return value

    whole.__name__ = f"whole number >= {low}"
    return whole


def _number(text: str, low: float, strict: bool) -> float:
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not math.isfinite(value) or value < low or (strict and value == low):
        sign = ">" if strict else ">="
        raise argparse.ArgumentTypeError(f"expected a finite number {sign} {low:g}, got {text!r}")
    return value


def positive_number(text: str) -> float:
    """An argparse type: a finite number > 0."""
    return _number(text, 0.0, strict=True)


def non_negative_number(text: str) -> float:
    """An argparse type: a finite number >= 0."""
    return _number(text, 0.0, strict=False)


def output_folder(text: str) -> str:
    """An output folder: missing ones are created when written, a file in its place is refused."""
    path = Path(text)
    if path.exists() and not path.is_dir():
        raise argparse.ArgumentTypeError(f"{text}: a file is there; expected a folder (created when missing)")
    _writable(path)
    return text


def output_file(*suffixes: str) -> Callable[[str], str]:
    """An output file (with one of ``suffixes``): missing folders are created when written,
    a folder in its place is refused."""

    def check(text: str) -> str:
        path = Path(text)
        if path.is_dir():
            raise argparse.ArgumentTypeError(f"{text}: a folder is there; expected a file name")
        if suffixes and path.suffix.lower() not in suffixes:
            raise argparse.ArgumentTypeError(f"{text}: expected a {' or '.join(suffixes)} file")
        _writable(path.parent)
        return text

    return check


def new_file(*suffixes: str) -> Callable[[str], str]:
    """An output file (:func:`output_file`) that is not there yet: nothing the user has is
    written over."""
    check = output_file(*suffixes)

    def new(text: str) -> str:
        if Path(text).exists():
            raise argparse.ArgumentTypeError(f"{text}: exists; expected a new file (it is kept as it is)")
        return check(text)

    return new


def viewer_address(text: str) -> tuple[str, int]:
    """``[HOST:]PORT`` of ``--viewer`` (the host defaults to 127.0.0.1; port 0: any free one)."""
    host, _, port = text.rpartition(":")
    try:
        number = int(port)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r}: expected [HOST:]PORT, a port from 0 to 65535") from None
    if not 0 <= number <= 65535:
        raise argparse.ArgumentTypeError(f"{text!r}: expected a port from 0 to 65535")
    return (host or "127.0.0.1", number)


def add_viewer_options(parser: argparse.ArgumentParser, linger: bool = True) -> None:
    """``--viewer [HOST:]PORT`` (and ``--linger S``) on the commands that run the tree."""
    parser.add_argument("--viewer", nargs="?", const="127.0.0.1:8765", type=viewer_address, metavar="[HOST:]PORT",
                        help="serve a live view of the session in the browser (default 127.0.0.1:8765; "
                        "another address only when given)")  # fmt: skip
    if linger:
        parser.add_argument("--linger", type=non_negative_number, default=0.0, metavar="S",
                            help="with --viewer: keep serving S seconds after the end (default 0)")  # fmt: skip


def add_calibration_option(parser: argparse.ArgumentParser) -> None:
    """``--calibration FILE``: the operator's pointing calibration (instead of the cell's)."""
    parser.add_argument("--calibration", metavar="FILE",
                        help="the operator's pointing calibration (python -m app calibrate operator), instead of "
                        "the cell file's operator.calibration; none: no calibration")  # fmt: skip


def load_cell(args: argparse.Namespace) -> Any:
    """The cell of ``--cell``, with the operator file of ``--calibration`` when one is given.

    Raises:
        ConfigError: either file is not what it should be (named, with line and column).
    """
    import dataclasses

    from app.cell import CellConfig
    from modalities.pointing_calibration import OperatorCalibration

    cell = CellConfig.load(args.cell)
    if getattr(args, "calibration", None) == "none":
        cell = dataclasses.replace(cell, calibration=None)
    elif getattr(args, "calibration", None):
        cell = dataclasses.replace(cell, calibration=OperatorCalibration.load(args.calibration))
    return cell


def _writable(folder: Path) -> None:
    """The nearest folder that exists above ``folder`` (or itself) must be one we may write in,
    and not the filesystem's root: a missing folder is created inside an existing one
    (``out/samples``, ``/tmp/run``), never as a new top-level folder (``/nonexistent/dir``
    is a typo far more often than a wish)."""
    existing = folder.absolute()
    while not existing.exists():
        existing = existing.parent
    if not existing.is_dir():
        raise argparse.ArgumentTypeError(f"{folder}: {existing} is a file, not a folder")
    if existing != folder.absolute() and existing.parent == existing:
        missing = folder.absolute().parts[1]
        raise argparse.ArgumentTypeError(
            f"{folder}: there is no folder {existing}{missing}; expected a path inside an existing folder"
        )
    import os

    if not os.access(existing, os.W_OK):
        raise argparse.ArgumentTypeError(f"{folder}: no permission to write in {existing}")


def print_json(data: Any) -> None:
    """Valid JSON always: a number that is not finite (a figure with nothing to measure) is null."""
    json.dump(_finite(data), sys.stdout, indent=2, allow_nan=False)
    sys.stdout.write("\n")


def _finite(data: Any) -> Any:
    if isinstance(data, float):
        return data if math.isfinite(data) else None
    if isinstance(data, dict):
        return {k: _finite(v) for k, v in data.items()}
    if isinstance(data, list | tuple):
        return [_finite(v) for v in data]
    return data


# -- figures written into documents (--markdown FILE) --------------------------------------
def add_markdown_option(parser: argparse.ArgumentParser, block: str) -> None:
    """``--markdown FILE`` on ``parser``: what the command prints is also written into FILE
    as the block ``block`` (see :func:`written`)."""
    parser.add_argument("--markdown", type=Path, metavar="FILE",
                        help=f"also write what it prints into FILE, as the block '{block}' (replaced when there, "
                        "added at the end when not): figures in a document come from the command")  # fmt: skip


def written(run: Callable[[argparse.Namespace], int], block: Callable[[argparse.Namespace], str],
            words: list[str]) -> Callable[[argparse.Namespace], int]:  # fmt: skip
    """``run``, and with ``--markdown FILE`` what it printed written into FILE as the block
    ``block(args)``: the command that reruns it (the command line when it starts with
    ``words``, else ``words``), when and on what machine, then the output as it was."""
    import functools

    @functools.wraps(run)  # still the command's own function (its module, its name)
    def run_and_write(args: argparse.Namespace) -> int:
        if args.markdown is None:
            return run(args)
        import contextlib
        import io
        import os
        import shlex
        from datetime import UTC, datetime

        from app.runtime.generated import write_block

        load = os.getloadavg()[0]
        printed = io.StringIO()
        with contextlib.redirect_stdout(_Tee(sys.stdout, printed)):
            status = run(args)
        given = sys.argv[1:] if sys.argv[1 : 1 + len(words)] == words else words
        shown = "python -m app " + " ".join(shlex.quote(w) for w in _without_markdown(given))
        when = datetime.now(UTC).strftime("%Y-%m-%d")
        body = (
            f"`{shown}` on {when}, {os.cpu_count()} cores, load average {load:.1f} when it started"
            f"{'' if status == 0 else f', exit status {status}'}:\n\n```text\n{printed.getvalue()}```\n"
        )
        name = block(args)
        write_block(args.markdown, name, body, command=f"python -m app {name} --markdown")
        print(f"{args.markdown}: block '{name}' written", file=sys.stderr)
        return status

    return run_and_write


def _without_markdown(words: list[str]) -> list[str]:
    """A command line without its ``--markdown FILE`` (what reruns the command)."""
    out, skip = [], False
    for w in words:
        if skip or w.startswith("--markdown="):
            skip = False
            continue
        skip = w == "--markdown"
        if not skip:
            out.append(w)
    return out


class _Tee:
    """A text stream writing to two others (the terminal and a buffer); it reads as the
    first (its encoding, whether it is a terminal): a module imported while it stands in for
    stdout may ask (py_trees reads ``sys.stdout.encoding`` as it is imported)."""

    def __init__(self, *streams: Any) -> None:
        self.streams = streams

    @property
    def encoding(self) -> str:
        return str(getattr(self.streams[0], "encoding", None) or "utf-8")

    @property
    def errors(self) -> str | None:
        return getattr(self.streams[0], "errors", None)

    def isatty(self) -> bool:
        return bool(getattr(self.streams[0], "isatty", lambda: False)())

    def write(self, text: str) -> int:
        for s in self.streams:
            s.write(text)
        return len(text)

    def flush(self) -> None:
        for s in self.streams:
            s.flush()
