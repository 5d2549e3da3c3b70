"""A live run: the same decision layer over real (or interactive simulated) modalities, on the
monotonic clock.

- Perception runs on its own thread (camera -> pose -> refinery -> gesture points; camera ->
  detector -> localisation -> detections) and hands results to the snap inputs under their
  lock, so per-frame work never blocks the tick loop.
- Speech sources (typed text, WAV files, the microphone) run on threads of their own and push
  parsed utterances.
- The tick loop ticks the tree at ``dialogue.tick_hz`` and polls the speaker; the terminal shows
  what is heard, said and decided. Ctrl-C stops the robot first.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import py_trees

from modalities.cameras import Camera
from modalities.cell import CellConfig
from modalities.detection import Detection
from modalities.detectors import ObjectDetector
from modalities.detectors.localisation import ObjectLocaliser
from modalities.pose import PoseEstimator
from modalities.refinery import GesturingRefinery
from modalities.workplane import Workplane
from skills.clock import Clock
from skills.events import EventLog
from skills.snap.inputs import SnapInputs


@dataclass
class Perception:
    """The camera thread: gesture points and detections into ``inputs``.

    Attributes:
        detect_every: run the detector on every n-th frame (it is the slow part).
        frames, errors: counts, for the end-of-run summary.
    """

    camera: Camera
    pose: PoseEstimator
    refinery: GesturingRefinery
    inputs: SnapInputs
    clock: Clock
    events: EventLog
    detector: ObjectDetector | None = None
    localiser: ObjectLocaliser | None = None
    detect_every: int = 5
    on_detections: Callable[[list[Detection]], None] | None = None
    frames: int = 0
    stopping: threading.Event = field(default_factory=threading.Event)
    ended: threading.Event = field(default_factory=threading.Event)

    def start(self) -> threading.Thread:
        thread = threading.Thread(target=self._run, name="perception", daemon=True)
        thread.start()
        return thread

    def _run(self) -> None:
        try:
            while not self.stopping.is_set():
                frame = self.camera.read()
                if frame is None:
                    break
                self.step(frame.color_rgb, frame.depth)
        except Exception as e:  # a camera or model failing mid-run: said, and the run ends
            self.events.record("error", what=f"perception stopped: {e}")
        finally:
            self.ended.set()

    def step(self, color_rgb: Any, depth: Any) -> None:
        now = self.clock()
        poses = self.pose.estimate(color_rgb)
        for person in self.refinery.process(now, poses, depth):
            for point in person.points.values():
                self.inputs.add_gesture(point)
        if self.detector is not None and self.localiser is not None and self.frames % self.detect_every == 0:
            found = self.localiser.locate(self.detector.detect(color_rgb), depth, now)
            self.inputs.set_detections(found)
            if self.on_detections is not None:
                self.on_detections(found)
        self.frames += 1


def base_from_camera(cell: CellConfig, workplane: Workplane | None) -> Any:
    """The camera in the base frame, through the calibrated workplane when there is one."""
    if workplane is not None:
        return workplane.base_from_camera(cell.robot.base_from_workplane)
    return cell.robot.base_from_workplane @ cell.camera.camera_from_workplane.inverse()


class TickLoop:
    """Ticks the tree at the cell's rate on the monotonic clock until told to stop."""

    def __init__(self, root: py_trees.behaviour.Behaviour, tick_hz: float, poll: Callable[[], None],
                 step: Callable[[], None] | None = None, step_hz: float = 30.0,
                 after_tick: Callable[[], None] | None = None) -> None:  # fmt: skip
        """``poll``: every pass of the loop (about 100 Hz); ``step``: at ``step_hz`` (a simulated
        cell's frames); ``after_tick``: after each tick of the tree."""
        self.root, self.period, self.poll = root, 1.0 / tick_hz, poll
        self.step, self.step_period, self.after_tick = step, 1.0 / step_hz, after_tick
        self.stopping = threading.Event()

    def run(self, until: Callable[[], bool] | None = None) -> None:
        next_tick = next_step = time.monotonic()
        while not self.stopping.is_set():
            now = time.monotonic()
            if self.step is not None and now >= next_step:
                self.step()
                next_step += self.step_period
            if now >= next_tick:
                self.root.tick_once()
                next_tick += self.period
                if self.after_tick is not None:
                    self.after_tick()
                if until is not None and until():
                    return
            self.poll()
            wake = min(next_tick, next_step) if self.step is not None else next_tick
            time.sleep(max(0.0, min(wake - time.monotonic(), 0.01)))
