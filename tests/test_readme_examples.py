"""Every example of "Try every command on the sample data" in the command reference
(app/cli/README.md) runs as written, from a folder laid out as the repository, with the venv's
python first on the PATH, and says what the reference says it says."""

import os
import re
import subprocess
import sys

import pytest

from .conftest import ROOT

pytestmark = pytest.mark.slow  # whole sessions and processes: make test, not make check

HEADING = "### Try every command on the sample data"

# What the reference's "What to expect" promises, per example (by its command words)
EXPECT = {
    "calibrate aruco": ["80.1 x 60.0 cm", "planarity residual 0.1 mm"],
    "point": ["person 0 right arm: board (0.248, 0.318) m", "operator: person 0", "person 1 right arm: board"],
    "listen": ["-> command pick, group big_bolt", "-> command place, group None, area left_area", "-> command stop"],
    "pose": ["config/samples/person.jpg: 1 person"],
    "run": ["selects big_bolt_1 (big_bolt) by speech_object", "2 of 2 skills done", "notice  nobody seen for 3 s"],
    "samples": ["config/samples: current"],
}
PICTURES = ["aruco.png", "corners.png", "point.png", "pose.png", "tree.png", "demo/board.png", "operator.png"]


def examples() -> list[str]:
    text = (ROOT / "app" / "cli" / "README.md").read_text(encoding="utf-8")
    block = re.search(re.escape(HEADING) + r".*?```sh\n(.*?)```", text, re.S)
    assert block, f"app/cli/README.md: no sh block under {HEADING!r}"
    return [line for line in block.group(1).replace("\\\n", " ").splitlines() if line.strip()]


def _command(line: str) -> str:
    words = line.split()[3:]  # after "python -m app"
    return " ".join(words[:2]) if words[0] in ("calibrate", "bench") else words[0]


def test_there_is_an_example_of_every_command_the_issue_names():
    have = {_command(line) for line in examples()}
    assert all(line.startswith("python -m app ") for line in examples())
    for command in ("calibrate aruco", "calibrate corners", "point", "listen", "pose", "run", "record", "demo",
                    "scenario", "replay", "record-info", "evaluate", "tree", "models", "samples"):  # fmt: skip
        assert command in have, command


def test_every_example_runs_as_written(tmp_path):
    for name in ("config", "tests"):  # what the examples read, where they read it
        (tmp_path / name).symlink_to(ROOT / name)
    env = {**os.environ, "PATH": f"{os.path.dirname(sys.executable)}{os.pathsep}{os.environ.get('PATH', '')}"}
    failed = []
    for line in examples():
        result = subprocess.run(["bash", "-c", line], cwd=tmp_path, env=env, capture_output=True, text=True,
                                timeout=300)  # fmt: skip
        said = result.stdout + result.stderr
        if result.returncode != 0 or "Traceback" in said or "XNNPACK" in said:
            failed.append(f"{line}\n  exit {result.returncode}: {said[-600:]}")
            continue
        for expected in EXPECT.get(_command(line), []):
            if expected not in said:
                failed.append(f"{line}\n  does not say {expected!r}: {said[-600:]}")
    for picture in PICTURES:
        if not (tmp_path / "out" / "samples" / picture).is_file():
            failed.append(f"out/samples/{picture}: not written")
    assert not failed, "\n".join(failed)
