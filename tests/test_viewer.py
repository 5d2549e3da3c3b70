"""The live viewer's server: its own files and the session's data, read only, on 127.0.0.1
unless told otherwise, nothing outside its static folder."""

import argparse
import http.client
import json
import socket
import subprocess
import sys
import time
import urllib.request

import pytest

from app.cli.options import viewer_address
from app.sim.scenario import load_scenario, run
from app.viewer.server import STATIC, ViewerServer, ViewerState

from .conftest import ROOT

SCENARIO = ROOT / "tests" / "scenarios" / "t1_sort_right.yaml"


@pytest.fixture(scope="module")
def served():
    """A viewer on a free port, holding the T1 scenario's ticks."""
    scenario = load_scenario(SCENARIO)
    state = ViewerState(scenario.cell, "t1")
    report = run(scenario, prepare=lambda session: session.observer.sinks.append(state.add))
    state.ended = True
    server = ViewerServer(state, "127.0.0.1", 0)
    yield server, report, scenario
    server.close()


def _get(server, path, method="GET"):
    conn = http.client.HTTPConnection(server.host, server.port, timeout=10)
    conn.request(method, path)  # sent as written: no client-side normalisation of ".."
    response = conn.getresponse()
    return response.status, response.getheader("Content-Type"), response.read()


@pytest.mark.slow
def test_the_page_and_its_files_come_from_the_server_itself(served):
    server = served[0]
    status, kind, page = _get(server, "/")
    assert status == 200 and kind.startswith("text/html")
    assert b'<script src="/viewer.js">' in page and b"http" not in page.replace(b"http-equiv", b"")  # no CDN
    for name in ("viewer.js", "viewer.css"):
        status, _, body = _get(server, f"/{name}")
        assert status == 200 and body == (STATIC / name).read_bytes()
    assert b"https://" not in (STATIC / "viewer.js").read_bytes()


@pytest.mark.parametrize("path", ["/../../etc/passwd", "/%2e%2e/%2e%2e/etc/passwd", "/static/../server.py",
                                  "/server.py", "//etc/passwd", "/api/../../etc/passwd", "/index.html/.."])  # fmt: skip
def test_nothing_outside_its_static_files_is_served(served, path):
    status, _, body = _get(served[0], path)
    assert status == 404 and b"root:" not in body


def test_it_is_read_only(served):
    for method in ("POST", "PUT", "DELETE"):
        assert _get(served[0], "/api/session", method)[0] == 405


def test_the_session_and_its_ticks_are_served_as_json(served):
    server, report, scenario = served
    session = json.loads(_get(server, "/api/session")[2])
    assert session["ended"] and session["structure"][0]["parent"] is None
    assert [n["path"] for n in session["structure"]][:1] == ["Cell"]
    first = json.loads(_get(server, "/api/ticks?since=-1")[2])
    assert len(first["ticks"]) == round(scenario.until * scenario.cell.dialogue.tick_hz)
    later = json.loads(_get(server, "/api/ticks?since=100")[2])
    assert later["ticks"][0]["i"] == 101
    tick = first["ticks"][-1]
    assert len(tick["status"]) == len(session["structure"]) == len(tick["feedback"])
    said = [line for t in first["ticks"] for line in t["said"]]
    assert said == report["said"]
    picked = {s["target"] for s in report["skills"] if s["skill"] == "pick"}
    assert picked and picked <= {s["id"] for t in first["ticks"] for s in t["scene"]["selected"]}
    assert _get(server, "/api/ticks?since=x")[0] == 400


def test_the_viewer_binds_the_loopback_address_unless_another_is_given(capsys):
    assert viewer_address("8765") == ("127.0.0.1", 8765)
    assert viewer_address("0.0.0.0:9000") == ("0.0.0.0", 9000)
    for bad in ("port", "70000", "host:"):
        with pytest.raises(argparse.ArgumentTypeError):
            viewer_address(bad)
    scenario = load_scenario(SCENARIO)
    quiet = ViewerServer(ViewerState(scenario.cell), "127.0.0.1", 0)
    quiet.close()
    assert capsys.readouterr().err == ""
    loud = ViewerServer(ViewerState(scenario.cell), "0.0.0.0", 0)
    loud.close()
    assert "reachable from other machines" in capsys.readouterr().err


def test_a_port_in_use_is_one_line_and_exit_2():
    with socket.socket() as taken:
        taken.bind(("127.0.0.1", 0))
        taken.listen()
        port = taken.getsockname()[1]
        done = subprocess.run([sys.executable, "-m", "app", "scenario", str(SCENARIO), "--viewer", f"127.0.0.1:{port}"],
                              cwd=ROOT, capture_output=True, text=True, timeout=60)  # fmt: skip
    assert done.returncode == 2 and len(done.stderr.strip().splitlines()) == 1 and "--viewer" in done.stderr


@pytest.mark.slow
def test_scenario_with_viewer_keeps_serving_while_it_lingers():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    cmd = [sys.executable, "-m", "app", "scenario", str(SCENARIO), "--viewer", f"127.0.0.1:{port}", "--linger", "20"]
    child = subprocess.Popen(cmd, cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    try:
        deadline, ended = time.monotonic() + 60, None
        while time.monotonic() < deadline:
            try:
                with urllib.request.urlopen(f"http://127.0.0.1:{port}/api/session", timeout=2) as r:
                    ended = json.load(r)["ended"]
                if ended:
                    break
            except OSError:
                pass
            time.sleep(0.2)
        assert ended, "the scenario ended and the viewer still serves"
        with urllib.request.urlopen(f"http://127.0.0.1:{port}/", timeout=5) as r:
            assert r.status == 200 and b"viewer.js" in r.read()
        with urllib.request.urlopen(f"http://127.0.0.1:{port}/api/ticks?since=-1", timeout=5) as r:
            assert len(json.load(r)["ticks"]) > 0
    finally:
        child.terminate()
        child.wait(timeout=30)


def test_a_camera_runs_projection_image_is_served_and_none_without_a_camera(served, cell, true_workplane):
    import cv2
    import numpy as np

    from app.cli.run import projected
    from app.viewer.server import Viewer
    from skills.perception import PerceptionFrame

    server, _, _ = served
    assert _get(server, "/api/camera.jpg")[0] == 404  # a scenario has no camera
    k = cell.camera.intrinsics
    followed = []
    camera = argparse.Namespace(image=np.full((k.height, k.width, 3), 90, np.uint8))  # what CameraThread keeps
    on_frame = projected(followed.append, camera, true_workplane, k, Viewer(server.state))
    on_frame(PerceptionFrame(0.0, (), None))
    on_frame(PerceptionFrame(0.1, (), None))  # within half a second: drawn once
    status, kind, body = _get(server, "/api/camera.jpg")
    assert status == 200 and kind == "image/jpeg" and len(followed) == 2
    assert cv2.imdecode(np.frombuffer(body, np.uint8), cv2.IMREAD_COLOR).shape == (k.height, k.width, 3)
    assert json.loads(_get(server, "/api/session")[2])["camera"] is True


def test_the_map_has_every_person_where_they_stand_though_a_bystander_comes_every_third_frame():
    """A bystander's keypoints come every ``bystander_every``-th frame, and the ticks every
    third: the map kept only the last frame's people and never drew the bystander."""
    from app.sim.scenario import load_scenario, session_for

    scenario = load_scenario(ROOT / "tests" / "scenarios" / "bystander_in_the_zone_points_last.yaml")
    session = session_for(scenario)
    session.run_until(3.0)
    people = session.observer.scene(session.clock())["people"]
    assert sorted(p["person"] for p in people) == [0, 1]
    assert [p["person"] for p in people if p["operator"]] == [0]
    camera = session.observer.scene(session.clock())["camera"]
    assert camera[1] < 0  # the default cell's camera stands on the board's y < 0 side
