"""The one composition root (app/runtime/assembly.py): every way the cell runs is assembled
there, with the ports its caller chooses."""

import ast

import numpy as np
import py_trees
import pytest
from py_trees.common import Status

from app.runtime.assembly import assemble, assemble_front
from app.sim.cell import Point, Say, SimulatedCell, SimulatedOperator
from app.sim.operator import PointingError
from app.sim.robot import SimulatedRobot
from app.sim.world import World
from skills.clock import ManualClock
from skills.events import EventLog
from skills.speaker import ConsoleVoice

from .conftest import ROOT

# what only the composition root puts together
ASSEMBLED = {"SnapInputs", "Hearing", "InputGate", "CellPorts", "HeardUtterances", "PerceptionPipeline"}
BUILDERS = {"create_servers", "build_decision_layer", "PerceptionPipeline.for_cell"}


def test_nothing_in_app_but_the_composition_root_puts_a_cell_together():
    root = ROOT / "app" / "runtime" / "assembly.py"
    for path in (ROOT / "app").rglob("*.py"):
        if path == root:
            continue
        for node in ast.walk(ast.parse(path.read_text(), str(path))):
            if not isinstance(node, ast.Call):
                continue
            f = node.func
            name = f.id if isinstance(f, ast.Name) else f.attr if isinstance(f, ast.Attribute) else None
            if isinstance(f, ast.Attribute) and isinstance(f.value, ast.Name):
                name = f"{f.value.id}.{f.attr}" if f"{f.value.id}.{f.attr}" in BUILDERS else name
            assert name not in ASSEMBLED | BUILDERS, (
                f"{path.relative_to(ROOT)}:{node.lineno} calls {name}: a cell is assembled in "
                "app/runtime/assembly.py (assemble_front, assemble)"
            )


def _operator(cell, script):
    return SimulatedOperator(cell, "right", PointingError.exact(), script, np.random.default_rng(0))


def test_the_simulated_operators_words_go_where_the_caller_says(cell):
    clock, said = ManualClock(), []
    sim = SimulatedCell(cell, clock, EventLog(clock), _operator(cell, [Say(0.0, "pick"), Say(0.5, "stop")]),
                        says=said.append)  # fmt: skip
    sim.step()
    assert said == ["pick"]
    assert len(sim.utterances) == 0  # nothing reached the cell's own hearing
    clock.advance(0.5)
    sim.step()
    assert said == ["pick", "stop"]
    assert len(sim.utterances) == 0


def test_the_simulated_cell_detects_on_the_detectors_frames_only(cell):
    """The modelled detector runs as the cell's does, on every ``perception.detect_every``-th
    camera frame (the first included); the frames between keep the last list."""
    clock = ManualClock()
    sim = SimulatedCell(cell, clock, EventLog(clock), _operator(cell, []))
    runs = []
    detect = sim.detector.detect
    sim.detector.detect = lambda now: runs.append(now) or detect(now)  # type: ignore[method-assign]
    n = cell.perception.detect_every
    assert n > 1
    for _ in range(2 * n + 1):
        sim.step()
        clock.advance(1 / 30)
    assert runs == pytest.approx([0.0, n / 30, 2 * n / 30])
    assert {d.instance_id for d in sim.inputs.detections(clock())} == {o.id for o in cell.objects}


def test_the_simulated_cell_shows_a_bystander_as_the_pose_estimator_runs_them(cell):
    """The operator's keypoints on every frame, a bystander's on every
    ``perception.pose.bystander_every``-th, as the schedule of a live pose estimator."""
    clock = ManualClock()
    bystander = SimulatedOperator(cell, "right", PointingError.exact(), [Point(0.0, (0.6, 0.2), 30.0)],
                                  np.random.default_rng(1), position=(0.9, 1.1))  # fmt: skip
    operator = SimulatedOperator(cell, "right", PointingError.exact(), [Point(0.0, "bb1", 30.0)],
                                 np.random.default_rng(0))  # fmt: skip
    sim = SimulatedCell(cell, clock, EventLog(clock), operator, bystanders=[bystander])
    shown = []
    poses = sim.perception.poses
    sim.perception.poses = lambda now, ps, depth: shown.append([p.person_id for p in ps]) or poses(now, ps, depth)  # type: ignore[method-assign]
    every = cell.perception.pose.bystander_every
    assert every > 1
    for _ in range(4 * every):
        sim.step()
        clock.advance(1 / 30)
    assert all(0 in ids for ids in shown)
    assert sum(1 in ids for ids in shown) == len(shown) // every
    assert sim.perception.policy.operator == 0


def test_by_default_the_simulated_operator_is_heard_by_the_cell(cell):
    clock = ManualClock()
    sim = SimulatedCell(cell, clock, EventLog(clock), _operator(cell, [Say(0.0, "pick")]))
    sim.step()
    assert len(sim.utterances) == 1
    assert [e.fields["text"] for e in sim.events.of("heard")] == ["pick"]


def test_a_gated_front_lets_its_inputs_in_only_when_the_tick_loop_admits_them(cell):
    clock = ManualClock()
    front = assemble_front(cell, clock, EventLog(clock), gated=True)
    assert front.gate is not None and front.writer is front.gate
    front.hear("pick")
    front.writer.set_operator(3)
    assert len(front.inputs.utterances) == 0 and front.inputs.operator is None
    assert front.gate.admit() == 2
    assert len(front.inputs.utterances) == 1 and front.inputs.operator == 3


def _robot(cell, clock):
    return SimulatedRobot(World(cell.objects, cell.areas), clock, cell)


def test_the_caller_chooses_the_snap_servers_and_then_nothing_is_learned_in_process(cell):
    clock = ManualClock()
    front = assemble_front(cell, clock, EventLog(clock))
    servers = {name: object() for names in cell.snap.servers.values() for name in names}
    robot = _robot(cell, clock)
    assembled = assemble(front, robot=robot, voice=ConsoleVoice(clock), servers=servers)  # type: ignore[arg-type]
    assert assembled.servers is servers and assembled.ports.snap_servers is servers
    assert assembled.learning is None
    assert assembled.robot is robot and assembled.hardware is robot  # not recorded
    assert isinstance(assembled.tree, py_trees.trees.BehaviourTree)
    assembled.tree.tick()
    assert assembled.tree.root.status is Status.SUCCESS  # one pass: inputs gathered, idle
    assert not robot.state.busy  # nothing was asked of it


def test_a_recorded_cell_calls_its_robot_through_the_recorder(cell, tmp_path):
    from app.runtime.recording import SessionRecorder

    clock = ManualClock()
    front = assemble_front(cell, clock, EventLog(clock))
    robot = _robot(cell, clock)
    recorder = SessionRecorder(tmp_path / "s.mcap", {"kind": "test", "name": "t", "cell": cell.source}, {})
    assembled = assemble(front, robot=robot, voice=ConsoleVoice(clock), recorder=recorder)
    assert assembled.hardware is robot and assembled.robot is not robot
    assert recorder.clock is clock
    assembled.tree.tick()
    recorder.close()
    assert recorder.counts.get("/tree/tick") == 1
