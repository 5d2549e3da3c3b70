"""The rendered camera of the simulated cell (app/sim/rendering.py): pybullet's CPU renderer
draws the board, the tagged objects and the Panda; the cell's own ArUco detector, the
localiser and the workplane calibration run on its pixels."""

import dataclasses
import subprocess
import sys

import cv2
import numpy as np
import pytest

from app.cell import CellConfig, WorldObject
from app.sim.camera import SimulatedCamera
from app.sim.cell import Say, SimulatedOperator
from app.sim.operator import PointingError
from app.sim.physics import PhysicsCell
from app.sim.rendering import CellRenderer, object_tags
from app.sim.session import simulated_session
from modalities.detectors.localisation import ObjectLocaliser
from modalities.perception import build_detector
from modalities.workplane import Workplane

from .conftest import CELL_PATH, ROOT

pytestmark = pytest.mark.slow
# Where the default cell's Panda, standing between the camera and the board, leaves the board in
# view at rest (measured on a 5 cm grid: x <= 0.15 m or x >= 0.65 m); the default objects all lie behind it.
IN_VIEW = {"bb1": (0.10, 0.30), "bb2": (0.72, 0.25)}
BEHIND_THE_ARM = {"bb3": (0.40, 0.30), "sb1": (0.30, 0.18)}


def _renderer(cell, seed=0):
    physics = PhysicsCell(cell, cell.objects, visuals=True)
    return physics, CellRenderer(physics, cell, np.random.default_rng(seed))


def _with_objects(cell, placed):
    objects = tuple(WorldObject(oid, "big_bolt" if oid.startswith("bb") else "small_bolt", xy)
                    for oid, xy in placed.items())  # fmt: skip
    return dataclasses.replace(cell, objects=objects)


def test_the_boards_markers_are_rendered_where_the_exact_warp_of_the_board_puts_them(cell):
    physics, renderer = _renderer(cell)
    colour, _ = renderer.render()
    mount = cell.camera
    exact = SimulatedCamera(mount.intrinsics, mount.camera_from_workplane).render_board(cell.board, px_per_m=1000)
    rendered = cv2.cvtColor(colour, cv2.COLOR_RGB2GRAY).astype(np.float32)
    for u, v in mount.intrinsics.project(mount.camera_from_workplane.apply(cell.board.corners_workplane)):
        window = np.s_[int(v) - 40 : int(v) + 40, int(u) - 40 : int(u) + 40]
        (du, dv), _ = cv2.phaseCorrelate(exact[..., 0].astype(np.float32)[window], rendered[window])
        assert np.hypot(du, dv) < 0.25, (u, v, du, dv)
    renderer.close()
    physics.close()


def test_the_objects_are_found_in_rendered_pixels_where_they_lie_and_the_arm_hides_what_is_behind_it(cell):
    placed = _with_objects(cell, {**IN_VIEW, **BEHIND_THE_ARM})
    physics, renderer = _renderer(placed)
    colour, depth = renderer.render()
    found = build_detector(placed.perception.objects).detect(colour)
    localiser = ObjectLocaliser(placed.camera.intrinsics, placed.camera.workplane_from_camera)
    seen = localiser.locate(found, depth, 0.0)
    tags = object_tags(placed)
    by_tag = {d.instance_id: d for d in seen}
    assert {f"big_bolt_{tags['bb1']}", f"big_bolt_{tags['bb2']}"} == set(by_tag), "only what the arm leaves in view"
    for oid in IN_VIEW:
        p = by_tag[f"big_bolt_{tags[oid]}"].p_workplane
        assert np.hypot(p[0] - IN_VIEW[oid][0], p[1] - IN_VIEW[oid][1]) < 0.005, (oid, p)
    physics.p.resetBasePositionAndOrientation(physics.arm, [3.0, 3.0, 0.0], [0, 0, 0, 1])  # the Panda gone
    colour, depth = renderer.render()
    seen = {d.instance_id for d in localiser.locate(build_detector(placed.perception.objects).detect(colour), depth, 0)}
    assert seen == {f"{o.class_id}_{tags[o.id]}" for o in placed.objects}, "what it hid is seen"
    renderer.close()
    physics.close()


def test_a_recorded_rendered_folder_calibrates_within_3_mm_of_a_board_the_renderer_was_not_tuned_on(tmp_path):
    moved = CELL_PATH.read_text().replace("position: [0.40, -0.90, 1.00]", "position: [0.55, -0.85, 1.10]")
    moved = moved.replace("look_at: [0.40, 0.68, 0.10]", "look_at: [0.35, 0.55, 0.0]")
    cell_file = tmp_path / "cell.yaml"
    cell_file.write_text(moved)
    folder = tmp_path / "rendered"
    run = [sys.executable, "-m", "app"]
    recorded = subprocess.run([*run, "record", "--camera", "sim", "--cell", str(cell_file), "--out", str(folder),
                               "--frames", "3"], cwd=ROOT, capture_output=True, text=True, timeout=300)  # fmt: skip
    assert recorded.returncode == 0, recorded.stderr
    images = sorted((folder / "color").glob("*.png"))
    depths = sorted((folder / "depth").glob("*.png"))
    assert len(images) == len(depths) == 3
    out = tmp_path / "workplane.yaml"
    calibrated = subprocess.run(
        [*run, "calibrate", "aruco", "--cell", str(cell_file), "--intrinsics", str(folder / "camera.yaml"),
         *[a for p in images for a in ("--image", str(p))], *[a for p in depths for a in ("--depth", str(p))],
         "--out", str(out)], cwd=ROOT, capture_output=True, text=True, timeout=300)  # fmt: skip
    assert calibrated.returncode == 0, calibrated.stderr
    cell = CellConfig.load(cell_file)
    truth = cell.camera.camera_from_workplane.apply(cell.board.corners_workplane)
    errors_mm = np.linalg.norm(Workplane.load(out).corners_camera - truth, axis=1) * 1000
    assert errors_mm.max() < 3.0, errors_mm
    from modalities.cameras.folder import FolderCamera

    played = FolderCamera(folder)
    frames = [played.read() for _ in range(4)]
    assert [f is None for f in frames] == [False, False, False, True]  # the folder plays back, three frames


def test_a_rendered_session_picks_the_bolt_its_detector_found_in_the_pixels_and_never_one_the_arm_hides(cell):
    placed = _with_objects(cell, {"bb1": IN_VIEW["bb1"], "bb3": BEHIND_THE_ARM["bb3"]})
    operator = SimulatedOperator(placed, "right", PointingError.exact(), [Say(0.0, "pick the big bolt")],
                                 np.random.default_rng(0))  # fmt: skip
    session = simulated_session(placed, operator, rendered=True)
    tags = object_tags(placed)
    seen: list[set[str]] = []  # what the inputs hold, tick by tick
    said: list[str] = []
    while "Picked the big bolt." not in said and session.clock() < 15.0:
        session.run_until(session.clock() + 0.1)  # a tick
        seen.append({d.instance_id for d in session.sim.inputs.detections(session.clock())})
        said = [e.fields["text"] for e in session.events.of("said")]
    assert seen[0] == {f"big_bolt_{tags['bb1']}"}, "at first the arm, at rest, hides the other bolt"
    assert "Picking the big bolt." in said and "Picked the big bolt." in said, said
    (pick,) = session.sim.robot.history
    assert (pick["skill"], pick["target"], pick["ok"]) == ("pick", "bb1", True)
    assert any(f"big_bolt_{tags['bb3']}" in s for s in seen), "the arm, reaching for the first, uncovered the other"


def test_bench_render_reports_both_sizes_the_calibration_error_and_what_the_arm_hides(cell):
    from app.bench import render_bench

    result = render_bench.measure(cell, frames=1)
    assert [r["size"] for r in result["rates"]] == [[640, 480], [1280, 720]]
    assert all(r["fps"] > 0 for r in result["rates"])
    assert max(result["calibration_error_mm"].values()) < 3.0
    found = result["objects_found"]
    assert found["ready"] < found["parked"] < result["tagged"] == len(cell.objects), found


@pytest.mark.parametrize(
    ("argv", "message"),
    [(["run", "--camera", "folder:config/samples/session", "--render"], "--render: renders the simulated cell"),
     (["record", "--camera", "sim", "--cell", "nowhere.yaml", "--out", "{tmp}/x"], "nowhere.yaml")],
)  # fmt: skip
def test_rendering_asked_where_it_cannot_be_is_one_line_and_exit_2(tmp_path, argv, message):
    argv = [a.replace("{tmp}", str(tmp_path)) for a in argv]
    done = subprocess.run([sys.executable, "-m", "app", *argv], cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert done.returncode == 2 and message in done.stderr and len(done.stderr.strip().splitlines()) == 1, done.stderr
    assert not (tmp_path / "x").exists()


def test_run_render_on_a_cell_whose_detector_reads_no_aruco_tags_is_one_line_and_exit_2(tmp_path):
    text = CELL_PATH.read_text()
    start, end = text.index("  objects:                      # or {detector: yolo"), text.index("  detect_every: 5")
    cell_file = tmp_path / "cell.yaml"
    cell_file.write_text(text[:start] + "  objects: {detector: none}\n" + text[end:])
    done = subprocess.run([sys.executable, "-m", "app", "run", "--camera", "sim", "--render", "--cell", str(cell_file),
                           "--record", "none", "--seconds", "1"], cwd=ROOT, capture_output=True, text=True,
                          timeout=120, stdin=subprocess.DEVNULL)  # fmt: skip
    assert done.returncode == 2, done.stderr
    assert "--render" in done.stderr and "ArUco" in done.stderr and len(done.stderr.strip().splitlines()) == 1


def test_a_world_loaded_without_the_pandas_visual_meshes_is_not_rendered(cell):
    physics = PhysicsCell(cell, cell.objects)  # the default: nobody renders it
    with pytest.raises(ValueError, match="visual meshes"):
        CellRenderer(physics, cell, np.random.default_rng(0))
    physics.close()


def test_the_pipeline_detects_on_every_nth_colour_frame_and_locates_only_with_a_detector(cell, camera, true_workplane):
    """The schedule is the cell's whatever makes its detections (a detector here, the
    simulated cell's modelled one elsewhere); only a pipeline with a detector runs one."""
    from app.runtime.assembly import assemble_front
    from skills.clock import ManualClock
    from skills.events import EventLog

    clock = ManualClock()
    localiser = ObjectLocaliser(cell.camera.intrinsics, cell.camera.workplane_from_camera)
    detecting = assemble_front(cell, clock, EventLog(clock), workplane=true_workplane, localiser=localiser,
                               detector=build_detector(cell.perception.objects), detect_every=3).perception  # fmt: skip
    assert [detecting.detects_this_frame() for _ in range(7)] == [True, False, False, True, False, False, True]
    blind = assemble_front(cell, clock, EventLog(clock), workplane=true_workplane, detect_every=2).perception
    assert [blind.detects_this_frame() for _ in range(3)] == [True, False, True]
    colour = np.zeros((720, 1280, 3), np.uint8)
    assert [blind.detect(0.0, colour, camera.table_image()) for _ in range(2)] == [None, None]
    with pytest.raises(ValueError, match="no object detector"):
        blind.locate(0.0, colour, camera.table_image())
