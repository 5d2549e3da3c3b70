"""The decision layer on the simulated cell: lifecycle, stop guard, flows' edge cases."""

import dataclasses

import numpy as np
import py_trees
import pytest

from app.sim.cell import Point, Say, SimulatedOperator
from app.sim.operator import PointingError
from app.sim.session import simulated_session
from modalities.refinery import DropReason
from modalities.workplane import Workplane
from skills.snap.server import SnapStatus
from trees.errors import TreeSetupError
from trees.root import create_root


def session(cell, script, hand="right"):
    operator = SimulatedOperator(cell, hand, PointingError.exact(), script, np.random.default_rng(0))
    return simulated_session(cell, operator)


def said(s):
    return [e.fields["text"] for e in s.events.of("said")]


def test_the_tree_renders_without_any_port(cell):
    text = py_trees.display.unicode_tree(create_root(cell))
    for name in ("Stop guard", "Pick flow", "Place flow", "Give flow", "Repeat flow", "Idle"):
        assert name in text


def test_setup_without_ports_is_a_typed_error(cell):
    with pytest.raises(TreeSetupError, match="ports"):
        py_trees.trees.setup(create_root(cell), snap_servers={})


def test_stop_during_selection_cancels_everything_within_one_tick(cell):
    s = session(cell, [Say(0.0, "pick"), Point(0.3, "bb1", 5.0)])
    s.run_until(0.35)  # selecting: the snap servers are collecting
    assert any(srv.status is SnapStatus.ACTIVE for srv in s.ports.snap_servers.values())
    s.ports.speaker.say("a long line nobody needs to hear any more, still queued behind the first one")
    s.sim.says("stop")
    s.tree.tick()  # one tick
    assert all(srv.status is not SnapStatus.ACTIVE for srv in s.ports.snap_servers.values())
    assert said(s)[-1] == cell.phrase("stopped")
    assert len(s.ports.speaker.queue) <= 1  # only the stop phrase may wait for the voice
    s.run_until(6.0)
    assert s.sim.robot.history == []  # nothing picked after the stop


def test_a_stop_overtakes_a_backlog_and_what_follows_it_is_kept(cell):
    s = session(cell, [Say(0.0, "pick"), Point(0.3, "bb1", 2.0)])
    s.run_until(2.5)
    assert s.sim.robot.state.busy
    for i in range(300):  # a burst heard before the stop: chit-chat and commands
        s.sim.says("place" if i % 3 == 0 else f"what a lovely day number {i}")
    s.sim.says("stop")
    s.sim.says("give me the screwdriver")  # said after the stop: a new command
    s.tree.tick()  # one tick
    assert not s.sim.robot.state.busy and s.sim.robot.history[-1]["ok"] is False
    assert said(s)[-1] == cell.phrase("stopped")
    s.run_until(12.0)
    assert [(h["skill"], h["target"]) for h in s.sim.robot.history] == [("pick", "bb1"), ("give", "sd1")]


def test_stop_during_the_pick_stops_the_robot_within_one_tick(cell):
    s = session(cell, [Say(0.0, "pick"), Point(0.3, "bb1", 2.0)])
    s.run_until(2.5)
    assert s.sim.robot.state.busy
    s.sim.says("cancel")  # a synonym
    s.tree.tick()
    assert not s.sim.robot.state.busy and s.sim.robot.history[-1]["ok"] is False
    s.run_until(8.0)
    assert s.sim.world.objects["bb1"].state == "table"


def test_holding_already_places_at_the_default_spot_first(cell):
    s = session(cell, [Say(0.0, "pick"), Point(0.3, "bb1", 2.0), Say(7.0, "pick"), Point(7.3, "sb2", 14.0)])
    s.run_until(20.0)
    skills = [(h["skill"], h["target"], h["ok"]) for h in s.sim.robot.history]
    assert skills == [("pick", "bb1", True), ("place", "bb1", True), ("pick", "sb2", True)]
    assert cell.phrase("holding_already", object="big bolt") in said(s)
    x, y = cell.dialogue.default_place
    assert s.sim.world.objects["bb1"].xy == pytest.approx((x, y), abs=0.005)  # where the fingers let go of it


def test_confirmation_yes_picks_and_no_is_said(cell):
    confirming = dataclasses.replace(cell, dialogue=dataclasses.replace(cell.dialogue, confirm="always"))
    s = session(confirming, [Say(0.0, "pick"), Point(0.3, "bb1", 2.0), Say(2.5, "yes")])
    s.run_until(8.0)
    assert "Confirm?" in said(s) and s.sim.robot.history[0]["ok"] is True
    s = session(confirming, [Say(0.0, "pick"), Point(0.3, "bb1", 2.0), Say(2.5, "no")])
    s.run_until(8.0)
    assert s.sim.robot.history == []
    assert said(s)[-1] == cell.phrase("failed", reason="the selection was not confirmed")


def test_an_unsure_command_is_asked_back_and_nothing_moves_before_yes(cell):
    """ "pick the big boat": the parser snapped "big boat" to "big bolt", so it is unsure."""
    s = session(cell, [Say(0.0, "pick the big boat"), Point(0.3, "bb1", 4.0), Say(3.0, "yes")])
    s.run_until(2.9)
    assert said(s)[-1] == cell.phrase("confirm_command", command="Pick the big bolt")
    assert s.sim.robot.history == []  # pointed at for three seconds, and still nothing moved
    s.run_until(12.0)
    assert [(h["skill"], h["target"], h["ok"]) for h in s.sim.robot.history] == [("pick", "bb1", True)]


def test_an_unsure_command_answered_no_or_not_at_all_moves_nothing(cell):
    s = session(cell, [Say(0.0, "pick the big boat"), Point(0.3, "bb1", 4.0), Say(2.0, "no")])
    s.run_until(9.0)
    assert s.sim.robot.history == []
    assert said(s)[-1] == cell.phrase("failed", reason="the command was not confirmed")
    s = session(cell, [Say(0.0, "pick the big boat"), Point(0.3, "bb1", 4.0)])
    s.run_until(cell.dialogue.confirm_timeout_s + 2.0)
    assert s.sim.robot.history == []
    assert said(s)[-1] == cell.phrase("failed", reason="no answer")


def test_with_confirm_never_an_unsure_command_is_refused_with_what_was_heard(cell):
    never = dataclasses.replace(cell, dialogue=dataclasses.replace(cell.dialogue, confirm="never"))
    s = session(never, [Say(0.0, "pick the big boat"), Point(0.3, "bb1", 4.0), Say(2.0, "yes")])
    s.run_until(9.0)
    assert s.sim.robot.history == []
    assert cell.phrase("unsure_refused", text="heard 'big boat' as 'big bolt'") in said(s)


def test_a_sure_command_is_not_asked_back(cell):
    s = session(cell, [Say(0.0, "pick the big bolt"), Point(0.3, "bb1", 2.0)])
    s.run_until(8.0)
    assert not any(line.endswith("?") and line.startswith("Pick") for line in said(s))
    assert [h["ok"] for h in s.sim.robot.history] == [True]


def test_a_compound_command_runs_both_in_order(cell):
    s = session(cell, [Say(0.0, "pick the big bolt and put it in the left area"), Point(0.3, "bb1", 2.0)])
    s.run_until(20.0)
    assert [(h["skill"], h["ok"]) for h in s.sim.robot.history] == [("pick", True), ("place", True)]
    assert cell.phrase("placed", object="big bolt", area="left area") in said(s)
    assert cell.areas["left_area"].contains(s.sim.world.objects["bb1"].xy)


def test_chit_chat_with_command_words_moves_nothing(cell):
    lines = ["could you take a break", "I think we should pick a restaurant", "did you hand in the report",
             "don't pick the bolt", "put on some music"]  # fmt: skip
    s = session(cell, [Say(2.0 * i, t) for i, t in enumerate(lines)] + [Point(0.3, "bb1", 9.0)])
    s.run_until(14.0)
    assert s.sim.robot.history == []
    assert said(s).count(cell.phrase("not_understood", text="could you take a break")) == 1


def test_repeat_says_the_last_line_again(cell):
    s = session(cell, [Say(0.0, "hello"), Say(1.0, "excuse me")])
    s.run_until(2.0)
    assert said(s)[-1] == said(s)[-2] == cell.phrase("not_understood", text="hello")


def test_a_command_heard_while_busy_waits_for_the_task_to_end(cell):
    s = session(cell, [Say(0.0, "pick"), Point(0.3, "bb1", 2.0), Say(2.0, "give")])
    s.run_until(2.5)
    assert cell.phrase("queued", command="give", current="pick") in said(s)
    assert [h["skill"] for h in s.sim.robot.history] == ["pick"]
    s.run_until(14.0)
    assert [(h["skill"], h["ok"]) for h in s.sim.robot.history] == [("pick", True), ("give", True)]
    assert s.sim.world.objects["bb1"].state == "given"  # the held object was handed over


def test_a_give_naming_another_class_than_the_held_one_puts_it_down_and_gives_one_of_that_class(cell):
    """Found by the soak: "give me a bolt" while holding the screwdriver handed the screwdriver over."""
    s = session(cell, [Say(0.0, "pick the screwdriver"), Say(9.0, "give me the small bolt"), Point(13.0, "sb2", 3.0)])
    s.run_until(8.9)
    assert s.sim.world.held == "sd1"
    s.run_until(40.0)
    skills = [(h["skill"], h["sent_class"], h["area"], h["ok"]) for h in s.sim.robot.history]
    assert skills == [("pick", "screwdriver", None, True), ("place", None, None, True),
                      ("give", "small_bolt", None, True)]  # fmt: skip
    assert s.sim.world.objects["sd1"].state == "table" and s.sim.world.objects["sb2"].state == "given"
    assert cell.phrase("holding_already", object="screwdriver") in said(s)
    assert cell.phrase("given", object="small bolt") in said(s)


def test_a_give_naming_the_held_class_hands_over_the_held_object(cell):
    s = session(cell, [Say(0.0, "pick the screwdriver"), Say(4.0, "hand me a tool")])
    s.run_until(15.0)
    assert [(h["skill"], h["target"]) for h in s.sim.robot.history] == [("pick", "sd1"), ("give", "sd1")]


def test_picked_says_what_the_robot_holds_not_what_was_detected(cell):
    """The detector calls the screwdriver a pipe; the gripper reports the screwdriver."""
    from app.sim.detector import DetectorErrors

    operator = SimulatedOperator(cell, "right", PointingError.exact(), [Say(0.0, "pick it"), Point(0.3, "sd1", 2.0)],
                                 np.random.default_rng(0))  # fmt: skip
    s = simulated_session(cell, operator, detector_errors=DetectorErrors(misclass_rate=1.0))
    s.sim.detector._misclassified["sd1"] = "pipe"
    s.run_until(10.0)
    assert cell.phrase("picking", object="pipe") in said(s)
    assert s.sim.world.held == "sd1" and said(s)[-1] == cell.phrase("picked", object="screwdriver")


def test_a_waiting_command_replaced_by_a_later_one_is_said(cell):
    # said while the robot picks (the selection asked which big bolt; answered at 1.9 s)
    s = session(cell, [Say(0.0, "pick"), Point(0.3, "bb1", 2.0), Say(3.0, "give"), Say(3.5, "place")])
    s.run_until(4.0)
    assert s.sim.robot.state.busy
    replaced = cell.phrase("queued_instead", command="place", previous="give", current="pick")
    queued = cell.phrase("queued", command="give", current="pick")
    assert said(s)[-2:] == [queued, replaced]
    assert s.events.of("decision")[-1].fields == {"queued": "place", "busy_with": "pick", "replaces": "give"}


def test_a_selection_without_pointing_reminds_the_operator_twice_then_times_out(cell):
    s = session(cell, [Say(0.0, "pick"), Point(0.3, "bb1", 0.3)])  # pointing that stops too soon
    s.run_until(6.5)
    assert cell.phrase("point_at_object") not in said(s)  # last pointed at 0.6 s (fresh for 0.5 s more)
    s.run_until(7.3)
    assert said(s)[-1] == cell.phrase("point_at_object")
    reminder = next(n for n in s.tree.root.iterate() if n.name == "Remind to point at the object")
    assert reminder.status is py_trees.common.Status.RUNNING and reminder.feedback_message.startswith("no pointing")
    s.run_until(19.9)
    assert said(s).count(cell.phrase("point_at_object")) == 2  # twice at most
    s.run_until(20.5)
    assert said(s)[-1] == cell.phrase("failed", reason="no selection within 20 seconds")
    assert reminder.status is py_trees.common.Status.INVALID  # ended with its selection


def test_no_reminder_while_the_operator_points(cell):
    s = session(cell, [Say(0.0, "pick"), Point(6.5, "bb1", 3.0)])
    s.run_until(12.0)
    assert said(s).count(cell.phrase("point_at_object")) == 1  # at 6 s, then the operator pointed
    assert [h["skill"] for h in s.sim.robot.history] == ["pick"]


def test_stop_drops_a_waiting_command(cell):
    s = session(cell, [Say(0.0, "pick"), Point(0.3, "bb1", 2.0), Say(2.0, "give"), Say(3.0, "stop")])
    s.run_until(14.0)
    assert [h["skill"] for h in s.sim.robot.history] == ["pick"]


def test_data_gathering_copies_the_inputs_to_the_blackboard(cell):
    s = session(cell, [Say(0.0, "pick"), Point(0.3, "bb1", 3.0)])
    s.run_until(1.0)
    bb = py_trees.blackboard.Client(name="test")
    for key in ("/inputs/gestures", "/inputs/detections", "/inputs/robot", "/inputs/operator"):
        bb.register_key(key=key, access=py_trees.common.Access.READ)
    gestures = bb.get("/inputs/gestures")
    assert bb.get("/inputs/operator") == 0  # the simulated operator is person track 0
    assert set(gestures) == {(0, "right")} and abs(gestures[(0, "right")].xy[0] - 0.25) < 0.01
    assert {d.instance_id for d in bb.get("/inputs/detections")} == {o.id for o in cell.objects}
    assert bb.get("/inputs/robot").holding is None


def test_ghost_gestures_make_the_resting_arm_point_too_unless_activation_rejects_them(cell):
    ghostly = dataclasses.replace(PointingError.exact(), ghost_rate=1.0)
    paper = dataclasses.replace(cell, gesture=dataclasses.replace(cell.gesture, activation=False))
    operator = SimulatedOperator(paper, "left", ghostly, [Point(0.0, "bb2", 2.0)], np.random.default_rng(0))
    s = simulated_session(paper, operator)
    s.run_until(1.5)
    arms = {arm for arm in ("right", "left") if s.ports.inputs.gestures_since(-1.0, [arm])}
    assert arms == {"right", "left"}  # the right arm, resting, seems to point as well
    operator = SimulatedOperator(cell, "left", ghostly, [Point(0.0, "bb2", 2.0)], np.random.default_rng(0))
    s = simulated_session(cell, operator)  # activation on (the cell's default)
    s.run_until(1.5)
    assert {arm for arm in ("right", "left") if s.ports.inputs.gestures_since(-1.0, [arm])} == {"left"}
    assert s.sim.perception.refinery.drops[DropReason.GHOST] >= 40  # every frame of the gesture
    operator = SimulatedOperator(
        cell, "left", PointingError.exact(), [Point(0.0, "bb2", 2.0)], np.random.default_rng(0)
    )
    s = simulated_session(cell, operator)
    s.run_until(1.5)
    assert not s.ports.inputs.gestures_since(-1.0, ["right"])


def test_put_downs_at_the_default_place_go_to_free_spots(cell):
    script = [Say(0.0, "pick"), Point(0.3, "bb1", 2.0), Say(5.0, "pick"), Point(8.0, "bb4", 2.5),
              Say(14.0, "pick"), Point(17.0, "sb4", 2.5)]  # fmt: skip
    s = session(cell, script)
    s.run_until(26.0)
    assert [h["skill"] for h in s.sim.robot.history] == ["pick", "place", "pick", "place", "pick"]
    first, second = (np.array(s.sim.world.objects[o].xy) for o in ("bb1", "bb4"))
    default = np.array(cell.dialogue.default_place)
    assert np.linalg.norm(first - second) > 0.05  # not on top of each other
    assert max(np.abs(first - default).max(), np.abs(second - default).max()) <= 0.1 + 1e-9
    assert s.sim.robot.state.holding == "sb4"


def test_an_unknown_transcript_is_echoed_short(cell):
    s = session(cell, [Say(0.0, "blah " * 10_000)])
    s.run_until(0.5)
    echo = said(s)[-1]
    assert echo.startswith("Sorry, I did not understand: blah blah") and echo.endswith("...")
    assert len(echo) < 120


def test_the_simulated_cell_perceives_with_the_workplane_it_is_given(cell, true_workplane):
    """A calibrated workplane (the demo's) is what perception uses, not the board's truth."""
    shifted = Workplane.from_corners(true_workplane.corners_camera + np.array([0.02, 0.0, 0.0]), source="calibration")
    operator = SimulatedOperator(cell, "right", PointingError.exact(), [], np.random.default_rng(0))
    s = simulated_session(cell, operator, workplane=shifted)
    assert s.sim.workplane is shifted and s.sim.perception.refinery.workplane is shifted


# -- an unsure selection: asked about, answered, or refused; never a motion on doubt -------------------
CLOSE_BOLTS = [("bb1", (0.38, 0.30)), ("bb2", (0.42, 0.30))]  # 4 cm apart


def close_bolts(cell, **dialogue):
    from app.cell import WorldObject

    objects = tuple(WorldObject(i, "big_bolt", xy) for i, xy in CLOSE_BOLTS)
    return dataclasses.replace(cell, objects=objects, dialogue=dataclasses.replace(cell.dialogue, **dialogue))


def calibrated(cell, gesture_sd_m):
    from modalities.pointing_calibration import ArmCorrection, OperatorCalibration, PointingModel

    arm = ArmCorrection("none", ((1.0, 0.0), (0.0, 1.0)), (0.0, 0.0), PointingModel(gesture_sd_m, 0.002))
    return dataclasses.replace(cell, calibration=OperatorCalibration("ann", {"right": arm}))


def test_an_unsure_selection_is_refused_with_confirm_never_and_nothing_moves(cell):
    c = close_bolts(cell, confirm="never")
    s = session(c, [Say(0.0, "pick"), Point(0.3, (0.40, 0.30), 2.0, meant="bb2")])
    refused = next(n for n in s.tree.root.iterate() if n.name == "Refuse an unsure object")
    seen = []
    s.tree.add_post_tick_handler(lambda _: seen.append(refused.status))
    s.run_until(4.0)
    assert c.phrase("unsure_target", object="big bolt") in said(s)
    assert not s.events.of("question") and s.sim.robot.history == []
    assert py_trees.common.Status.FAILURE in seen and py_trees.common.Status.RUNNING not in seen


def test_an_unsure_selection_asked_twice_without_an_answer_gives_up_and_moves_nothing(cell):
    c = close_bolts(cell, confirm_timeout_s=3.0)
    operator = SimulatedOperator(c, "right", PointingError.exact(), [Say(0.0, "pick"), Point(0.3, (0.40, 0.30), 2.0)],
                                 np.random.default_rng(0), answers=False)  # fmt: skip
    s = simulated_session(c, operator)
    s.run_until(1.5)
    asked = next(n for n in s.tree.root.iterate() if n.name == "Ask at most 2 times")
    assert asked.status is py_trees.common.Status.RUNNING and len(s.events.of("question")) == 1
    s.run_until(5.0)
    assert len(s.events.of("question")) == 2  # no answer within 3 s: asked again
    s.run_until(9.0)
    assert said(s)[-1] == c.phrase("unsure_target", object="big bolt") and s.sim.robot.history == []
    assert s.events.of("error")[-1].fields["message"] == c.phrase("unsure_target", object="big bolt")


def test_a_new_gesture_sure_between_the_two_answers_the_question(cell):
    c = calibrated(close_bolts(cell), 0.008)
    script = [Say(0.0, "pick"), Point(0.3, (0.40, 0.30), 1.5), Point(2.6, "bb2", 2.0)]  # the arm down, then at bb2
    operator = SimulatedOperator(c, "right", PointingError.exact(), script, np.random.default_rng(0), answers=False)
    s = simulated_session(c, operator)
    s.run_until(2.4)
    question = s.events.of("question")
    assert len(question) == 1 and question[0].fields["options"] == {"left": "bb2", "right": "bb1"}
    assert s.sim.robot.history == []  # nothing moves while it asks
    s.run_until(8.0)
    assert [(h["skill"], h["target"]) for h in s.sim.robot.history] == [("pick", "bb2")]
    snaps = s.events.of("snap")
    assert snaps[0].fields["unsure"] and not snaps[-1].fields["unsure"] and snaps[-1].fields["target"] == "bb2"


def test_a_command_heard_while_the_selection_waits_ends_it_and_takes_the_next_gesture(cell):
    """The operator points where nothing is (no selection), then says place and points at the
    area: the pick still waiting must not take the area's gesture for an object."""
    script = [Say(0.0, "pick"), Point(0.3, (0.70, 0.55), 1.5), Say(4.0, "place"), Point(4.5, "right_area", 2.0)]
    s = session(cell, script)
    guard = next(n for n in s.tree.root.iterate() if n.name == "No command after the object?")
    s.run_until(3.5)
    assert guard.status is py_trees.common.Status.RUNNING and s.sim.robot.history == []
    s.run_until(4.4)
    # one announcement of the one decision: never "I will place after the pick." before it
    assert said(s).count(cell.phrase("replaced", command="place", current="pick")) == 1
    assert cell.phrase("queued", command="place", current="pick") not in said(s) and s.sim.robot.history == []
    assert s.events.of("decision")[-1].fields["command"] == "place"  # the waiting place starts


def test_a_command_that_waited_before_the_selection_began_leaves_it_be(cell):
    """Heard while the held object is put down: announced to come after the give, so the
    give's selection that follows goes on (and is not ended contradicting that)."""
    script = [Say(0.0, "pick the screwdriver"), Say(4.0, "give me the small bolt"), Say(5.0, "pick"),
              Point(8.0, "sb2", 3.0)]  # fmt: skip
    s = session(cell, script)
    s.run_until(25.0)
    assert cell.phrase("queued", command="pick", current="give") in said(s)
    assert not any("instead" in t for t in said(s))
    assert [h["skill"] for h in s.sim.robot.history][:3] == ["pick", "place", "give"]


def test_the_simulated_robots_history_stays_bounded_over_a_shift(cell, monkeypatch):
    """A live cell runs for hours: what the robot remembers of its skills is the latest only."""
    import app.sim.robot as robot_module

    monkeypatch.setattr(robot_module, "MAX_HISTORY", 2)
    script = [Say(0.0, "pick the screwdriver"), Say(5.0, "place it in the left area"),
              Say(12.0, "pick the screwdriver"), Say(17.0, "place it in the right area")]  # fmt: skip
    s = session(cell, script)
    s.run_until(25.0)
    assert [(h["skill"], h["area"]) for h in s.sim.robot.history] == [("pick", None), ("place", "right_area")]


def test_no_object_seen_says_why_when_objects_were_detected(cell, monkeypatch):
    """The frames stop coming (a stalled camera thread): the cell does not just say "No
    object seen." while the last frames showed objects, it says what is wrong."""
    s = session(cell, [Say(8.0, "pick")])
    s.run_until(1.0)
    assert s.ports.inputs.detections(s.clock())  # the table as the last frames showed it
    monkeypatch.setattr(s.ports.inputs, "set_detections", lambda detections, stamp=None: None)  # no frame since
    s.run_until(9.0)
    line = next(t for t in said(s) if t.startswith("No object seen"))
    assert "more than detection.max_age (5 s): frames are late" in line
    assert s.sim.robot.history == []


def test_the_other_arm_is_judged_with_its_own_wider_spread(cell):
    from skills.snap.strategy import SnapContext

    context = SnapContext(None, cell.snap, cell.classes, cell.groups, cell.areas,
                          dominant_arm=cell.operator.handedness)  # fmt: skip
    right, left = context.pointing("right").gesture_sd_m, context.pointing("left").gesture_sd_m
    assert cell.operator.handedness == "right"
    assert (right, left) == (cell.snap.pointing.gesture_sd_m, cell.snap.other_arm_pointing.gesture_sd_m)
    assert left > right  # the paper: the other arm's error is about twice the dominant's
    lefty = SnapContext(None, cell.snap, cell.classes, cell.groups, cell.areas,
                        dominant_arm="left")  # fmt: skip
    assert (lefty.pointing("left").gesture_sd_m, lefty.pointing("right").gesture_sd_m) == (right, left)
