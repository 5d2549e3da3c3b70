"""`python -m app bench scenarios`: how much faster than real time the scenarios run."""

from __future__ import annotations

import statistics
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from app.sim.scenario import load_scenario, run

GOAL_SPEEDUP = 200.0  # all scenarios together, CPU time
GOAL_BYSTANDER_SPEEDUP = 100.0  # each scenario with a bystander


def run_all(folders: list[Path], rounds: int = 3, progress: Callable[[str], None] | None = None) -> dict[str, Any]:
    """Each scenario of ``folders`` ``rounds`` times, the rounds interleaved (every scenario
    once, then again), after one untimed warm-up run (imports, the table's depth image). Per
    scenario the median CPU time (the process's, over the whole run: loading, setting up the
    cell, running it) and the median wall time; a busy machine inflates wall time far more
    than CPU time."""
    paths = sorted((p for folder in folders for p in folder.glob("*.yaml")), key=lambda p: p.stem)
    if paths:
        run(load_scenario(paths[0]))
    cpu: dict[str, list[float]] = {p.stem: [] for p in paths}
    wall: dict[str, list[float]] = {p.stem: [] for p in paths}
    passed: dict[str, bool] = {}
    simulated: dict[str, float] = {}
    bystanders: dict[str, int] = {}
    for i in range(rounds):
        if progress is not None:
            progress(f"round {i + 1}/{rounds}")
        for path in paths:
            start_cpu, start_wall = time.process_time(), time.perf_counter()
            scenario = load_scenario(path)
            result = run(scenario)
            cpu[path.stem].append(time.process_time() - start_cpu)
            wall[path.stem].append(time.perf_counter() - start_wall)
            passed[path.stem] = passed.get(path.stem, True) and bool(result["passed"])
            simulated[path.stem] = scenario.until
            bystanders[path.stem] = len(scenario.bystanders)
    rows: list[dict[str, Any]] = []
    for path in paths:
        name = path.stem
        c, w = statistics.median(cpu[name]), statistics.median(wall[name])
        rows.append({"scenario": name, "simulated_s": simulated[name], "cpu_s": round(c, 4), "wall_s": round(w, 4),
                     "speedup": round(simulated[name] / c, 1), "wall_speedup": round(simulated[name] / w, 1),
                     "bystanders": bystanders[name], "passed": passed[name]})  # fmt: skip
    total_sim = sum(r["simulated_s"] for r in rows)
    total_cpu = sum(r["cpu_s"] for r in rows)
    total_wall = sum(r["wall_s"] for r in rows)
    with_bystanders = [r["speedup"] for r in rows if r["bystanders"]]
    return {
        "scenarios": rows,
        "rounds": rounds,
        "simulated_s": total_sim,
        "cpu_s": round(total_cpu, 3),
        "wall_s": round(total_wall, 3),
        "speedup": round(total_sim / total_cpu, 1) if total_cpu else None,
        "wall_speedup": round(total_sim / total_wall, 1) if total_wall else None,
        "slowest_speedup": min((r["speedup"] for r in rows), default=None),
        "slowest_bystander_speedup": min(with_bystanders, default=None),
        "goal_speedup": GOAL_SPEEDUP,
        "goal_bystander_speedup": GOAL_BYSTANDER_SPEEDUP,
    }
