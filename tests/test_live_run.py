"""The live run on the interactive simulated cell: typed speech, pointing on request, the same
tree; Ctrl-C stops the robot first; bad options are clear errors."""

import os
import signal
import subprocess
import sys
import time

import pytest

from app.cli.run import parse_objects
from app.errors import InputError

from .conftest import ROOT

pytestmark = pytest.mark.slow  # whole sessions and processes: make test, not make check

RUN = [
    sys.executable,
    "-m",
    "app",
    "run",
    "--camera",
    "sim",
    "--speech",
    "text",
    "--pointing",
    "exact",
    "--idle",
    "0",
    "--record",
    "none",
]


def _as_from_a_terminal() -> None:
    """Ctrl-C reaches the child as it would from a terminal: a shell without job control
    starts a background job (``make test &``) with SIGINT ignored, and a child inherits that
    (then Python does not raise KeyboardInterrupt, and the run ends by itself, exit 0)."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def test_typed_commands_and_pointing_drive_the_same_tree():
    script = "pick @bb2\nsleep 5\nplace @left_area\n"
    result = subprocess.run(RUN, input=script, cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert result.returncode == 0, result.stderr
    out = result.stdout
    assert 'heard   "pick"' in out and "selects bb2 (big_bolt) by gesture_object" in out
    assert "robot   pick done" in out and "selects left_area (area) by gesture_area" in out
    assert "robot   place done" in out and "2 of 2 skills done" in result.stderr


def test_ctrl_c_stops_the_robot_first():
    process = subprocess.Popen(RUN, stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                               cwd=ROOT, text=True, preexec_fn=_as_from_a_terminal)  # fmt: skip
    assert process.stdin is not None and process.stdout is not None
    process.stdin.write("pick @bb1\n")
    process.stdin.flush()
    deadline = time.monotonic() + 60
    lines = []
    while time.monotonic() < deadline:
        line = process.stdout.readline()
        lines.append(line)
        if "Picking the" in line:
            break
    time.sleep(0.5)  # the pick is under way (the tree ticks at 10 Hz)
    process.send_signal(signal.SIGINT)
    out, err = process.communicate(timeout=60)
    assert process.returncode == 130, err  # ended by Ctrl-C: the shell's convention
    out = "".join(lines) + out
    assert out.index("decides stop") < out.index("robot   pick FAILED: the motion was aborted")
    assert "0 of 1 skills done" in err


def test_ctrl_c_in_any_command_is_one_line_and_exit_130(tmp_path):
    demo = [sys.executable, "-m", "app", "demo", "--speed", "realtime", "--out", str(tmp_path)]
    process = subprocess.Popen(demo, stdout=subprocess.PIPE, stderr=subprocess.PIPE, cwd=ROOT, text=True,
                               preexec_fn=_as_from_a_terminal)  # fmt: skip
    assert process.stdout is not None
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline and ". the session (" not in process.stdout.readline():
        pass
    process.send_signal(signal.SIGINT)
    _, err = process.communicate(timeout=60)
    assert (
        process.returncode == 130 and "Traceback" not in err and err.strip().splitlines()[-1] == "interrupted (Ctrl-C)"
    )


def test_a_mistyped_pointing_target_is_said_and_the_session_goes_on():
    result = subprocess.run([*RUN, "--seconds", "9"], input="pick @nothere @\npick @bb1\nsleep 8\n", cwd=ROOT,
                            capture_output=True, text=True, timeout=120)  # fmt: skip
    assert result.returncode == 0, result.stderr
    assert "@nothere: not an object or area of the cell" in result.stderr and "Traceback" not in result.stderr
    assert "selects bb1" in result.stdout and "robot   pick done" in result.stdout  # the session went on


def test_object_detector_options_are_checked(cell):
    assert parse_objects("none", cell) is None
    config = parse_objects("aruco:DICT_4X4_50:3=big_bolt,7=screwdriver", cell)
    assert config.markers == {3: "big_bolt", 7: "screwdriver"} and config.dictionary == "DICT_4X4_50"
    yolo = parse_objects("yolo:m.onnx:yolov8:bolt_big=big_bolt", cell)
    assert yolo.layout == "yolov8" and yolo.classes == {"bolt_big": "big_bolt"}
    with pytest.raises(InputError, match="layout"):
        parse_objects("yolo:m.onnx:yolov7:bolt_big=big_bolt", cell)
    with pytest.raises(InputError, match="not classes of the cell"):
        parse_objects("aruco:DICT_4X4_50:3=spanner", cell)
    with pytest.raises(InputError, match="marker ids must be integers"):
        parse_objects("aruco:DICT_4X4_50:x=big_bolt", cell)
    with pytest.raises(InputError, match="expected none"):
        parse_objects("hog:3=big_bolt", cell)


def test_a_real_camera_needs_a_workplane_and_an_existing_source():
    result = subprocess.run([sys.executable, "-m", "app", "run", "--camera", "folder:/nonexistent"], cwd=ROOT,
                            capture_output=True, text=True, timeout=60)  # fmt: skip
    assert result.returncode == 2 and "--workplane is needed" in result.stderr


def test_a_recorded_cell_with_tagged_objects_runs_through_the_real_perception_path(cell, tmp_path):
    """Camera frames from a folder (rendered: the board, ArUco-tagged objects on it), BlazePose
    (nobody in view), ArUco object detection and localisation, typed speech, the tree."""
    import numpy as np

    from app.sim.camera import SimulatedCamera
    from modalities.cameras import RgbdFrame
    from modalities.cameras.folder import FolderRecorder
    from modalities.workplane import Workplane

    m = cell.camera
    camera = SimulatedCamera(m.intrinsics, m.camera_from_workplane, m.depth_scale_m)
    tags = [(9, (0.40, 0.30)), (1, (0.20, 0.20))]  # the cell's markers: 9 a screwdriver, 1 a big bolt
    image = camera.render_board(cell.board, tags=tags, blur_px=0.8, noise=3.0, rng=np.random.default_rng(0))
    recorder = FolderRecorder(tmp_path / "rec", m.intrinsics, m.depth_scale_m)
    for i in range(20):
        recorder.write(RgbdFrame(i / 10, np.ascontiguousarray(image[:, :, ::-1]), camera.table_image()))
    recorder.close()
    Workplane.from_corners(m.camera_from_workplane.apply(cell.board.corners_workplane)).save(tmp_path / "wp.yaml")
    result = subprocess.run(
        [sys.executable, "-m", "app", "run", "--camera", f"folder:{tmp_path / 'rec'}", "--workplane",
         str(tmp_path / "wp.yaml"), "--speech", "text", "--idle", "0", "--record", "none"],
        input="sleep 1\ngive me the screwdriver\n", cwd=ROOT, capture_output=True, text=True, timeout=120,
    )  # fmt: skip
    assert result.returncode == 0, result.stderr
    assert "selects screwdriver_9 (screwdriver) by speech_object" in result.stdout, result.stdout
    assert "robot   give done" in result.stdout and "1 of 1 skills done" in result.stderr


def test_the_simulated_operator_can_speak_too():
    run = [sys.executable, "-m", "app", "run", "--camera", "sim", "--speech", "sim", "--seconds", "5",
           "--record", "none"]  # fmt: skip
    result = subprocess.run(run, cwd=ROOT, capture_output=True, text=True, timeout=60)
    assert result.returncode == 0, result.stderr
    assert 'heard   "pick"' in result.stdout and "selects bb1 (big_bolt) by gesture_object" in result.stdout
    wrong = subprocess.run([sys.executable, "-m", "app", "run", "--camera", "realsense", "--speech", "sim"],
                           cwd=ROOT, capture_output=True, text=True, timeout=60)  # fmt: skip
    assert wrong.returncode == 2 and "--speech sim needs --camera sim" in wrong.stderr


def test_missing_speech_sources_are_clear_errors(tmp_path):
    from modalities.asr import AudioError

    result = subprocess.run([*RUN[:-2], "--speech", f"wav:{tmp_path / 'nope.wav'}"], cwd=ROOT, capture_output=True,
                            text=True, timeout=60)  # fmt: skip
    assert result.returncode == 2 and "nope.wav: no such audio file" in result.stderr
    from app.runtime.speech_sources import MicSource

    with pytest.raises(AudioError, match="no usable microphone 'no-such-device-xyz'"):
        MicSource(lambda _: None, None, device="no-such-device-xyz")  # type: ignore[arg-type]


def test_espeak_without_a_sound_device_writes_wav_files_and_says_so(tmp_path, capsys):
    import shutil

    from app.cli.run import make_voice
    from skills.speaker import EspeakVoice

    if shutil.which("espeak-ng") is None:
        pytest.skip("espeak-ng is not installed")
    voice = make_voice("espeak", lambda: 0.0, sound=tmp_path / "no-snd", wav_dir=tmp_path / "voice")
    assert isinstance(voice, EspeakVoice) and voice.wav_dir == tmp_path / "voice"
    assert "no sound device" in capsys.readouterr().err


SAMPLE_RUN = [sys.executable, "-m", "app", "run", "--camera", "folder:config/samples/session", "--loop",
              "--workplane", "config/samples/workplane.yaml", "--speech",
              "wav:config/samples/voice/pick_the_big_bolt.wav,config/samples/voice/place_it_in_the_left_area.wav",
              "--record", "none"]  # fmt: skip


def test_ctrl_c_at_random_moments_of_a_run_with_whisper_always_exits_130():
    """Found from outside: a Ctrl-C while Whisper still decoded the first WAV crashed the
    process (a signal, no traceback) in 4 of 9 tries: the decode's native threads outlived
    the interpreter. Seeded moments from the imports and the model's loading to the pick."""
    import random

    rng = random.Random(22)
    for attempt in range(12):
        process = subprocess.Popen(SAMPLE_RUN, cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                                   preexec_fn=_as_from_a_terminal)  # fmt: skip
        time.sleep(rng.uniform(1.0, 7.0))  # from the imports (not the interpreter's own start) to the pick
        process.send_signal(signal.SIGINT)
        out, err = process.communicate(timeout=120)
        assert process.returncode == 130 and "Traceback" not in err, (attempt, process.returncode, err[-500:])
        if "Picking the" in out:  # a pick was under way: the robot was stopped before anything else
            assert "decides stop" in out, (attempt, out[-800:])


def _exits_130_in_one_line(folder, module):
    """``python -m module`` (a script in ``folder`` that runs ``python -m app`` its way) ends as
    a Ctrl-C does: exit 130, one line."""
    result = subprocess.run([sys.executable, "-m", module], cwd=folder, capture_output=True, text=True, timeout=60,
                            env={**os.environ, "PYTHONPATH": str(ROOT)})  # fmt: skip
    assert result.returncode == 130, result
    assert result.stderr.strip().splitlines() == ["interrupted (Ctrl-C)"]


def test_a_ctrl_c_inside_code_run_from_a_string_still_exits_130(tmp_path):
    """Found by the random Ctrl-C test on a busy machine (exit -2 after "interrupted"): a
    Ctrl-C that lands in an ``exec`` of a string (dataclasses builds its methods so, during
    an import) marks the interpreter as ended by Ctrl-C, and it killed itself with SIGINT at
    exit whatever the command returned. Here the command is interrupted exactly there."""
    (tmp_path / "interrupted_in_exec.py").write_text(
        "import runpy, sys\n"
        "import app.cli\n"
        "class Args:\n"
        "    def run(self, args):\n"
        "        exec('raise KeyboardInterrupt')\n"
        "app.cli.parse = lambda argv: Args()\n"
        "runpy.run_module('app', run_name='__main__')\n",
        encoding="utf-8",
    )
    _exits_130_in_one_line(tmp_path, "interrupted_in_exec")


def test_a_ctrl_c_that_a_native_module_turned_into_another_error_while_importing_is_still_ctrl_c(tmp_path):
    """Found by the random Ctrl-C test on a loaded machine (exit 1, a traceback ending in
    ``TypeError: expected a message argument`` from ``_ssl``'s start): a Ctrl-C while the
    command line is still imported, turned into another error by a native module. Here the
    Ctrl-C comes while the named command's module is imported (as its options are read), and
    becomes a TypeError."""
    (tmp_path / "interrupted_in_import.py").write_text(
        "import importlib.abc, os, runpy, signal, sys\n"
        "sys.argv = ['app', 'bench', 'scenarios', '--help']\n"
        "class Boom(importlib.abc.MetaPathFinder):\n"
        "    def find_spec(self, name, path, target=None):\n"
        "        if name == 'app.cli.bench':\n"
        "            try:\n"
        "                os.kill(os.getpid(), signal.SIGINT)\n"
        "            except KeyboardInterrupt:\n"
        "                raise TypeError('expected a message argument') from None\n"
        "        return None\n"
        "sys.meta_path.insert(0, Boom())\n"
        "runpy.run_module('app', run_name='__main__')\n",
        encoding="utf-8",
    )
    _exits_130_in_one_line(tmp_path, "interrupted_in_import")


def test_a_ctrl_c_that_a_native_module_turned_into_a_user_error_is_still_ctrl_c(capsys):
    """Found the same way (exit 2, "the LiteRT interpreter is missing"): a Ctrl-C during the
    interpreter's native start raised ImportError, which the model loader reports as the
    user's error. Once Ctrl-C was pressed, any error is the Ctrl-C."""
    import argparse

    from app.cli import _command, _CtrlC
    from modalities.models import ModelError

    def run(args):
        ctrl_c.pressed = True
        raise ModelError("the LiteRT interpreter is missing: pip install ai-edge-litert")

    ctrl_c = _CtrlC()
    assert _command(argparse.Namespace(run=run), ctrl_c) == 130
    assert capsys.readouterr().err.strip() == "interrupted (Ctrl-C)"

    def wrong(args):
        raise ModelError("the LiteRT interpreter is missing: pip install ai-edge-litert")

    assert _command(argparse.Namespace(run=wrong), _CtrlC()) == 2  # no Ctrl-C: the user's error
    assert "error: the LiteRT interpreter is missing" in capsys.readouterr().err


def test_a_decode_that_does_not_finish_at_exit_is_abandoned_not_torn_down(monkeypatch, capsys):
    """The error path of the ordered shutdown: the source's decode outlives the wait, so the
    process ends at once (os._exit) instead of freeing the model under it."""
    import app.cli.run as run_module

    waits = []

    class Stuck:
        def close(self, timeout):
            waits.append(timeout)
            return False

    class ExitedError(Exception):
        pass

    def exit_now(code):
        raise ExitedError(code)

    monkeypatch.setattr(run_module.os, "_exit", exit_now)
    with pytest.raises(ExitedError, match="130"):
        run_module.close_speech(Stuck())
    assert waits == [0.5, run_module.SPEECH_SHUTDOWN_S]
    assert "did not finish" in capsys.readouterr().err
    run_module.close_speech(object())  # a source without close(): nothing to wait for


def test_a_run_whose_speech_ends_on_a_command_ends_when_the_command_is_done():
    """Found on a loaded machine: the run ended once the speech had ended and the robot stood
    still, with the last command heard and not yet acted on (and nothing said about it)."""
    result = subprocess.run(RUN, input="give me the screwdriver\n", cwd=ROOT, capture_output=True, text=True,
                            timeout=120)  # fmt: skip
    assert result.returncode == 0, result.stderr
    assert "robot   give done" in result.stdout and "1 of 1 skills done" in result.stderr, result.stdout


def test_runs_old_linger_is_taken_as_idle_and_said(tmp_path):
    """``--linger`` keeps a viewer serving on demo, scenario and replay; on run it was the idle
    time before ending, now ``--idle``: the old name still works, with one line saying so."""
    from app.cli import parse

    assert parse(["run", "--camera", "sim", "--idle", "2.5"]).idle == 2.5
    done = subprocess.run([*RUN[:-4], "--linger", "0", "--record", "none", "--seconds", "1"], input="", cwd=ROOT,
                          capture_output=True, text=True, timeout=120)  # fmt: skip
    assert done.returncode == 0, done.stderr
    assert "--linger is now --idle (taken as --idle 0.0)" in done.stderr
