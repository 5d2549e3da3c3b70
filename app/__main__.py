"""``python -m app``: a Ctrl-C while the command line is still being imported or its options
read ends it like one at any later moment (one line, exit 130), not with a traceback; one
after the command has ended changes nothing (its exit status stands).

A process ended by Ctrl-C leaves at once (``os._exit``) once its output is flushed: by then
the command has stopped its robot and closed what it wrote. Leaving through the interpreter
would not always give 130: a Ctrl-C that landed inside code run from a string (the
``exec`` with which ``dataclasses`` builds its methods during an import) marks the
interpreter as ended by an unhandled Ctrl-C, and it then kills itself with SIGINT (exit
-2) whatever the command returned.

Run by a Python without the project's packages (the system's ``python3`` rather than the
venv's), it says so in one line, naming the Python to use, and exits 2."""

import contextlib
import os
import signal
import sys

from app import PACKAGES

pressed: list[bool] = []


def _interrupted(signum: int, frame: object) -> None:
    """Ctrl-C while the command line is imported: remembered, since a native module being
    initialised (``_ssl``, under ``http.server``) can turn the KeyboardInterrupt into another
    error (``TypeError: expected a message argument``), which is still the Ctrl-C."""
    pressed.append(True)
    raise KeyboardInterrupt


signal.signal(signal.SIGINT, _interrupted)
try:
    try:
        from app.cli import main
    except Exception as exc:
        if pressed:  # whatever the import became, it was the Ctrl-C
            raise KeyboardInterrupt from None
        if not isinstance(exc, ModuleNotFoundError) or (exc.name or "").split(".")[0] in PACKAGES:
            raise  # a bug (a module of this project missing is one too), not the user's Python
        venv = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), ".venv", "bin", "python")
        print(f"python -m app: {sys.executable} does not have the project's packages (no module named "
              f"{exc.name!r}); run {venv} -m app, or `source .venv/bin/activate` first "
              "(make demo or ./bootstrap.sh makes the venv)", file=sys.stderr)  # fmt: skip
        sys.exit(2)
    signal.signal(signal.SIGINT, signal.default_int_handler)  # main() puts its own in (app.cli._CtrlC)
    code = main()
except KeyboardInterrupt:
    print("interrupted (Ctrl-C)", file=sys.stderr)
    code = 130
signal.signal(signal.SIGINT, signal.SIG_IGN)
if code == 130:
    for stream in (sys.stdout, sys.stderr):
        with contextlib.suppress(OSError, ValueError):  # a closed pipe or stream: nothing more reaches it
            stream.flush()
    os._exit(130)
sys.exit(code)
