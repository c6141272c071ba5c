"""User letter sets (folders of recorded strokes) and the handwriting CLI."""

from __future__ import annotations

import argparse
import json
import re
from pathlib import Path

import numpy as np
import pytest

from dmpjoin import read_demonstration
from dmpjoin.errors import FileFormatError
from dmpjoin.handwriting import (
    LetterSet,
    builtin_letters,
    load_letters,
    quality,
    save_letters,
    write,
)
from dmpjoin.handwriting import cli as hw_cli
from dmpjoin.handwriting.font import font_glyphs
from dmpjoin.handwriting.recording import trim_rest
from dmpjoin.handwriting.timing import EndSpec, TimingModel, time_path
from dmpjoin.handwriting.userset import glyph_char, learn_letters

#: The recording frame of the synthetic tablet: x-height 4 units, baseline at y = 2.
X_HEIGHT = 4.0
BASELINE = 2.0


@pytest.fixture(scope="session")
def cache(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return tmp_path_factory.getbasetemp() / "dmpjoin-letter-cache"


@pytest.fixture(scope="session")
def letters(cache: Path) -> LetterSet:
    return builtin_letters(cache=cache)


def _record(char: str, index: int = 0) -> np.ndarray:
    """A stroke "written alone" (at rest at both ends) from the font, as a t, x, y table
    in tablet units with a lead-in and lead-out, offset by 1 unit to the right."""
    # a brisk start and stop (80 ms ramps, 40 ms rest before the lift), so that the cuts
    # 8 samples from the start and 8 before the rest at the end are moving
    model = TimingModel(x_height=X_HEIGHT, speed=20.0, stop_time=0.08, hold=0.04)
    path = font_glyphs(char)[char].paths[index] * X_HEIGHT
    demo = time_path(path, model, 20.0, EndSpec(False), EndSpec(False)).demo
    y = demo.y + np.array([1.0, BASELINE])
    return np.column_stack([demo.t + 3.0, y])


def _write_csv(path: Path, table: np.ndarray) -> None:
    lines = ["t,x,y", *(",".join(f"{v:.9g}" for v in row) for row in table)]
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")


@pytest.fixture
def folder(tmp_path: Path) -> Path:
    """A user folder: a (cut at entry/exit), b (CSV), i with its dot (NPY), a capital T as
    u0054 (JSON), a period by name."""
    root = tmp_path / "hand"
    root.mkdir()
    _write_csv(root / "a.0.csv", _record("a"))
    _write_csv(root / "b.0.csv", _record("b"))
    np.save(root / "i.0.npy", _record("i"))
    np.save(root / "i.1.npy", _record("i", 1))
    table = _record("T")
    (root / "u0054.0.json").write_text(
        json.dumps({"t": table[:, 0].tolist(), "y": table[:, 1:].tolist()}), encoding="utf-8"
    )
    _write_csv(root / "period.0.csv", _record("."))
    a = _record("a")[:, 1:]
    meta = {
        "name": "tablet",
        "x_height": X_HEIGHT,
        "baseline": BASELINE,
        "space": 3.0,
        "glyphs": {
            "a": {"left": 1.0, "entry": a[8].tolist(), "exit": a[-16].tolist()},
            "b": {"left": 1.0, "advance": 14 / 9 * X_HEIGHT},
            "i": {"left": 1.0},
        },
    }
    (root / "letters.json").write_text(json.dumps(meta), encoding="utf-8")
    return root


# --------------------------------------------------------------------------- user sets
def test_learn_a_folder_and_write_with_it(folder: Path, tmp_path: Path) -> None:
    learned = learn_letters(folder)
    assert learned.characters == ".Tabi"
    assert learned.x_height == X_HEIGHT and learned.space == 3.0
    assert len(learned["i"].extras) == 1 and not learned["T"].joins_left
    # written by default at the speed it was recorded at (learned slower: userset "Tempo")
    stretch = (learned.timing.writing_speed or learned.speed) / learned.speed
    assert stretch >= 1.0
    # the origin is the glyph's left side on the baseline
    # (after the at-rest start is trimmed: the first sample where the pen moves)
    start = learned["b"].primitive("isolated", "modified").start
    recorded = trim_rest(read_demonstration(folder / "b.0.csv"))
    assert start == pytest.approx(recorded.y[0] - [1.0, BASELINE], abs=1e-6)
    assert np.linalg.norm(start - font_glyphs("b")["b"].paths[0][0] * X_HEIGHT) < 0.01
    # a is cut at its entry and exit, b at its automatic ones: both moving there
    for char in "ab":
        medial = learned[char].primitive("medial", "modified")
        assert np.linalg.norm(medial.start_velocity) > 1.0
        assert np.linalg.norm(medial.end_velocity) > 1.0
    # T does not join: one form, at rest at both ends
    assert set(learned["T"].forms) == {"isolated"}
    # round trip through the JSON file
    path = save_letters(learned, tmp_path / "set.json")
    loaded = load_letters(path)
    hw = write("ab ia. T", loaded, x_height=8.0)
    # the i dot comes after its word, which ends with the period; the way from the foot
    # of the i to the a's start at the top of its bowl would cut through the bowl, so
    # the pen lifts there (handwriting.crossing)
    assert [s.letters for s in hw.strokes] == ["ab", "i", "a", ".", "i", "T"]
    q = quality(hw)
    assert q.font_distance < 0.03
    assert q.n_junctions >= 2


def test_extend_the_builtin_set(folder: Path, cache: Path, letters: LetterSet) -> None:
    merged = learn_letters(folder, extend=True, cache_dir=cache)
    assert set(letters.letters) <= set(merged.letters)
    assert merged.x_height == letters.x_height
    # the user's a replaces the built-in one, scaled to the built-in x-height
    mine = merged["a"].primitive("isolated", "modified")
    builtin = letters["a"].primitive("isolated", "modified")
    assert mine is not builtin
    assert np.ptp(mine.rollout().y[:, 1]) == pytest.approx(
        np.ptp(builtin.rollout().y[:, 1]), rel=0.05
    )
    assert merged["z"] is letters["z"]


def test_extends_from_the_metadata(folder: Path, cache: Path, monkeypatch) -> None:
    meta = json.loads((folder / "letters.json").read_text(encoding="utf-8"))
    meta["extends"] = "builtin"
    (folder / "letters.json").write_text(json.dumps(meta), encoding="utf-8")
    monkeypatch.setenv("DMPJOIN_CACHE_DIR", str(cache))
    assert "z" in learn_letters(folder)
    assert "z" not in learn_letters(folder, extend=False)


@pytest.mark.parametrize(
    ("name", "char"),
    [("a", "a"), ("period", "."), ("u0041", "A"), ("U+00e9", "é"), ("slash", "/")],
)
def test_glyph_names(name: str, char: str) -> None:
    assert glyph_char(name) == char


def _meta(folder: Path, change: object) -> None:
    path = folder / "letters.json"
    data = json.loads(path.read_text(encoding="utf-8"))
    change(data)  # type: ignore[operator]
    path.write_text(json.dumps(data), encoding="utf-8")


@pytest.mark.parametrize(
    ("damage", "message"),
    [
        (lambda f: (f / "letters.json").unlink(), "no letters.json"),
        (lambda f: (f / "letters.json").write_text("{oops"), "malformed or truncated JSON"),
        (lambda f: (f / "letters.json").write_text("[1]"), "expected a JSON object"),
        (lambda f: _meta(f, lambda d: d.pop("x_height")), "missing 'x_height'"),
        (lambda f: _meta(f, lambda d: d.update(x_height=-2)), r"x_height must lie in \(0, "),
        (lambda f: _meta(f, lambda d: d.update(colour="red")), r"unknown field\(s\) colour"),
        (lambda f: _meta(f, lambda d: d.update(extends="mine")), "'extends' must be"),
        (lambda f: _meta(f, lambda d: d.update(glyphs=[])), "'glyphs' must be an object"),
        (
            lambda f: _meta(f, lambda d: d["glyphs"].update(q={})),
            r"metadata for glyph\(s\) without stroke files: q",
        ),
        (
            lambda f: _meta(f, lambda d: d["glyphs"]["a"].update(joins="yes")),
            "'joins' must be two booleans",
        ),
        (
            lambda f: _meta(f, lambda d: d["glyphs"]["a"].update(entry=[1.0])),
            r"must be a point \[x, y\]",
        ),
        (
            lambda f: _meta(f, lambda d: d["glyphs"]["a"].update(size=3)),
            r"unknown field\(s\) size",
        ),
        (
            lambda f: _meta(
                f,
                lambda d: d["glyphs"]["a"].update(
                    entry=d["glyphs"]["a"]["exit"], exit=d["glyphs"]["a"]["entry"]
                ),
            ),
            "the entry point comes after the exit point",
        ),
        (lambda f: (f / "b.0.csv").rename(f / "b.2.csv"), r"numbered 0\.\.0 without gaps"),
        (lambda f: (f / "b.0.csv").rename(f / "b.csv"), r"named <glyph>\.<index>\.<ext>"),
        (lambda f: (f / "b.0.csv").rename(f / "hello.0.csv"), "unknown glyph name 'hello'"),
        (lambda f: np.save(f / "b.0.npy", _record("b")), "stroke 0 of 'b' given twice"),
        (lambda f: (f / "u0061.0.csv").write_text("t,x,y\n0,1,2\n"), "same character"),
        (
            lambda f: (f / "b.0.csv").write_text("t,x,y,z\n0,0,0,0\n1,1,1,1\n2,2,0,2\n3,3,1,3\n"),
            r"needs two coordinates \(x, y\), got 3",
        ),
        (lambda f: (f / "b.0.csv").write_text("t,x,y\n0,0,0\n1,1,1\n"), "invalid stroke"),
        (lambda f: (f / "b.0.csv").write_text("t,x,y\n0,a,0\n"), "non-numeric value"),
    ],
)
def test_malformed_user_folders(folder: Path, damage: object, message: str) -> None:
    damage(folder)  # type: ignore[operator]
    with pytest.raises(FileFormatError, match=message):
        learn_letters(folder, extend=False)


@pytest.mark.parametrize(
    ("meta", "message"),
    [
        ({"x_height": 0}, r"x_height must lie in \(0, "),
        ({"x_height": 1, "baseline": "low"}, "baseline must be a number"),
        ({"x_height": 1, "space": -1}, r"space must lie in \(0, "),
    ],
)
def test_metadata_errors_name_the_file(folder: Path, meta: dict, message: str) -> None:
    (folder / "letters.json").write_text(json.dumps(meta), encoding="utf-8")
    where = re.escape(str(folder / "letters.json"))
    with pytest.raises(FileFormatError, match=f"^{where}: {message}"):
        learn_letters(folder, extend=False)


def test_no_stroke_files(tmp_path: Path) -> None:
    (tmp_path / "letters.json").write_text('{"x_height": 3}', encoding="utf-8")
    with pytest.raises(FileFormatError, match="no stroke files"):
        learn_letters(tmp_path)


def test_missing_or_not_a_folder(tmp_path: Path) -> None:
    with pytest.raises(FileNotFoundError, match="no such letter folder"):
        learn_letters(tmp_path / "nope")
    (tmp_path / "file").write_text("", encoding="utf-8")
    with pytest.raises(NotADirectoryError, match="not a folder"):
        learn_letters(tmp_path / "file")


# --------------------------------------------------------------------------- CLI
@pytest.fixture
def run(cache: Path, monkeypatch: pytest.MonkeyPatch, letters: LetterSet):
    """Run the handwriting subcommands through a parser built here (only the plug-in)."""
    monkeypatch.setenv("DMPJOIN_CACHE_DIR", str(cache))

    def invoke(*argv: str) -> int:
        parser = argparse.ArgumentParser(prog="dmpjoin")
        hw_cli.register(parser.add_subparsers(dest="command"))
        args = parser.parse_args(list(argv))
        return int(args.handler(args))

    return invoke


def test_cli_write(run, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "out"
    assert run("write", "dmp demo", "-o", str(out), "--format", "svg,csv", "--x-height", "6") == 0
    printed = capsys.readouterr().out
    assert "min junction-speed ratio" in printed and "2 strokes" in printed
    assert sorted(p.name for p in out.iterdir()) == ["handwriting.svg", "path.csv", "summary.json"]
    summary = json.loads((out / "summary.json").read_text(encoding="utf-8"))
    assert summary["text"] == "dmp demo"


def test_cli_write_simple_original(run, tmp_path: Path, capsys) -> None:
    out = tmp_path / "simple"
    assert (
        run(
            "write",
            "ab",
            "-o",
            str(out),
            "--method",
            "simple",
            "--kind",
            "original",
            "--format",
            "csv",
        )
        == 0
    )
    assert "(simple, original DMPs)" in capsys.readouterr().out


def test_cli_demo(run, tmp_path: Path, capsys) -> None:
    assert run("demo", "-o", str(tmp_path), "--format", "svg") == 0
    printed = capsys.readouterr().out
    for folder in ("dmp-demo", "dmp-demo-simple-original", "sentence"):
        assert (tmp_path / folder / "handwriting.svg").is_file()
        assert str(tmp_path / folder / "summary.json") in printed
    assert printed.count("min junction-speed ratio") == 3


def test_cli_letters_learn_and_show(run, folder: Path, tmp_path: Path, capsys) -> None:
    target = tmp_path / "set.json"
    assert run("letters", "learn", str(folder), "-o", str(target), "--no-extend") == 0
    assert "5 glyphs" in capsys.readouterr().out
    assert load_letters(target).characters == ".Tabi"
    sheet = tmp_path / "sheet.png"
    assert run("letters", "show", str(target), "-o", str(sheet), "--dpi", "40") == 0
    assert sheet.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    out = tmp_path / "mine"
    assert run("write", "ab", "--letters", str(target), "-o", str(out), "--format", "csv") == 0


def test_cli_show_builtin(run, tmp_path: Path) -> None:
    sheet = tmp_path / "builtin.png"
    assert run("letters", "show", "builtin", "-o", str(sheet), "--dpi", "30") == 0
    assert sheet.stat().st_size > 1000


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["write", "naïve", "-o", "{out}"], r"no glyph for character\(s\) 'ï'"),
        (["write", " ", "-o", "{out}"], "the text is empty"),
        (["write", "ab", "-o", "{out}", "--format", "svg,tiff"], "unknown output format"),
        (["write", "ab", "-o", "{out}", "--kind", "original"], "needs modified DMPs"),
        (["write", "ab", "-o", "{out}", "--letters", "{out}/none.json"], "no such letter set"),
        (["write", "ab", "-o", "{out}", "--x-height", "-3"], "x_height must be finite"),
        (["letters", "learn", "{out}/none", "-o", "{out}/s.json"], "no such letter folder"),
        (["letters", "show", "{out}/none.json", "-o", "{out}/s.png"], "no such letter set"),
        (["letters", "show", "builtin", "-o", "{out}/s.jpg"], r"a PNG: use a name ending in \.png"),
    ],
)
def test_cli_errors_are_one_line(
    cache: Path,
    letters: LetterSet,
    tmp_path: Path,
    monkeypatch: pytest.MonkeyPatch,
    capsys: pytest.CaptureFixture[str],
    argv: list[str],
    message: str,
) -> None:
    from dmpjoin.cli import main

    monkeypatch.setenv("DMPJOIN_CACHE_DIR", str(cache))
    assert main([a.replace("{out}", str(tmp_path)) for a in argv]) == 2
    err = capsys.readouterr().err
    assert err.startswith("dmpjoin: error: ") and err.count("\n") == 1
    assert re.search(message, err)


def test_cli_skip_unknown(run, tmp_path: Path, capsys) -> None:
    with pytest.warns(UserWarning, match="skipping"):
        assert run("write", "a€b", "-o", str(tmp_path), "--skip-unknown", "--format", "csv") == 0
