"""`python -m app bench pose`: frames per second of pose estimation plus the refinery.

The frames are a real photograph (scikit-image's ``astronaut``, a person facing the camera)
scaled onto 640 x 480 and 1280 x 720 canvases. BlazePose runs as it does live: the detector
on the first frame, then the landmark model on the tracked region; the refinery then turns
the keypoints (scaled into the default cell's 1280 x 720 depth image) into gesture points.
The detector's and the landmark model's costs are also timed apart.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.typing import NDArray

from app.cell import CellConfig
from app.sim.camera import SimulatedCamera
from app.sim.samples import people_photo, person_photo
from modalities.keypoints import Pose2D
from modalities.perception import BlazePoseConfig
from modalities.pose.blazepose import BlazePose
from modalities.refinery import GesturingRefinery
from modalities.workplane import Workplane

SIZES = ((640, 480), (1280, 720))
GOAL_FPS = 30.0


def _best_ms(step: Callable[[], Any], frames: int, repeats: int = 3) -> float:
    best = np.inf
    for _ in range(repeats):
        start = time.perf_counter()
        for _ in range(frames):
            step()
        best = min(best, (time.perf_counter() - start) / frames * 1000)
    return float(best)


def _cpu_ms(step: Callable[[], Any], frames: int) -> float:
    """CPU time per call (the process's: both of the interpreter's threads), in ms."""
    start = time.process_time()
    for _ in range(frames):
        step()
    return (time.process_time() - start) / frames * 1000


def policy_with_schedule(every: int, progress: Callable[[str], None] | None = None) -> dict[str, Any]:
    """The operator policy's mistakes when a bystander's keypoints come only every ``every``
    frames: each scenario with bystanders (tests/scenarios) run with everyone on every frame
    and with the schedule, on the same seed; a mistake is a frame on which the policy chose
    another operator than with everyone seen (frames compared by time)."""
    import dataclasses
    from pathlib import Path

    from app.sim.scenario import load_scenario, run

    def chosen(path: Path, n: int) -> tuple[dict[float, int | None], bool]:
        scenario = load_scenario(path)
        pose = dataclasses.replace(scenario.cell.perception.pose, bystander_every=n)  # type: ignore[arg-type]
        cell = dataclasses.replace(scenario.cell, perception=dataclasses.replace(scenario.cell.perception, pose=pose))
        operators: dict[float, int | None] = {}

        def prepare(session: Any) -> None:
            pipeline = session.sim.perception
            poses = pipeline.poses

            def recorded(stamp: float, *args: Any) -> Any:
                frame = poses(stamp, *args)
                operators[round(stamp, 4)] = frame.operator
                return frame

            pipeline.poses = recorded

        result = run(dataclasses.replace(scenario, cell=cell), prepare=prepare)
        return operators, bool(result["passed"])

    root = Path(__file__).resolve().parents[2] / "tests" / "scenarios"
    rows = []
    for path in sorted(root.glob("*.yaml")):
        if not load_scenario(path).bystanders:
            continue
        if progress:
            progress(f"operator policy: {path.stem}")
        (everyone, passed_all), (scheduled, passed) = chosen(path, 1), chosen(path, every)
        common = everyone.keys() & scheduled.keys()
        mistakes = sum(everyone[t] != scheduled[t] for t in common)
        rows.append({"scenario": path.stem, "frames": len(common), "mistakes": mistakes,
                     "passed_every_frame": passed_all, "passed": passed})  # fmt: skip
    return {"bystander_every": every, "scenarios": rows, "frames": sum(r["frames"] for r in rows),
            "mistakes": sum(r["mistakes"] for r in rows)}  # fmt: skip


def _time(estimator: BlazePose, image: NDArray[np.uint8], after: Callable[[list[Pose2D]], None],
          frames: int) -> dict[str, Any]:  # fmt: skip
    """The live loop (estimate, then ``after``), and the two models apart."""

    def step() -> None:
        after(estimator.estimate(image))

    def detect() -> None:
        estimator.detect(image)

    estimator.reset()
    found = len(estimator.estimate(image))
    total_ms = _best_ms(step, frames)
    detector_ms = _best_ms(detect, max(10, frames // 3))
    roi = estimator.detect(image)
    landmark_ms = float("nan")
    if roi is not None:
        tracked = roi

        def landmarks() -> None:
            estimator.landmark_pass(image, tracked)

        landmark_ms = _best_ms(landmarks, max(10, frames // 3))
    return {"people": found, "ms_per_frame": round(total_ms, 2), "fps": round(1000 / total_ms, 1),
            "detector_ms": round(detector_ms, 2), "landmark_ms": round(landmark_ms, 2)}  # fmt: skip


def run(cell: CellConfig, frames: int = 60, progress: Callable[[str], None] | None = None) -> dict[str, Any]:
    m = cell.camera
    depth = SimulatedCamera(m.intrinsics, m.camera_from_workplane, m.depth_scale_m).table_image()
    workplane = Workplane.from_corners(m.camera_from_workplane.apply(cell.board.corners_workplane))
    refinery = GesturingRefinery(workplane, m.intrinsics, cell.gesture, cell.robot.base_from_workplane)
    out: dict[str, Any] = {"goal_fps": GOAL_FPS, "frames": frames, "runs": []}
    clock = [0.0]
    for threads, sizes in ((2, SIZES), (1, SIZES[:1])):
        estimator = BlazePose(threads=threads)
        for w, h in sizes:
            if progress:
                progress(f"{w}x{h}, {threads} thread{'s' if threads > 1 else ''}")
            to_depth = np.array([m.intrinsics.width / w, m.intrinsics.height / h, 1.0])

            def refine(poses: list[Pose2D], to_depth: NDArray[np.float64] = to_depth) -> None:
                clock[0] += 1 / 30
                refinery.process(clock[0], [Pose2D(p.layout, p.keypoints * to_depth) for p in poses], depth)

            timed = _time(estimator, person_photo(w, h), refine, frames)
            out["runs"].append({"size": [w, h], "threads": threads, **timed})
    out["people_runs"] = []
    for every in sorted({1, BlazePoseConfig().bystander_every}):
        estimator = BlazePose(threads=2, max_people=3, bystander_every=every)
        for people in (1, 2, 3):
            if progress:
                progress(f"{people} {'person' if people == 1 else 'people'} in 1280x720, 2 threads, "
                         f"bystanders every {every} frame(s)")  # fmt: skip
            image = people_photo(people)
            estimator.reset()
            seen: set[int] = set()
            for _ in range(12):  # the detector has looked twice
                seen |= {p.person_id for p in estimator.estimate(image) if p.person_id is not None}
            estimator.focus(min(seen, default=None))  # the operator: the first one found, as a policy would
            poses: list[int] = []

            def track(image: NDArray[np.uint8] = image, estimator: BlazePose = estimator,
                      poses: list[int] = poses) -> None:  # fmt: skip
                found = estimator.estimate(image)
                poses.append(len(found))
                clock[0] += 1 / 30
                refinery.process(clock[0], found, depth)  # the image is the depth's size: the operator's arms refined

            ms, cpu_ms = _best_ms(track, frames), _cpu_ms(track, frames)
            out["people_runs"].append({"people": people, "bystander_every": every, "tracked": estimator.tracked,
                                       "poses_per_frame": round(sum(poses) / len(poses), 2),
                                       "ms_per_frame": round(ms, 2), "cpu_ms_per_frame": round(cpu_ms, 2),
                                       "fps": round(1000 / ms, 1)})  # fmt: skip
    out["policy"] = policy_with_schedule(BlazePoseConfig().bystander_every, progress)
    by = {(tuple(r["size"]), r["threads"]): r["fps"] for r in out["runs"]}
    out["fps_640x480"] = by[((640, 480), 2)]
    out["fps_1280x720"] = by[((1280, 720), 2)]
    out["fps_640x480_1thread"] = by[((640, 480), 1)]
    three = next(
        r for r in out["people_runs"] if r["people"] == 3 and r["bystander_every"] == BlazePoseConfig().bystander_every
    )
    out["fps_three_people"], out["three_tracked"] = three["fps"], three["tracked"] == 3
    return out
