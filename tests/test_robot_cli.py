"""`dmpjoin robot`: handwriting drawn by the simulated arm, end to end through the CLI."""

from __future__ import annotations

import json
import os

import pytest

pytest.importorskip("mujoco")
os.environ.setdefault("MUJOCO_GL", "egl")

from dmpjoin.cli import main


def test_robot_writes_a_word_within_the_tracking_target(tmp_path, capsys) -> None:
    out = tmp_path / "robot"
    status = main(["robot", "dm", "-o", str(out), "--no-frames", "--no-gif"])
    assert status == 0
    tracking = json.loads((out / "tracking.json").read_text())
    # the targets at the default size, while the pen is down
    assert tracking["mean_error_mm"] <= 0.5
    assert tracking["max_error_mm"] <= 2.0
    assert (out / "joints.csv").read_text().startswith("t,")
    assert (out / "joint_velocities.png").stat().st_size > 0
    assert not (out / "writing.gif").exists()
    assert "tracking error mean" in capsys.readouterr().out


def test_text_too_large_for_the_arm_is_refused_before_anything_runs(tmp_path, capsys) -> None:
    out = tmp_path / "robot"
    status = main(["robot", "dmp", "-o", str(out), "--size", "2000", "--no-gif"])
    assert status == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("dmpjoin: error:")
    assert "reach" in err[0].lower() or "workspace" in err[0].lower()
    assert not out.exists() or not any(out.iterdir())


@pytest.mark.parametrize(
    ("text", "message"), [("", "empty"), ("d\u20ac", "no glyph for character")]
)
def test_bad_text_is_one_line_error(tmp_path, capsys, text: str, message: str) -> None:
    status = main(["robot", text, "-o", str(tmp_path / "r")])
    assert status == 2
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err
    assert not (tmp_path / "r").exists()
