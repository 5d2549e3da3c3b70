"""`make demo` / `python -m app demo`: a narrated session on the simulated default cell, with
no ROS, camera, microphone or robot.

1. The workplane is calibrated from the simulated camera's view of the ArUco board.
2. The operator sorts bolts into the place areas by pointing (the paper's T1), picks a big
   bolt by naming the group first (T2) and asks for the screwdriver (T3). The terminal shows
   what is heard, said and decided, the selected targets and, at each decision, where the
   tree is (``--snapshots``: the whole tree with statuses).
3. A summary table, and a picture of the board with the selections (``--out``).
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import cv2
import numpy as np
import py_trees

from app.cell import CellConfig
from app.cli.commands import add_command
from app.cli.options import (
    DEFAULT_CELL,
    Subparsers,
    add_calibration_option,
    add_viewer_options,
    at_least,
    load_cell,
    output_file,
    output_folder,
    pointing_spec,
)
from app.errors import InputError
from app.runtime.annotation import Choice, draw_board, draw_outcome
from app.runtime.decision import snapshot, watch
from app.runtime.images import write_image
from app.runtime.narration import print_event
from app.runtime.recording import SessionRecorder
from app.sim.camera import SimulatedCamera
from app.sim.cell import Point, Say, SimulatedOperator
from app.sim.demo_script import script_for
from app.sim.operator import pointing_for
from app.sim.operator_calibration import simulated
from app.sim.session import SimulatedSession, simulated_session
from app.viewer.server import serving
from modalities.calibration import corners_of_board
from modalities.workplane import CORNER_NAMES, Workplane
from skills.events import Event
from skills.speaker import ConsoleVoice, EspeakVoice, Voice

HAND_STEP_M = 0.005  # the hand's path in the picture: a point each time it moved this far


def main(args: argparse.Namespace) -> int:
    cell = load_cell(args)
    out_dir = Path(args.out)
    rng = np.random.default_rng(args.seed)
    print(f"cell: {cell.name} ({cell.source}); the operator points with the {args.hand} hand\n")

    voice: Voice | None = None
    if args.voice:
        wav_dir = None if Path("/dev/snd").exists() else out_dir / "voice"
        try:
            voice = EspeakVoice(wav_dir=wav_dir)
        except FileNotFoundError as exc:
            raise InputError(f"--voice: {exc}") from exc
        where = f" (no sound device: WAV files in {wav_dir}; {wav_dir}/index.tsv: which says what)" if wav_dir else ""
        print(f"voice: espeak-ng{where}\n")
    workplane, board_image = calibrate(cell, rng)
    cell = calibrate_operator(cell, args, out_dir)
    script, until = script_for(cell)
    error = pointing_for(args.pointing, args.hand, cell.operator.handedness)
    operator = SimulatedOperator(cell, args.hand, error, script, rng)
    recorder = None
    if args.record:
        recorder = SessionRecorder(args.record, {"kind": "demo", "name": "demo", "cell": cell.source},
                                   {"cell.yaml": Path(cell.source)})  # fmt: skip
    session = simulated_session(cell, operator, voice=voice, seed=args.seed, workplane=workplane, recorder=recorder)
    if voice is None:
        session.ports.speaker.voice = ConsoleVoice(session.clock)  # lines are printed as events

    pace = "real time" if args.speed == "realtime" else "as fast as possible"
    print(f"3. the session ({until:.0f} s of simulated time, {pace})")
    narrator = Narrator(session, args.snapshots)
    session.events.listeners.append(narrator.on_event)
    start = time.perf_counter()
    watch(session.tree, narrator.on_tick)
    hand: list[tuple[float, float]] = []  # where the robot's hand went, seen from above, tick by tick

    def follow_the_hand(_: Any) -> None:
        x, y, _z = session.sim.robot.arm_pose().links[-1]
        if not hand or math.hypot(x - hand[-1][0], y - hand[-1][1]) > HAND_STEP_M:
            hand.append((x, y))

    session.tree.add_post_tick_handler(follow_the_hand)
    if args.speed == "realtime":
        session.in_real_time()
    with serving(args.viewer, cell, "demo", linger=args.linger) as shown:
        session.observer.sinks.extend(shown.sinks)
        try:
            session.run_until(until)
        finally:
            if recorder is not None:
                recorder.close()
        wall = time.perf_counter() - start
    if voice is not None:
        while session.ports.speaker.busy:  # let the voice finish
            session.ports.speaker.poll()
            time.sleep(0.05)

    print(f"\n4. summary ({until:.0f} s simulated in {wall:.2f} s, {until / wall:.0f}x real time)")
    print_summary(session)
    write_image(out_dir / "board.png", picture(session, board_image, workplane, hand))
    print(f"\npicture of the board and the selections: {out_dir / 'board.png'}")
    if recorder is not None:
        print(f"recording: {recorder.path} (python -m app replay {recorder.path}; opens in Foxglove)")
    if args.viewer is None:
        print("watch the session live in the browser: python -m app demo --viewer --speed realtime "
              "(then open http://127.0.0.1:8765/)")  # fmt: skip
    return 0


def calibrate(cell: CellConfig, rng: np.random.Generator) -> tuple[Workplane, Any]:
    mount = cell.camera
    camera = SimulatedCamera(mount.intrinsics, mount.camera_from_workplane, mount.depth_scale_m)
    images = [camera.render_board(cell.board, blur_px=0.8, noise=3.0, rng=rng) for _ in range(3)]
    depth = camera.render_depth(noise_m=0.002, rng=rng)
    found = corners_of_board(cell.board, images, mount.intrinsics, depths=[depth])
    workplane = Workplane.from_corners(found.corners_camera, source="aruco_depth", camera_frame=mount.frame)
    errors = np.linalg.norm(
        found.corners_camera - mount.camera_from_workplane.apply(cell.board.corners_workplane), axis=1
    )
    worst = CORNER_NAMES[int(np.argmax(errors))]
    print(
        f"1. workplane from the ArUco board seen by the simulated camera: corners within {errors.max() * 1000:.1f} mm "
        f"of the truth (worst: {worst}); board {workplane.size_m[0] * 100:.1f} x {workplane.size_m[1] * 100:.1f} cm\n"
    )
    return workplane, images[0]


def calibrate_operator(cell: CellConfig, args: argparse.Namespace, out_dir: Path) -> CellConfig:
    """The operator's pointing calibration: the one given (``--calibration`` or the cell's),
    none (``--calibration none``), or, by default, the simulated operator's, asked for and
    fitted as ``calibrate operator --sim`` does, written to ``OUT/operator.yaml``."""
    if args.calibration == "none" or cell.calibration is not None:
        what = "none (--calibration none)" if cell.calibration is None else f"{cell.calibration.source}"
        print(f"2. the operator's pointing calibration: {what}\n")
        return cell
    started = time.perf_counter()
    errors = {args.hand: pointing_for(args.pointing, args.hand, cell.operator.handedness)}
    dialogue = simulated(cell, errors, args.seed)
    calibration = dialogue.fit("simulated operator")
    path = calibration.save(out_dir / "operator.yaml")
    arm = calibration.arms[args.hand]
    means = dialogue.collected[args.hand]
    before = np.mean([np.hypot(m[0] - s[0], m[1] - s[1]) for s, ms in zip(means.spots, means.means, strict=True)
                      for m in ms]) * 100  # fmt: skip
    print(f"2. the operator's pointing calibration: {len(dialogue.asks)} gestures at 9 printed targets asked aloud "
          f"({time.perf_counter() - started:.1f} s); {arm.model} correction of the {args.hand} arm: "
          f"{before:.1f} cm off before, {arm.residual_cm:.1f} cm after; {path}\n")  # fmt: skip
    return dataclasses.replace(cell, calibration=calibration)


class Narrator:
    """Prints each event as it happens; at each decision where the tree is."""

    def __init__(self, session: SimulatedSession, snapshots: bool) -> None:
        self.session = session
        self.snapshots = snapshots
        self.decided = False

    def on_event(self, e: Event) -> None:
        if e.kind == "decision":
            self.decided = True
        print_event(e)

    def on_tick(self, tree: py_trees.trees.BehaviourTree) -> None:
        """A post-tick handler: after a tick with a decision, where the tree is."""
        if not self.decided:
            return
        self.decided = False
        if self.snapshots:
            print(snapshot(tree, self.session.clock()).text)
        else:
            tip = tree.root.tip()
            path = []
            node = tip
            while node is not None:
                path.append(node.name)
                node = node.parent
            print(f"            tree: {' > '.join(reversed(path))}")


def meant_at(script: list[Say | Point], t: float) -> str | None:
    """What the operator meant by the command said last before ``t``: the words' own
    ``meant``, else what the pointing that follows them (before the next words) means."""
    said = [a for a in script if isinstance(a, Say) and a.at <= t + 1e-9]
    if not said:
        return None
    last = said[-1]
    if last.meant is not None:
        return last.meant
    later = [a for a in script if isinstance(a, Say) and a.at > last.at]
    until = later[0].at if later else float("inf")
    return next((a.means for a in script if isinstance(a, Point) and last.at <= a.at < until), None)


@dataclass
class Task:
    """One task of the session as the summary shows it: when it started, the command, what the
    operator meant beside what was selected (ids, in order), by which server, the robot's
    outcome and the result."""

    t: float
    command: str
    meant: str | None
    selected: list[str] = field(default_factory=list)
    by: list[str] = field(default_factory=list)
    robot: str = "-"
    result: str = ""

    @property
    def wrong(self) -> bool:
        """Done on another target than the one meant."""
        return self.meant is not None and bool(self.selected) and self.selected[-1] != self.meant


def session_tasks(session: SimulatedSession) -> list[Task]:
    """The tasks that ended, from the session's events."""
    tasks: list[Task] = []
    task: Task | None = None
    script = list(session.sim.operator.script)
    for e in session.events.events:
        f = e.fields
        if e.kind == "decision" and "command" in f:
            task = Task(e.t, f["command"], meant_at(script, e.t))
        elif task is None:
            continue
        elif e.kind == "snap":
            task.selected.append(str(f["target"]))
            task.by.append(str(f["server"]))
        elif e.kind == "skill":
            task.robot = f"{f['skill']} {'ok' if f['ok'] else 'failed'}"
        elif e.kind == "decision" and "done" in f:
            task.result = ("done on a WRONG TARGET" if task.wrong else "done") if f["ok"] else "failed"
            tasks.append(task)
            task = None
    return tasks


def print_summary(session: SimulatedSession) -> None:
    """One row per task: what the operator meant beside what was selected; a task done on
    another target than the one meant says so."""
    rows = [[f"{t.t:.1f}", t.command, t.meant or "-", ", ".join(t.selected) or "-", ", ".join(t.by) or "-",
             t.robot, t.result] for t in session_tasks(session)]  # fmt: skip
    header = ["t (s)", "command", "meant", "selected", "by", "robot", "result"]
    widths = [max(len(r[i]) for r in [header, *rows]) for i in range(len(header))]
    for r in [header, ["-" * w for w in widths], *rows]:
        print("  " + "  ".join(c.ljust(w) for c, w in zip(r, widths, strict=True)))
    world = session.sim.world
    where = ", ".join(f"{o.id}: {world.area_of(o.id) or o.state}" for o in world.objects.values()
                      if o.state != "table" or world.area_of(o.id))  # fmt: skip
    print(f"  moved: {where or 'nothing'}; holding: {world.held}")


def picture(
    session: SimulatedSession, image: Any, workplane: Workplane, hand: Sequence[tuple[float, float]] = ()
) -> Any:
    """The board as the camera saw it at calibration, cropped and enlarged: the place areas,
    where each object started and where the robot moved it, each selection beside what the
    operator meant, which side is the operator's right (they face the camera), and ``hand``:
    where the robot's hand went (workplane x, y, seen from above)."""
    cell, world = session.cell, session.sim.world
    k, to_camera = cell.camera.intrinsics, cell.camera.camera_from_workplane

    def px(xy: tuple[float, float]) -> tuple[int, int]:
        u, v = k.project(to_camera.apply([xy[0], xy[1], 0.0]))
        return round(float(u)), round(float(v))

    start = {o.id: o.at for o in cell.objects}

    def where(target: str | None) -> tuple[float, float] | None:
        if target is None:
            return None
        return start[target] if target in start else cell.areas[target].center if target in cell.areas else None

    choices = [Choice(t.command, where(t.meant), where(t.selected[-1]) if t.selected else None, t.wrong)
               for t in session_tasks(session)]  # fmt: skip
    moves = [(o.id if o.state != "given" else f"{o.id} (given)", start[o.id],
              o.xy if o.state == "table" else None) for o in world.objects.values()]  # fmt: skip
    areas = {a.id: (a.center, a.size) for a in world.areas.values()}
    x0, h = cell.operator.position[0], cell.board.size[1]
    right = ((x0 + 0.12, h + 0.10), (x0 - 0.12, h + 0.10))  # facing the camera (-y), their right is -x
    board = np.array([px((float(x), float(y))) for x, y, _ in cell.board.corners_workplane])
    (u0, v0), (u1, v1) = board.min(axis=0) - 40, board.max(axis=0) + 40
    v0 = max(v0 - 40, 0)
    outlined = image.copy()
    draw_board(outlined, workplane, k)  # the calibrated board's outline
    crop = outlined[max(v0, 0) : min(v1, image.shape[0]), max(u0, 0) : min(u1, image.shape[1])]
    scale = 1.6
    big = np.asarray(cv2.resize(crop, None, fx=scale, fy=scale, interpolation=cv2.INTER_CUBIC), dtype=np.uint8)

    def big_px(xy: tuple[float, float]) -> tuple[int, int]:
        u, v = px(xy)
        return round((u - max(u0, 0)) * scale), round((v - max(v0, 0)) * scale)

    return draw_outcome(big, big_px, areas, moves, choices, right, hand)


def add_parser(sub: Subparsers) -> None:
    """This command's options (``python -m app demo --help``)."""
    demo = add_command(sub, "demo")
    demo.add_argument("--cell", default=str(DEFAULT_CELL), help="cell file (default: %(default)s)")
    demo.add_argument("--seed", type=at_least(0), default=1, help="seed of every random generator")
    demo.add_argument(
        "--out", type=output_folder, default="out/demo", help="folder for the pictures (default: %(default)s)"
    )
    demo.add_argument("--hand", choices=["right", "left"], default="right", help="the pointing hand")
    demo.add_argument("--pointing", type=pointing_spec, default="paper",
                      help="the operator's pointing error: exact, paper (the default) or a pointing file (evaluate fit "
                      "--save FILE)")  # fmt: skip
    demo.add_argument(
        "--speed", choices=["fast", "realtime"], default="fast", help="simulated time: as fast as possible or real time"
    )
    demo.add_argument(
        "--voice", action="store_true", help="speak through espeak-ng (WAV files when there is no sound device)"
    )
    demo.add_argument("--snapshots", action="store_true", help="print the whole tree with statuses at each decision")
    demo.add_argument("--record", type=output_file(".mcap"), metavar="OUT.mcap", help="record the session (MCAP)")
    add_calibration_option(demo)
    add_viewer_options(demo)
    demo.set_defaults(run=main)
