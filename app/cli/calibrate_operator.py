"""`python -m app calibrate operator --name NAME (--sim | --camera SPEC --workplane FILE)`: the
operator's pointing calibration, asked aloud (:mod:`app.runtime.operator_calibration`), fitted
per arm and written to an operator file that ``run``, ``demo``, ``scenario`` and the cell
file (``operator.calibration``) take."""

from __future__ import annotations

import argparse
import dataclasses
import re
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

from app.cell import CellConfig
from app.cli.commands import add_subcommand
from app.cli.options import DEFAULT_CELL, Subparsers, at_least, output_file, pointing_spec, print_json
from app.errors import InputError
from app.runtime.operator_calibration import CalibrationDialogue
from app.sim.operator import pointing_for
from app.sim.operator_calibration import simulated
from skills.events import EventLog
from skills.speaker import Speaker

TICK_HZ = 10.0


def main(args: argparse.Namespace) -> int:
    cell = dataclasses.replace(CellConfig.load(args.cell), calibration=None)  # measured without any correction
    hands = ["right", "left"] if args.hand == "both" else [args.hand]
    out = Path(args.out) if args.out else Path("out/operators") / f"{_file_name(args.name)}.yaml"
    started = time.perf_counter()
    if args.sim and args.workplane:
        raise InputError("--workplane: for --camera; the simulated camera sees the cell's own board")
    if args.sim:
        errors = {h: pointing_for(args.pointing, h, cell.operator.handedness) for h in hands}
        dialogue = simulated(cell, errors, args.seed, voice=lambda clock: _voice(args.voice, clock), progress=_progress)
    else:
        dialogue = _live(cell, hands, args)
    try:
        calibration = dialogue.fit(args.name)
    except ValueError as exc:
        raise InputError(f"calibrate operator: {exc}; nothing written") from exc
    calibration.save(out)
    before = _before(dialogue)
    if args.annotate:
        from app.runtime.annotation import draw_operator_calibration
        from app.runtime.images import write_image

        gestures = {arm: (g.spots, g.means) for arm, g in dialogue.collected.items()}
        fixes = {arm: c.correct for arm, c in calibration.arms.items()}
        write_image(args.annotate, draw_operator_calibration(cell.board.size, gestures, fixes))
    if args.json:
        print_json({"file": str(out), "arms": {arm: _arm(c, before.get(arm)) for arm, c in calibration.arms.items()}})
        return 0
    print(f"calibrated {args.name} in {time.perf_counter() - started:.1f} s: {out}")
    for arm, c in calibration.arms.items():
        print(f"  {arm} arm: {c.model} correction; error at the spots {before.get(arm, float('nan')):.1f} cm "
              f"before, {c.residual_cm:.1f} cm after (each spot fitted without it); spread left "
              f"{c.pointing.gesture_sd_m * 100:.1f} cm")  # fmt: skip
        print("    " + "  ".join(f"({s.at[0]:.2f}, {s.at[1]:.2f}) {s.residual_cm:.1f}" for s in c.spots))
    if args.annotate:
        print(f"picture: {args.annotate}")
    print(f"use it: python -m app run ... --calibration {out}  (or operator.calibration in the cell file)")
    return 0


def _file_name(name: str) -> str:
    slug = re.sub(r"[^a-z0-9_-]+", "_", name.strip().lower()).strip("_")
    if not slug:
        raise InputError(f"--name {name!r}: expected a name with letters or digits")
    return slug


def _arm(c: Any, before_cm: float | None) -> dict[str, Any]:
    return {"model": c.model, "before_cm": None if before_cm is None else round(before_cm, 3),
            "residual_cm": round(c.residual_cm, 3), "gesture_sd_cm": round(c.pointing.gesture_sd_m * 100, 3),
            "spots": [{"at": list(s.at), "residual_cm": s.residual_cm} for s in c.spots]}  # fmt: skip


def _before(dialogue: CalibrationDialogue) -> dict[str, float]:
    """Per arm, the mean distance of the held gestures from their spots, uncorrected (cm)."""
    out = {}
    for arm, g in dialogue.collected.items():
        d = [np.hypot(m[0] - s[0], m[1] - s[1]) for s, ms in zip(g.spots, g.means, strict=True) for m in ms]
        if d:
            out[arm] = float(np.mean(d)) * 100
    return out


def _live(cell: CellConfig, hands: list[str], args: argparse.Namespace) -> CalibrationDialogue:
    """The dialogue with a person at a real (or recorded) camera, on the monotonic clock."""
    from app.runtime.assembly import assemble_front
    from app.runtime.camera_thread import CameraThread
    from app.runtime.cameras import open_camera
    from app.runtime.scene_watch import SceneWatch
    from modalities.perception import build_pose
    from modalities.workplane import Workplane

    if not args.workplane:
        raise InputError("--workplane is needed with --camera (python -m app calibrate aruco ... --out FILE)")
    workplane = Workplane.load(args.workplane)
    camera = open_camera(args.camera, paced=True)
    start = time.monotonic()

    def clock() -> float:
        return time.monotonic() - start

    events = EventLog(clock)
    front = assemble_front(cell, clock, events, workplane=workplane, intrinsics=camera.intrinsics,
                           pose=build_pose(cell.perception.pose))  # fmt: skip
    assert front.perception is not None
    inputs = front.inputs
    thread = CameraThread(camera, front.perception, clock, events)
    thread.watch = SceneWatch.for_cell(cell, events, watch_objects=False).frame  # "nobody seen for 3 s: ..."
    events.listeners.append(lambda e: print(f"  {e.fields['text']}", file=sys.stderr, flush=True)
                            if e.kind == "notice" else None)  # fmt: skip
    speaker = Speaker(_voice(args.voice, clock), events)
    dialogue = CalibrationDialogue(inputs, speaker, clock, events, hands)
    thread.start()
    try:
        while not dialogue.step():
            speaker.poll()
            if thread.ended.is_set():
                errors = events.of("error")
                why = errors[-1].fields.get("message", "it ended") if errors else "it ended"
                raise InputError(f"--camera {args.camera}: {why} before the calibration was done "
                                 f"({dialogue.asked} of {len(dialogue.asks)} gestures asked)")  # fmt: skip
            time.sleep(1 / TICK_HZ)
    finally:
        thread.stopping.set()
    return dialogue


def _progress(dialogue: CalibrationDialogue, now: float) -> None:
    if dialogue.asked % 12 == 0:  # every third target
        print(f"  {now:.0f} s: {dialogue.asked}/{len(dialogue.asks)} gestures asked", file=sys.stderr, flush=True)


def _voice(name: str, clock: Any) -> Any:
    from app.cli.run import make_voice

    return make_voice(name, clock)


def add_parser(cal: Subparsers) -> None:
    """``python -m app calibrate operator``'s options (a method of ``calibrate``)."""
    operator = add_subcommand(cal, "operator", "an operator's pointing: they point at 9 printed targets, asked aloud")
    operator.add_argument("--name", required=True, help="the operator's name (the file's default name)")
    source = operator.add_mutually_exclusive_group(required=True)
    source.add_argument("--sim", action="store_true", help="the simulated operator (the paper's pointing error)")
    source.add_argument("--camera", help="realsense[:SERIAL] or folder:DIR (a recorded RGB-D folder)")
    operator.add_argument("--workplane", help="--camera: the workplane YAML (from calibrate aruco|corners)")
    operator.add_argument("--hand", choices=["right", "left", "both"], default="both",
                          help="the arms to calibrate (default: %(default)s)")  # fmt: skip
    operator.add_argument("--seed", type=at_least(0), default=0, help="--sim: seed of every random generator")
    operator.add_argument("--pointing", type=pointing_spec, default="paper",
                          help="--sim: the operator's pointing error: exact, paper or a pointing file")  # fmt: skip
    operator.add_argument("--voice", choices=["console", "espeak", "pyttsx3"], default="console",
                          help="how the prompts are said (default: %(default)s)")  # fmt: skip
    operator.add_argument("--out", type=output_file(".yaml", ".yml"),
                          help="operator file to write (default: out/operators/NAME.yaml)")  # fmt: skip
    operator.add_argument("--cell", default=str(DEFAULT_CELL), help="cell file (default: %(default)s)")
    operator.add_argument("--annotate", type=output_file(".png", ".jpg", ".jpeg"), metavar="OUT.png",
                          help="write a picture: the targets, each careful gesture before and after")  # fmt: skip
    operator.add_argument("--json", action="store_true", help="print the result as JSON")
    operator.set_defaults(run=main)
