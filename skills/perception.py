"""The one perception pipeline: camera frame -> pose -> refinery -> operator policy -> snap
inputs; every ``detect_every`` frames, detector -> localisation -> snap inputs.

The live run, the simulated cell, the ROS gesturing node and the evaluation all run frames
through :class:`PerceptionPipeline`. A source that already has the 2-D poses (the simulated
camera, OpenDR's pose topic) enters at :meth:`PerceptionPipeline.poses`; a source that has
the detections already (the simulated detector) hands them to
:meth:`PerceptionPipeline.detections`. It does no I/O and keeps no thread: the live run's
:class:`~app.runtime.camera_thread.CameraThread` runs it over a camera on a thread of its own.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, Protocol

from modalities.cell import CameraMount, OperatorBody, RobotMount
from modalities.detection import Detection
from modalities.detectors import ObjectDetector
from modalities.detectors.localisation import ObjectLocaliser
from modalities.geometry.depth import DepthImage
from modalities.geometry.intrinsics import CameraIntrinsics
from modalities.keypoints import Pose2D
from modalities.operator import OperatorPolicy
from modalities.pointing_calibration import OperatorCalibration
from modalities.pose import FocusesOnOperator, PoseEstimator
from modalities.refinery import DropReason, GesturingRefinery, PersonFrame, RefineryParams
from modalities.workplane import Workplane
from skills.snap.inputs import InputWriter

CALIBRATED_MARGIN_M = 0.10  # with a calibration, hits this far off the board may be corrected onto it


class PerceptionCell(Protocol):
    """What perception reads of a cell: the camera's and the robot's mounts, the gesture
    settings, the operator (their policy) and their pointing calibration (or None)."""

    @property
    def camera(self) -> CameraMount: ...
    @property
    def robot(self) -> RobotMount: ...
    @property
    def gesture(self) -> RefineryParams: ...
    @property
    def operator(self) -> OperatorBody: ...
    @property
    def calibration(self) -> OperatorCalibration | None: ...


@dataclass(frozen=True)
class PerceptionFrame:
    """What one frame gave: every tracked person (with their arms' samples and gesture
    points), the operator's person id (or None), and the detections when the detector ran."""

    stamp: float
    people: tuple[PersonFrame, ...]
    operator: int | None
    detections: tuple[Detection, ...] | None = None

    @property
    def operator_frame(self) -> PersonFrame | None:
        return next((p for p in self.people if p.person_id == self.operator), None)


SEEN_KEPT_S = 30.0  # a person not seen for this long is forgotten by ``seen``


class PerceptionPipeline:
    """Frames in, snap inputs out.

    Args:
        refinery: keypoints + depth -> gesture points per person and arm.
        policy: chooses the operator among the tracked people.
        inputs: where gesture points (every person's, the operator named) and detections go.
        pose: the 2-D pose estimator for :meth:`frame` (None: poses come from the source).
        detector, localiser: objects in the image, placed in the workplane frame.
        detect_every: run the detector on every n-th frame (it is the slow part).
        calibration: the operator's pointing calibration: their gesture points are corrected
            (per arm) before anything else sees them: the frame, the snap inputs, a recording.
    """

    def __init__(self, refinery: GesturingRefinery, policy: OperatorPolicy, inputs: InputWriter, *,
                 pose: PoseEstimator | None = None, detector: ObjectDetector | None = None,
                 localiser: ObjectLocaliser | None = None, detect_every: int = 5,
                 calibration: OperatorCalibration | None = None) -> None:  # fmt: skip
        if detect_every < 1:
            raise ValueError(f"detect_every must be at least 1, got {detect_every}")
        self.refinery, self.policy, self.inputs = refinery, policy, inputs
        self.pose, self.detector, self.localiser, self.detect_every = pose, detector, localiser, detect_every
        self.calibration = calibration
        self.frames = 0
        self.last: PerceptionFrame | None = None  # the latest frame's people and operator
        self.seen: dict[int, tuple[float, PersonFrame]] = {}  # each person's latest frame (not every frame has all)
        self._colour_frames = 0  # what the detector's schedule counts (every n-th of them)

    @staticmethod
    def for_cell(cell: PerceptionCell, workplane: Workplane, inputs: InputWriter, *,
                 intrinsics: CameraIntrinsics | None = None, **stages: Any) -> PerceptionPipeline:  # fmt: skip
        """The pipeline of ``cell`` on a calibrated ``workplane``: its refinery (for the
        camera's ``intrinsics``; default: the cell's camera), operator policy and operator
        calibration, and the ``stages`` (``pose``, ``detector``, ``localiser``,
        ``detect_every``) as given."""
        margin = CALIBRATED_MARGIN_M if cell.calibration is not None else 0.0
        refinery = GesturingRefinery(workplane, intrinsics or cell.camera.intrinsics, cell.gesture,
                                     cell.robot.base_from_workplane, margin)  # fmt: skip
        policy = OperatorPolicy(cell.operator.policy)
        return PerceptionPipeline(refinery, policy, inputs, **{"calibration": cell.calibration, **stages})

    def frame(self, stamp: float, color_rgb: Any, depth: DepthImage) -> PerceptionFrame:
        """One camera frame: pose estimation, then :meth:`poses`; the detector on every n-th."""
        if self.pose is None:
            raise ValueError("this pipeline has no pose estimator: give it poses")
        found = self.detect(stamp, color_rgb, depth)
        result = self.poses(stamp, self.pose.estimate(color_rgb), depth)
        if isinstance(self.pose, FocusesOnOperator):  # the operator's landmarks on every frame
            self.pose.focus(result.operator)
        return PerceptionFrame(result.stamp, result.people, result.operator, None if found is None else tuple(found))

    def detect(self, stamp: float, color_rgb: Any, depth: DepthImage) -> list[Detection] | None:
        """The detector on every ``detect_every``-th colour frame given here (the first
        included): what it found, localised (workplane frame) and handed to the inputs (an
        empty list: it saw nothing); None on the frames between, and without a detector.
        :meth:`frame` calls it; a source whose poses come from elsewhere calls it with its
        colour frames."""
        if not self.detects_this_frame() or self.detector is None or self.localiser is None:
            return None
        return self.locate(stamp, color_rgb, depth)

    def detects_this_frame(self) -> bool:
        """Counts one colour frame; whether the detector runs on it (every ``detect_every``-th,
        the first included). :meth:`detect` asks it; a source that makes only the frames the
        detector reads (the rendered simulated cell) asks it first, then gives such a frame to
        :meth:`locate`; a source whose detections come from elsewhere (the simulated cell's
        modelled detector) asks it first, then gives them to :meth:`detections`."""
        due = self._colour_frames % self.detect_every == 0
        self._colour_frames += 1
        return due

    def locate(self, stamp: float, color_rgb: Any, depth: DepthImage) -> list[Detection]:
        """The detector on this colour frame: what it found, localised (workplane frame) and
        handed to the inputs.

        Raises:
            ValueError: this pipeline has no detector and localiser.
        """
        if self.detector is None or self.localiser is None:
            raise ValueError("this pipeline has no object detector and localiser: give it detections")
        found = self.localiser.locate(self.detector.detect(color_rgb), depth, stamp)
        self.detections(found, stamp)
        return found

    def poses(self, stamp: float, poses: Sequence[Pose2D], depth: DepthImage) -> PerceptionFrame:
        """One frame of 2-D poses with its aligned depth: refined, the operator chosen, every
        gesture point handed to the inputs."""
        people = self.refinery.process(stamp, poses, depth)
        operator = self.policy.choose(stamp, people)
        if self.calibration is not None:  # the operator's points corrected; off the board, none's kept
            people = [self._corrected(p) if p.person_id == operator else self._on_board(p) for p in people]
        self.inputs.set_operator(operator)
        for person in people:
            for point in person.points.values():
                self.inputs.add_gesture(point)
        self.frames += 1
        for person in people:
            self.seen[person.person_id] = (stamp, person)
        for gone in [i for i, (t, _) in self.seen.items() if stamp - t > SEEN_KEPT_S]:
            del self.seen[gone]
        self.last = PerceptionFrame(stamp, tuple(people), operator)
        return self.last

    def _corrected(self, person: PersonFrame) -> PersonFrame:
        assert self.calibration is not None
        moved = {arm: self.refinery.moved(p, self.calibration.correct(arm, p.xy)) for arm, p in person.points.items()}
        return self._on_board(person._replace(points=moved))

    def _on_board(self, person: PersonFrame) -> PersonFrame:
        kept = {arm: p for arm, p in person.points.items() if self.refinery.on_board(p)}
        self.refinery.drops[DropReason.OUTSIDE_WORKPLANE] += len(person.points) - len(kept)
        return person._replace(points=kept) if len(kept) != len(person.points) else person

    def detections(self, found: Sequence[Detection], stamp: float | None = None) -> None:
        """The detector's latest list (localised, workplane frame) on the frame of ``stamp``."""
        self.inputs.set_detections(found, stamp)


def workplane_from_camera(cell: PerceptionCell, workplane: Workplane | None) -> Any:
    """The camera in the workplane frame: the calibrated workplane's when there is one, else
    the cell file's camera pose."""
    if workplane is not None:
        return workplane.camera_from_workplane.inverse()
    return cell.camera.camera_from_workplane.inverse()
