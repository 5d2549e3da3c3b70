import dataclasses
import math

import pytest

from modalities.speech import UtteranceParser
from skills.snap.goal import SnapGoal, TargetType

from .snap_helpers import Rig

BOLTS = [
    ("bb1", "big_bolt", (0.30, 0.30)),
    ("bb2", "big_bolt", (0.40, 0.30)),
    ("sb1", "small_bolt", (0.34, 0.30)),
    ("sd1", "screwdriver", (0.60, 0.10)),
]
OBJECT = SnapGoal(TargetType.OBJECT)
AREA = SnapGoal(TargetType.AREA)


@pytest.fixture
def rig(cell):
    r = Rig(cell)
    r.detect(BOLTS)
    return r


def test_stable_gesture_snaps_to_the_nearest_object(rig):
    server = rig.servers["gesture_object"]
    server.send(OBJECT)
    status = rig.run(server, rig.hold((0.31, 0.29), 30, noise=0.004))
    assert status.value == "succeeded"
    r = server.result
    assert (r.target_id, r.class_id, r.strategy, r.is_group) == ("bb1", "big_bolt", "gesture_object", False)
    assert len(r.samples) == rig.cell.snap.samples
    assert math.dist(r.p_workplane[:2], (0.30, 0.30)) < 1e-9
    assert r.p_workplane == pytest.approx((0.30, 0.30, 0.0))
    assert 0 < r.confidence < 1


def test_the_paper_needs_n_samples_all_within_the_radius(rig):
    server = rig.servers["gesture_object"]
    server.send(OBJECT)
    n = rig.cell.snap.samples
    assert rig.run(server, rig.hold((0.31, 0.29), n - 1)).value == "active"
    assert server.feedback.samples == n - 1 and server.feedback.needed == n
    assert rig.run(server, [(0.31, 0.29)]).value == "succeeded"


def test_unstable_gesture_never_selects_and_times_out(rig):
    server = rig.servers["gesture_object"]
    server.send(SnapGoal(TargetType.OBJECT, timeout_s=3.0))
    status = rig.run(server, rig.hold((0.35, 0.25), 200, noise=0.06))
    assert status.value == "aborted"
    assert "3 seconds" in server.failure.reason
    assert server.feedback.spread_m > rig.cell.snap.radius_m


def test_a_drifting_gesture_is_followed_until_it_holds(rig):
    server = rig.servers["gesture_object"]
    server.send(OBJECT)
    drift = [(0.60 - 0.01 * i, 0.10 + 0.01 * i) for i in range(20)]  # 1 cm a frame towards (0.4, 0.3)
    assert rig.run(server, drift).value == "active"  # 15 samples spread over 14 cm
    assert rig.run(server, rig.hold((0.40, 0.30), 30)).value == "succeeded"
    assert server.result.target_id == "bb2"


def test_the_group_limits_the_candidates(rig):
    server = rig.servers["gesture_object"]
    server.send(SnapGoal(TargetType.OBJECT, group="big_bolt"))
    assert rig.run(server, rig.hold((0.36, 0.30), 20)).value == "succeeded"  # sb1 is nearest
    assert server.result.target_id == "bb2"
    server.send(SnapGoal(TargetType.OBJECT, group="bolt"))  # a group of classes
    assert rig.run(server, rig.hold((0.36, 0.30), 20)).value == "succeeded"
    assert server.result.target_id == "sb1"


def by_rule(cell, rule: str) -> Rig:
    """A rig whose gesture servers select by ``rule`` (``posterior``, ``nearest``)."""
    r = Rig(dataclasses.replace(cell, snap=dataclasses.replace(cell.snap, rule=rule)))
    r.detect(BOLTS)
    return r


@pytest.mark.parametrize(
    ("rule", "said"), [("nearest", "No object within 10 cm"), ("posterior", "You point at no object")]
)
def test_no_object_within_reach_keeps_watching(cell, rule, said):
    rig = by_rule(cell, rule)
    server = rig.servers["gesture_object"]
    server.send(OBJECT)
    assert rig.run(server, rig.hold((0.75, 0.55), 40)).value == "active"
    assert said in server.feedback.text


@pytest.mark.parametrize(
    ("detections", "age"),
    [([], None), (BOLTS, "older than max_age"), ([("far", "big_bolt", (0.4, 0.3))], None)],
    ids=["empty", "stale", "outside-workspace"],
)
def test_no_usable_detection_fails_with_a_reason(cell, detections, age):
    rig = Rig(cell)  # nothing seen before
    if age == "older than max_age":
        age = cell.detection.max_age_s + 0.5
    if detections and detections[0][0] == "far":  # a robot workspace that excludes the board
        rig.inputs.detection_filter.params = type(rig.cell.detection)(None, (0.9, 1.0), (-0.1, 0.1))
    rig.detect(detections, age=age)
    server = rig.servers["gesture_object"]
    server.send(OBJECT)
    assert rig.run(server, rig.hold((0.4, 0.3), 20)).value == "aborted"
    assert server.failure.reason == "I see no objects"


def test_an_object_missed_in_a_frame_is_still_there_until_runs_contradict_it(rig):
    from skills.snap.inputs import CONTRADICTED_AFTER_S, MISSES_TO_FORGET

    for _ in range(2 * MISSES_TO_FORGET):  # many runs in a row miss every bolt, within a moment
        rig.clock.advance(0.1)  # (the arm hides them): they are still there
        rig.detect([])
        assert len(rig.inputs.detections(rig.clock())) == len(BOLTS)
    rig.clock.advance(CONTRADICTED_AFTER_S)
    rig.objects = BOLTS[:1]
    rig.detect(BOLTS[:1])  # and over a second too: the others were taken away
    assert list(rig.inputs._detections) == ["bb1"]


def test_late_frames_keep_what_was_seen_until_max_age(rig):
    """A busy cell computer: the next detector run comes 2.8 s late; nothing contradicted the
    objects meanwhile, so they are still on the table (the reference's 1 s made it empty)."""
    rig.clock.advance(2.8)
    assert len(rig.inputs.detections(rig.clock())) == len(BOLTS)
    assert rig.inputs.why_none(rig.clock()) is None
    rig.clock.advance(rig.cell.detection.max_age_s)
    assert rig.inputs.detections(rig.clock()) == []
    why = rig.inputs.why_none(rig.clock())
    assert why is not None and "more than detection.max_age" in why and "frames are late" in why


def test_gesture_area_outside_every_area_is_no_area_by_the_posterior(rig):
    server = rig.servers["gesture_area"]
    server.send(AREA)
    assert rig.run(server, rig.hold((0.55, 0.20), 40)).value == "active"  # 13 cm and more from both areas
    assert "You point at no area" in server.feedback.text
    assert rig.run(server, rig.hold((0.66, 0.47), 20, noise=0.003)).value == "succeeded"
    r = server.result
    assert (r.target_id, r.fallback, r.unsure) == ("left_area", False, False)
    assert r.posterior[0].id == "left_area" and r.posterior[0].p >= rig.cell.snap.threshold


def test_gesture_area_inside_and_fallback_by_the_papers_rule(cell):
    rig = by_rule(cell, "nearest")
    server = rig.servers["gesture_area"]
    server.send(AREA)
    assert rig.run(server, rig.hold((0.15, 0.50), 20, noise=0.003)).value == "succeeded"
    assert (server.result.target_id, server.result.fallback) == ("right_area", False)
    server.send(AREA)
    assert rig.run(server, rig.hold((0.55, 0.20), 20)).value == "succeeded"  # outside both areas
    r = server.result
    assert (r.target_id, r.fallback) == ("left_area", True)
    assert r.confidence < 0.5
    assert r.p_workplane == (0.68, 0.45, 0.0)


def test_only_the_configured_arm_selects(cell):
    import dataclasses

    one_arm = dataclasses.replace(cell, snap=dataclasses.replace(cell.snap, arm="left"))
    rig = Rig(one_arm)
    rig.detect(BOLTS)
    server = rig.servers["gesture_object"]
    server.send(OBJECT)
    assert rig.run(server, rig.hold((0.3, 0.3), 30), arm="right").value == "active"
    assert rig.run(server, rig.hold((0.3, 0.3), 30), arm="left").value == "succeeded"


def test_speech_object_one_several_none(rig):
    parser = UtteranceParser(rig.cell)
    server = rig.servers["speech_object"]
    server.send(OBJECT)
    assert server.poll().value == "active"  # nothing said yet
    rig.inputs.utterances.push(rig.clock.advance(0.5), parser.parse("the screwdriver please"))
    assert server.poll().value == "succeeded"
    assert (server.result.target_id, server.result.confidence) == ("sd1", 1.0)

    server.send(SnapGoal(TargetType.OBJECT, group="big_bolt"))  # "pick the big bolt"
    assert server.poll().value == "succeeded"
    r = server.result
    assert (r.is_group, r.target_id, r.class_id) == (True, "big_bolt", "big_bolt")

    server.send(OBJECT)
    rig.inputs.utterances.push(rig.clock.advance(0.5), parser.parse("allen key"))
    assert server.poll().value == "aborted"
    assert server.failure.reason == "I see no allen key"


def test_speech_area(rig):
    parser = UtteranceParser(rig.cell)
    server = rig.servers["speech_area"]
    server.send(AREA)
    assert server.poll().value == "active"
    rig.inputs.utterances.push(rig.clock.advance(0.2), parser.parse("put it on the left side"))
    assert server.poll().value == "succeeded" and server.result.target_id == "left_area"
    server.send(SnapGoal(TargetType.AREA, area="right_area"))
    assert server.poll().value == "succeeded" and server.result.target_id == "right_area"
    server.send(SnapGoal(TargetType.AREA, area="top_shelf"))
    assert server.poll().value == "aborted" and "no top shelf" in server.failure.reason


def test_cancel_takes_effect_at_once_and_stops_stepping(rig):
    server = rig.servers["gesture_object"]
    server.send(OBJECT)
    rig.run(server, rig.hold((0.3, 0.3), 5))
    server.cancel()
    assert server.status.value == "cancelled"
    assert rig.run(server, rig.hold((0.3, 0.3), 30)).value == "cancelled"  # not stepped any more
    assert server.result is None


def test_a_new_goal_replaces_the_old_and_ignores_earlier_points(rig):
    server = rig.servers["gesture_object"]
    server.send(OBJECT)
    rig.run(server, rig.hold((0.6, 0.1), 14))
    server.send(OBJECT)  # the samples before this goal do not count
    assert rig.run(server, rig.hold((0.3, 0.3), 14)).value == "active"
    assert rig.run(server, [(0.3, 0.3)]).value == "succeeded" and server.result.target_id == "bb1"


def test_filtered_detections_follow_time_and_updates(rig):
    now = rig.clock.now
    first = rig.inputs.detections(now)
    assert first == rig.inputs.detections(now) and len(first) == len(BOLTS)
    assert rig.inputs.detections(now + rig.cell.detection.max_age_s + 1) == []  # stale later: not cached
    rig.detect(BOLTS)  # seen in a second detector run: objects (one seen once is not yet one: a ghost)
    rig.detect([("bb1", "big_bolt", (0.20, 0.40))])  # bb1 moved: a new list is seen at once
    moved = {d.instance_id: d.p_workplane for d in rig.inputs.detections(now)}
    assert moved.keys() == {"bb1", "bb2", "sb1", "sd1"}  # the others were seen within max_age
    assert moved["bb1"] == pytest.approx((0.2, 0.4, 0.0))
