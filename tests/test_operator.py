"""Who the operator is: the policy over tracked people, and inputs that pass only the
operator's gestures."""

import pytest

from modalities.operator import OperatorPolicy, OperatorPolicyParams
from modalities.refinery import GesturePoint, PersonFrame
from skills.snap.inputs import SnapInputs


def person(pid, xy, pointing=False):
    p = (0.3, 0.3, 0.0)
    points = {"right": GesturePoint(pid, "right", 0.0, p, p, None, (p,))} if pointing else {}
    return PersonFrame(pid, {}, points, xy)


def test_nearest_in_the_zone_is_the_operator():
    policy = OperatorPolicy(OperatorPolicyParams((0.4, 0.85), zone_radius_m=0.5))
    assert policy.choose(0.0, [person(7, (0.75, 0.95)), person(3, (0.42, 0.86))]) == 3
    assert policy.choose(0.1, [person(7, (0.75, 0.95), pointing=True), person(3, (0.42, 0.86))]) == 3


def test_nobody_in_the_zone_is_nobody_after_the_hold():
    policy = OperatorPolicy(OperatorPolicyParams((0.4, 0.85), zone_radius_m=0.3, hold_s=1.0))
    assert policy.choose(0.0, [person(1, (0.40, 0.90))]) == 1
    assert policy.choose(0.5, [person(2, (1.20, 0.90))]) == 1  # the operator missed for a moment: kept
    assert policy.choose(1.5, [person(2, (1.20, 0.90))]) is None  # gone: a bystander never takes over
    assert policy.choose(1.6, []) is None


def test_last_pointing_follows_who_pointed_last_inside_the_zone():
    policy = OperatorPolicy(OperatorPolicyParams((0.4, 0.85), zone_radius_m=0.6, policy="last_pointing"))
    a, b = (0.35, 0.85), (0.60, 0.90)
    assert policy.choose(0.0, [person(1, a), person(2, b)]) == 1  # nobody pointed: the nearest
    assert policy.choose(0.1, [person(1, a), person(2, b, pointing=True)]) == 2
    assert policy.choose(0.2, [person(1, a), person(2, b)]) == 2
    assert policy.choose(0.3, [person(1, a, pointing=True), person(2, b)]) == 1
    assert policy.choose(0.4, [person(1, a), person(9, (1.5, 0.9), pointing=True)]) == 1  # outside the zone


def test_last_pointing_forgets_old_pointing_and_keeps_its_memory_small():
    from modalities.operator import FORGET_POINTING_S

    policy = OperatorPolicy(OperatorPolicyParams((0.4, 0.85), zone_radius_m=0.6, policy="last_pointing"))
    a, b = (0.35, 0.85), (0.60, 0.90)
    assert policy.choose(0.0, [person(1, a), person(2, b, pointing=True)]) == 2
    assert policy.choose(FORGET_POINTING_S + 1, [person(1, a), person(2, b)]) == 1  # long ago: the nearest again
    for t in range(1000):  # a thousand short-lived tracks point, far from the operator's place
        policy.choose(100.0 + t, [person(100 + t, (1.5, 0.9), pointing=True)])
    assert len(policy._pointed_at) <= FORGET_POINTING_S + 1


def test_bad_parameters_are_refused_with_the_value():
    with pytest.raises(ValueError, match="'closest'"):
        OperatorPolicyParams((0.4, 0.85), policy="closest")
    with pytest.raises(ValueError, match="-1"):
        OperatorPolicyParams((0.4, 0.85), zone_radius_m=-1)


def test_inputs_give_strategies_only_the_operators_points():
    inputs = SnapInputs()
    for pid in (0, 1):
        for t in (1.0, 2.0):
            p = (0.1 * pid, 0.2, 0.0)
            inputs.add_gesture(GesturePoint(pid, "right", t, p, p, None, (p,)))
    assert inputs.gestures_since(0.0, ["right"]) == []  # nobody is the operator yet
    inputs.set_operator(1)
    assert {g.person_id for g in inputs.gestures_since(0.0, ["right"])} == {1}
    assert [(g.person_id, g.stamp) for g in inputs.latest_gestures()] == [(1, 2.0)]
    assert {g.person_id for g in inputs.latest_gestures(everyone=True)} == {0, 1}


def test_the_pipeline_refuses_what_it_cannot_run(cell, true_workplane):
    import numpy as np

    from app.runtime.perception import PerceptionPipeline

    with pytest.raises(ValueError, match="detect_every must be at least 1, got 0"):
        PerceptionPipeline.for_cell(cell, true_workplane, SnapInputs(), detect_every=0)
    poses_only = PerceptionPipeline.for_cell(cell, true_workplane, SnapInputs())  # fed poses, not images
    with pytest.raises(ValueError, match="no pose estimator"):
        poses_only.frame(0.0, np.zeros((720, 1280, 3), np.uint8), None)
