"""``python -m app``: a Ctrl-C while the command line is still being imported or its options
read ends it like one at any later moment (one line, exit 130), not with a traceback; one
after the command has ended changes nothing (its exit status stands).

A process ended by Ctrl-C leaves at once (``os._exit``) once its output is flushed: by then
the command has stopped its robot and closed what it wrote. Leaving through the interpreter
would not always give 130: a Ctrl-C that landed inside code run from a string (the
``exec`` with which ``dataclasses`` builds its methods during an import) marks the
interpreter as ended by an unhandled Ctrl-C, and it then kills itself with SIGINT (exit
-2) whatever the command returned."""

import contextlib
import os
import signal
import sys

try:
    from app.cli import main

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
