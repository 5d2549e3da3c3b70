"""The posterior over a selection's candidates, the gesture strategies' posterior rule, and the
question that tells two close candidates apart."""

import dataclasses
import math

import pytest

from modalities.pointing_calibration import ArmCorrection, OperatorCalibration, PointingModel
from modalities.speech import UtteranceParser
from skills.snap.goal import SnapGoal, TargetType
from skills.snap.inputs import MISSES_TO_FORGET
from skills.snap.posterior import Belief, Candidate, posterior
from skills.snap.question import COULD_BE_MEANT, answer, ask_which, declines

from .snap_helpers import Rig

BOARD = 0.8 * 0.6
OBJECT = SnapGoal(TargetType.OBJECT)


def test_a_mean_on_one_candidate_far_from_the_others_is_clear():
    cands = [Candidate("a", (0.30, 0.30)), Candidate("b", (0.40, 0.30)), Candidate("c", (0.30, 0.40))]
    beliefs, nothing = posterior(cands, (0.30, 0.30), 0.01, board_area_m2=BOARD)
    assert beliefs[0].id == "a" and beliefs[0].p > 0.999
    assert nothing < 1e-3


def test_a_mean_midway_between_two_is_split_and_the_order_follows_the_distance():
    cands = [Candidate("a", (0.30, 0.30)), Candidate("b", (0.34, 0.30))]
    beliefs, _ = posterior(cands, (0.321, 0.30), 0.02, board_area_m2=BOARD)
    assert [b.id for b in beliefs] == ["b", "a"]  # b is 1.9 cm away, a 2.1 cm
    assert 0.45 < beliefs[1].p < beliefs[0].p < 0.6


def test_the_prior_of_a_confident_detection_weighs_in():
    cands = [Candidate("a", (0.30, 0.30), prior=0.9), Candidate("b", (0.34, 0.30), prior=0.1)]
    beliefs, _ = posterior(cands, (0.32, 0.30), 0.02, board_area_m2=BOARD)
    assert beliefs[0].id == "a" and beliefs[0].p == pytest.approx(0.9, abs=0.01)


def test_far_from_every_candidate_nothing_is_meant():
    beliefs, nothing = posterior([Candidate("a", (0.1, 0.1))], (0.6, 0.5), 0.03, board_area_m2=BOARD)
    assert nothing > 0.99 and beliefs[0].p < 0.01


def test_an_area_is_meant_anywhere_inside_it():
    areas = [Candidate("near", (0.1, 0.45), size=(0.2, 0.2)), Candidate("far", (0.7, 0.45), size=(0.2, 0.2))]
    for spot in [(0.1, 0.45), (0.03, 0.38), (0.17, 0.52)]:  # the centre and near two corners
        beliefs, _ = posterior(areas, spot, 0.01, board_area_m2=BOARD)
        assert beliefs[0].id == "near" and beliefs[0].p > 0.95, spot


@pytest.mark.parametrize("sd", [0.0, -0.01, math.nan, math.inf])
def test_a_spread_that_is_not_a_positive_number_is_refused(sd):
    with pytest.raises(ValueError, match="sd_m"):
        posterior([Candidate("a", (0.1, 0.1))], (0.1, 0.1), sd, board_area_m2=BOARD)


def test_a_pointing_model_of_more_samples_is_tighter_but_never_below_the_gesture_spread():
    model = PointingModel(gesture_sd_m=0.02, sample_sd_m=0.01)
    assert model.sd_m(5) > model.sd_m(15) > model.sd_m(1000) > 0.02
    with pytest.raises(ValueError, match="gesture_sd_m"):
        PointingModel(gesture_sd_m=0.0)


# -- the posterior rule of the gesture strategies ----------------------------------------------------
CLOSE = [("bb1", "big_bolt", (0.38, 0.30)), ("bb2", "big_bolt", (0.42, 0.30)), ("sd1", "screwdriver", (0.6, 0.1))]


@pytest.fixture
def rig(cell):
    r = Rig(cell)
    r.detect(CLOSE)
    return r


def test_a_clear_target_is_selected_before_the_papers_15_samples(rig):
    server = rig.servers["gesture_object"]
    server.send(OBJECT)
    points = rig.hold((0.60, 0.10), 30)
    assert rig.run(server, points).value == "succeeded"
    r = server.result
    assert (r.target_id, r.unsure) == ("sd1", False)
    assert rig.cell.snap.min_samples <= len(r.samples) < rig.cell.snap.samples
    assert r.confidence >= rig.cell.snap.threshold and r.posterior[0] == Belief("sd1", r.confidence, (0.6, 0.1),
                                                                                 "screwdriver")  # fmt: skip
    assert "right arm" in r.reason and f"{len(r.samples)} samples" in r.reason


def test_two_close_candidates_give_an_unsure_answer_naming_both_after_the_full_window(rig):
    server = rig.servers["gesture_object"]
    server.send(OBJECT)
    assert rig.run(server, rig.hold((0.40, 0.30), 14)).value == "active"  # not yet: it may still clear
    assert "Hold still" in server.feedback.text
    assert rig.run(server, rig.hold((0.40, 0.30), 10)).value == "succeeded"
    r = server.result
    assert r.unsure and len(r.samples) == rig.cell.snap.samples
    assert {b.id for b in r.posterior[:2]} == {"bb1", "bb2"}
    assert r.confidence < rig.cell.snap.threshold


def calibrated(cell, gesture_sd_m: float) -> Rig:
    arm = ArmCorrection("none", ((1.0, 0.0), (0.0, 1.0)), (0.0, 0.0), PointingModel(gesture_sd_m, 0.002))
    r = Rig(dataclasses.replace(cell, calibration=OperatorCalibration("ann", {"right": arm})))
    r.detect(CLOSE)
    return r


def test_a_follow_up_among_two_answers_only_when_sure(cell):
    rig = calibrated(cell, 0.01)
    server = rig.servers["gesture_object"]
    server.send(SnapGoal(TargetType.OBJECT, among=("bb1", "bb2")))
    assert rig.run(server, rig.hold((0.40, 0.30), 60)).value == "active"  # still between them: no answer
    assert "Still unsure" in server.feedback.text
    server.send(SnapGoal(TargetType.OBJECT, among=("bb1", "bb2")))
    assert rig.run(server, rig.hold((0.375, 0.30), 30)).value == "active"  # the same gesture moving on: not an answer
    assert "lower your arm" in server.feedback.text
    rig.clock.advance(0.5)  # the arm down, then a new gesture
    assert rig.run(server, rig.hold((0.375, 0.30), 60)).value == "succeeded"  # at bb1 (0.5 cm beyond it)
    assert (server.result.target_id, server.result.unsure) == ("bb1", False)


def test_a_follow_up_waits_until_both_objects_asked_about_are_seen(cell):
    rig = calibrated(cell, 0.01)
    server = rig.servers["gesture_object"]
    rig.clock.advance(1.5)
    rig.detect([o for o in CLOSE if o[0] != "bb2"])  # bb2 drops out of the detections (for over max_age)
    server.send(SnapGoal(TargetType.OBJECT, among=("bb1", "bb2")))
    assert rig.run(server, rig.hold((0.375, 0.30), 40)).value == "active"
    assert "Waiting to see the bb2" in server.feedback.text
    rig.detect(CLOSE)
    assert rig.run(server, rig.hold((0.375, 0.30), 40)).value == "succeeded"


def test_an_object_that_drops_out_still_counts_against_its_neighbour(cell, rig):
    server = rig.servers["gesture_object"]
    server.send(OBJECT)
    assert rig.run(server, rig.hold((0.41, 0.30), 3)).value == "active"  # both bolts seen at first
    for _ in range(MISSES_TO_FORGET):  # then bb1's detection drops out, for long enough to be forgotten
        rig.clock.advance(0.4)
        rig.detect([o for o in CLOSE if o[0] != "bb1"])
    assert "bb1" not in {d.instance_id for d in rig.inputs.detections(rig.clock())}
    assert rig.run(server, rig.hold((0.41, 0.30), 30)).value == "succeeded"
    assert server.result.unsure and {b.id for b in server.result.posterior[:2]} == {"bb1", "bb2"}


def test_objects_merged_as_one_detection_are_not_selected(cell):
    rig = calibrated(cell, 0.005)
    rig.detect([("bb1", "big_bolt", (0.40, 0.30)), ("bb2", "big_bolt", (0.42, 0.30))])  # 2 cm: one detection
    assert [d.instance_id for d in rig.inputs.detections(rig.clock()) if d.class_id == "big_bolt"] == ["bb1"]
    server = rig.servers["gesture_object"]
    server.send(OBJECT)
    assert rig.run(server, rig.hold((0.41, 0.30), 30)).value == "aborted"
    assert "too close together to tell apart (bb1, bb2)" in server.failure.reason


def test_a_calibrated_operator_is_sure_where_an_uncalibrated_one_is_asked(cell, rig):
    results = {}
    for name, r in [("uncalibrated", rig), ("calibrated", calibrated(cell, 0.005))]:
        server = r.servers["gesture_object"]
        server.send(OBJECT)
        assert r.run(server, r.hold((0.412, 0.30), 30)).value == "succeeded"  # 0.8 cm from bb2, 3.2 from bb1
        results[name] = server.result
    assert results["uncalibrated"].unsure
    assert (results["calibrated"].target_id, results["calibrated"].unsure) == ("bb2", False)


# -- the question ----------------------------------------------------------------------------------
OPERATOR = (0.40, 0.85)  # across the board from the camera, facing it: their right is the low-x side
CENTRE = (0.40, 0.30)


def noun(class_id):
    return (class_id or "area").replace("_", " ")


def test_side_by_side_candidates_are_asked_left_or_right_as_the_operator_sees_them():
    beliefs = [Belief("bb1", 0.5, (0.38, 0.30), "big_bolt"), Belief("bb2", 0.5, (0.42, 0.30), "big_bolt")]
    q = ask_which(beliefs, OPERATOR, CENTRE, noun)
    assert (q.kind, q.options, q.noun) == ("side", (("left", "bb2"), ("right", "bb1")), "big bolt")


def test_one_behind_the_other_is_asked_near_or_far():
    beliefs = [Belief("bb1", 0.5, (0.40, 0.28), "big_bolt"), Belief("bb2", 0.5, (0.41, 0.33), "big_bolt")]
    q = ask_which(beliefs, OPERATOR, CENTRE, noun)
    assert (q.kind, q.options) == ("depth", (("near", "bb2"), ("far", "bb1")))


def test_candidates_of_two_classes_are_asked_by_class():
    beliefs = [Belief("sb1", 0.5, (0.38, 0.30), "small_bolt"), Belief("sd1", 0.5, (0.42, 0.30), "screwdriver")]
    q = ask_which(beliefs, OPERATOR, CENTRE, noun)
    assert (q.kind, q.said) == ("class", ("small bolt", "screwdriver"))


def test_one_candidate_against_nothing_is_a_yes_or_no_question(cell):
    q = ask_which([Belief("bb1", 0.6, (0.4, 0.3), "big_bolt")], OPERATOR, CENTRE, noun)
    assert (q.kind, q.ids, q.said) == ("confirm", ("bb1",), ("big bolt",))
    parser = UtteranceParser(cell)
    assert [answer(q, parser.parse(t)) for t in ("yes", "the big bolt", "no", "the left one", "the small bolt")] == [
        "bb1", "bb1", None, None, None]  # fmt: skip
    assert declines(parser.parse("no")) and not declines(parser.parse("yes"))


def test_a_candidate_that_could_not_be_meant_is_not_offered():
    """Pointing just outside the left area: the right area at 0.00 is no option (one left)."""
    beliefs = [Belief("left_area", 0.70, (0.1, 0.5), None), Belief("right_area", 0.001, (0.1, 0.1), None)]
    q = ask_which(beliefs, OPERATOR, CENTRE, noun)
    assert (q.kind, q.ids) == ("confirm", ("left_area",))
    beliefs[1] = Belief("right_area", COULD_BE_MEANT, (0.1, 0.1), None)
    assert ask_which(beliefs, OPERATOR, CENTRE, noun).ids == ("left_area", "right_area")


def test_a_question_needs_a_candidate():
    with pytest.raises(ValueError, match="needs a candidate"):
        ask_which([], OPERATOR, CENTRE, noun)


@pytest.mark.parametrize(
    ("said", "chosen"),
    [("the left one", "bb2"), ("left", "bb2"), ("right", "bb1"), ("the right one please", "bb1"),
     ("far", None), ("no", None), ("the big bolt", None), ("pick", None)],
)  # fmt: skip
def test_the_answer_is_a_direction_of_the_question(cell, said, chosen):
    beliefs = [Belief("bb1", 0.5, (0.38, 0.30), "big_bolt"), Belief("bb2", 0.5, (0.42, 0.30), "big_bolt")]
    q = ask_which(beliefs, OPERATOR, CENTRE, noun)
    assert answer(q, UtteranceParser(cell).parse(said)) == chosen


def test_a_class_question_is_answered_by_the_class():
    beliefs = [Belief("sb1", 0.5, (0.38, 0.30), "small_bolt"), Belief("sd1", 0.5, (0.42, 0.30), "screwdriver")]
    q = ask_which(beliefs, OPERATOR, CENTRE, noun)
    from app.cell import CellConfig

    parser = UtteranceParser(CellConfig.load("config/cell.yaml"))
    assert answer(q, parser.parse("the screwdriver")) == "sd1"
    assert answer(q, parser.parse("the left one")) is None


def test_picking_first_for_a_place_takes_nothing_that_lies_in_a_place_area(cell):
    rig = Rig(cell)
    rig.detect([("bb1", "big_bolt", (0.12, 0.45)), ("bb2", "big_bolt", (0.40, 0.30))])  # bb1 in right_area
    server = rig.servers["gesture_object"]
    server.send(SnapGoal(TargetType.OBJECT, outside_areas=True))
    assert rig.run(server, rig.hold((0.12, 0.45), 40)).value == "active"  # the area's gesture is for the place
    assert "You point at no object" in server.feedback.text
    server.send(SnapGoal(TargetType.OBJECT))
    assert rig.run(server, rig.hold((0.12, 0.45), 40)).value == "succeeded" and server.result.target_id == "bb1"
