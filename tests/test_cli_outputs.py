"""What the CLI leaves on disk when it refuses its input, and the messages it gives.

Each test runs :func:`dmpjoin.cli.main` in-process with the session's letter cache.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from dmpjoin.cli import main


@pytest.fixture
def cli(letter_cache: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]):
    """Run the CLI; returns (exit status, stderr)."""
    monkeypatch.setenv("DMPJOIN_CACHE_DIR", str(letter_cache))

    def run(*argv: str) -> tuple[int, str]:
        capsys.readouterr()
        status = main(list(argv))
        return status, capsys.readouterr().err

    return run


@pytest.mark.parametrize(
    ("options", "message"),
    [
        (["--bed", "100x100"], r"would leave the machine area X0\.\.100 Y0\.\.100 mm"),
        (["--page", "a6", "--x-height", "20", "--width", "400"], "does not fit page 'a6'"),
    ],
)
def test_a_refused_write_writes_no_file(cli, tmp_path: Path, options, message) -> None:
    """The bed and page are checked before the first file (svg, png) is written."""
    import re

    out = tmp_path / "w"
    status, err = cli("write", "dmp", "-o", str(out), *options)
    assert status == 2
    assert re.search(message, err)
    assert not out.exists()


def test_a_refused_demo_writes_no_folder(cli, tmp_path: Path) -> None:
    """The sentence (the demo's third job) fails the bed: the first two are not written."""
    out = tmp_path / "d"
    status, err = cli("demo", "-o", str(out), "--format", "svg,gcode", "--bed", "150x297")
    assert status == 2
    assert "would leave the machine area" in err
    assert not out.exists()


def test_variation_without_a_spread_warns_in_the_cli(cli, tmp_path: Path) -> None:
    """The warning reaches the user (its one-line form: test_cli.test_warnings_are_one_line)."""
    from dmpjoin.errors import NoVariationWarning

    out = tmp_path / "v"
    with pytest.warns(NoVariationWarning, match="variation 1 changes nothing"):
        status, _ = cli("write", "dmp", "-o", str(out), "--format", "csv", "--variation", "1")
    assert status == 0
    assert (out / "path.csv").is_file()


def test_a_negative_seed_is_refused_by_name(letters) -> None:
    from dmpjoin.errors import InvalidParameterError
    from dmpjoin.handwriting import write

    with pytest.raises(InvalidParameterError, match="seed must be a non-negative integer, got -1"):
        write("dmp", letters, variation=1.0, seed=-1)
    with pytest.raises(TypeError, match="seed must be a non-negative integer or a numpy"):
        write("dmp", letters, seed="7")  # type: ignore[arg-type]


def test_a_negative_seed_in_the_cli(cli, tmp_path: Path) -> None:
    status, err = cli("write", "dmp", "-o", str(tmp_path / "s"), "--seed", "-1")
    assert status == 2
    assert err == "dmpjoin: error: seed must be a non-negative integer, got -1\n"
    assert not (tmp_path / "s").exists()


def test_an_output_file_that_is_a_folder_is_named(tmp_path: Path) -> None:
    from dmpjoin._atomic import atomic_write_text

    folder = tmp_path / "taken"
    folder.mkdir()
    with pytest.raises(IsADirectoryError, match=r"taken is a folder; give the name of a file"):
        atomic_write_text(folder, "x")
    assert list(folder.iterdir()) == []
    in_the_way = tmp_path / "file.txt"
    in_the_way.write_text("keep")
    with pytest.raises(NotADirectoryError, match=r"file\.txt is a file, not a folder"):
        atomic_write_text(in_the_way / "sub" / "x.csv", "x")
    assert in_the_way.read_text() == "keep"


def test_cli_outputs_that_are_folders_or_files(cli, tmp_path: Path, modified) -> None:
    """fit/rollout/join to a folder, write/demo into a file: the user's path is named."""
    import dmpjoin

    model = tmp_path / "m.json"
    dmpjoin.save(modified, model)
    folder = tmp_path / "taken"
    folder.mkdir()
    for argv in (["rollout", str(model)], ["join", str(model), str(model)]):
        status, err = cli(*argv, "-o", str(folder))
        assert status == 2
        assert err == f"dmpjoin: error: {folder} is a folder; give the name of a file to write\n"
    assert list(folder.iterdir()) == []
    for command in (["write", "dmp"], ["demo"]):
        status, err = cli(*command, "-o", str(model), "--format", "csv")
        assert status == 2
        assert err.startswith(f"dmpjoin: error: {model} is a file; -o names the folder")


def test_every_command_creates_the_missing_folders_of_its_output(
    cli, tmp_path: Path, monkeypatch: pytest.MonkeyPatch, modified
) -> None:
    """One rule for all commands (docs/cli.md): a missing folder is made, anywhere."""
    import dmpjoin

    here = tmp_path / "here"
    here.mkdir()
    monkeypatch.chdir(here)
    model = here / "m.json"
    dmpjoin.save(modified, model)
    outside = tmp_path / "missing"
    demo = here / "demo.csv"
    trajectory = modified.rollout()
    demo.write_text(
        "t,x,y\n"
        + "".join(
            f"{t},{x},{y}\n"
            for t, (x, y) in zip(trajectory.t.tolist(), trajectory.y.tolist(), strict=True)
        )
    )
    runs = {
        "fit": (["fit", str(demo)], outside / "fit" / "m.json"),
        "rollout": (["rollout", str(model)], outside / "rollout" / "r.csv"),
        "join": (["join", str(model), str(model)], outside / "join" / "j.json"),
        "simple": (["join", str(model), str(model), "--method", "simple"], outside / "s" / "j.csv"),
        "write": (["write", "dmp", "--format", "csv"], outside / "write" / "w"),
        "plot": (["plot", str(model)], outside / "plot" / "p.png"),
    }
    for name, (argv, target) in runs.items():
        status, err = cli(*argv, "-o", str(target))
        assert status == 0, (name, err)
        assert target.exists(), name
    # --parents is still accepted (it was needed outside the current folder before)
    status, _ = cli("rollout", str(model), "-o", str(outside / "p" / "r.csv"), "--parents")
    assert status == 0 and (outside / "p" / "r.csv").is_file()
