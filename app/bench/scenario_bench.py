"""`python -m app bench scenarios`: how much faster than real time the scenarios run."""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

from app.sim.scenario import load_scenario, run


def run_all(folders: list[Path]) -> dict[str, Any]:
    """Each scenario of ``folders`` once, after one untimed warm-up run (imports, the table's
    depth image)."""
    paths = sorted((p for folder in folders for p in folder.glob("*.yaml")), key=lambda p: p.stem)
    if paths:
        run(load_scenario(paths[0]))
    rows = []
    for path in paths:
        scenario = load_scenario(path)
        start = time.perf_counter()
        result = run(scenario)
        wall = time.perf_counter() - start
        rows.append({"scenario": path.stem, "simulated_s": scenario.until, "wall_s": round(wall, 4),
                     "speedup": round(scenario.until / wall, 1), "passed": result["passed"]})  # fmt: skip
    simulated = sum(r["simulated_s"] for r in rows)
    wall = sum(r["wall_s"] for r in rows)
    return {
        "scenarios": rows,
        "simulated_s": simulated,
        "wall_s": round(wall, 3),
        "speedup": round(simulated / wall, 1) if wall else None,
        "slowest_speedup": min((r["speedup"] for r in rows), default=None),
        "goal_speedup": 100.0,
    }
