"""Where the arm is, seen from outside: the simulated Panda tells its links (ShowsArm), the
tick records carry them for the viewer's map, recordings draw them as a SceneUpdate entity,
and the demo's board picture draws where the hand went."""

import numpy as np
import pytest

from app.runtime.annotation import HAND, draw_outcome
from app.runtime.foxglove import scene_update
from app.sim.cell import Point, Say, SimulatedOperator
from app.sim.operator import PointingError
from app.sim.session import simulated_session

pytestmark = pytest.mark.slow


def _pick_bb1(cell):
    script = [Say(0.0, "pick"), Point(0.5, "bb1", 2.0)]
    operator = SimulatedOperator(cell, "right", PointingError.exact(), script, np.random.default_rng(0))
    session = simulated_session(cell, operator)
    records = []
    session.observer.sinks.append(records.append)
    return session, records


def test_each_tick_record_carries_the_arm_as_physics_has_it_and_the_gripper_closes_on_the_pick(cell):
    session, records = _pick_bb1(cell)
    session.run_until(8.0)
    arms = [r.scene["arm"] for r in records]
    assert all(a is not None and len(a["links"]) == 10 for a in arms)  # base, 7 links, hand, fingertips
    hand = session.sim.robot.physics.hand()
    assert np.allclose(arms[-1]["links"][-1], hand, atol=1e-3), (arms[-1]["links"][-1], hand)
    base = session.sim.robot.physics.base_position
    assert all(np.allclose(a["links"][0], base) for a in arms), "the base stays where the cell mounts it"
    holding = [a["holding"] for a in arms]
    assert holding[0] is None and holding[-1] == "bb1", holding
    travelled = max(np.hypot(a["links"][-1][0] - arms[0]["links"][-1][0], a["links"][-1][1] - arms[0]["links"][-1][1])
                    for a in arms)  # fmt: skip
    bb1 = cell.objects[0].at
    assert (
        travelled > 0.1 and min(np.hypot(a["links"][-1][0] - bb1[0], a["links"][-1][1] - bb1[1]) for a in arms) < 0.01
    )
    opening = [a["opening"] for a in arms]
    assert max(opening) > 0.07 and opening[-1] < 0.03, "opened over the bolt, closed on it"


def test_the_recordings_scene_has_the_arm_as_one_entity_of_its_links(cell):
    session, records = _pick_bb1(cell)
    session.run_until(1.0)
    update = scene_update(records[-1].t, records[-1].scene)
    (arm,) = [e for e in update["entities"] if e["id"] == "robot/arm"]
    links = records[-1].scene["arm"]["links"]
    assert len(arm["spheres"]) == len(links) and len(arm["lines"][0]["points"]) == len(links)
    assert arm["lines"][0]["points"][-1] == dict(zip("xyz", links[-1], strict=True))
    assert "gripper open" in arm["texts"][0]["text"]
    no_arm = scene_update(0.0, {**records[-1].scene, "arm": None})
    assert "robot/arm" not in {e["id"] for e in no_arm["entities"]}


def test_the_board_picture_draws_the_hands_path_under_the_other_marks():
    image = np.zeros((200, 300, 3), np.uint8)

    def to_px(xy):
        return round(xy[0] * 1000), round(xy[1] * 1000)

    drawn = draw_outcome(image.copy(), to_px, {}, [], [], ((0.01, 0.01), (0.02, 0.01)), [(0.05, 0.15), (0.25, 0.15)])
    plain = draw_outcome(image.copy(), to_px, {}, [], [], ((0.01, 0.01), (0.02, 0.01)))
    row = drawn[150, 60:240]
    assert (np.abs(row.astype(int) - HAND).sum(axis=1) < 60).mean() > 0.9, "the path from (50, 150) to (250, 150)"
    assert not (np.abs(plain[150, 60:240].astype(int) - HAND).sum(axis=1) < 60).any()
    assert drawn.shape[0] > plain.shape[0] or not np.array_equal(drawn[200:], plain[200:]), "its legend line"
