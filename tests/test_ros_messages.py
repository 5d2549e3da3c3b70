"""Generating the ROS messages: where ROS is missing, a clear error (and a quiet skip for the
bootstrap); this needs no ROS installed."""

import subprocess
import sys

import pytest

from app.ros import messages

from .conftest import ROOT


def test_generation_without_ros_names_what_is_missing(tmp_path, monkeypatch):
    monkeypatch.setattr(messages, "GENACTION", tmp_path / "no" / "genaction.py")
    with pytest.raises(messages.RosMissingError, match=r"genaction\.py.*libactionlib-msgs-dev"):
        messages.generate(tmp_path / "out")
    assert not (tmp_path / "out").exists()


def test_the_command_skips_quietly_for_the_bootstrap_only_when_asked(tmp_path):
    script = ("import sys; from app.ros import messages; from pathlib import Path; "
              "messages.GENMSG = Path('/nonexistent/genmsg_py.py'); from app.cli import main; "
              "sys.exit(main(sys.argv[1:]))")  # fmt: skip
    for flag, code in (([], 2), (["--if-installed"], 0)):
        result = subprocess.run([sys.executable, "-c", script, "ros-msgs", "--out", str(tmp_path), *flag], cwd=ROOT,
                                capture_output=True, text=True, timeout=60)  # fmt: skip
        assert result.returncode == code, result.stderr
        assert "skipped" in result.stderr and "genmsg_py.py" in result.stderr
