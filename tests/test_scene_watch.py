"""A live run says once what the camera has stopped showing: frame by frame."""

import numpy as np

from app.runtime.scene_watch import SceneWatch
from modalities.refinery import PersonFrame
from skills.events import EventLog
from skills.perception import PerceptionFrame

IMAGE = np.zeros((4, 4, 3), np.uint8)
PERSON = PersonFrame(0, {}, {})


def notices(events: EventLog) -> list[str]:
    return [e.fields["text"] for e in events.of("notice")]


def watch(markers: list[int] | None = None) -> tuple[SceneWatch, EventLog, list[int]]:
    events = EventLog(lambda: 0.0)
    seen = markers if markers is not None else []
    return SceneWatch(events, ("DICT_ARUCO_ORIGINAL", (100, 101, 102, 103)), lambda image, d: seen), events, seen


def test_nobody_in_view_is_said_once_after_three_seconds_and_again_after_a_return():
    w, events, _ = watch([100, 101, 102, 103])
    for i in range(29):  # 2.8 s of frames at 10 Hz with nobody: not yet
        w.frame(PerceptionFrame(i / 10, (), None), IMAGE)
    assert notices(events) == []
    w.frame(PerceptionFrame(3.0, (), None), IMAGE)
    assert len(notices(events)) == 1 and notices(events)[0].startswith("nobody seen for 3 s: is the operator")
    for i in range(31, 80):  # still nobody: nothing more
        w.frame(PerceptionFrame(i / 10, (), None), IMAGE)
    assert len(notices(events)) == 1
    w.frame(PerceptionFrame(8.0, (PERSON,), 0), IMAGE)  # back, then gone again
    for i in range(81, 112):
        w.frame(PerceptionFrame(i / 10, (), None), IMAGE)
    assert [n.split(":")[0] for n in notices(events)] == ["nobody seen for 3 s", "nobody seen for 3 s"]


def test_no_board_marker_and_no_object_are_said_and_a_person_stops_nothing():
    w, events, seen = watch([])
    for i in range(40):  # someone in view; no detection ran on odd frames (None), none found on even ones
        detections = () if i % 2 == 0 else None
        w.frame(PerceptionFrame(i / 10, (PERSON,), 0, detections), IMAGE)
    said = [n.split(" for ")[0] for n in notices(events)]
    assert sorted(said) == ["no board marker seen", "no object detected"]
    seen.append(7)  # another marker than the board's is no board
    for i in range(40, 80):
        w.frame(PerceptionFrame(i / 10, (PERSON,), 0, None), IMAGE)
    assert len(notices(events)) == 2


def test_without_a_detector_objects_are_not_watched():
    events = EventLog(lambda: 0.0)
    w = SceneWatch(events, None, None, watch_objects=False)
    for i in range(50):
        w.frame(PerceptionFrame(i / 10, (PERSON,), 0, ()), IMAGE)
    assert notices(events) == []


def test_poses_without_an_image_watch_people_but_not_the_board():
    w, events, _ = watch([])
    for i in range(50):  # poses from OpenDR's topic: no image to look for the board in
        w.frame(PerceptionFrame(i / 10, (), None), None)
    assert [n.split(" for ")[0] for n in notices(events)] == ["nobody seen"]
