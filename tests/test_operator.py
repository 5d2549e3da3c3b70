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


def test_a_bystander_in_the_zone_who_points_never_becomes_the_operator():
    """The operator stands at their place; a bystander 0.41 m away, inside the 0.5 m zone,
    points after them, for as long as they like: the operator stays the operator."""
    policy = OperatorPolicy(OperatorPolicyParams((0.4, 0.85), zone_radius_m=0.5))
    operator, bystander = (0.40, 0.86), (0.80, 0.95)
    assert policy.choose(0.0, [person(1, operator, pointing=True), person(2, bystander)]) == 1
    for t in range(1, 100):
        assert policy.choose(0.1 * t, [person(1, operator), person(2, bystander, pointing=True)]) == 1


def test_the_removed_last_pointing_policy_is_refused_saying_why(tmp_path):
    from app.cell import CellConfig
    from modalities.schema import ConfigError

    from .conftest import CELL_PATH

    path = tmp_path / "cell.yaml"
    path.write_text(CELL_PATH.read_text().replace("  policy: nearest ", "  policy: last_pointing "))
    with pytest.raises(ConfigError, match="last_pointing is gone: a bystander") as err:
        CellConfig.load(path)
    assert err.value.key == "operator.policy"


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

    from skills.perception import PerceptionPipeline

    with pytest.raises(ValueError, match="detect_every must be at least 1, got 0"):
        PerceptionPipeline.for_cell(cell, true_workplane, SnapInputs(), detect_every=0)
    poses_only = PerceptionPipeline.for_cell(cell, true_workplane, SnapInputs())  # fed poses, not images
    with pytest.raises(ValueError, match="no pose estimator"):
        poses_only.frame(0.0, np.zeros((720, 1280, 3), np.uint8), None)
