"""``python -m app``: a Ctrl-C while the command line is still being imported or its options
read ends it like one at any later moment (one line, exit 130), not with a traceback; one
after the command has ended changes nothing (its exit status stands)."""

import signal
import sys

try:
    from app.cli import main

    code = main()
except KeyboardInterrupt:
    print("interrupted (Ctrl-C)", file=sys.stderr)
    code = 130
signal.signal(signal.SIGINT, signal.SIG_IGN)
sys.exit(code)
