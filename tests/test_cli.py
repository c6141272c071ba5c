"""CLI end to end in a temporary directory: fit, rollout, join, info, help, and errors."""

from __future__ import annotations

import csv
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from dmpjoin import Demonstration, ModifiedDMP, OriginalDMP, fit, load, read_demonstration
from dmpjoin.cli import build_parser, main

CORE_COMMANDS = ("fit", "rollout", "join", "info")


def read_table(path: Path) -> tuple[list[str], np.ndarray]:
    with path.open(newline="") as handle:
        rows = list(csv.reader(handle))
    return rows[0], np.array([[float(v) for v in row] for row in rows[1:]])


def one_error_line(capsys: pytest.CaptureFixture[str], contains: str) -> None:
    err = capsys.readouterr().err
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith("dmpjoin: error: ")
    assert contains in lines[0]
    assert "Traceback" not in err


@pytest.fixture
def workspace(tmp_path: Path, demo: Demonstration) -> Path:
    """Demonstration files: a CSV with a t column and an NPY without."""
    with (tmp_path / "demo.csv").open("w", newline="") as handle:
        writer = csv.writer(handle)
        writer.writerow(["t", "x", "y"])
        rows = np.column_stack([demo.t, demo.y])
        writer.writerows([[repr(float(v)) for v in row] for row in rows])
    np.save(tmp_path / "demo.npy", demo.y)
    return tmp_path


@pytest.fixture
def model(workspace: Path) -> Path:
    path = workspace / "model.json"
    assert main(["fit", str(workspace / "demo.csv"), "-o", str(path)]) == 0
    return path


# ---------------------------------------------------------------------------- success paths
def test_fit_csv(workspace: Path, demo: Demonstration, capsys: pytest.CaptureFixture[str]) -> None:
    out = workspace / "m.json"
    assert main(["fit", str(workspace / "demo.csv"), "-o", str(out), "--kernels", "20"]) == 0
    assert "modified DMP, 20 kernels, 2 dims" in capsys.readouterr().out
    p = load(out)
    expected = fit(read_demonstration(workspace / "demo.csv"), ModifiedDMP(n_kernels=20))
    np.testing.assert_array_equal(p.weights, expected.weights)
    assert p.names == ("x", "y")


def test_fit_npy_with_dt_and_original_kind(workspace: Path, demo: Demonstration) -> None:
    out = workspace / "o.json"
    argv = ["fit", str(workspace / "demo.npy"), "--dt", "0.005", "-o", str(out)]
    assert main([*argv, "--kind", "original", "--ridge", "1e-6"]) == 0
    p = load(out)
    assert p.kind == "original"
    expected = fit(Demonstration.from_samples(demo.y, 0.005), OriginalDMP(), ridge=1e-6)
    np.testing.assert_array_equal(p.weights, expected.weights)


def test_rollout_with_start_goal_and_duration(model: Path) -> None:
    out = model.parent / "traj.csv"
    argv = ["rollout", str(model), "-o", str(out), "--start=-1,2", "--goal", "3;4"]
    assert main([*argv, "--duration", "1.5", "--extra-time", "0.2"]) == 0
    header, table = read_table(out)
    assert header == ["t", "x", "y", "dx", "dy", "ddx", "ddy"]
    expected = load(model).rollout(start=[-1, 2], goal=[3, 4], duration=1.5, extra_time=0.2)
    np.testing.assert_array_equal(table[:, 0], expected.t)  # repr floats: exact
    np.testing.assert_array_equal(table[:, 1:3], expected.y)
    np.testing.assert_array_equal(table[:, 3:5], expected.yd)
    np.testing.assert_array_equal(table[:, 5:7], expected.ydd)
    assert table[-1, 0] == pytest.approx(1.7)
    np.testing.assert_allclose(table[0, 1:3], [-1, 2])


def test_join_overlap_and_simple(model: Path, capsys: pytest.CaptureFixture[str]) -> None:
    joined = model.parent / "joined.json"
    assert main(["join", str(model), str(model), "-o", str(joined)]) == 0
    assert "2 primitives joined, 30 kernels" in capsys.readouterr().out
    p = load(joined)
    assert p.n_segments == 2
    assert p.duration == pytest.approx(2 * load(model).duration)
    simple = model.parent / "simple.csv"
    assert main(["join", str(model), str(model), "--method", "simple", "-o", str(simple)]) == 0
    header, table = read_table(simple)
    assert header == ["t", "x", "y"]
    assert table[-1, 0] == pytest.approx(2 * load(model).duration)
    kept = model.parent / "kept.json"
    assert main(["join", str(model), str(model), "--keep-positions", "-o", str(kept)]) == 0
    np.testing.assert_array_equal(load(kept).segment_starts[1], load(model).start)


def test_info(model: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["info", str(model)]) == 0
    out = capsys.readouterr().out
    assert "kind        modified DMP" in out
    assert "dimensions  2 (x, y)" in out
    assert "kernels     15" in out
    assert "segments    1" in out
    assert "alpha_z=25 beta_z=6.25 tau=1" in out


def test_version_and_bare_invocation(capsys: pytest.CaptureFixture[str]) -> None:
    import dmpjoin

    with pytest.raises(SystemExit) as exit_info:
        main(["--version"])
    assert exit_info.value.code == 0
    assert capsys.readouterr().out.strip() == f"dmpjoin {dmpjoin.__version__}"
    assert main([]) == 2
    assert "usage: dmpjoin" in capsys.readouterr().out


def all_commands() -> list[str]:
    parser = build_parser()
    action = next(a for a in parser._actions if a.dest == "command")
    return sorted(action.choices)  # type: ignore[arg-type]


def test_every_core_command_is_registered() -> None:
    assert set(CORE_COMMANDS) <= set(all_commands())


@pytest.mark.parametrize("command", all_commands())
def test_help_for_every_subcommand(command: str, capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as exit_info:
        main([command, "--help"])
    assert exit_info.value.code == 0
    assert f"usage: dmpjoin {command}" in capsys.readouterr().out


# ---------------------------------------------------------------------------- errors
def test_missing_demonstration(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "m.json"
    assert main(["fit", str(tmp_path / "absent.csv"), "-o", str(out)]) == 2
    one_error_line(capsys, "no such demonstration file")
    assert not out.exists()


def test_malformed_csv(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    bad = tmp_path / "bad.csv"
    bad.write_text("t,x\n0,1\n0.1,oops\n0.2,3\n0.3,4\n")
    out = tmp_path / "m.json"
    assert main(["fit", str(bad), "-o", str(out)]) == 2
    one_error_line(capsys, "non-numeric value")
    assert list(tmp_path.iterdir()) == [bad]


def test_invalid_demonstration_data(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    still = tmp_path / "still.csv"
    still.write_text("t,x\n0,1\n0.1,1\n0.2,1\n0.3,1\n")
    assert main(["fit", str(still), "-o", str(tmp_path / "m.json")]) == 2
    one_error_line(capsys, "does not move")


@pytest.mark.parametrize("command", ["rollout", "info", "join"])
def test_truncated_model(command: str, model: Path, capsys: pytest.CaptureFixture[str]) -> None:
    text = model.read_text()
    model.write_text(text[: len(text) // 3])
    out = model.parent / "out.file"
    argv = {
        "rollout": ["rollout", str(model), "-o", str(out)],
        "info": ["info", str(model)],
        "join": ["join", str(model), str(model), "-o", str(out)],
    }[command]
    assert main(argv) == 2
    one_error_line(capsys, "malformed or truncated JSON")
    assert not out.exists()


@pytest.mark.parametrize("command", ["rollout", "info", "join", "plot"])
def test_a_distribution_file_is_refused_in_one_line(
    command: str, tmp_path: Path, demo: Demonstration, capsys: pytest.CaptureFixture[str]
) -> None:
    from dmpjoin import fit_distribution, save

    shifted = Demonstration(demo.t, demo.y * 1.1 + 0.5)
    dist = save(fit_distribution([demo, shifted]), tmp_path / "dist.json")
    out = tmp_path / ("out.png" if command == "plot" else "out.file")
    argv = {
        "rollout": ["rollout", str(dist), "-o", str(out)],
        "info": ["info", str(dist)],
        "join": ["join", str(dist), str(dist), "-o", str(out)],
        "plot": ["plot", str(dist), "-o", str(out)],
    }[command]
    assert main(argv) == 2
    one_error_line(capsys, "dist.json: a primitive distribution, not a primitive")
    assert not out.exists()


def test_missing_model(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["info", str(tmp_path / "absent.json")]) == 2
    one_error_line(capsys, "no such model file")


def test_bad_goal_dimension(model: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = model.parent / "traj.csv"
    assert main(["rollout", str(model), "-o", str(out), "--goal", "1,2,3"]) == 2
    one_error_line(capsys, "goal must have 2 element(s)")
    assert not out.exists()


def test_duration_and_tau_together(model: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = model.parent / "traj.csv"
    assert main(["rollout", str(model), "-o", str(out), "--duration", "2", "--tau", "2"]) == 2
    one_error_line(capsys, "give duration or tau, not both")
    assert not out.exists()


def test_joining_an_original_model(
    workspace: Path, model: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    original = workspace / "orig.json"
    assert (
        main(["fit", str(workspace / "demo.csv"), "--kind", "original", "-o", str(original)]) == 0
    )
    capsys.readouterr()
    out = workspace / "j.json"
    assert main(["join", str(model), str(original), "-o", str(out)]) == 2
    one_error_line(capsys, "use join_simple")
    assert not out.exists()


def test_unparseable_vector_is_a_usage_error(
    model: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    with pytest.raises(SystemExit) as exit_info:
        main(["rollout", str(model), "-o", str(model.parent / "t.csv"), "--goal", "a,b"])
    assert exit_info.value.code == 2
    err = capsys.readouterr().err
    assert "expected comma-separated numbers, got 'a,b'" in err
    assert "Traceback" not in err


def test_negative_vector_as_a_separate_argument(model: Path) -> None:
    out = model.parent / "t.csv"
    assert main(["rollout", str(model), "-o", str(out), "--goal", "-1,2"]) == 0


def test_a_broken_plugin_does_not_break_the_core_commands(
    model: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    plugin_dir = model.parent / "plugins"
    plugin_dir.mkdir()
    (plugin_dir / "dmpjoin_broken_plugin.py").write_text(
        "raise ImportError('No module named mujoco')\n"
    )
    monkeypatch.syspath_prepend(str(plugin_dir))
    monkeypatch.setattr("dmpjoin.cli.PLUGINS", ("dmpjoin_broken_plugin",))
    assert main(["info", str(model)]) == 0
    assert "kind        modified DMP" in capsys.readouterr().out


# ---------------------------------------------------------------------------- entry point
def entry_point() -> Path:
    return Path(sys.executable).parent / "dmpjoin"


@pytest.mark.skipif(not entry_point().exists(), reason="dmpjoin entry point not installed")
def test_installed_entry_point_reports_one_line(tmp_path: Path) -> None:
    out = tmp_path / "m.json"
    completed = subprocess.run(
        [str(entry_point()), "fit", str(tmp_path / "absent.csv"), "-o", str(out)],
        capture_output=True,
        text=True,
        timeout=60,
        check=False,
    )
    assert completed.returncode == 2
    lines = completed.stderr.strip().splitlines()
    assert len(lines) == 1, completed.stderr
    assert lines[0].startswith("dmpjoin: error: no such demonstration file")
    assert "Traceback" not in completed.stderr
    assert completed.stdout == ""
    assert not out.exists()


def test_fit_classic_original_dmp(tmp_path: Path) -> None:
    t = np.linspace(0.0, 2.0, 401)
    y = np.c_[30 * np.sin(np.pi * t) + 10 * t, 20 * np.cos(np.pi * t)]
    demo = tmp_path / "demo.csv"
    rows = np.column_stack([t, y])
    demo.write_text("t,x,y\n" + "".join(",".join(repr(float(v)) for v in r) + "\n" for r in rows))
    assert main(["fit", str(demo), "-o", str(tmp_path / "c.json"), "--kind", "classic"]) == 0
    model = load(tmp_path / "c.json")
    assert model.kind == "original" and model.info["rmse"] < 0.5


def test_validation_errors_name_the_file(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    bad = tmp_path / "nan.csv"
    bad.write_text("t,x\n0,1\n0.1,nan\n0.2,3\n0.3,4\n")
    assert main(["fit", str(bad), "-o", str(tmp_path / "n.json")]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("dmpjoin: error:") and str(bad) in err and "NaN" in err
    assert not (tmp_path / "n.json").exists()


def test_warnings_are_one_line(tmp_path: Path) -> None:
    # pytest records warnings itself, so run the installed command as a user would
    out = tmp_path / "w"
    command = [str(entry_point()), "write", "d\u20acm", "-o", str(out), "--skip-unknown"]
    env = {**os.environ, "DMPJOIN_CACHE_DIR": str(tmp_path / "cache")}
    done = subprocess.run(
        [*command, "--format", "svg"],
        capture_output=True,
        text=True,
        timeout=300,
        check=False,
        env=env,
    )
    assert done.returncode == 0, done.stderr
    lines = [line for line in done.stderr.splitlines() if line.strip()]
    assert lines == ["dmpjoin: warning: skipping character(s) without a glyph: '\u20ac'"]
