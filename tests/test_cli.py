"""The command line, end to end, on files written from the simulated cell."""

import argparse
import json
import subprocess
import sys

import numpy as np
import pytest
import yaml

from app.runtime.images import write_depth, write_image
from app.sim.operator import skeleton
from modalities.keypoints import layout, openpose_json

from .conftest import ROOT


def app(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "app", *args], cwd=ROOT, capture_output=True, text=True, timeout=120)


@pytest.fixture(scope="module")
def files(tmp_path_factory, cell, camera):
    d = tmp_path_factory.mktemp("cli")
    rng = np.random.default_rng(5)
    write_image(d / "board.png", camera.render_board(cell.board, blur_px=0.8, noise=3, rng=rng))
    write_depth(d / "table.png", camera.render_depth(noise_m=0.001, rng=rng))
    (d / "intrinsics.yaml").write_text(yaml.safe_dump(cell.camera.intrinsics.to_dict()))
    joints = skeleton(cell.operator, {"right": (0.3, 0.2)})
    write_depth(d / "frame.png", camera.render_depth(joints))
    (d / "keypoints.json").write_text(json.dumps(openpose_json([camera.keypoints(joints, layout("body25"))])))
    return d


def test_help_lists_the_subcommands():
    result = app("--help")
    assert result.returncode == 0
    for command in ("demo", "calibrate", "point", "bench"):
        assert command in result.stdout


def test_help_and_a_mistyped_command_load_no_command_module():
    """``--help`` lists every command from the registry; no command's module (nor NumPy,
    OpenCV, py_trees, onnxruntime ...) is imported for it, nor for a mistyped command."""
    heavy = ("numpy", "cv2", "py_trees", "onnxruntime", "faster_whisper", "pybullet")
    probe = ("import json, sys\nfrom app import cli\ntry:\n    cli.main(sys.argv[1:])\nfinally:\n"
             f"    print(json.dumps(sorted(m for m in sys.modules if m.split('.')[0] in {heavy!r} "
             "or m.startswith(('app.sim', 'app.cli.')))))")  # fmt: skip
    for args, code in ((["--help"], 0), (["dmeo"], 2)):
        done = subprocess.run([sys.executable, "-c", probe, *args], cwd=ROOT, capture_output=True, text=True,
                              timeout=60)  # fmt: skip
        assert done.returncode == code, done.stderr
        assert json.loads(done.stdout.strip().splitlines()[-1]) == ["app.cli.commands", "app.cli.options"], args
    assert "invalid choice: 'dmeo'" in done.stderr


def test_the_command_registry_is_what_the_commands_modules_build():
    """Each command's line in ``--help`` and its place in the list come from one registry;
    the full parser (every module's own) has exactly its commands, in its order."""
    from app.cli import build_parser
    from app.cli.commands import COMMANDS

    full = build_parser()
    sub = next(a for a in full._actions if isinstance(a, argparse._SubParsersAction))
    assert list(sub.choices) == [c.name for c in COMMANDS]
    assert [a.help for a in sub._choices_actions] == [c.help for c in COMMANDS]
    lazy = build_parser(["scenario", "x.yaml"])
    lazy_sub = next(a for a in lazy._actions if isinstance(a, argparse._SubParsersAction))
    assert list(lazy_sub.choices) == [c.name for c in COMMANDS]
    assert lazy_sub.choices["scenario"].format_help() == sub.choices["scenario"].format_help()


def test_calibrate_aruco_then_point(files, cell):
    result = app(
        "calibrate",
        "aruco",
        "--image",
        str(files / "board.png"),
        "--depth",
        str(files / "table.png"),
        "--intrinsics",
        str(files / "intrinsics.yaml"),
        "--out",
        str(files / "workplane.yaml"),
        "--json",
    )
    assert result.returncode == 0, result.stderr
    report = json.loads(result.stdout)
    truth = cell.camera.camera_from_workplane.apply(cell.board.corners_workplane)
    assert np.linalg.norm(np.array(report["corners_camera"]) - truth, axis=1).max() < 0.005
    assert report["source"] == "aruco_depth" and len(report["normal_camera"]) == 3
    assert set(report["camera_from_workplane"]) == {"translation", "quaternion_xyzw"}
    assert report["planarity_rms_m"] < 0.002

    result = app(
        "point",
        "--workplane",
        str(files / "workplane.yaml"),
        "--intrinsics",
        str(files / "intrinsics.yaml"),
        "--depth",
        str(files / "frame.png"),
        "--keypoints",
        str(files / "keypoints.json"),
        "--layout",
        "body25",
        "--json",
    )
    assert result.returncode == 0, result.stderr
    seen = json.loads(result.stdout)
    arms = seen["people"][0]["arms"]
    assert seen["operator"] == 0  # the one person stands where the cell's operator stands
    assert np.hypot(*(np.array(seen["people"][0]["standing_xy"]) - cell.operator.position)) < 0.03
    assert np.hypot(*(np.array(arms["right"]["workplane_xy"]) - (0.3, 0.2))) < 0.006
    assert len(arms["right"]["camera_xyz"]) == 3 and arms["right"]["dropped"] is None
    assert arms["left"] == {
        "workplane_xy": None,
        "camera_xyz": None,
        "dropped": "outside_workplane",
    }


def test_calibrate_corners(files, cell):
    truth = cell.camera.camera_from_workplane.apply(cell.board.corners_workplane)
    pixels = [f"{u:.1f},{v:.1f}" for u, v in cell.camera.intrinsics.project(truth)]
    result = app(
        "calibrate",
        "corners",
        "--color",
        str(files / "board.png"),
        "--depth",
        str(files / "table.png"),
        "--intrinsics",
        str(files / "intrinsics.yaml"),
        "--pixels",
        *pixels,
        "--json",
    )
    assert result.returncode == 0, result.stderr
    assert np.linalg.norm(np.array(json.loads(result.stdout)["corners_camera"]) - truth, axis=1).max() < 0.005


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (
            [
                "calibrate",
                "aruco",
                "--image",
                "{d}/table.png",
                "--intrinsics",
                "{d}/intrinsics.yaml",
            ],
            "not found in any",
        ),
        (
            [
                "calibrate",
                "aruco",
                "--image",
                "{d}/missing.png",
                "--intrinsics",
                "{d}/intrinsics.yaml",
            ],
            "missing.png: no such image",
        ),
        (
            [
                "calibrate",
                "aruco",
                "--image",
                "{d}/board.png",
                "--intrinsics",
                "{d}/keypoints.json",
            ],
            "keypoints.json",
        ),
        (
            [
                "calibrate",
                "corners",
                "--color",
                "{d}/board.png",
                "--depth",
                "{d}/board.png",
                "--intrinsics",
                "{d}/intrinsics.yaml",
                "--pixels",
                "1,1",
                "2,2",
                "3,3",
                "4,4",
            ],
            "16-bit single-channel",
        ),
        (
            [
                "calibrate",
                "corners",
                "--color",
                "{d}/board.png",
                "--depth",
                "{d}/table.png",
                "--intrinsics",
                "{d}/intrinsics.yaml",
                "--pixels",
                "1;1",
                "2,2",
                "3,3",
                "4,4",
            ],
            "expected U,V",
        ),
    ],
)
def test_bad_input_is_one_clear_line_and_exit_2(files, args, message):
    result = app(*[a.format(d=files) for a in args])
    assert result.returncode == 2
    assert result.stderr.startswith("error: ") and message in result.stderr, result.stderr
    assert "Traceback" not in result.stderr


@pytest.mark.slow
def test_bench_refinery_prints_its_figures():
    result = app("bench", "refinery", "--frames", "50", "--json")
    assert result.returncode == 0, result.stderr
    figures = json.loads(result.stdout)
    assert {"us_per_frame", "reference_us_per_frame", "speedup", "accuracy"} <= set(figures)
    assert figures["us_per_frame"] > 0 and figures["speedup"] > 0
    assert figures["clean_agreement_m"] < 1e-3  # on clean frames both compute the same point
    bystander = figures["accuracy"]["bystander"]  # the reference's shared buffers mix the two people
    assert bystander["wrong"]["ours"] == 0 < bystander["wrong"]["reference"]


def test_missing_tools_are_clear_errors(monkeypatch, capsys):
    from app import cli

    monkeypatch.setattr("shutil.which", lambda name: None)
    assert cli.main(["tree", "--format", "svg", "--out", "/tmp/never.svg"]) == 2
    assert "graphviz" in capsys.readouterr().err
    assert cli.main(["tree", "--format", "png", "--split", "--out", "/tmp/never.png"]) == 2
    assert "graphviz" in capsys.readouterr().err
    assert cli.main(["demo", "--voice", "--out", "/tmp/never-demo"]) == 2
    assert "espeak-ng is not installed" in capsys.readouterr().err


POINT = ("point", "--workplane", "w", "--intrinsics", "k", "--depth", "d", "--keypoints", "j", "--layout", "body25")


@pytest.mark.parametrize(
    ("args", "option"),
    [
        (("bench", "refinery", "--frames", "0"), "--frames"),
        (("bench", "refinery", "--frames", "-5"), "--frames"),
        (("bench", "pose", "--sessions", "5"), "--sessions"),  # a soak option given to another bench
        (("bench", "scenarios", "--frames", "5"), "--frames"),
        (("run", "--gap", "-1"), "--gap"),
        (("run", "--seconds", "nan"), "--seconds"),
        (("demo", "--seed", "-3"), "--seed"),
        (("evaluate", "p4", "--runs", "0"), "--runs"),
        (("evaluate", "fit", "--candidates", "0"), "--candidates"),
        (("evaluate", "fit", "--corrections", "-1"), "--corrections"),
        (("pose", "--image", "x.png", "--threads", "0"), "--threads"),
        (("record", "--camera", "folder:x", "--out", "y", "--frames", "-3"), "--frames"),
        (("calibrate", "aruco", "--image", "x.png", "--intrinsics", "k.yaml", "--marker-size", "0"), "--marker-size"),
        (("bench", "scenarios", "--folder", "app/bench"), "--folder"),  # a folder with no scenario in it
        (("bench", "scenarios", "--folder", "no/such/folder"), "--folder"),
        (("tree", "--format", "dot", "--out", "t.png"), "--out"),  # dot text into a .png: refused
        (("demo", "--out", "README.md"), "--out"),  # a file where a folder goes
        (("evaluate", "p1", "--out", "README.md"), "--out"),
        (("record", "--camera", "folder:x", "--out", "Makefile"), "--out"),
        (("tree", "--out", "tests"), "--out"),  # a folder where a file goes
        (("calibrate", "aruco", "--image", "x.png", "--intrinsics", "k.yaml", "--out", "README.md/w.yaml"), "--out"),
        (("pose", "--image", "x.png", "--annotate", "out.txt"), "--annotate"),  # not an image
        (("run", "--camera", "sim", "--objects", "garbage", "--seconds", "1"), "--objects"),  # not used: refused
        (("run", "--camera", "sim", "--workplane", "no/such.yaml", "--seconds", "1"), "no/such.yaml"),
        (("run", "--speech", "wav:README.md", "--seconds", "1"), "README.md"),  # not a WAV: before the run
        (("demo", "--pointing", "no/such.yaml"), "--pointing"),
        (("demo", "--pointing", "config/cell.yaml"), "--pointing"),  # a YAML file, not a pointing model
        (("demo", "--calibration", "config/cell.yaml"), "cell.yaml"),  # not an operator file
        (("evaluate", "p1", "--pointing", "Makefile"), "--pointing"),
        (("calibrate", "operator", "--name", "x", "--sim", "--workplane", "w.yaml"), "--workplane"),
        (("calibrate", "operator", "--name", "!!!", "--sim"), "--name"),
        (("calibrate", "operator", "--name", "x", "--sim", "--camera", "folder:x"), "--camera"),  # one or the other
        (("run", "--camera", "sim", "--loop", "--seconds", "1"), "--loop"),  # only a recorded folder loops
        ((*POINT, "--color", "c.png"), "--color"),  # an image to draw on, and nothing drawn
        ((*POINT, "--annotate", "out.txt"), "--annotate"),
        (("calibrate", "operator", "--name", "x", "--sim", "--annotate", "o.yaml"), "--annotate"),
        (("samples", "--out", "README.md"), "--out"),
        (("tree", "--out", "/nonexistent-pointing-cell/dir/x.png"), "--out"),  # never a new top-level folder
        (("demo", "--out", "/nonexistent-pointing-cell/demo"), "--out"),
    ],
)
def test_bad_options_are_one_line_naming_the_option_and_exit_2_and_write_nothing(args, option, tmp_path,
                                                                                 monkeypatch, capsys):  # fmt: skip
    """In process (a subprocess adds nothing here), in a folder that holds only the files the
    cases name: a refused command leaves it as it was (no recording, no output folder)."""
    from app import cli

    for name in ("README.md", "Makefile", "config", "tests", "app"):
        (tmp_path / name).symlink_to(ROOT / name)
    monkeypatch.chdir(tmp_path)
    before = sorted(tmp_path.iterdir())
    try:
        code = cli.main(list(args))
    except SystemExit as e:  # argparse's refusals
        code = e.code
    err = capsys.readouterr().err
    assert code == 2, err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and option in lines[0] and "Traceback" not in err, err
    assert sorted(tmp_path.iterdir()) == before, "a refused command wrote something"


def test_an_internal_error_is_one_line_with_the_saved_traceback_and_exit_70(monkeypatch, capsys, tmp_path):
    from app import cli

    def broken(args):
        raise RuntimeError("a bug\nover two lines")

    monkeypatch.setenv("POINTING_CELL_CRASHES", str(tmp_path))
    monkeypatch.setattr("app.cli.tree.main", broken)
    assert cli.main(["tree"]) == cli.INTERNAL_ERROR == 70
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("internal error: RuntimeError: a bug over two lines"), err
    (saved,) = tmp_path.iterdir()
    assert str(saved) in err[0]
    text = saved.read_text()
    assert "Traceback" in text and "broken" in text and "a bug" in text


def test_a_command_needing_a_developers_package_says_which_and_how_to_install_it_exit_2(tmp_path):
    """A cell's run-time install (./bootstrap.sh, the image) has no matplotlib: `evaluate`
    says so in one line, naming the module and the bootstrap that installs it."""
    blocked = (
        "import runpy, sys\n"
        "class Blocker:\n"
        "    def find_spec(self, name, path=None, target=None):\n"
        "        if name.split('.')[0] == 'matplotlib':\n"
        "            raise ModuleNotFoundError(f'No module named {name!r}', name=name)\n"
        "sys.meta_path.insert(0, Blocker())\n"
        "sys.argv = ['app', 'evaluate', 'p2', '--hand', 'right', '--out', sys.argv[1]]\n"
        "runpy.run_module('app', run_name='__main__')\n"
    )
    run = subprocess.run([sys.executable, "-c", blocked, str(tmp_path / "report")], cwd=ROOT, capture_output=True,
                         text=True, timeout=300)  # fmt: skip
    assert run.returncode == 2, run.stderr
    (line,) = run.stderr.strip().splitlines()
    assert "evaluate" in line and "'matplotlib" in line and "./bootstrap.sh --test" in line, line


def test_a_module_of_the_project_itself_missing_is_an_internal_error(monkeypatch, capsys, tmp_path):
    from app import cli

    def broken(args):
        raise ModuleNotFoundError("No module named 'modalities.gone'", name="modalities.gone")

    monkeypatch.setenv("POINTING_CELL_CRASHES", str(tmp_path))
    monkeypatch.setattr("app.cli.tree.main", broken)
    assert cli.main(["tree"]) == 70
    assert capsys.readouterr().err.startswith("internal error: ModuleNotFoundError")


def test_an_internal_error_that_cannot_be_saved_still_shows_its_traceback(monkeypatch, capsys, tmp_path):
    from app import cli

    (tmp_path / "file").write_text("not a folder")
    monkeypatch.setenv("POINTING_CELL_CRASHES", str(tmp_path / "file" / "crashes"))
    monkeypatch.setattr("app.cli.tree.main", lambda args: 1 / 0)
    assert cli.main(["tree"]) == 70
    err = capsys.readouterr().err
    assert "Traceback" in err and "ZeroDivisionError" in err.splitlines()[-1]


def test_json_output_is_valid_json_even_for_figures_that_are_not_finite(capsys):
    from app.cli.options import print_json

    print_json({"rate": float("nan"), "runs": [1.5, float("inf")], "name": "x"})
    assert json.loads(capsys.readouterr().out) == {"rate": None, "runs": [1.5, None], "name": "x"}


def test_outputs_go_into_folders_that_do_not_exist_yet(tmp_path):
    out = tmp_path / "new" / "deeper" / "tree.txt"
    assert app("tree", "--out", str(out)).returncode == 0 and "Cell" in out.read_text()


@pytest.mark.slow
def test_the_demo_runs_on_a_cell_with_other_ids(tmp_path):
    """The demo's script comes from the cell's own objects and areas."""
    from .conftest import CELL_PATH

    other = tmp_path / "other.yaml"
    other.write_text(CELL_PATH.read_text().replace("bb1", "first_bolt").replace("right_area", "east_area"))
    result = app("demo", "--cell", str(other), "--out", str(tmp_path / "demo"))
    assert result.returncode == 0, result.stderr
    assert "first_bolt: east_area" in result.stdout and (tmp_path / "demo" / "board.png").is_file()


@pytest.mark.slow
def test_the_demo_says_what_a_cell_lacks_for_it(tmp_path):
    from .conftest import CELL_PATH

    text = CELL_PATH.read_text()
    bare = tmp_path / "bare.yaml"
    bare.write_text(text[: text.index("objects:  ")] + text[text.index("vocabulary:") :])
    result = app("demo", "--cell", str(bare), "--out", str(tmp_path / "demo"))
    assert result.returncode == 2 and "the demo needs two classes" in result.stderr, result.stderr


@pytest.mark.parametrize("size", ["0.008", "0.5", "0.8"])
def test_a_wrong_marker_size_is_named_not_reported_as_a_bad_board(files, size):
    result = app("calibrate", "aruco", "--image", str(files / "board.png"), "--intrinsics",
                 str(files / "intrinsics.yaml"), "--marker-size", size)  # fmt: skip
    lines = result.stderr.strip().splitlines()
    assert result.returncode == 2 and len(lines) == 1 and f"--marker-size {size}:" in lines[0], result.stderr


def test_the_demo_summary_sets_what_was_meant_beside_what_was_selected(cell, capsys):
    import numpy as np

    from app.cli.demo import meant_at, print_summary
    from app.sim.cell import Point, Say, SimulatedOperator
    from app.sim.operator import PointingError
    from app.sim.session import simulated_session

    script = [Say(0.0, "pick"), Point(0.5, "bb2", 2.0, meant="bb1"),  # aimed at the neighbour of what is meant
              Say(2.5, "the left one"),  # ... and "The left or the right big bolt?" answered for it: wrong
              Say(7.0, "place"), Point(7.5, "right_area", 2.0),
              Say(13.0, "give me the screwdriver", meant="sd1")]  # fmt: skip
    assert [meant_at(script, t) for t in (0.05, 7.1, 13.2)] == ["bb1", "right_area", "sd1"]
    operator = SimulatedOperator(cell, "right", PointingError.exact(), script, np.random.default_rng(0),
                                 answers=False)  # fmt: skip
    session = simulated_session(cell, operator)
    session.run_until(24.0)
    capsys.readouterr()
    print_summary(session)
    rows = {line.split()[1]: line for line in capsys.readouterr().out.splitlines()[2:] if line.split()[1:2]}
    assert "bb1" in rows["pick"] and "bb2" in rows["pick"] and rows["pick"].rstrip().endswith("done on a WRONG TARGET")
    assert rows["place"].split()[2:4] == ["right_area", "right_area"] and rows["place"].rstrip().endswith("done")
    assert rows["give"].split()[2:4] == ["sd1", "sd1"]


def _options(parser, name="app"):
    import argparse

    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for sub_name, sub in action.choices.items():
                yield from _options(sub, f"{name} {sub_name}")
        elif action.option_strings and action.dest != "help":
            yield name, parser, action


def test_every_command_and_sub_command_says_what_it_does_atop_its_help():
    """``python -m app COMMAND [SUB] --help`` starts with a description line, the same words
    as the command's line in its parent's ``--help``."""
    from app.cli import build_parser

    def walk(parser, path):
        for action in parser._actions:
            if isinstance(action, argparse._SubParsersAction):
                lines = {a.dest: a.help for a in action._choices_actions}
                for name, child in action.choices.items():
                    assert child.description, f"{' '.join((*path, name))}: no description"
                    assert child.description.rstrip(".").lower() == lines[name].lower(), (path, name)
                    walk(child, (*path, name))

    walk(build_parser(), ())
    calibrate = app("--help").stdout
    assert "operator's pointing" in " ".join(calibrate.split())  # the calibrate line names all three


def test_help_names_every_options_default():
    """Every option says what it is for, and --help shows the default of each that has one."""
    from app.cli import build_parser

    for name, parser, action in _options(build_parser()):
        assert action.help, f"{name} {action.option_strings[0]}: no help"
        if action.default is None or action.default is False or action.dest == "version":
            continue
        shown = " ".join(parser.format_help().split())
        line = " ".join(parser._get_formatter()._expand_help(action).split())
        assert "default" in line, f"{name} {action.option_strings[0]}: {line!r}"
        assert line in shown


def test_each_command_is_run_by_the_module_that_declares_its_options():
    """Every command (and bench, and calibration method) runs a function of the module whose
    ``add_parser`` declared it: the options sit beside the code that reads them."""
    import importlib

    from app.cli import build_parser
    from app.cli.commands import COMMANDS

    declared = {}
    for module in dict.fromkeys(importlib.import_module(c.module) for c in COMMANDS):
        sub = argparse.ArgumentParser().add_subparsers()
        module.add_parser(sub)
        for name, parser in sub.choices.items():
            declared[name] = (module.__name__, parser)

    def leaves(parser, path):
        subs = [a for a in parser._actions if isinstance(a, argparse._SubParsersAction)]
        if not subs:
            yield path, parser
        for action in subs:
            for name, child in action.choices.items():
                yield from leaves(child, (*path, name))

    seen = set()
    for name, (owner, parser) in declared.items():
        for path, leaf in leaves(parser, (name,)):
            run = leaf.get_default("run")
            assert run is not None, f"{' '.join(path)}: no run"
            expected = "app.cli.calibrate_operator" if path == ("calibrate", "operator") else owner
            assert run.__module__ == expected, f"{' '.join(path)} runs {run.__module__}.{run.__name__}"
            seen.add(path[0])
    top = next(a for a in build_parser()._actions if isinstance(a, argparse._SubParsersAction))
    assert seen == set(top.choices)


def test_help_shows_paths_in_the_repository_as_typed():
    result = app("evaluate", "--help")
    assert result.returncode == 0 and "(default: config/cell.yaml)" in " ".join(result.stdout.split())
    assert "seed of every random generator (default: 0)" in " ".join(result.stdout.split())


def test_version_is_the_projects():
    import tomllib

    result = app("--version")
    number = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["version"]
    assert result.returncode == 0 and result.stdout.startswith(f"pointing-cell {number}")


def test_a_python_without_the_projects_packages_is_told_which_to_use_in_one_line():
    """``python3 -m app`` outside the venv: no ModuleNotFoundError traceback (``-S``: a Python
    that sees none of the venv's packages)."""
    result = subprocess.run([sys.executable, "-S", "-m", "app", "--help"], cwd=ROOT, capture_output=True, text=True,
                            timeout=60)  # fmt: skip
    lines = result.stderr.strip().splitlines()
    assert result.returncode == 2 and len(lines) == 1 and "Traceback" not in result.stderr, result.stderr
    assert ".venv/bin/python -m app" in lines[0] and "source .venv/bin/activate" in lines[0]


def test_calibrate_takes_the_cells_markers_and_camera_frame_unless_told_otherwise(tmp_path, capsys):
    """Command-line defaults come from the cell file where the cell has the setting."""
    from app import cli

    samples = ROOT / "config" / "samples"
    text = (ROOT / "config" / "cell.yaml").read_text()
    assert "frame: st_cam_color_optical_frame" in text and "ids: [100, 101, 102, 103]" in text
    other = tmp_path / "other.yaml"
    other.write_text(text.replace("frame: st_cam_color_optical_frame", "frame: my_camera"))
    wrong_ids = tmp_path / "wrong_ids.yaml"
    wrong_ids.write_text(text.replace("ids: [100, 101, 102, 103]", "ids: [40, 41, 42, 43]"))
    aruco = ["calibrate", "aruco", "--image", str(samples / "session/color/000000.png"), "--depth",
             str(samples / "session/depth/000000.png"), "--intrinsics", str(samples / "camera_info.yaml")]  # fmt: skip
    assert cli.main([*aruco, "--cell", str(other), "--out", str(tmp_path / "w.yaml")]) == 0
    assert yaml.safe_load((tmp_path / "w.yaml").read_text())["workplane"]["camera_frame"] == "my_camera"
    assert cli.main([*aruco, "--cell", str(other), "--frame", "given", "--out", str(tmp_path / "g.yaml")]) == 0
    assert (
        yaml.safe_load((tmp_path / "g.yaml").read_text())["workplane"]["camera_frame"] == "given"
    )  # what is given wins
    capsys.readouterr()
    assert cli.main([*aruco, "--cell", str(wrong_ids)]) == 2  # the cell's ids are looked for, and are not there
    assert "40" in capsys.readouterr().err
    assert cli.main([*aruco, "--cell", str(wrong_ids), "--ids", "100", "101", "102", "103"]) == 0


def test_a_bench_with_markdown_runs_in_a_fresh_interpreter(tmp_path):
    """Found when the commands' modules became lazy: py_trees, first imported while --markdown
    tees stdout, read the tee's ``encoding`` and the bench crashed."""
    folder = tmp_path / "scenarios"
    folder.mkdir()
    (folder / "t.yaml").write_text((ROOT / "tests" / "scenarios" / "no_detections.yaml").read_text())
    doc = tmp_path / "figures.md"
    doc.write_text("# Figures\n")
    result = app("bench", "scenarios", "--rounds", "1", "--folder", str(folder), "--markdown", str(doc))
    assert result.returncode == 0, result.stderr
    assert "<!-- generated by `python -m app bench scenarios --markdown`" in doc.read_text()


def test_a_bench_writes_what_it_printed_into_a_document_block(tmp_path, capsys):
    """`--markdown FILE`: the figures in a document are the command's output, replaced on a
    rerun, with everything else in the document kept."""
    from app import cli

    folder = tmp_path / "scenarios"
    folder.mkdir()
    (folder / "t.yaml").write_text((ROOT / "tests" / "scenarios" / "no_detections.yaml").read_text())
    doc = tmp_path / "figures.md"
    doc.write_text("# Figures\n\nwritten by hand, kept\n")
    assert cli.main(["bench", "scenarios", "--folder", str(folder), "--markdown", str(doc)]) == 0
    printed = capsys.readouterr().out
    text = doc.read_text()
    assert text.startswith("# Figures\n\nwritten by hand, kept\n")
    assert f"```text\n{printed}```\n" in text
    assert "<!-- generated by `python -m app bench scenarios --markdown`: bench scenarios -->" in text
    assert "`python -m app bench scenarios` on " in text  # the command that reruns it, without --markdown
    doc.write_text(text + "\nafter the block, kept\n")
    assert cli.main(["bench", "scenarios", "--folder", str(folder), "--markdown", str(doc)]) == 0
    again = doc.read_text()
    assert (
        again.count("<!-- generated by") == 1
        and again.count("<!-- end of bench scenarios -->") == 1
        and again.endswith("\nafter the block, kept\n")
    )
    assert f"```text\n{capsys.readouterr().out}```\n" in again


def test_ros_remappings_are_taken_by_ros_nodes_only(capsys):
    from app import cli

    args = cli.parse(["ros", "snap", "/detections:=/cam1/detections", "--wait", "5", "__name:=snap2"])
    assert (args.node, args.wait, args.remaps) == ("snap", 5.0, ["/detections:=/cam1/detections", "__name:=snap2"])
    for argv, said in ((["demo", "a:=b"], "a:=b: a ROS remapping; only 'ros NODE' takes one"),
                       (["ros", "snap", "--bogus"], "unrecognized arguments: --bogus")):  # fmt: skip
        with pytest.raises(SystemExit) as exited:
            cli.parse(argv)
        err = capsys.readouterr().err
        assert exited.value.code == 2 and said in err and len(err.strip().splitlines()) == 1, err
