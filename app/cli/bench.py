"""`python -m app bench refinery [--json]`."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable

from app.bench import refinery_bench
from app.cell import CellConfig
from app.cli import print_json
from app.cli.errors import InputError


def main(args: argparse.Namespace) -> int:
    if args.what == "scenarios":
        return scenarios(args)
    if args.what == "pose":
        return pose(args)
    if args.what == "asr":
        return asr(args)
    if args.what == "soak":
        return soak(args)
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
    print(f"refinery, one person, two arms, {w}x{h} depth, one core:")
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
    from pathlib import Path

    from app.bench.scenario_bench import run_all
    from app.cli import ROOT

    default = [ROOT / "tests" / "scenarios"]
    folders = [Path(f) for f in args.folder] if args.folder else default
    missing = [str(f) for f in folders if not f.is_dir()]
    if missing:
        raise InputError(f"--folder {', '.join(missing)}: no such folder")
    empty = [str(f) for f in folders if not any(f.glob("*.yaml"))]
    if empty:
        raise InputError(f"--folder {', '.join(empty)}: no scenario files (*.yaml) in it")
    result = run_all(folders)
    if args.json:
        print_json(result)
        return 0
    where = ", ".join(map(str, folders))
    print(f"scenarios of {where}, simulated time vs wall time (goal: {result['goal_speedup']:.0f}x real time):")
    for r in result["scenarios"]:
        status = "passed" if r["passed"] else "FAILED"
        print(
            f"  {r['scenario']:24s} {r['simulated_s']:6.1f} s in {r['wall_s']:6.3f} s  {r['speedup']:6.0f}x  {status}"
        )
    print(
        f"  all: {result['simulated_s']:.0f} s in {result['wall_s']:.2f} s, {result['speedup']:.0f}x "
        f"(slowest {result['slowest_speedup']:.0f}x)"
    )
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
    frames = min(args.frames, 100)
    result = pose_bench.run(cell, frames=frames, progress=_progress(args.json, "timing "))
    if args.json:
        print_json(result)
        return 0
    print(f"pose (BlazePose on LiteRT) + refinery, a photograph of one person, {frames} frames, best of 3:")
    for r in result["runs"]:
        w, h = r["size"]
        print(f"  {w}x{h}, {r['threads']} thread(s): {r['fps']:6.1f} fps ({r['ms_per_frame']:.1f} ms/frame; "
              f"detector {r['detector_ms']:.1f} ms when it runs, landmarks {r['landmark_ms']:.1f} ms)")  # fmt: skip
    print("several people (copies of the photograph side by side, 1280x720, 2 threads, max_people 3):")
    for r in result["people_runs"]:
        seen = f"{r['people']} in the image, {r['tracked']} tracked"
        print(f"  {seen}: {r['fps']:6.1f} fps ({r['ms_per_frame']:.1f} ms/frame)")
    print(
        f"  goal: {result['goal_fps']:.0f} fps at 640x480 on two threads: "
        f"{'met' if result['fps_640x480'] >= result['goal_fps'] else 'NOT met'}"
    )
    return 0


def asr(args: argparse.Namespace) -> int:
    from app.bench import asr_bench
    from modalities.asr.sphinx import SphinxRecogniser

    cell = CellConfig.load(args.cell)
    result = asr_bench.run(cell, SphinxRecogniser(cell), quick=args.quick, progress=_progress(args.json))
    if args.json:
        print_json(result)
        return 0
    goal = result["goal"]
    print(f"speech recognition (pocketsphinx, the cell's grammar) on {result['utterances']} utterances synthesised "
          f"with espeak-ng ({', '.join(result['voices'])}; {result['speeds_wpm']} words/min; noise at "
          f"{result['snr_db']:.0f} dB SNR):")  # fmt: skip
    accuracy, wanted = result["intent_accuracy"] * 100, goal["intent_accuracy"] * 100
    print(f"  intent accuracy   {accuracy:5.1f} %   (goal >= {wanted:.0f} %)")
    for kind, rate in result["intent_accuracy_by_kind"].items():
        print(f"    {kind:16s} {rate * 100:5.1f} %")
    print(f"  real-time factor  {result['real_time_factor']:7.3f}   (goal < {goal['real_time_factor']})")
    print(f"  false commands    {result['false_commands']:5d} of {result['false_command_trials']} noise, silence and "
          f"out-of-grammar inputs (goal {goal['false_commands']})")  # fmt: skip
    for e in result["errors"][:10]:
        print(f"    said {e['said']!r:28s} heard {e['heard']!r} ({e['voice']}, {e['speed']} wpm)")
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
