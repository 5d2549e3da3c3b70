"""The live viewer: a read-only HTTP server for one session (``--viewer [HOST:]PORT``).

It serves its own static files (``app/viewer/static``: the page, its script and style, no
library, nothing from elsewhere) and the session's data as JSON, from the same server:

- ``GET /api/session``: the cell (board, areas), the tree's structure (each node's path,
  name, kind, memory and parent) and whether the session has ended.
- ``GET /api/ticks?since=I``: the tick records after index ``I`` (each: ``i``, ``t``,
  ``tick``, every node's status, feedback and whether it ran (aligned with the structure),
  ``false``: the leaves whose FAILURE was a condition's "no" (drawn neutral),
  the lines said, the events, the blackboard keys that changed, the workplane map and
  perception's counters), at most ``BATCH`` at a time.
- ``GET /api/camera.jpg``: a camera run's latest projection image (404 without a camera).

Nothing else: any other path (``/../../etc/passwd`` included) is 404, any other method 405.
It binds 127.0.0.1 unless another address is given, and says so on stderr when it is.
The page polls at the tick rate; with a recording replayed, the timeline plays it.
"""

from __future__ import annotations

import contextlib
import ipaddress
import json
import sys
import threading
import time
from collections.abc import Callable, Iterator
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from pathlib import Path
from typing import Any
from urllib.parse import parse_qs, urlsplit

from app.cell import CellConfig
from app.runtime.observation import TickRecord

STATIC = Path(__file__).with_name("static")
TYPES = {".html": "text/html; charset=utf-8", ".js": "text/javascript; charset=utf-8",
         ".css": "text/css; charset=utf-8", ".svg": "image/svg+xml"}  # fmt: skip
KEEP = 36000  # tick records kept (an hour at 10 Hz); older ones are forgotten
BATCH = 2000  # tick records per answer


class ViewerState:
    """What the page is served: the tree's structure and the tick records, kept compact (each
    node's status, feedback and "ran" in the structure's order). Thread-safe: the tick loop
    adds, the server's threads read."""

    def __init__(self, cell: CellConfig, title: str = "") -> None:
        self.cell, self.title = cell, title
        self.structure: list[dict[str, Any]] = []
        self.records: list[dict[str, Any]] = []
        self.first = 0  # the index of records[0]
        self.ended = False
        self.image: bytes | None = None  # the camera's projection image (JPEG), when there is a camera
        self._lock = threading.Lock()

    def add(self, record: TickRecord) -> None:
        """A post-tick sink (:class:`~app.runtime.observation.SessionObserver`)."""
        with self._lock:
            if not self.structure:
                self.structure = [{k: n[k] for k in ("path", "name", "kind", "memory")} | {"parent": i_parent}
                                  for n, i_parent in _parents(record.nodes)]  # fmt: skip
            compact = {
                "i": self.first + len(self.records), "t": record.t, "tick": record.tick,
                "status": [n["status"] for n in record.nodes], "feedback": [n["feedback"] for n in record.nodes],
                "ran": [i for i, n in enumerate(record.nodes) if n["ran"]], "said": record.said,
                "false": [i for i, n in enumerate(record.nodes) if n.get("false")],
                "events": record.events, "blackboard": record.blackboard, "scene": record.scene,
                "health": record.health,
            }  # fmt: skip
            self.records.append(compact)
            if len(self.records) > KEEP:
                drop = len(self.records) - KEEP
                del self.records[:drop]
                self.first += drop

    def session(self) -> dict[str, Any]:
        with self._lock:
            return {"title": self.title, "cell": self.cell.name, "tick_hz": self.cell.dialogue.tick_hz,
                    "board": list(self.cell.board.size), "structure": self.structure, "ended": self.ended,
                    "first": self.first, "camera": self.image is not None}  # fmt: skip

    def ticks(self, since: int) -> dict[str, Any]:
        with self._lock:
            start = max(0, since + 1 - self.first)
            return {"first": self.first, "ended": self.ended, "ticks": self.records[start : start + BATCH]}


def _parents(nodes: list[dict[str, Any]]) -> Iterator[tuple[dict[str, Any], int | None]]:
    """Each node with its parent's index in ``nodes`` (None for the root)."""
    index = {n["id"]: i for i, n in enumerate(nodes)}
    for n in nodes:
        yield n, (index[n["parent"]] if n["parent"] is not None else None)


def _handler(state: ViewerState) -> type[BaseHTTPRequestHandler]:
    files = {f"/{p.name}": p for p in STATIC.iterdir() if p.suffix in TYPES}
    files["/"] = STATIC / "index.html"

    class Handler(BaseHTTPRequestHandler):
        server_version = "pointing-cell-viewer"

        def do_GET(self) -> None:
            url = urlsplit(self.path)
            if url.path == "/api/session":
                return self._json(state.session())
            if url.path == "/api/ticks":
                try:
                    since = int(parse_qs(url.query).get("since", ["-1"])[0])
                except ValueError:
                    return self._send(400, "text/plain; charset=utf-8", b"since: expected an integer")
                return self._json(state.ticks(since))
            if url.path == "/api/camera.jpg":
                image = state.image
                if image is None:
                    return self._send(404, "text/plain; charset=utf-8", b"no camera in this session")
                return self._send(200, "image/jpeg", image)
            file = files.get(url.path)
            if file is None:
                return self._send(404, "text/plain; charset=utf-8", b"not found")
            return self._send(200, TYPES[file.suffix], file.read_bytes())

        def do_HEAD(self) -> None:
            self.do_GET()

        def _refuse(self) -> None:
            self._send(405, "text/plain; charset=utf-8", b"read only")

        do_POST = do_PUT = do_DELETE = do_PATCH = _refuse  # noqa: N815

        def _json(self, data: Any) -> None:
            self._send(200, "application/json", json.dumps(data, allow_nan=False, default=str).encode())

        def _send(self, code: int, kind: str, body: bytes) -> None:
            self.send_response(code)
            self.send_header("Content-Type", kind)
            self.send_header("Content-Length", str(len(body)))
            self.send_header("Cache-Control", "no-store")
            self.end_headers()
            if self.command != "HEAD":
                self.wfile.write(body)

        def log_message(self, format: str, *args: Any) -> None:
            return

    return Handler


class ViewerServer:
    """Serves ``state`` on ``(host, port)`` in a daemon thread (port 0: a free one)."""

    def __init__(self, state: ViewerState, host: str = "127.0.0.1", port: int = 8765) -> None:
        self.state = state
        try:
            self.httpd = ThreadingHTTPServer((host, port), _handler(state))
        except OSError as e:
            from app.errors import InputError

            raise InputError(f"--viewer {host}:{port}: cannot serve there ({e.strerror})") from e
        self.httpd.daemon_threads = True
        self.host, self.port = host, int(self.httpd.server_address[1])
        if not _loopback(host):
            print(f"--viewer: serving on {host}, reachable from other machines (read only)", file=sys.stderr)
        threading.Thread(target=self.httpd.serve_forever, name="viewer", daemon=True).start()

    @property
    def url(self) -> str:
        return f"http://{self.host}:{self.port}/"

    def close(self) -> None:
        self.httpd.shutdown()
        self.httpd.server_close()


def _loopback(host: str) -> bool:
    if host == "localhost":
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False


class Viewer:
    """What a session gives its viewer: ``sinks`` for its observer (none when nothing is
    served) and :meth:`image` for a camera's projection image (JPEG)."""

    def __init__(self, state: ViewerState | None = None) -> None:
        self.state = state
        self.sinks: list[Callable[[TickRecord], None]] = [state.add] if state is not None else []

    @property
    def shows(self) -> bool:
        return self.state is not None

    def image(self, jpeg: bytes) -> None:
        if self.state is not None:
            self.state.image = jpeg


@contextlib.contextmanager
def serving(
    address: tuple[str, int] | None, cell: CellConfig, title: str = "", linger: float = 0.0
) -> Iterator[Viewer]:
    """With ``address``, a viewer for the session while the block runs (and ``linger`` seconds
    after); without, a :class:`Viewer` that shows nothing."""
    if address is None:
        yield Viewer()
        return
    state = ViewerState(cell, title)
    server = ViewerServer(state, *address)
    print(f"viewer: {server.url}", file=sys.stderr, flush=True)
    try:
        yield Viewer(state)
    finally:
        state.ended = True
        if linger > 0:
            print(f"viewer: serving {linger:g} s more ({server.url})", file=sys.stderr, flush=True)
            time.sleep(linger)
        server.close()
