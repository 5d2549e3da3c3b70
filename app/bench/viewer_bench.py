"""What watching and recording cost (``python -m app bench viewer``).

- The tick's cost: the demo's session (47 s of simulated time, the paper's three tasks) run
  four ways, interleaved and repeated: plain; with the tick records built (the observer with a
  sink that drops them); with a viewer served and a page polling it at the tick rate (a
  client thread reading ``/api/ticks`` as the page does); with a recording. Each tick's time
  (the tree's tick and every post-tick handler) is measured on the wall clock.
- A recording's size per minute: the same session recorded without images, and with the
  simulated camera's rendered 1280x720 colour frames (fresh sensor noise in each, as in a
  real camera's: the same frame again would be squeezed away by the compression) kept at
  2 Hz as a camera run keeps them (JPEG, quality 80).
"""

from __future__ import annotations

import json
import tempfile
import threading
import time
import urllib.request
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from app.cell import CellConfig
from app.runtime.recording import SessionRecorder
from app.sim.camera import SimulatedCamera
from app.sim.cell import SimulatedOperator
from app.sim.operator import PointingError
from app.sim.session import SimulatedSession, simulated_session
from app.viewer.server import ViewerServer, ViewerState

MODES = ("plain", "tick records", "viewer + page", "recording")


def _session(cell: CellConfig, recorder: SessionRecorder | None = None) -> tuple[SimulatedSession, float]:
    from app.sim.demo_script import script_for

    script, until = script_for(cell)
    operator = SimulatedOperator(cell, "right", PointingError.paper("right", cell.operator.handedness), script,
                                 np.random.default_rng(1))  # fmt: skip
    return simulated_session(cell, operator, seed=1, recorder=recorder), until


def _timed(session: SimulatedSession, until: float) -> list[float]:
    """Each tick's wall time (the tick and its post-tick handlers), seconds."""
    times: list[float] = []
    tick = session.tree.tick

    def timed_tick(*args: Any, **kwargs: Any) -> None:
        start = time.perf_counter()
        tick(*args, **kwargs)
        times.append(time.perf_counter() - start)

    session.tree.tick = timed_tick  # type: ignore[method-assign]
    session.run_until(until)
    return times


def _poller(url: str, hz: float, stop: threading.Event) -> Callable[[], int]:
    """A page's polling: ``/api/ticks?since=last`` at ``hz``, in a thread; returns the count read."""
    got = {"n": 0, "last": -1}

    def poll() -> None:
        while not stop.is_set():
            with urllib.request.urlopen(f"{url}api/ticks?since={got['last']}", timeout=5) as r:
                ticks = json.load(r)["ticks"]
            if ticks:
                got["n"] += len(ticks)
                got["last"] = ticks[-1]["i"]
            stop.wait(1.0 / hz)

    threading.Thread(target=poll, daemon=True).start()
    return lambda: got["n"]


def _one(cell: CellConfig, mode: str, folder: Path) -> list[float]:
    if mode == "recording":
        recorder = SessionRecorder(folder / "bench.mcap", {"kind": "bench", "cell": cell.source},
                                   {"cell.yaml": Path(cell.source)})  # fmt: skip
        session, until = _session(cell, recorder)
        try:
            return _timed(session, until)
        finally:
            recorder.close()
    session, until = _session(cell)
    if mode == "tick records":
        session.observer.sinks.append(lambda record: None)
        return _timed(session, until)
    if mode == "viewer + page":
        state = ViewerState(cell)
        server = ViewerServer(state, "127.0.0.1", 0)
        session.observer.sinks.append(state.add)
        stop = threading.Event()
        _poller(server.url, cell.dialogue.tick_hz, stop)
        try:
            return _timed(session, until)
        finally:
            stop.set()
            server.close()
    return _timed(session, until)


def _recorded(cell: CellConfig, path: Path, hz: float, frame: Callable[[], Any]) -> dict[str, Any]:
    """The demo's session recorded into ``path``, with ``frame()`` (a new BGR image each
    call: a camera's frames differ at least by their noise) as the camera's image at ``hz``."""
    recorder = SessionRecorder(path, {"kind": "bench", "cell": cell.source}, {"cell.yaml": Path(cell.source)},
                               images_hz=hz)  # fmt: skip
    session, until = _session(cell, recorder)

    def keep_image(_: Any) -> None:
        if recorder.wants_image(session.clock()):
            recorder.image(session.clock(), frame(), cell.camera.frame)

    if hz > 0:
        session.tree.add_post_tick_handler(keep_image)
    session.run_until(until)
    recorder.close()
    size = path.stat().st_size
    return {"mb_per_minute": round(size / 1e6 / (until / 60.0), 3), "bytes": size, "seconds": until}


def recording_sizes(cell: CellConfig, folder: Path, images_hz: float = 2.0) -> dict[str, Any]:
    """MB per minute of session, without and with camera images."""
    mount = cell.camera
    camera = SimulatedCamera(mount.intrinsics, mount.camera_from_workplane, mount.depth_scale_m)
    rng = np.random.default_rng(0)

    def frame() -> Any:  # rendered as RGB, with fresh sensor noise: no two frames alike
        return np.ascontiguousarray(camera.render_board(cell.board, blur_px=0.8, noise=3.0, rng=rng)[..., ::-1])

    sizes: dict[str, Any] = {name: _recorded(cell, folder / f"{hz:g}.mcap", hz, frame)
                             for name, hz in (("without images", 0.0), ("with images", images_hz))}  # fmt: skip
    sizes["image"] = {"width": mount.intrinsics.width, "height": mount.intrinsics.height, "hz": images_hz}
    return sizes


def run(cell: CellConfig, repeats: int = 3, progress: Callable[[str], None] = print) -> dict[str, Any]:
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        times: dict[str, list[float]] = {m: [] for m in MODES}
        for r in range(repeats):
            for mode in MODES:  # interleaved: drifts of the machine hit every mode alike
                times[mode] += _one(cell, mode, folder)
            progress(f"  round {r + 1} of {repeats} done")
        sizes = recording_sizes(cell, folder)
    per_tick = {m: {"mean_ms": round(float(np.mean(t)) * 1e3, 3), "p95_ms": round(float(np.percentile(t, 95)) * 1e3, 3),
                    "ticks": len(t)} for m, t in times.items()}  # fmt: skip
    plain = per_tick["plain"]["mean_ms"]
    for m in MODES:
        per_tick[m]["added_ms"] = round(per_tick[m]["mean_ms"] - plain, 3)
    return {"per_tick": per_tick, "tick_period_ms": 1e3 / cell.dialogue.tick_hz, "recording": sizes}
