"""`python -m app bench BENCH [options]`: benchmarks that print figures, each with its own
options (``python -m app bench BENCH --help``)."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

from app.cell import CellConfig
from app.cli.commands import add_command, add_subcommand
from app.cli.options import (
    DEFAULT_CELL,
    Subparsers,
    add_markdown_option,
    at_least,
    non_negative_number,
    print_json,
    written,
)
from app.errors import InputError
from modalities.asr.settings import ENGINES


def refinery(args: argparse.Namespace) -> int:
    from app.bench import refinery_bench

    cell = CellConfig.load(args.cell)
    if not args.json:
        print(
            f"timing the refinery and the reference's per-frame path, interleaved, {args.frames} frames x 5, "
            "then their accuracy under five conditions ...",
            flush=True,
        )
    result = refinery_bench.run(cell, frames=args.frames)
    if args.json:
        print_json(result)
        return 0
    w, h = result["image"]
    print(f"refinery, one person, two arms, {w}x{h} depth, one core, CPU time per frame "
          f"(median of {result['repeats']} interleaved rounds of {result['frames']} frames):")  # fmt: skip
    print(f"  ours                 {result['us_per_frame']:8.1f} us/frame (goal <= {result['goal_us_per_frame']:.0f})")
    print(f"  the reference's path {result['reference_us_per_frame']:8.1f} us/frame")
    print(f"  ratio                {result['speedup']:8.1f} x   (clean frames: the two agree within "
          f"{result['clean_agreement_m'] * 1000:.1f} mm)")  # fmt: skip
    print(f"accuracy, right arm pointing: wrong frames (published > {result['wrong_m'] * 100:.0f} cm off, or "
          "published after the arm came down) / published frames:")  # fmt: skip
    print(f"  {'condition':16s} {'ours':>12s} {'reference':>12s}")
    for condition, a in result["accuracy"].items():
        ours, ref = (f"{a['wrong'][k]}/{a['published'][k]}" for k in ("ours", "reference"))
        print(f"  {condition:16s} {ours:>12s} {ref:>12s}   of {a['frames']} frames")
    return 0


def scenarios(args: argparse.Namespace) -> int:

    from app.bench.scenario_bench import run_all
    from app.cli.options import ROOT

    default = [ROOT / "tests" / "scenarios"]
    folders = [Path(f) for f in args.folder] if args.folder else default
    missing = [str(f) for f in folders if not f.is_dir()]
    if missing:
        raise InputError(f"--folder {', '.join(missing)}: no such folder")
    empty = [str(f) for f in folders if not any(f.glob("*.yaml"))]
    if empty:
        raise InputError(f"--folder {', '.join(empty)}: no scenario files (*.yaml) in it")
    result = run_all(folders, rounds=args.rounds, progress=_progress(args.json))
    if args.json:
        print_json(result)
        return 0
    where = ", ".join(str(f.resolve().relative_to(ROOT)) if f.resolve().is_relative_to(ROOT) else str(f)
                      for f in folders)  # fmt: skip
    goals = f"{result['goal_speedup']:.0f}x real time, {result['goal_bystander_speedup']:.0f}x with bystanders"
    print(f"scenarios of {where}, simulated time vs CPU time (median of {result['rounds']} interleaved rounds; "
          f"goal: {goals}):")  # fmt: skip
    width = max((len(r["scenario"]) for r in result["scenarios"]), default=0)
    for r in result["scenarios"]:
        status = "passed" if r["passed"] else "FAILED"
        people = f"  {r['bystanders']} bystander(s)" if r["bystanders"] else ""
        print(f"  {r['scenario']:{width}s} {r['simulated_s']:5.1f} s in {r['cpu_s']:6.3f} s CPU  {r['speedup']:5.0f}x"
              f"  (wall {r['wall_speedup']:4.0f}x)  {status}{people}")  # fmt: skip
    crowded = result["slowest_bystander_speedup"]
    print(
        f"  all: {result['simulated_s']:.0f} s in {result['cpu_s']:.2f} s of CPU, {result['speedup']:.0f}x "
        f"(wall {result['wall_s']:.2f} s, {result['wall_speedup']:.0f}x); slowest {result['slowest_speedup']:.0f}x"
        + ("" if crowded is None else f", slowest with bystanders {crowded:.0f}x")
    )
    return 0


def startup(args: argparse.Namespace) -> int:
    from app.bench import startup_bench
    from app.cli.options import ROOT

    result = startup_bench.run(ROOT, rounds=args.rounds, progress=_progress(args.json))
    if args.json:
        print_json(result)
        return 0
    print(f"start-up, each command in a fresh interpreter, median of {result['rounds']} interleaved rounds "
          f"(goal: under {result['goal_s']} s):")  # fmt: skip
    width = max(len(r["command"]) for r in result["commands"])
    for r in result["commands"]:
        print(f"  python -m app {r['command']:{width}s}  {r['wall_s']:5.2f} s wall, {r['cpu_s']:5.2f} s CPU")
    met = "met" if result["slowest_wall_s"] < result["goal_s"] else "NOT met"
    print(f"  slowest {result['slowest_wall_s']:.2f} s: {met}")
    return 0


def _progress(quiet: bool, verb: str = "") -> Callable[[str], None]:
    """What a benchmark says it is doing, on stderr (nothing with ``--json``)."""

    def progress(label: str) -> None:
        if not quiet:
            print(f"  {verb}{label} ...", file=sys.stderr, flush=True)

    return progress


def pose(args: argparse.Namespace) -> int:
    from app.bench import pose_bench

    cell = CellConfig.load(args.cell)
    frames = args.frames
    result = pose_bench.run(cell, frames=frames, progress=_progress(args.json, "timing "))
    if args.json:
        print_json(result)
        return 0
    print(f"pose (BlazePose on LiteRT) + refinery, a photograph of one person, {frames} frames, best of 3:")
    for r in result["runs"]:
        w, h = r["size"]
        print(f"  {w}x{h}, {r['threads']} thread(s): {r['fps']:6.1f} fps ({r['ms_per_frame']:.1f} ms/frame; "
              f"detector {r['detector_ms']:.1f} ms when it runs, landmarks {r['landmark_ms']:.1f} ms)")  # fmt: skip
    print("several people + refinery (copies of the photograph side by side, 1280x720, 2 threads, max_people 3; "
          "the operator's landmarks on every frame, a bystander's every N-th):")  # fmt: skip
    for r in result["people_runs"]:
        seen = f"{r['people']} in the image, {r['tracked']} tracked, N = {r['bystander_every']}"
        cost = f"{r['ms_per_frame']:.1f} ms/frame, {r['cpu_ms_per_frame']:.1f} ms of CPU"
        print(f"  {seen}: {r['fps']:6.1f} fps ({cost}; {r['poses_per_frame']:.2f} landmark passes a frame)")
    policy = result["policy"]
    print(f"the operator policy with bystanders every {policy['bystander_every']} frames, against everyone on every "
          f"frame (the scenarios with bystanders): {policy['mistakes']} of {policy['frames']} frames chose another "
          "operator")  # fmt: skip
    for r in policy["scenarios"]:
        outcome = "passed" if r["passed"] else "FAILED"
        print(f"  {r['scenario']:34s} {r['mistakes']:3d} of {r['frames']:4d} frames  {outcome}")
    print(
        f"  goal: {result['goal_fps']:.0f} fps at 640x480 on two threads: "
        f"{'met' if result['fps_640x480'] >= result['goal_fps'] else 'NOT met'}; "
        f"{result['goal_fps']:.0f} fps at 1280x720 with three people, all tracked: "
        f"{'met' if result['fps_three_people'] >= result['goal_fps'] and result['three_tracked'] else 'NOT met'}"
    )
    return 0


def asr(args: argparse.Namespace) -> int:
    from app.bench import asr_bench
    from app.sim import voices
    from modalities.asr.engines import recogniser

    cell = CellConfig.load(args.cell)
    names = args.engines.split(",") if args.engines else ["whisper", "sphinx"]
    for name in names:
        if name not in ENGINES:
            raise InputError(f"--engines {args.engines!r}: {name!r} is not one of {', '.join(ENGINES)}")
    engines = {name: recogniser(cell, name, cell.speech.model) for name in names}
    result = asr_bench.run(cell, engines, seed=args.seed, per_voice=args.per_voice, quick=args.quick,
                           progress=_progress(args.json))  # fmt: skip
    if args.json:
        print_json(result)
        return 0
    goal = result["goal"]

    def pct(x: float | None) -> str:
        return "  -  " if x is None else f"{x * 100:5.1f}"

    skipped = result["skipped_synthesisers"]
    print(
        f"speech on {result['clips']} clips (voices: tuning and held out; conditions: "
        f"{', '.join(voices.CONDITIONS)})" + (f"; not installed: {', '.join(skipped)}" if skipped else "")
    )
    header = "".join(f"{n:>12s}" for n in names)
    print(f"  {'':34s}{header}   goal")
    rows = [("intents right, %", "intents_right", f">= {goal['intents_right'] * 100:.0f}"),
            ("  held-out voices", "intents_right_held_out", ""), ("  tuning voices", "intents_right_tuning", ""),
            ("wrong intent, %", "wrong_intent", f"<= {goal['wrong_intent'] * 100:.0f}"),
            ("  a motion not meant, unasked", "wrong_motion_unasked", ""),
            ("  a stop instead (safe)", "stop_instead", ""),
            ("asked back (unsure motion), %", "asked_back", ""),
            ("stops heard (with the detector), %", "stop_recall", f">= {goal['stop_recall_20_db'] * 100:.1f}"),
        ]  # fmt: skip
    for label, key, want in rows:
        print(f"  {label:34s}" + "".join(f"{pct(result['engines'][n][key]):>12s}" for n in names) + f"   {want}")
    for c in voices.CONDITIONS:
        want = f">= {goal['intents_right_10_db'] * 100:.0f}" if c == "10 dB" else ""
        print(f"    {c:32s}" + "".join(f"{pct(result['engines'][n]['by_condition'][c]):>12s}" for n in names)
              + f"   {want}")  # fmt: skip
    kinds = list(result["engines"][names[0]]["by_kind"])
    for k in kinds:
        print(f"    {k:32s}" + "".join(f"{pct(result['engines'][n]['by_kind'][k]):>12s}" for n in names))
    print(f"  {'motion from chit-chat and sounds':34s}" + "".join(
        f"{result['engines'][n]['motion_from_other']:>7d}/{result['engines'][n]['other_inputs']:<4d}" for n in names)
          + "   0")  # fmt: skip
    print(f"  {'  asked back instead':34s}" + "".join(
        f"{result['engines'][n]['asked_back_from_other']:>7d}/{result['engines'][n]['other_inputs']:<4d}"
        for n in names))  # fmt: skip
    print(
        f"  {'median s per clip':34s}" + "".join(f"{result['engines'][n]['median_s_per_clip']:>12.3f}" for n in names)
    )

    def timed(n: str, mode: str, key: str) -> str:
        x = result["engines"][n]["microphone_path"][mode][key]
        return f"{'-' if x is None else f'{x:.3f}':>12s}"

    print(f"  {'end of speech -> intent (live), s':34s}" + "".join(timed(n, "drafts", "median_s") for n in names)
          + f"   <= {goal['end_of_speech_to_intent_s']}")  # fmt: skip
    print(f"  {'  95th percentile':34s}" + "".join(timed(n, "drafts", "p95_s") for n in names))
    print(f"  {'  waiting for the final cut':34s}" + "".join(timed(n, "waiting", "median_s") for n in names))
    print(f"  {'real-time factor':34s}" + "".join(f"{result['engines'][n]['real_time_factor']:>12.3f}" for n in names))
    for n in names:
        false = result["engines"][n]["false_commands"]
        motions = result["engines"][n]["false_motions"]
        print(f"  {n}: {len(false)} commands from chit-chat and sounds, {len(motions)} motions not meant "
              f"(each input, what was heard, what it became):")  # fmt: skip
        for f in false:
            asked = " (asked back)" if f["asked_back"] else ""
            print(f"    not for the cell: {f['input']!r} ({f['voice']}, {f['condition']}) heard {f['heard']!r} "
                  f"-> {f['command']}{asked}")  # fmt: skip
        for f in motions:
            print(f"    meant {f['meant']}: {f['input']!r} ({f['voice']}, {f['condition']}) heard {f['heard']!r} "
                  f"-> {f['command']}")  # fmt: skip
    st = result["stop_detector"]
    print(f"  stop detector: recall {pct(st['recall'])} % (held out {pct(st['recall_held_out'])} %, clean to 20 dB "
          f"{pct(st['recall_20_db_or_better'])} %; goal >= {goal['stop_recall_20_db'] * 100:.1f}), latency median "
          f"{st['latency_s_median']} s, p95 {st['latency_s_p95']} s (goal <= {goal['stop_latency_s']}), "
          f"false stops {st['false_stops']} ({st['false_stops_per_hour']} per hour of other speech; held-out voices "
          f"{st['false_stops_per_hour_held_out']}, commands {st['false_stops_per_hour_commands']}, sentences with "
          f"top/shop/laptop {st['false_stops_per_hour_traps']}; goal < 1), "
          f"real-time factor {st['real_time_factor']}")  # fmt: skip
    print("    by word: " + ", ".join(f"{w} {pct(r)} %" for w, r in st["recall_by_word"].items()))
    print(
        "    by word, held-out voices: "
        + ", ".join(f"{w} {pct(r)} %" for w, r in st["recall_by_word_held_out"].items())
    )
    for m in st["missed"][:8]:
        print(f"    missed {m['said']!r} ({m['voice']}, {m['condition']})")
    for f in st["false_stop_examples"][:8]:
        print(f"    false stop in {f['said']!r} ({f['voice']}): spotted {', '.join(map(str, f['spotted']))}")
    return 0


def soak(args: argparse.Namespace) -> int:
    from app.bench import soak as soak_bench

    cell = CellConfig.load(args.cell)
    if not args.json:
        print(f"soak: {args.sessions} random sessions of seed {args.seed} on {cell.name}, the invariants checked "
              f"every tick, then a {args.long_s:.0f} s session for memory ...", flush=True)  # fmt: skip
    result = soak_bench.soak(cell, args.sessions, args.seed, start=args.start, long_s=args.long_s, jobs=args.jobs,
                             progress=_progress(args.json))  # fmt: skip
    failed = any(result["violations"].values())
    if args.json:
        print_json(result)
        return 1 if failed else 0
    print(f"{result['sessions']} sessions, {result['simulated_s']:.0f} s simulated in {result['wall_s']:.0f} s "
          f"({result['sessions_per_s']:.2f} sessions/s)")  # fmt: skip
    memory = result["memory"]
    if memory:
        print(f"long session: {memory['long_session_s']:.0f} s simulated, live objects {memory['live_objects']}")
    print("violations:")
    for invariant, count in result["violations"].items():
        print(f"  {invariant:24s} {count}")
    for e in result["examples"][:10]:
        rerun = "" if e["session"] == "long" else f"  (alone: --seed {args.seed} --start {e['session']} --sessions 1)"
        print(f"  session {e['session']} at {e['t']:.2f} s, {e['invariant']}: {e['detail']}{rerun}")
    print("no violation" if not failed else "VIOLATIONS found")
    return 1 if failed else 0


def learning(args: argparse.Namespace) -> int:
    from app.bench import learning_bench

    cell = CellConfig.load(args.cell)
    result = learning_bench.run(cell, args.seeds, progress=_progress(args.json))
    if args.json:
        print_json(result)
        return 0
    print(f"twelve picks by pointing per session on {cell.name}, {args.seeds} sessions a row:")
    print(f"  {'pointing':8s} {'hand':5s} {'learning':8s} {'first asked':>11s} {'asked from 6th':>14s} "
          f"{'wrong':>7s} {'not picked':>10s}")  # fmt: skip
    for r in result["rows"]:
        print(f"  {r['pointing']:8s} {r['hand']:5s} {'on' if r['learn'] else 'off':8s} "
              f"{r['first_asked']:>5d} of {r['sessions']:<2d} {r['asked_from_6th'] * 100:13.0f}% "
              f"{r['wrong']:>3d}/{r['picks']:<3d} {r['not_picked']:>10d}")  # fmt: skip
    return 0


def viewer(args: argparse.Namespace) -> int:
    from app.bench import viewer_bench

    cell = CellConfig.load(args.cell)
    if not args.json:
        print("the demo's session four ways (plain, tick records, a viewer with a polling page, a recording), "
              "interleaved, 3 rounds; then a recording's size ...", flush=True)  # fmt: skip
    result = viewer_bench.run(cell, progress=(lambda line: None) if args.json else print)
    if args.json:
        print_json(result)
        return 0
    print(
        f"cost of a tick (the tree and its post-tick handlers; the tick period is {result['tick_period_ms']:.0f} ms):"
    )
    for mode, t in result["per_tick"].items():
        print(f"  {mode:14s} {t['mean_ms']:7.3f} ms mean, {t['p95_ms']:7.3f} ms p95  (+{t['added_ms']:.3f} ms)")
    rec = result["recording"]
    image = rec["image"]
    print(
        f"recording size: {rec['without images']['mb_per_minute']:.2f} MB per minute without images, "
        f"{rec['with images']['mb_per_minute']:.2f} MB per minute with {image['width']}x{image['height']} "
        f"JPEG images at {image['hz']:g} Hz"
    )
    return 0


def ros_restarts(args: argparse.Namespace) -> int:
    from app.ros import bench as ros_bench

    result = ros_bench.restarts(args.runs, progress=_progress(args.json))
    if args.json:
        print_json(result)
        return 0
    print(f"{len(result['runs'])} master restarts, each mid-scenario: every node's exit code")
    for r in result["runs"]:
        codes = ", ".join(f"{name} {code}" for name, code in r["codes"].items())
        print(f"  run {r['run']:2d}: {codes}; all ended {r['ended_s']:.1f} s after the restart"
              + (f"; tracebacks: {', '.join(r['tracebacks'])}" if r["tracebacks"] else ""))  # fmt: skip
    print("no traceback, no crash" if result["clean"] else "TRACEBACKS or crashes found")
    return 0 if result["clean"] else 1


def ros_stop(args: argparse.Namespace) -> int:
    from app.ros import bench as ros_bench

    result = ros_bench.stop_latency(args.runs, progress=_progress(args.json))
    if args.json:
        print_json(result)
        return 0
    print(f"{result['stops']} stops said during a pick, {result['cancelled']} cancel requests seen:")
    if result["median_ms"] is not None:
        print(f"  from the stop transcript to the robot's cancel: median {result['median_ms']:.0f} ms, "
              f"max {result['max_ms']:.0f} ms")  # fmt: skip
    return 0 if result["cancelled"] == result["stops"] == args.runs else 1


def robot(args: argparse.Namespace) -> int:
    from app.bench import robot_bench

    result = robot_bench.measure(CellConfig.load(args.cell), args.stops, args.seed, progress=_progress(args.json))
    if args.json:
        print_json(result)
        return 0
    for skill in ("pick", "place"):
        d = result[f"{skill}_s"]
        if d["n"]:
            print(f"{skill}: {d['n']} done, {d['min']:.1f} to {d['max']:.1f} s, median {d['median']:.1f} s "
                  "(from the trajectories)")  # fmt: skip
    for failure in result["failures"]:
        print(f"  failed: {failure}")
    travel = result["stop_travel_m"]
    if travel["n"]:
        print(f"the hand after a stop: {travel['n']} stops while moving, travelled median "
              f"{travel['median'] * 1000:.0f} mm, max {travel['max'] * 1000:.0f} mm, then held")  # fmt: skip
    print(f"physics: {result['step_rate_hz']:.0f} steps per CPU second while moving; "
          f"{result['cpu_per_simulated_s'] * 1000:.1f} ms of CPU per simulated second")  # fmt: skip
    return 0 if not result["failures"] else 1


def render(args: argparse.Namespace) -> int:
    from app.bench import render_bench

    result = render_bench.measure(CellConfig.load(args.cell), args.frames, progress=_progress(args.json))
    if args.json:
        print_json(result)
        return 0
    for r in result["rates"]:
        print(f"rendered camera {r['size'][0]}x{r['size'][1]}: {r['fps']:.1f} frames/s, "
              f"{r['cpu_ms_per_frame']:.0f} ms of CPU a frame")  # fmt: skip
    errors = result["calibration_error_mm"]
    print(f"workplane from 3 rendered frames ({result['calibration_method']}): corners within "
          f"{max(errors.values()):.1f} mm of the true board (" + ", ".join(f"{k} {v:.1f}" for k, v in errors.items())
          + ")")  # fmt: skip
    found = result["objects_found"]
    print(f"objects found in the pixels by the cell's detector: {found['ready']} of {result['tagged']} tagged with "
          f"the Panda at rest (READY), {found['parked']} with it parked out of the camera's way (PARKED)")  # fmt: skip
    return 0


def add_parser(sub: Subparsers) -> None:
    """``python -m app bench BENCH``: one sub-command per benchmark, each with its own options
    (an option of another bench is refused, naming it)."""
    bench = add_command(sub, "bench")
    benches = bench.add_subparsers(dest="what", required=True, metavar="BENCH")

    def add(name: str, run: Callable[[argparse.Namespace], int], help: str, cell: bool = True) -> Any:
        b = add_subcommand(benches, name, help)
        if cell:
            b.add_argument("--cell", default=str(DEFAULT_CELL), help="cell file")
        b.add_argument("--json", action="store_true", help="print JSON")
        add_markdown_option(b, f"bench {name}")
        b.set_defaults(run=written(run, lambda args: f"bench {args.what}", ["bench", name]))
        return b

    b = add("refinery", refinery, "the refinery's time per frame and accuracy against the reference's")
    b.add_argument("--frames", type=at_least(1), default=3000, help="frames timed")
    b = add("scenarios", scenarios, "every scenario's simulated time against CPU time", cell=False)
    b.add_argument("--folder", action="append",
                   help="a folder of scenario files (repeat for several; default: tests/scenarios)")  # fmt: skip
    b.add_argument("--rounds", type=at_least(1), default=3, help="rounds over all scenarios (medians are printed)")
    b = add("pose", pose, "frames per second of pose estimation plus the refinery")
    b.add_argument("--frames", type=at_least(1), default=100, help="frames timed per run")
    b = add("asr", asr, "the recognisers and the stop detector on voices they were never tuned on")
    b.add_argument("--quick", action="store_true", help="two voices, one condition each")
    b.add_argument("--engines", help="comma-separated recognisers side by side (default: whisper,sphinx)")
    b.add_argument("--per-voice", type=at_least(1), default=2, help="conditions drawn per phrase and voice")
    b.add_argument("--seed", type=at_least(0), default=0, help="the seed of the clips' conditions and noise")
    b = add("soak", soak, "invariants checked on random sessions")
    b.add_argument("--sessions", type=at_least(1), default=100, help="random sessions")
    b.add_argument("--seed", type=at_least(0), default=0, help="the seed of the sessions")
    b.add_argument("--start", type=at_least(0), default=0, help="the first session's number")
    b.add_argument("--jobs", type=at_least(1), default=1,
                   help="processes running sessions side by side (the same results)")  # fmt: skip
    b.add_argument("--long", type=non_negative_number, default=600.0, dest="long_s",
                   help="simulated seconds of the long session that checks memory (0: none)")  # fmt: skip
    add("viewer", viewer, "what the viewer and the recorder cost a session")
    b = add("ros-restarts", ros_restarts, "master restarts on a real roscore: every node's exit code", cell=False)
    b.add_argument("--runs", type=at_least(1), default=10, help="restarts")
    b = add("ros-stop", ros_stop, "stop latency over ROS: the stop transcript to the robot's cancel", cell=False)
    b.add_argument("--runs", type=at_least(1), default=20, help="stops, each during a pick")
    b = add("robot", robot, "the simulated Panda: skill durations, the hand's travel after a stop, physics cost")
    b.add_argument("--stops", type=at_least(1), default=20, help="stops, each during a pick")
    b.add_argument("--seed", type=at_least(0), default=0, help="the seed of the stops' targets and moments")
    b = add("render", render, "the rendered camera: frames per second, calibration error, objects in view")
    b.add_argument("--frames", type=at_least(1), default=10, help="frames timed per size")
    b = add("startup", startup, "how long --help and short commands take to start", cell=False)
    b.add_argument("--rounds", type=at_least(1), default=5, help="rounds over the commands (medians are printed)")
    b = add("learning", learning, "questions asked with and without learning the operator's pointing")
    b.add_argument("--seeds", type=at_least(1), default=4, help="sessions per row")
