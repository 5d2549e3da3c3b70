"""The simulated cell: an operator who speaks and points, bystanders who point, the camera
and the real perception pipeline, a detector, a robot and the world they share, behind the
same ports as a real cell.

Each camera frame (:meth:`SimulatedCell.step`): the operator's due utterances are heard
(parsed, logged, queued for the tree and the snap servers); the detector reports the world;
every person's joints are rendered into keypoints and depth and go through the perception
pipeline (refinery, operator policy, snap inputs), as a pose estimator's output would. While
everybody's arms rest (after one frame of it) the camera is skipped: hanging arms point off
the board and give only dropped samples.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from app.cell import CellConfig
from app.runtime.assembly import assemble_front
from app.sim.camera import Observation, Patch, Projected, SimulatedCamera
from app.sim.detector import DetectorErrors, SimulatedDetector
from app.sim.operator import FloatArray, PointingError, pointing_arm, resting_skeleton
from app.sim.robot import Faults, SimulatedRobot
from app.sim.world import World
from modalities.keypoints import layout
from modalities.perception import bystander_every
from modalities.pose.schedule import RoleSchedule
from modalities.speech import HeardUtterances
from modalities.workplane import Workplane
from skills.clock import Clock
from skills.events import Event, EventLog
from skills.hearing import Hearing
from skills.perception import PerceptionPipeline
from skills.snap.inputs import SnapInputs

KEYPOINT_NOISE_PX = 1.0
DEPTH_NOISE_M = 0.002
_RAY_JOINTS = {f"{arm}_{j}" for arm in ("right", "left") for j in ("shoulder", "elbow", "wrist", "eye")}


@dataclass(frozen=True)
class Say:
    """Words said at ``at``; ``meant``: the object or area they are about, when the script
    knows it (a command by speech alone), so that what was selected can be judged."""

    at: float
    text: str
    meant: str | None = None


@dataclass(frozen=True)
class Point:
    """Pointing at ``target`` (an object id, an area id, or a board point) from ``at`` for
    ``duration`` seconds; ``meant``: the object or area the operator means when the target
    is a board point (a gesture aimed short of it, the name deciding); ``careful``: held
    carefully on a printed target (a calibration's: the error model's held pointing)."""

    at: float
    target: str | tuple[float, float]
    duration: float
    meant: str | None = None
    careful: bool = False

    @property
    def means(self) -> str | None:
        return self.meant if self.meant is not None else (self.target if isinstance(self.target, str) else None)


REPLY_DELAY_S = 1.0  # a simulated operator answers a question this long after it is asked


class SimulatedOperator:
    """Follows a script of things to say and places to point at, with one hand.

    ``position`` (workplane x, y) puts the person elsewhere than the cell's operator position:
    a bystander (whose script only points; bystanders do not speak to the cell). With
    ``answers``, asked which of two targets they mean ("The left or the right big bolt?"),
    the operator says the one their last gesture meant ("the left one"), ``REPLY_DELAY_S``
    later; nothing when it is neither; asked whether it is the one ("The big bolt?"), yes or
    no.
    """

    def __init__(self, cell: CellConfig, hand: str, error: PointingError, script: list[Say | Point],
                 rng: np.random.Generator, position: tuple[float, float] | None = None,
                 answers: bool = True) -> None:  # fmt: skip
        self.cell = cell
        self.answers = answers
        self._replies: list[tuple[float, str]] = []
        self.body = cell.operator if position is None else dataclasses.replace(cell.operator, position=position)
        self.hand = hand
        self.error = error
        self.script = sorted(script, key=lambda a: a.at)
        self.rng = rng
        self._said = 0
        self._says: list[Say] = []  # the script's words, in order (worked out again when the script grows)
        self._scanned = -1  # the script's length when they were
        self._gesture: tuple[Point, np.ndarray, bool] | None = None  # the action, offset, ghost
        self._centre: tuple[tuple[float, float], FloatArray] | None = None  # the gesture's target, its centre

    def due_utterances(self, now: float) -> list[str]:
        """The words said by ``now`` and not yet given (asked every frame)."""
        if len(self.script) != self._scanned:  # the script grew (a gesture added as the run goes)
            self._says, self._scanned = [a for a in self.script if isinstance(a, Say)], len(self.script)
        due = [a.text for a in self._says[self._said :] if a.at <= now]
        self._said += len(due)
        if not self._replies:
            return due
        replies = [text for at, text in self._replies if at <= now]
        self._replies = [(at, text) for at, text in self._replies if at > now]
        return due + replies

    def meant_at(self, now: float) -> str | None:
        """What the operator's latest gesture begun by ``now`` means (an object or area id)."""
        begun = [a for a in self.script if isinstance(a, Point) and a.at <= now]
        return begun[-1].means if begun else None

    def asked(self, now: float, kind: str, options: dict[str, str]) -> None:
        """The cell asked which of ``options`` (answer -> candidate id) is meant."""
        meant = self.meant_at(now)
        word = next((w for w, target in options.items() if target == meant), None)
        if not self.answers or meant is None:
            return
        if kind == "confirm":  # "The big bolt?": yes when it is the one meant, else no
            self._replies.append((now + REPLY_DELAY_S, "yes" if word is not None else "no"))
            return
        if word is None:
            return
        if kind == "class":
            c = self.cell.classes.get(word)
            reply = f"the {c.names[0] if c else word.replace('_', ' ')}"
        else:
            reply = f"the {word} one"
        self._replies.append((now + REPLY_DELAY_S, reply))

    def pointing_at(self, now: float) -> str | tuple[float, float] | None:
        for a in self.script:
            if isinstance(a, Point) and a.at <= now < a.at + a.duration:
                if self._gesture is None or self._gesture[0] is not a:  # a new gesture
                    error = self.error.held() if a.careful else self.error
                    ghost = bool(error.ghost_rate) and bool(self.rng.random() < error.ghost_rate)
                    self._gesture = (a, error.gesture_offset(self.rng), ghost)
                    self._centre = None
                return a.target
        return None

    @property
    def gesture_offset(self) -> np.ndarray | None:
        return None if self._gesture is None else self._gesture[1]

    def aim(self, target_xy: tuple[float, float], rng: np.random.Generator) -> FloatArray:
        """The board point (3,) this frame of the gesture points at (:meth:`PointingError.aim`);
        its centre is worked out once for the gesture while its target stays where it is."""
        if self._centre is None or self._centre[0] != target_xy:
            self._centre = (target_xy, self.error.centre(self.body, self.hand, target_xy, self.gesture_offset))
        return self.error.jitter(self._centre[1], rng)

    @property
    def ghost(self) -> bool:
        """The pose estimator puts the resting arm's wrist on the pointing arm this gesture."""
        return self._gesture is not None and self._gesture[2]


class SimulatedCell:
    """Everything simulated, wired to the ports the decision layer uses."""

    def __init__(
        self,
        cell: CellConfig,
        clock: Clock,
        events: EventLog,
        operator: SimulatedOperator,
        *,
        bystanders: Sequence[SimulatedOperator] = (),
        detector_errors: DetectorErrors | None = None,
        faults: Faults | None = None,
        rng: np.random.Generator | None = None,
        workplane: Workplane | None = None,
        gated: bool = False,
        says: Callable[[str], None] | None = None,
        rendered: bool = False,
    ) -> None:
        """``workplane``: a calibrated one (default: the board's true corners). The cell's
        inputs are assembled by the composition root (:func:`~app.runtime.assembly.assemble_front`),
        behind a gate when ``gated`` (a live run whose typed lines come from another thread).
        ``says``: where the operator's words go (default: the cell's hearing; a ROS cell
        publishes them as a recogniser's transcripts). The objects are detected on every
        ``perception.detect_every``-th frame, as the cell's detector runs. ``rendered``: the camera renders the
        physics world (:mod:`app.sim.rendering`) on every ``perception.detect_every``-th
        frame, and the cell's own detector (``perception.objects``) and the localiser find
        the objects in those pixels, instead of the modelled detector reporting the world;
        people still enter as keypoints, their bodies painted into the rendered depth."""
        self.cell, self.clock, self.events, self.operator = cell, clock, events, operator
        self.people = (operator, *bystanders)  # person track i is people[i] (as a tracking pose estimator gives)
        self.rng = rng if rng is not None else np.random.default_rng(0)
        self.world = World(cell.objects, cell.areas)
        mount = cell.camera
        self.camera = SimulatedCamera(mount.intrinsics, mount.camera_from_workplane, mount.depth_scale_m)
        self.depth = self.camera.table_image()  # joints are patched in per frame
        self.workplane = workplane or Workplane.from_corners(  # what perception believes the board is
            mount.camera_from_workplane.apply(cell.board.corners_workplane),
            source="simulation",
            camera_frame=mount.frame,
        )
        stages: dict[str, Any] = {"detect_every": cell.perception.detect_every}
        if rendered:
            from modalities.detectors.localisation import ObjectLocaliser
            from modalities.perception import build_detector
            from skills.perception import workplane_from_camera

            localiser = ObjectLocaliser(mount.intrinsics, workplane_from_camera(cell, workplane))
            stages |= {"detector": build_detector(cell.perception.objects), "localiser": localiser}
        self.front = assemble_front(cell, clock, events, gated=gated, workplane=self.workplane, **stages)
        self.says = says if says is not None else self.front.hear
        self.detector = SimulatedDetector(self.world, cell.board.size, list(cell.classes), detector_errors, self.rng)
        self.robot = SimulatedRobot(self.world, clock, cell, faults=faults, visuals=rendered)
        self.renderer = None
        if rendered:
            from app.sim.rendering import CellRenderer

            self.renderer = CellRenderer(self.robot.physics, cell, np.random.default_rng(self.rng.integers(2**32)))
        self.layout = layout("openpose18")
        self.schedule = RoleSchedule(bystander_every(cell.perception.pose))  # whose keypoints a frame gives
        self._rest_joints = [{name: p for name, p in resting_skeleton(person.body).items() if name in _RAY_JOINTS}
                         for person in self.people]  # fmt: skip
        self._resting = False
        events.listeners.append(self._heard_by_operator)

    def _heard_by_operator(self, event: Event) -> None:
        """The operator hears the cell's questions (and answers them, see SimulatedOperator)."""
        if event.kind == "question":
            self.operator.asked(event.t, event.fields["by"], event.fields["options"])

    def position_of(self, target: str | tuple[float, float]) -> tuple[float, float]:
        if isinstance(target, tuple):
            return target
        if target in self.world.areas:
            return self.world.areas[target].center
        return self.world.objects[target].xy

    def step(self) -> None:
        """One camera frame at the clock's time."""
        now = self.clock()
        for text in self.operator.due_utterances(now):
            self.says(text)
        if self.perception.detects_this_frame():  # the frames the cell's detector reads, as at the cell
            if self.renderer is None:
                self.perception.detections(self.detector.detect(now), now)
            else:  # only these frames are rendered
                colour, self.depth = self.renderer.render()  # the bodies are painted into this depth from now on
                self.perception.locate(now, colour, self.depth)
        targets = [person.pointing_at(now) for person in self.people]
        if all(t is None for t in targets) and self._resting:
            return  # arms at rest give the refinery nothing but dropped samples: skip the camera
        self._resting = all(t is None for t in targets)
        seen: list[Observation] = []  # the people whose keypoints this frame takes, as the pose estimator runs
        unseen: list[list[Projected]] = []  # the others: in view (in depth, in front of others) all the same
        painted: list[list[Patch]] = []
        try:
            for person_id, (person, target) in enumerate(zip(self.people, targets, strict=True)):
                joints = self._joints(person_id, person, target)
                if self.schedule.due(person_id):
                    o = self.camera.observe(self.depth, joints, self.layout, noise_px=KEYPOINT_NOISE_PX,
                                            noise_m=DEPTH_NOISE_M, rng=self.rng, person_id=person_id)  # fmt: skip
                    seen.append(o)
                    painted.append(o.patches)
                else:
                    patches, projected = self.camera.paint(self.depth, joints, self.layout, noise_m=DEPTH_NOISE_M,
                                                           rng=self.rng)  # fmt: skip
                    unseen.append(projected)
                    painted.append(patches)
            if len(self.people) > 1:
                poses = self.camera.hide_occluded([(o.pose, o.joints) for o in seen], occluders=unseen)
            else:
                poses = [o.pose for o in seen]
            self.schedule.focus(self.perception.poses(now, poses, self.depth).operator)
            self.schedule.next_frame()
        finally:
            for patches in reversed(painted):
                self.camera.restore(self.depth, patches)

    def _joints(
        self, person_id: int, person: SimulatedOperator, target: str | tuple[float, float] | None
    ) -> dict[str, FloatArray]:
        """The joints the refinery reads of ``person`` (workplane frame, m), as skeleton() gives them."""
        used = dict(self._rest_joints[person_id])
        if target is not None:
            aim = person.aim(self.position_of(target), self.rng)
            hand = person.hand
            used[f"{hand}_elbow"], used[f"{hand}_wrist"] = pointing_arm(person.body, hand, aim)
            if person.ghost:  # overlapping arms: the resting wrist seen on the pointing one
                used[f"{'left' if hand == 'right' else 'right'}_wrist"] = used[f"{hand}_wrist"]
        return used

    def close(self) -> None:
        """The simulated cell is done with: its renderer's files and its physics world go."""
        if self.renderer is not None:
            self.renderer.close()
        self.robot.close()

    @property
    def inputs(self) -> SnapInputs:
        return self.front.inputs

    @property
    def utterances(self) -> HeardUtterances:
        return self.front.inputs.utterances

    @property
    def hearing(self) -> Hearing:
        return self.front.hearing

    @property
    def perception(self) -> PerceptionPipeline:
        assert self.front.perception is not None  # the simulated camera always has its workplane
        return self.front.perception
