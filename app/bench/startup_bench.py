"""`python -m app bench startup`: how long the command line takes to start, each command run
in a fresh interpreter (``python -m app ...``), the commands interleaved round by round.

Per command the median wall time and the median CPU time (the child's, user and system);
the goal is half a second for ``--help`` and for a short command. Only the module of the
command named is imported (:mod:`app.cli.commands`); ``python -X importtime -m app ...``
shows what each import costs."""

from __future__ import annotations

import resource
import statistics
import subprocess
import sys
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

GOAL_S = 0.5
COMMANDS: tuple[tuple[str, ...], ...] = (
    ("--help",),
    ("scenario", "--help"),
    ("run", "--help"),
    ("keys",),
    ("tree", "--format", "ascii"),
    ("evaluate", "--help"),
)


def run(root: Path, rounds: int = 5, commands: Sequence[tuple[str, ...]] = COMMANDS,
        progress: Callable[[str], None] | None = None) -> dict[str, Any]:  # fmt: skip
    wall: dict[tuple[str, ...], list[float]] = {c: [] for c in commands}
    cpu: dict[tuple[str, ...], list[float]] = {c: [] for c in commands}
    for i in range(rounds):
        if progress is not None:
            progress(f"round {i + 1}/{rounds}")
        for command in commands:
            before = resource.getrusage(resource.RUSAGE_CHILDREN)
            start = time.perf_counter()
            done = subprocess.run([sys.executable, "-m", "app", *command], cwd=root,
                                  stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)  # fmt: skip
            wall[command].append(time.perf_counter() - start)
            after = resource.getrusage(resource.RUSAGE_CHILDREN)
            cpu[command].append(after.ru_utime - before.ru_utime + after.ru_stime - before.ru_stime)
            if done.returncode != 0:
                raise RuntimeError(f"python -m app {' '.join(command)} exited {done.returncode}: {done.stderr.strip()}")
    rows: list[dict[str, Any]] = [{"command": " ".join(c), "wall_s": round(statistics.median(wall[c]), 3),
             "cpu_s": round(statistics.median(cpu[c]), 3)} for c in commands]  # fmt: skip
    return {"rounds": rounds, "commands": rows, "goal_s": GOAL_S,
            "slowest_wall_s": max(r["wall_s"] for r in rows)}  # fmt: skip
