"""A real cell's run-time install (``./bootstrap.sh --cell``, docker/Dockerfile's run-time
image) holds pyproject's dependencies and what they need, no extra; ``./bootstrap.sh`` adds
the ``sim`` extra. The speech path runs with every other module of the venv hidden, as it
would in the run-time image, and the demo with the ``sim`` extra's too."""

import re
import subprocess
import sys
from importlib import metadata
from pathlib import Path

import pytest

from .conftest import ROOT

HIDE = """
import runpy, sys
hidden = set(sys.argv[1].split(","))
class Hidden:
    def find_spec(self, name, path=None, target=None):
        if name.split(".")[0] in hidden:
            raise ModuleNotFoundError(f"No module named {name!r} (hidden: not a run-time package)", name=name)
sys.meta_path.insert(0, Hidden())
sys.argv = ["app", *sys.argv[2:]]
runpy.run_module("app", run_name="__main__")
"""


def _name(requirement: str) -> str:
    return re.split(r"[<>=!~;\[ ]", requirement, maxsplit=1)[0].lower().replace("_", "-")


def _runtime_closure(extras: tuple[str, ...] = ()) -> set[str]:
    """pyproject's dependencies (and those of ``extras``) and theirs, transitively (markers of
    this machine)."""
    from packaging.requirements import Requirement

    seen: set[str] = set()
    todo = ["pointing-cell"]
    while todo:
        dist = todo.pop()
        for r in metadata.requires(dist) or []:
            req = Requirement(r)
            wanted = (
                dist == "pointing-cell"
                and req.marker is not None
                and any(req.marker.evaluate({"extra": e}) for e in extras)
            )
            if req.marker is not None and not req.marker.evaluate({"extra": ""}) and not wanted:
                continue
            name = _name(req.name)
            if name not in seen:
                seen.add(name)
                todo.append(name)
    return seen


def _hidden_modules(extras: tuple[str, ...] = ()) -> list[str]:
    """The top-level modules of every distribution in the venv that a run-time install (with
    ``extras``) lacks."""
    runtime = _runtime_closure(extras) | {"pointing-cell", "pip", "setuptools"}
    venv = Path(sys.prefix).resolve()
    hidden = set()
    for module, dists in metadata.packages_distributions().items():
        owners = [metadata.distribution(d) for d in dists]
        in_venv = all(venv in Path(str(d.locate_file(""))).resolve().parents for d in owners)
        if in_venv and not any(_name(d.metadata["Name"]) in runtime for d in owners):
            hidden.add(module)
    return sorted(hidden)


def test_the_hidden_set_holds_the_developers_packages_and_spares_the_cells():
    hidden = _hidden_modules()
    for module in ("matplotlib", "scipy", "faster_whisper", "av", "pytest", "playwright", "skimage", "pybullet"):
        assert module in hidden
    assert "pybullet" not in _hidden_modules(("sim",))
    for module in ("numpy", "cv2", "ctranslate2", "tokenizers", "onnxruntime", "py_trees", "yaml", "mcap"):
        assert module not in hidden


VOICE = ROOT / "config" / "samples" / "voice"


@pytest.mark.slow
@pytest.mark.parametrize(
    ("command", "extras"),
    [(["demo"], ("sim",)), (["listen", "--wav", str(VOICE / "pick_the_big_bolt.wav"), str(VOICE / "stop.wav")], ())],
    ids=["demo", "listen"],
)
def test_the_cell_runs_on_its_run_time_packages_alone(command, extras, tmp_path):
    run = subprocess.run([sys.executable, "-c", HIDE, ",".join(_hidden_modules(extras)), *command], cwd=tmp_path,
                         capture_output=True, text=True, timeout=600, env={"PYTHONPATH": str(ROOT),
                         "PATH": "/usr/bin:/bin", "HOME": str(Path.home())})  # fmt: skip
    assert run.returncode == 0, run.stderr[-3000:]
    assert "hidden" not in run.stdout + run.stderr
    if command[0] == "listen":
        assert "pick" in run.stdout and "stop" in run.stdout, run.stdout
