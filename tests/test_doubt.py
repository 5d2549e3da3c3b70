"""Doubt about the target, tick by tick and fuzzed: whatever posterior a snap server answers
with (none, one or many candidates, sure or not, objects or areas) and whatever the operator
answers, a tick never raises, and the robot only moves to a target that was sure or chosen
by an answer."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from app.runtime.assembly import in_process_servers
from app.sim.cell import Say, SimulatedOperator
from app.sim.operator import PointingError
from app.sim.session import simulated_session
from skills.snap.goal import SnapFailure, SnapFeedback, SnapGoal, SnapResult, TargetType
from skills.snap.posterior import Belief
from skills.snap.question import COULD_BE_MEANT
from skills.snap.server import SnapStatus


class AnsweringServer:
    """A snap server that answers every goal with ``result`` on its second poll (a
    follow-up goal, ``among``, gets nothing: it stays active until cancelled)."""

    def __init__(self, name: str, result: SnapResult | None) -> None:
        self.name, self._result, self.status, self._polls, self.goal = name, result, SnapStatus.IDLE, 0, None

    def send(self, goal: SnapGoal) -> None:
        self.goal, self.status, self._polls = goal, SnapStatus.ACTIVE, 0

    def poll(self) -> SnapStatus:
        if self.status is SnapStatus.ACTIVE and self.goal is not None and self.goal.among is None:
            self._polls += 1
            if self._polls >= 2:
                self.status = SnapStatus.SUCCEEDED if self._result is not None else SnapStatus.ABORTED
        return self.status

    def cancel(self) -> None:
        if self.status is SnapStatus.ACTIVE:
            self.status = SnapStatus.CANCELLED

    @property
    def result(self) -> SnapResult | None:
        return self._result if self.status is SnapStatus.SUCCEEDED else None

    @property
    def failure(self) -> SnapFailure | None:
        return SnapFailure(f"{self.name}: nothing") if self.status is SnapStatus.ABORTED else None

    @property
    def feedback(self) -> SnapFeedback:
        return SnapFeedback(f"{self.name} working")


def run_with(cell, object_result, area_result, said):
    """A session on ``cell`` whose gesture servers answer with the given results, the speech
    servers with nothing; the operator says ``said`` (``(t, text)``)."""

    def servers(front):
        out = dict(in_process_servers(front))
        for name in out:
            result = object_result if name == "gesture_object" else area_result if name == "gesture_area" else None
            out[name] = AnsweringServer(name, result)
        return out

    operator = SimulatedOperator(cell, "right", PointingError.exact(), [Say(t, text) for t, text in said],
                                 np.random.default_rng(0), answers=False)  # fmt: skip
    s = simulated_session(cell, operator, servers=servers)
    s.run_until(max(t for t, _ in said) + 14.0)
    return s


def result_of(target: TargetType, beliefs: list[Belief], unsure: bool) -> SnapResult:
    top = beliefs[0] if beliefs else Belief("bb1", 1.0, (0.2, 0.25), "big_bolt")
    x, y = top.xy
    return SnapResult(top.id, target, top.class_id if target is TargetType.OBJECT else None, (x, y, 0.0), False, top.p,
                      "gesture", posterior=tuple(beliefs), unsure=unsure)  # fmt: skip


OBJECTS = [("bb1", "big_bolt", (0.20, 0.25)), ("bb2", "big_bolt", (0.25, 0.25)), ("sb1", "small_bolt", (0.40, 0.25)),
           ("sd1", "screwdriver", (0.60, 0.35)), ("ghost", "big_bolt", (0.5, 0.5))]  # fmt: skip
AREAS = [("left_area", (0.10, 0.50)), ("right_area", (0.10, 0.10)), ("nowhere", (0.7, 0.7))]
ANSWERS = ["yes", "no", "the left one", "the right one", "near", "far", "the big bolt", "the screwdriver",
           "the left area", "banana", "pick", "place"]  # fmt: skip


def beliefs_from(pool, draw_p):
    return st.lists(st.sampled_from(pool), unique=True, max_size=4).flatmap(
        lambda chosen: st.lists(draw_p, min_size=len(chosen), max_size=len(chosen)).map(
            lambda ps: sorted(
                (Belief(c[0], p, c[-1], c[1] if len(c) == 3 else None) for c, p in zip(chosen, ps, strict=True)),
                key=lambda b: -b.p,
            )
        )
    )


PROBABILITY = st.one_of(st.floats(0.0, 1.0), st.sampled_from([0.0, 0.00999, 0.01, 0.05, 0.5, 0.99, 1.0]))


@pytest.mark.slow
@settings(max_examples=60)
@given(
    objects=beliefs_from(OBJECTS, PROBABILITY),
    areas=beliefs_from(AREAS, PROBABILITY),
    object_unsure=st.booleans(),
    area_unsure=st.booleans(),
    command=st.sampled_from(["pick", "place", "give"]),
    answers=st.lists(st.sampled_from(ANSWERS), max_size=3),
)
def test_no_posterior_and_no_answer_makes_a_tick_raise_or_moves_on_doubt(
    cell, objects, areas, object_unsure, area_unsure, command, answers
):
    obj = result_of(TargetType.OBJECT, objects, object_unsure)
    area = result_of(TargetType.AREA, areas, area_unsure)
    said = [(0.0, command)] + [(2.0 + 1.5 * i, a) for i, a in enumerate(answers)]
    s = run_with(cell, obj, area, said)  # raises if a tick does
    chosen = {e.fields["chosen"] for e in s.events.of("answer")}
    for h in s.sim.robot.history:
        if h["skill"] in ("pick", "give") and h.get("target") is not None:
            assert not obj.unsure or h["target"] in chosen, (h, obj)
            assert h["target"] == obj.target_id or h["target"] in chosen
        if h["skill"] == "place" and h.get("area") is not None:
            assert not area.unsure or h["area"] in chosen, (h, area)
    questions = [e.fields for e in s.events.of("question")]
    for q in questions:  # only what could be meant is offered
        posterior = q["posterior"]
        offered = set(q["options"].values())
        best = max(posterior, key=posterior.get)
        assert all(i == best or posterior[i] >= COULD_BE_MEANT - 5e-4 for i in offered), q  # (rounded to 3)


def test_a_no_to_the_question_is_said_once_and_nothing_is_asked_again(cell):
    obj = result_of(TargetType.OBJECT, [Belief("bb1", 0.9, (0.20, 0.25), "big_bolt")], True)
    s = run_with(cell, obj, None, [(0.0, "pick"), (2.0, "no")])
    said = [e.fields["text"] for e in s.events.of("said")]
    assert said.count("The big bolt?") == 1
    assert said.count(cell.phrase("declined")) == 1
    assert s.sim.robot.history == []
    assert not any(cell.phrase("unsure_target", object="big bolt") in t for t in said)


def test_a_yes_to_the_one_candidate_picks_it(cell):
    obj = result_of(TargetType.OBJECT, [Belief("bb1", 0.9, (0.20, 0.25), "big_bolt")], True)
    s = run_with(cell, obj, None, [(0.0, "pick"), (2.0, "yes")])
    assert [(h["skill"], h["target"]) for h in s.sim.robot.history] == [("pick", "bb1")]
