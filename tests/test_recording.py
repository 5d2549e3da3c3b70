"""Session recordings (MCAP) and deterministic replay: a recorded scenario read back with the
``mcap`` reader (every channel's schema and message count), replayed with no difference on
unchanged code, and replayed after deliberate changes to the tree that are reported where
they diverge."""

import json
import subprocess
import sys

import pytest
import yaml
from mcap.reader import make_reader

from app.sim.replay import cell_of, read_recording, replay
from app.sim.scenario import load_scenario, recorder_for, run

from .conftest import ROOT

pytestmark = pytest.mark.slow  # whole sessions and processes: make test, not make check

SCENARIO = ROOT / "tests" / "scenarios" / "t1_sort_right.yaml"
FOXGLOVE = {"/events": "foxglove.Log", "/workplane/scene": "foxglove.SceneUpdate"}


@pytest.fixture(scope="module")
def recorded(tmp_path_factory):
    """The T1 scenario, recorded, with its report."""
    path = tmp_path_factory.mktemp("rec") / "t1.mcap"
    scenario = load_scenario(SCENARIO)
    report = run(scenario, recorder=recorder_for(scenario, path))
    assert report["passed"]
    return path, scenario, report


def _read(path):
    with path.open("rb") as f:
        reader = make_reader(f)
        counts, schemas = {}, {}
        for schema, channel, message in reader.iter_messages():
            counts[channel.topic] = counts.get(channel.topic, 0) + 1
            schemas[channel.topic] = (schema.name, schema.encoding, channel.message_encoding)
            json.loads(message.data)  # every message is JSON
        attachments = {a.name: a.data for a in reader.iter_attachments()}
        metadata = {m.name: dict(m.metadata) for m in reader.iter_metadata()}
    return counts, schemas, attachments, metadata


def test_every_channel_has_its_schema_and_the_messages_the_session_made(recorded):
    path, scenario, report = recorded
    counts, schemas, attachments, metadata = _read(path)
    spoken = yaml.safe_load(SCENARIO.read_text())["script"]
    heard = sum(e["kind"] == "heard" for e in report["events"])  # the script's lines, and answers to questions
    assert counts["/inputs/heard"] == heard >= sum("say" in a for a in spoken)
    assert counts["/tree/tick"] == round(scenario.until * scenario.cell.dialogue.tick_hz)
    assert counts["/tree/structure"] == 1
    assert counts["/events"] == counts["/events/fields"] == len(report["events"])
    assert counts["/inputs/gesture"] > 0 and counts["/inputs/detections"] > 0 and counts["/inputs/operator"] >= 1
    robot_calls = [m for m in read_recording(path).of("/robot") if m["call"] in ("pick", "place", "give")]
    assert [(m["call"]) for m in robot_calls] == [s["skill"] for s in report["skills"]]
    for topic, (name, encoding, message_encoding) in schemas.items():
        assert encoding == "jsonschema" and message_encoding == "json", topic
        assert name == FOXGLOVE.get(topic, name) and (topic in FOXGLOVE or name.startswith("pointing_cell.")), topic
    assert attachments["scenario.yaml"] == SCENARIO.read_bytes()
    assert attachments["cell.yaml"] == (ROOT / "config" / "cell.yaml").read_bytes()
    assert metadata["session"]["kind"] == "scenario"


def test_a_simulated_sessions_timeline_starts_at_its_documented_epoch_and_a_live_ones_at_the_wall_clock(
        recorded, tmp_path):  # fmt: skip
    """Foxglove shows a recording on its log times: a simulated session's clock 0 is
    2026-01-01 00:00:00 UTC (not 1970), a live one's the time it started; ``t`` (what a
    replay reads) is unchanged, and the Foxglove messages' own stamps agree with the log time."""
    import time

    from app.runtime.recording import SIMULATED_EPOCH_NS, SessionRecorder, live_epoch_ns

    with recorded[0].open("rb") as f:
        reader = make_reader(f)
        metadata = {m.name: dict(m.metadata) for m in reader.iter_metadata()}
        messages = [(channel.topic, message.log_time, json.loads(message.data))
                    for _, channel, message in reader.iter_messages()]  # fmt: skip
    assert int(metadata["session"]["epoch_ns"]) == SIMULATED_EPOCH_NS == 1_767_225_600 * 10**9
    for topic, log_time, data in messages:
        assert log_time == SIMULATED_EPOCH_NS + round(data["t"] * 1e9) if "t" in data else True, topic
        if "timestamp" in data:
            assert data["timestamp"]["sec"] * 10**9 + data["timestamp"]["nsec"] == log_time, topic
    start = time.time_ns()
    live = SessionRecorder(tmp_path / "live.mcap", {"kind": "run"}, {}, clock=lambda: 2.0,
                           epoch_ns=live_epoch_ns(lambda: 2.0))  # fmt: skip
    live.write("/inputs/operator", 2.0, {"t": 2.0, "person_id": 0})
    live.close()
    with (tmp_path / "live.mcap").open("rb") as f:
        ((_, _, message),) = make_reader(f).iter_messages()
    assert start <= message.log_time <= time.time_ns()  # the session clock read 2 s just now


def test_the_events_read_as_words_with_their_fields_beside_them(recorded):
    recording = read_recording(recorded[0])
    words = [m["message"] for m in recording.of("/events")]
    fields = list(recording.of("/events/fields"))
    assert len(words) == len(fields) and all("{" not in w and "=" not in w for w in words)
    heard = next(i for i, f in enumerate(fields) if f["kind"] == "heard")
    assert words[heard] == f'heard   "{fields[heard]["fields"]["text"]}"'


def test_the_foxglove_messages_have_foxglove_fields(recorded):
    recording = read_recording(recorded[0])
    log = next(recording.of("/events"))
    assert set(log) >= {"timestamp", "level", "message", "name"} and set(log["timestamp"]) == {"sec", "nsec"}
    scene = next(recording.of("/workplane/scene"))
    ids = {e["id"] for e in scene["entities"]}
    assert "board" in ids and {f"area/{a}" for a in recorded[1].cell.areas} <= ids
    assert all(e["frame_id"] == "workplane" for e in scene["entities"])


def test_a_replay_on_unchanged_code_reproduces_every_decision(recorded):
    recording = read_recording(recorded[0])
    result = replay(recording, cell_of(recording))
    assert result.ticks == recording.counts["/tree/tick"]
    assert result.differences == []


def test_a_replay_after_a_change_to_the_tree_says_where_it_diverges(recorded, monkeypatch):
    from py_trees.common import Status

    from trees.robot_skills import RobotSkill

    recording = read_recording(recorded[0])
    started = next(m for m in recording.of("/tree/tick") if any(p.endswith("/Robot pick") and s == "RUNNING"
                                                                 for p, s, _ in m["changes"]))  # fmt: skip
    original = RobotSkill.update

    def refuses_picks(self):
        return Status.FAILURE if self.skill == "pick" else original(self)

    monkeypatch.setattr(RobotSkill, "update", refuses_picks)
    result = replay(recording, cell_of(recording))
    assert result.differences[0].tick == started["tick"]
    at_first = [d for d in result.differences if d.tick == started["tick"]]
    pick = next(d for d in at_first if d.node.endswith("/Robot pick"))
    assert (pick.recorded, pick.replayed) == ("RUNNING", "FAILURE")
    assert "Sorry, that failed: unknown." in pick.said["replayed"]  # what was said instead
    assert "Sorry, that failed: unknown." not in pick.said["recorded"]


def test_a_replay_on_another_cell_shows_the_question_it_would_have_asked(recorded, tmp_path):
    changed = _changed_cell(tmp_path, "  confirm: when_unsure", "  confirm: always")
    recording = read_recording(recorded[0])
    result = replay(recording, cell_of(recording, str(changed)))
    assert any(d.replayed == "RUNNING" and d.node.endswith("Yes or no?") for d in result.differences)


def _changed_cell(folder, line, instead):
    """The default cell file with ``line`` replaced by ``instead`` (once; it must be there)."""
    text = (ROOT / "config" / "cell.yaml").read_text()
    assert text.count(line) == 1
    changed = folder / "cell.yaml"
    changed.write_text(text.replace(line, instead))
    return changed


def _app(*args, cwd=ROOT):
    return subprocess.run([sys.executable, "-m", "app", *map(str, args)], cwd=cwd, capture_output=True, text=True,
                          timeout=120)  # fmt: skip


def test_the_command_line_records_replays_and_summarises(tmp_path):
    out = tmp_path / "out.mcap"
    assert _app("scenario", ROOT / "tests/scenarios/contract_example.yaml", "--record", out).returncode == 0
    done = _app("replay", out, "--json")
    assert done.returncode == 0, done.stderr
    report = json.loads(done.stdout)
    assert report["ticks"] > 0 and report["differences"] == []
    info = _app("record-info", out, "--json")
    summary = json.loads(info.stdout)
    assert summary["ticks"] == report["ticks"] and summary["channels"]["/tree/tick"]["schema"] == "pointing_cell.Tick"


def test_a_replay_that_differs_exits_1_and_a_file_that_is_no_recording_exits_2(recorded, tmp_path):
    changed = _changed_cell(tmp_path, 'picking: "Picking the {object}."', 'picking: "Now picking {object}."')
    differs = _app("replay", recorded[0], "--cell", changed, "--json")
    assert differs.returncode == 1, differs.stderr
    assert any("Now picking" in " ".join(d["said"]["replayed"]) for d in json.loads(differs.stdout)["differences"])
    for bad in (tmp_path / "missing.mcap", changed):
        refused = _app("replay", bad)
        assert refused.returncode == 2 and len(refused.stderr.strip().splitlines()) == 1, refused.stderr
        assert str(bad) in refused.stderr


def test_run_records_by_default_and_refuses_a_recording_that_is_not_mcap(tmp_path):
    done = _app("run", "--camera", "sim", "--speech", "sim", "--seconds", "3", "--cell", ROOT / "config/cell.yaml",
                cwd=tmp_path)  # fmt: skip
    assert done.returncode == 0, done.stderr
    (recording,) = (tmp_path / "out" / "sessions").glob("*.mcap")
    assert read_recording(recording).counts["/tree/tick"] >= 20
    refused = _app("run", "--record", tmp_path / "x.txt", "--seconds", "1")
    assert refused.returncode == 2 and "--record" in refused.stderr


def test_a_recording_its_session_never_closed_is_read_up_to_its_last_whole_chunk(tmp_path, monkeypatch):
    monkeypatch.setattr("app.runtime.recording.CHUNK_BYTES", 16 * 1024)  # several chunks in a short session
    path = tmp_path / "whole.mcap"
    scenario = load_scenario(SCENARIO)
    run(scenario, recorder=recorder_for(scenario, path))
    whole = path.read_bytes()
    cut = tmp_path / "killed.mcap"
    cut.write_bytes(whole[: int(len(whole) * 0.7)])  # the session was killed: no summary, a chunk cut short
    done = _app("replay", cut, "--json")
    assert done.returncode == 0, done.stderr  # what it holds replays with no difference
    ticks = json.loads(done.stdout)["ticks"]
    assert 0 < ticks < read_recording(path).counts["/tree/tick"]
    assert "ends early" in done.stderr and str(cut) in done.stderr
    garbage = tmp_path / "garbage.mcap"
    garbage.write_bytes(b"\x89MCAP0\r\n" + bytes(range(256)) * 4)
    refused = _app("replay", garbage)
    assert refused.returncode == 2 and len(refused.stderr.strip().splitlines()) == 1, refused.stderr


def test_a_recording_whose_cell_does_not_load_here_says_so_and_how_to_replay_it(tmp_path):
    from app.runtime.recording import SessionRecorder

    broken = tmp_path / "cell.yaml"
    broken.write_text("name: [not, a, name\n")
    path = tmp_path / "old.mcap"
    SessionRecorder(path, {"kind": "run", "cell": str(broken)}, {"cell.yaml": broken}).close()
    refused = _app("replay", path)
    assert refused.returncode == 2 and len(refused.stderr.strip().splitlines()) == 1, refused.stderr
    assert str(path) in refused.stderr and "--cell" in refused.stderr
    elsewhere = _app("replay", path, "--cell", ROOT / "config" / "cell.yaml", "--json")
    assert elsewhere.returncode == 0 and json.loads(elsewhere.stdout) == {"ticks": 0, "differences": []}


def test_camera_images_are_kept_at_the_rate_asked_and_open_as_jpeg(tmp_path):
    import base64

    import cv2
    import numpy as np

    from app.runtime.recording import SessionRecorder

    clock = {"t": 0.0}
    path = tmp_path / "images.mcap"
    recorder = SessionRecorder(path, {"kind": "run", "cell": "c"}, {}, images_hz=2.0, clock=lambda: clock["t"])
    frame = np.zeros((48, 64, 3), np.uint8)
    for i in range(50):  # 10 frames a second for 5 s
        clock["t"] = i / 10
        recorder.image(clock["t"], frame)
    recorder.close()
    images = list(read_recording(path).of("/camera/image"))
    assert len(images) == 10 and images[0]["format"] == "jpeg"
    jpeg = np.frombuffer(base64.b64decode(images[0]["data"]), np.uint8)
    assert cv2.imdecode(jpeg, cv2.IMREAD_COLOR).shape == (48, 64, 3)


def test_a_kept_camera_image_gets_the_projection_as_foxglove_image_annotations(tmp_path, cell):
    """The camera panel of Foxglove draws what the viewer's projection draws: the same shapes
    (skeletons, rays, hits, labels), written beside each image the recording keeps."""
    import dataclasses

    import cv2
    import numpy as np

    from app.cli.run import annotated
    from app.runtime.annotation import draw_pointing, projection_shapes
    from app.runtime.recording import SessionRecorder
    from modalities.geometry.depth import DepthImage
    from modalities.keypoints import read_openpose_json
    from modalities.workplane import Workplane

    samples = ROOT / "config" / "samples"
    image = cv2.imread(str(samples / "pointing/color.png"))
    depth = DepthImage(cv2.imread(str(samples / "pointing/depth.png"), cv2.IMREAD_UNCHANGED),
                       cell.camera.depth_scale_m)  # fmt: skip
    workplane = Workplane.load(samples / "workplane.yaml")
    frame, _ = draw_pointing(image, cell, workplane, cell.camera.intrinsics, depth,
                             read_openpose_json(samples / "pointing/keypoints.json", "body25"))  # fmt: skip
    path = tmp_path / "annotated.mcap"
    clock = {"t": 0.0}
    recorder = SessionRecorder(path, {"kind": "run", "cell": "c"}, {}, images_hz=2.0, clock=lambda: clock["t"])
    on_frame = annotated(None, recorder, workplane, cell.camera.intrinsics)
    for t in (0.0, 0.1, 0.6):  # the image of 0.1 is not kept (2 Hz): no annotations for it
        clock["t"] = t
        recorder.image(t, np.zeros((720, 1280, 3), np.uint8))
        on_frame(dataclasses.replace(frame, stamp=t))
    recorder.close()
    recording = read_recording(path)
    notes = list(recording.of("/camera/annotations"))
    assert [n["circles"][0]["timestamp"] for n in notes] == [list(recording.of("/camera/image"))[i]["timestamp"]
                                                           for i in (0, 1)]  # fmt: skip
    points = [p for person in frame.people for p in person.points.values()]
    shapes = projection_shapes(workplane, cell.camera.intrinsics, list(frame.people), points, frame.operator)
    first = notes[0]
    assert len(first["points"]) == sum(s.kind in ("line", "arrow") for s in shapes) > 10  # board, limbs, rays
    assert len(first["circles"]) == sum(s.kind == "circle" for s in shapes)
    assert {t["text"] for t in first["texts"]} == {s.text for s in shapes if s.kind == "text"}
    assert any(t["text"].startswith("person 0 (operator)") for t in first["texts"])
    board = next(p for p in first["points"] if p["type"] == 2)  # the board's outline: a loop of its 4 corners
    assert len(board["points"]) == 4
    with path.open("rb") as f:
        schemas = {c.topic: s.name for s, c, _ in make_reader(f).iter_messages()}
    assert schemas["/camera/annotations"] == "foxglove.ImageAnnotations"
