"""`python -m app run --camera realsense|folder:DIR|sim --speech mic|wav:FILE[,FILE]|text|sim
--robot sim`: the live pipeline with the same tree.

With ``--camera sim`` the simulated cell stands in for the camera and the operator: a typed
line ``pick @bb1`` is heard as "pick" while the simulated operator points at ``bb1`` (an object
or area id) for a couple of seconds. With a real camera, ``--workplane`` (from ``calibrate``)
is needed, BlazePose finds the operator, and ``--objects`` says how objects are detected.
"""

from __future__ import annotations

import argparse
import os
import sys
import threading
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from app.cell import CellConfig
from app.cli.commands import add_command
from app.cli.options import (
    DEFAULT_CELL,
    Subparsers,
    add_calibration_option,
    add_viewer_options,
    at_least,
    load_cell,
    new_file,
    non_negative_number,
    pointing_spec,
    positive_number,
)
from app.errors import InputError
from app.runtime.annotation import draw_projection, projection_shapes
from app.runtime.assembly import assemble, assemble_front
from app.runtime.camera_thread import CameraThread
from app.runtime.cameras import open_camera
from app.runtime.decision import still_going
from app.runtime.narration import print_event
from app.runtime.recording import SessionRecorder, default_path, live_epoch_ns
from app.runtime.scene_watch import SceneWatch
from app.runtime.speech_sources import Answering, Hear, MicSource, TextSource, WavSource
from app.runtime.tick import TickClock, TickLoop
from app.sim.cell import Point, Say, SimulatedCell, SimulatedOperator
from app.sim.operator import pointing_for
from app.sim.robot import SimulatedRobot
from app.sim.world import World
from app.viewer.server import Viewer, serving
from modalities.asr.settings import ENGINES
from modalities.detectors.localisation import ObjectLocaliser
from modalities.detectors.yolo import YoloConfig
from modalities.perception import ArucoObjectsConfig
from modalities.workplane import Workplane
from skills.events import LIVE_EVENTS, EventLog
from skills.perception import PerceptionFrame, workplane_from_camera
from skills.snap.learning import OperatorLearning
from skills.speaker import ConsoleVoice, EspeakVoice, Pyttsx3Voice, Speaker, Voice

POINT_S = 2.5  # how long the interactive simulated operator points


class InteractiveOperator(SimulatedOperator):
    """The simulated operator, told what to point at as the run goes."""

    def point(self, target: str, now: float, duration: float = POINT_S) -> None:
        self.script.append(Point(now, target, duration))

    def pointing(self, now: float) -> bool:
        return any(isinstance(a, Point) and a.at <= now < a.at + a.duration for a in list(self.script))


def parse_objects(spec: str, cell: CellConfig) -> ArucoObjectsConfig | YoloConfig | None:
    """The object detector ``--objects`` names, as the cell file's ``perception.objects`` would
    (``build_detector`` builds it): ``none``, ``aruco:DICT:ID=CLASS,...`` or
    ``yolo:MODEL:LAYOUT:LABEL=CLASS,...``."""
    kind, _, rest = spec.partition(":")
    if kind == "none":
        return None
    parts = rest.split(":")
    try:
        pairs = dict(p.split("=", 1) for p in parts[-1].split(",") if p)
    except ValueError:
        raise InputError(f"--objects {spec!r}: expected NAME=CLASS pairs separated by commas") from None
    unknown = sorted(set(pairs.values()) - set(cell.classes))
    if unknown:
        raise InputError(f"--objects: {', '.join(unknown)} are not classes of the cell ({', '.join(cell.classes)})")
    if kind == "aruco" and len(parts) == 2:
        try:
            markers = {int(k): v for k, v in pairs.items()}
        except ValueError:
            raise InputError(f"--objects {spec!r}: marker ids must be integers") from None
        return ArucoObjectsConfig(markers, parts[0])
    if kind == "yolo" and len(parts) == 3:
        try:
            return YoloConfig(Path(parts[0]), parts[1], pairs)
        except ValueError as e:
            raise InputError(f"--objects {spec!r}: {e}") from None
    raise InputError(f"--objects {spec!r}: expected none, aruco:DICT:ID=CLASS,... or yolo:MODEL:LAYOUT:LABEL=CLASS,...")


def annotated(follow: Callable[[PerceptionFrame], None] | None, recorder: SessionRecorder, workplane: Workplane,
              intrinsics: Any) -> Callable[[PerceptionFrame], None]:  # fmt: skip
    """``follow``, and then, for a frame whose image the recording kept, what perception saw
    in it (the projection picture's shapes) as the image's annotations."""

    def on_frame(frame: PerceptionFrame) -> None:
        if follow is not None:
            follow(frame)
        if recorder.last_image == frame.stamp:
            everyone = [p for person in frame.people for p in person.points.values()]
            shapes = projection_shapes(workplane, intrinsics, list(frame.people), everyone, frame.operator)
            recorder.annotations(frame.stamp, shapes)

    return on_frame


def projected(follow: Callable[[PerceptionFrame], None] | None, camera: CameraThread, workplane: Workplane,
              intrinsics: Any, viewer: Viewer, hz: float = 2.0) -> Callable[[PerceptionFrame], None]:  # fmt: skip
    """``follow``, and then, at most ``hz`` times a second, the frame's projection (skeletons,
    rays, hits) drawn on its colour image for the viewer (as the ROS gesturing node draws it)."""
    import cv2

    last = [-float("inf")]

    def on_frame(frame: PerceptionFrame) -> None:
        if follow is not None:
            follow(frame)
        if frame.stamp - last[0] < 1.0 / hz or camera.image is None:
            return
        last[0] = frame.stamp
        everyone = [p for person in frame.people for p in person.points.values()]
        drawn = draw_projection(np.ascontiguousarray(camera.image[:, :, ::-1]), workplane, intrinsics,
                                list(frame.people), everyone, operator=frame.operator)  # fmt: skip
        ok, jpeg = cv2.imencode(".jpg", drawn, [cv2.IMWRITE_JPEG_QUALITY, 75])
        if ok:
            viewer.image(jpeg.tobytes())

    return on_frame


def make_voice(name: str, clock: Any, sound: Path = Path("/dev/snd"), wav_dir: Path = Path("out/run/voice")) -> Voice:
    """The ``--voice``; espeak-ng without a sound device writes WAV files (and says where)."""
    try:
        if name == "espeak":
            if sound.exists():
                return EspeakVoice()
            print(f"--voice espeak: no sound device ({sound}); each line goes to a WAV file in {wav_dir}",
                  file=sys.stderr, flush=True)  # fmt: skip
            return EspeakVoice(wav_dir=wav_dir)
        if name == "pyttsx3":
            return Pyttsx3Voice()
    except FileNotFoundError as e:
        raise InputError(f"--voice {name}: {e}") from e
    return ConsoleVoice(clock)


def main(args: argparse.Namespace) -> int:
    if args.speech == "sim" and args.camera != "sim":
        raise InputError("--speech sim needs --camera sim (the simulated operator speaks and points)")
    if args.loop and not args.camera.startswith("folder:"):
        raise InputError(f"--loop: plays a recorded folder over and over (--camera folder:DIR), not {args.camera}")
    if args.camera == "sim" and args.objects:
        raise InputError(f"--objects {args.objects}: for a real camera; the simulated one (--camera sim) "
                         "detects the cell's own objects")  # fmt: skip
    if args.render and args.camera != "sim":
        raise InputError(f"--render: renders the simulated cell (--camera sim), not {args.camera}")
    if args.camera != "sim" and not args.workplane:
        raise InputError("--workplane is needed with a real camera (python -m app calibrate ... --out FILE)")
    record = None if args.record == "none" else Path(args.record) if args.record else default_path()
    if record is not None and record.suffix.lower() != ".mcap":
        raise InputError(f"--record {args.record}: expected an .mcap file, or none")
    cell = load_cell(args)
    if args.render and not isinstance(cell.perception.objects, ArucoObjectsConfig):
        raise InputError(f"--render: the rendered objects carry ArUco tags; {cell.source}'s perception.objects "
                         "reads none (expected detector: aruco)")  # fmt: skip
    workplane = Workplane.load(args.workplane) if args.workplane else None  # checked, and used
    start = time.monotonic()

    def clock() -> float:
        return time.monotonic() - start

    tick_clock = TickClock(clock)  # what the tree, its robot calls and the recording read: one time a tick
    events = EventLog(tick_clock, keep=LIVE_EVENTS)
    events.listeners.append(print_event)
    step = None
    perception: CameraThread | None = None
    on_line = None
    operator: InteractiveOperator | None = None
    if args.camera == "sim":
        error = pointing_for(args.pointing, args.hand, cell.operator.handedness)
        script: list[Say | Point] = []
        if args.speech == "sim":  # the demo's session, said and pointed by the simulated operator
            from app.sim.demo_script import script_for

            script, script_end = script_for(cell)
            source = ScriptSource(clock, script_end)
        operator = InteractiveOperator(cell, args.hand, error, script, np.random.default_rng(args.seed))
        # typed lines come from another thread: they wait at the gate for the tick (so do the frames)
        sim = SimulatedCell(cell, tick_clock, events, operator, rng=np.random.default_rng(args.seed),
                            workplane=workplane, gated=True, rendered=args.render)  # fmt: skip
        front, robot, step = sim.front, sim.robot, sim.step
        known = {*(o.id for o in cell.objects), *cell.areas}

        def on_line(text: str) -> str:
            """``@ID`` words point the simulated operator at an object or area (an unknown one
            is said and ignored: a typing mistake never ends the session)."""
            assert operator is not None
            words = text.split()
            for w in words:
                if w.startswith("@") and w[1:] in known:
                    operator.point(w[1:], clock())
                elif w.startswith("@"):
                    print(f"{w}: not an object or area of the cell ({', '.join(sorted(known))}); not pointed at",
                          file=sys.stderr, flush=True)  # fmt: skip
            return " ".join(w for w in words if not w.startswith("@"))
    else:
        assert workplane is not None
        from modalities.perception import build_detector, build_pose

        p = cell.perception
        detector = build_detector(parse_objects(args.objects, cell) if args.objects else p.objects)
        camera = open_camera(args.camera, paced=True, loop=args.loop)
        # the camera's and the recogniser's threads write through the gate
        front = assemble_front(
            cell, tick_clock, events, gated=True, workplane=workplane, intrinsics=camera.intrinsics,
            pose=build_pose(p.pose), detector=detector, detect_every=p.detect_every,
            localiser=ObjectLocaliser(camera.intrinsics, workplane_from_camera(cell, workplane)),
        )  # fmt: skip
        assert front.perception is not None
        world = World((), cell.areas)
        robot = SimulatedRobot(world, tick_clock, cell)

        def follow(frame: PerceptionFrame) -> None:  # the simulated robot's world follows what is seen
            world.see(frame.detections or ())

        perception = CameraThread(camera, front.perception, clock, events, on_frame=follow)
        perception.watch = SceneWatch.for_cell(cell, events, watch_objects=detector is not None).frame
    if args.speech != "sim":  # checked (a file that is no WAV is refused) before anything is written
        source = speech_source(args, cell, front.hear, on_line, lambda: speaker.expects_answer)
    recorder = None
    if record is not None:  # every check passed: from here on the run is recorded
        session = {"kind": "run", "name": f"run {args.camera} {args.speech}", "cell": cell.source}
        recorder = SessionRecorder(record, session, {"cell.yaml": Path(cell.source)}, images_hz=args.record_images,
                                   clock=tick_clock, epoch_ns=live_epoch_ns(tick_clock))  # fmt: skip
        if perception is not None:
            keep = recorder
            perception.on_image = lambda t, rgb: keep.image(t, rgb[..., ::-1], cell.camera.frame)
            if workplane is not None:
                perception.on_frame = annotated(perception.on_frame, keep, workplane, camera.intrinsics)
    assembled = assemble(front, robot=robot, voice=make_voice(args.voice, clock), recorder=recorder)
    speaker, learning, ports, tree = assembled.speaker, assembled.learning, assembled.ports, assembled.tree
    observer, gate = assembled.observer, front.gate
    assert gate is not None
    loop = TickLoop(tree, cell.dialogue.tick_hz, speaker.poll, step, admit=gate.admit, clock=tick_clock)
    idle_since: list[float | None] = [None]

    def finished() -> bool:
        now = clock()
        if args.seconds is not None and now >= args.seconds:
            return True
        if perception is not None and perception.ended.is_set() and events.of("error"):
            return True  # the camera or a model failed
        pointing = operator is not None and operator.pointing(now)
        quiet = source.ended.is_set() and not gate.waiting and not still_going(ports) and not speaker.busy \
            and not pointing  # fmt: skip
        if not quiet:
            idle_since[0] = None
            return False
        since = idle_since[0] = idle_since[0] if idle_since[0] is not None else now
        return now - since >= args.idle

    print(f"live run: camera {args.camera}, speech {args.speech}, robot {args.robot}, voice {args.voice}; "
          "Ctrl-C stops the robot and ends the run", file=sys.stderr, flush=True)  # fmt: skip
    with serving(args.viewer, cell, f"run {args.camera} {args.speech}") as shown:
        observer.sinks.extend(shown.sinks)
        if perception is not None and workplane is not None and shown.shows:
            perception.on_frame = projected(perception.on_frame, perception, workplane, camera.intrinsics, shown)
        interrupted = drive(loop, finished, tree, robot, speaker, events, perception, source)
        if recorder is not None:
            recorder.close()
            print(f"recording: {recorder.path} (python -m app replay {recorder.path})", file=sys.stderr)
    if args.save_operator:
        save_learned(learning, cell, Path(args.save_operator))
    done = [e for e in events.of("skill")]
    print(f"run ended after {clock():.1f} s: {_count(len(events.of('heard')), 'utterance')} heard, "
          f"{sum(e.fields['ok'] for e in done)} of {len(done)} skills done", file=sys.stderr)  # fmt: skip
    return 130 if interrupted else 0  # 130: ended by Ctrl-C, the shell's convention


def drive(loop: TickLoop, finished: Any, tree: Any, robot: Any, speaker: Speaker, events: EventLog,
          perception: CameraThread | None, source: Any) -> bool:  # fmt: skip
    """Runs the tick loop until ``finished``; Ctrl-C stops the robot first (True: interrupted),
    a bug stops it and is raised; perception is stopped in any case.

    A scripted source (typed lines, WAV files) starts once the camera's first frame has been
    through perception (its models loaded, the detector run once), however long that takes
    on a busy machine: "give me the screwdriver" is not said to a cell that has seen nothing
    yet. A microphone listens from the start (what is said meanwhile waits for the tick)."""
    if perception is not None:
        perception.start()
    try:
        if perception is not None and not isinstance(source, MicSource):
            while not (perception.first.wait(0.1) or perception.ended.is_set()):
                pass
        source.start()
        loop.run(until=finished)
    except KeyboardInterrupt:
        robot.stop()  # the robot first
        events.record("decision", stop=True, reason="Ctrl-C")
        for _ in range(3):  # the tree sees the skill end and logs it
            loop.tick()
        tree.interrupt()  # whatever still runs is cancelled
        robot.stop()
        speaker.stop()
        return True
    except Exception:  # a bug: reported by the command line's error path, never with the robot moving
        robot.stop()
        speaker.stop()
        raise
    finally:
        if perception is not None:
            perception.stopping.set()
            perception.ended.wait(timeout=5.0)  # a model torn down mid-frame at exit aborts the process
        close_speech(source)
    return False


def save_learned(learning: OperatorLearning | None, cell: CellConfig, path: Path) -> None:
    """``--save-operator``: what was learned, on top of the calibration the run started from."""
    if learning is None:
        print(f"--save-operator {path}: nothing written: the cell's snap.learn is off", file=sys.stderr)
        return
    counts = {arm: len(learning.labels(arm)) for arm in ("right", "left") if learning.labels(arm)}
    if not counts:
        print(f"--save-operator {path}: nothing written: no pick by pointing was confirmed", file=sys.stderr)
        return
    start = cell.calibration
    learned = learning.calibration(start.name if start is not None else "operator", start)
    learned.save(path, made_by="learned from the picks of python -m app run --save-operator")
    arms = ", ".join(f"{arm} arm from {n} pick{'s' if n > 1 else ''}" for arm, n in counts.items())
    print(f"operator: {path} ({arms}; python -m app run --calibration {path})", file=sys.stderr)


SPEECH_SHUTDOWN_S = 30.0  # the longest a decode under way may take to finish at exit


def close_speech(source: Any) -> None:
    """The speech source shut down in order: the recogniser's decode under way finishes
    before the interpreter frees its model (a Ctrl-C during Whisper's first decode crashed
    the process with a segfault). One that does not finish in ``SPEECH_SHUTDOWN_S`` is
    abandoned: the process ends at once (the robot is stopped already), never tearing the
    model down under it."""
    close = getattr(source, "close", None)
    if close is None or close(0.5):
        return
    print("run: waiting for the speech recogniser to finish its decode", file=sys.stderr, flush=True)
    if not close(SPEECH_SHUTDOWN_S):
        print("run: the recogniser did not finish; ending without tearing it down", file=sys.stderr, flush=True)
        sys.stdout.flush()
        os._exit(130)


class ScriptSource:
    """The simulated operator's script as the speech source: it has ended once its last line is due."""

    def __init__(self, clock: Any, end: float) -> None:
        self.clock, self.end = clock, end
        self.ended = threading.Event()

    def start(self) -> None:
        def watch() -> None:
            while self.clock() < self.end:
                time.sleep(0.1)
            self.ended.set()

        threading.Thread(target=watch, name="script", daemon=True).start()


def speech_source(args: argparse.Namespace, cell: CellConfig, hear: Hear, on_line: Any, answering: Answering) -> Any:
    kind, _, rest = args.speech.partition(":")
    if kind == "text":
        return TextSource(hear, on_line=on_line)
    from modalities.asr.engines import recogniser
    from modalities.asr.stop import StopSpotter

    engine = args.engine or cell.speech.engine
    if kind == "wav" and rest:
        files = [Path(p) for p in rest.split(",")]
        return WavSource(hear, recogniser(cell, engine, cell.speech.model), files, gap_s=args.gap,
                         stops=StopSpotter(cell), answering=answering)  # fmt: skip
    if kind == "mic":
        return MicSource(hear, recogniser(cell, engine, cell.speech.model), device=rest or None,
                         stops=StopSpotter(cell), answering=answering)  # fmt: skip
    raise InputError(f"--speech {args.speech!r}: expected text, wav:FILE[,FILE...], mic[:DEVICE] or sim")


def _count(n: int, noun: str) -> str:
    return f"{n} {noun}{'' if n == 1 else 's'}"


class _RenamedOption(argparse.Action):
    """``run --linger S``, the old name of ``--idle S``: taken as it, with one line saying so
    (on ``demo``, ``scenario`` and ``replay`` ``--linger`` keeps the viewer serving)."""

    def __call__(self, parser: argparse.ArgumentParser, namespace: argparse.Namespace, values: Any,
                 option_string: str | None = None) -> None:  # fmt: skip
        print(f"python -m app run: --linger is now --idle (taken as --idle {values})", file=sys.stderr)
        setattr(namespace, self.dest, values)


def add_parser(sub: Subparsers) -> None:
    """This command's options (``python -m app run --help``)."""
    run = add_command(sub, "run")
    run.add_argument("--camera", default="sim", help="realsense[:SERIAL], folder:DIR or sim (default: %(default)s)")
    run.add_argument("--render", action="store_true",
                     help="sim: the camera renders the physics cell and the cell's ArUco detector finds the "
                          "objects in its pixels (slower; people enter as keypoints)")  # fmt: skip
    run.add_argument("--loop", action="store_true",
                     help="folder:DIR: play the recording over and over (a short one)")  # fmt: skip
    run.add_argument(
        "--speech", default="text", help="text, wav:FILE[,FILE...], mic[:DEVICE] or sim (default: %(default)s)"
    )
    run.add_argument(
        "--robot",
        choices=["sim"],
        default="sim",
        help="the robot: sim (a ROS cell drives its robot through python -m app ros decision)",
    )
    run.add_argument("--voice", choices=["console", "espeak", "pyttsx3"], default="console",
                     help="how the cell speaks: printed, espeak-ng or pyttsx3 (WAV files without sound)")  # fmt: skip
    run.add_argument("--workplane", help="workplane YAML (needed with a real camera)")
    run.add_argument("--objects", help="real camera, instead of the cell's perception.objects: none, "
                     "aruco:DICT:ID=CLASS,... or yolo:MODEL:LAYOUT:LABEL=CLASS,...")  # fmt: skip
    run.add_argument("--hand", choices=["right", "left"], default="right", help="sim: the pointing hand")
    run.add_argument("--pointing", type=pointing_spec, default="paper",
                     help="sim: the pointing error: exact, paper or a pointing file")  # fmt: skip
    run.add_argument("--seed", type=at_least(0), default=0, help="sim: seed of every random generator")
    run.add_argument("--seconds", type=positive_number, help="end the run after this long")
    run.add_argument("--idle", type=non_negative_number, default=1.0, metavar="S",
                     help="end after S idle seconds, once the speech has ended and no task is left (nothing "
                          "heard and not taken, no question, no motion)")  # fmt: skip
    run.add_argument(
        "--linger", type=non_negative_number, dest="idle", action=_RenamedOption, metavar="S", help=argparse.SUPPRESS
    )  # run's --idle was called --linger, which keeps a viewer serving elsewhere
    run.add_argument("--gap", type=non_negative_number, default=4.0, help="wav: seconds between files")
    run.add_argument("--save-operator", metavar="FILE.yaml", type=new_file(".yaml", ".yml"),
                     help="at the end, what the cell learned of the operator's pointing (snap.learn) as an "
                          "operator file for --calibration (a new file: none is written over)")  # fmt: skip
    run.add_argument("--engine", choices=ENGINES, help="wav, mic: the recogniser (default: the cell's speech.engine)")
    run.add_argument(
        "--record",
        metavar="OUT.mcap|none",
        help="the session's recording (default: out/sessions/DATE-TIME.mcap; none: no recording)",
    )
    run.add_argument(
        "--record-images",
        type=non_negative_number,
        default=2.0,
        metavar="HZ",
        help="camera images kept in the recording per second (default %(default)s; 0: none)",
    )
    add_calibration_option(run)
    add_viewer_options(run, linger=False)
    run.add_argument("--cell", default=str(DEFAULT_CELL), help="cell file")
    run.set_defaults(run=main)
