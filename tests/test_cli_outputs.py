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
