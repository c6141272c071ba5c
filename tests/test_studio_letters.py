"""Letters recorded alone, from rest, join: rest trimming and automatic entry/exit points."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np
import pytest

from dmpjoin import Demonstration, read_demonstration
from dmpjoin.errors import FileFormatError, InvalidDemonstrationError, InvalidParameterError
from dmpjoin.handwriting import cli as hw_cli
from dmpjoin.handwriting import load_letters, quality, recording, write
from dmpjoin.handwriting.quality import polyline_distance
from dmpjoin.handwriting.userset import learn_letters
from dmpjoin.handwriting.writer import _layout, _run_primitives, _runs
from recorded import BASELINE, X_HEIGHT, make_folder, record

#: Words of letters that each were recorded alone.
WORDS = ("nin ini", "minimum", "aua")


def _demo(table: np.ndarray) -> Demonstration:
    return Demonstration(table[:, 0], table[:, 1:])


def test_trim_rest_removes_the_rest_and_keeps_the_moving_boundary() -> None:
    table = record("n", rest=0.3)
    demo = _demo(table)
    trimmed = recording.trim_rest(demo)
    v = recording.speed(demo)
    typical = recording.typical_speed(v)
    # about 0.3 s of rest at each end removed (the font's own stop ramps are slow too)
    assert demo.duration - trimmed.duration == pytest.approx(0.6, abs=0.15)
    # the kept ends are the last sample at rest before the motion and the first after it
    kept = recording.speed(trimmed)
    assert kept[0] <= recording.REST_SPEED * typical < kept[1:4].max()
    assert kept[-1] <= recording.REST_SPEED * typical < kept[-4:-1].max()
    # their velocities are the data's, not forced to zero
    assert np.array_equal(trimmed.start_velocity, trimmed.velocity[0])
    # what is removed moves slower than the threshold: at most 0.1 % of the x-height
    removed = demo.duration - trimmed.duration
    bound = recording.REST_SPEED * typical * removed
    assert polyline_distance(demo.y, trimmed.y).max() <= min(bound, 1e-3 * X_HEIGHT)


def test_join_points_are_where_the_pen_is_at_speed() -> None:
    demo = recording.trim_rest(_demo(record("m")))
    entry, exit_ = recording.join_points(demo)
    v = recording.speed(demo)
    median = float(np.median(v))
    assert v[entry] >= recording.JOIN_SPEED * median
    assert v[exit_] >= recording.JOIN_SPEED * median
    assert (v[:entry] < recording.JOIN_SPEED * median).all()
    assert (v[exit_ + 1 :] < recording.JOIN_SPEED * median).all()


def test_recording_errors() -> None:
    t = np.linspace(0, 1, 50)
    y = np.zeros((50, 2))
    y[25, 0] = 1e-3  # one blip: no movement to speak of
    with pytest.raises(InvalidDemonstrationError, match="barely moves"):
        recording.trim_rest(Demonstration(t, y))
    demo = _demo(record("n"))
    with pytest.raises(InvalidParameterError, match=r"rest_speed must be a number in \(0, 1\)"):
        recording.trim_rest(demo, rest_speed=1.5)
    with pytest.raises(InvalidParameterError, match=r"join_speed must be a number in \(0, 1\)"):
        recording.join_points(demo, join_speed=0.0)


def test_a_barely_moving_stroke_file_names_the_file(tmp_path: Path) -> None:
    root = make_folder(tmp_path / "hand", "n")
    t = np.linspace(0, 1, 50)
    y = np.full((50, 2), 2.0)
    y[25, 0] += 1e-3
    (root / "i.0.csv").write_text(
        "t,x,y\n" + "\n".join(f"{a},{b},{c}" for a, (b, c) in zip(t, y, strict=True)) + "\n",
        encoding="utf-8",
    )
    with pytest.raises(FileFormatError, match=r"i\.0\.csv: the stroke barely moves"):
        learn_letters(root)


@pytest.fixture(scope="module")
def rest_folder(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return make_folder(tmp_path_factory.mktemp("rest") / "hand", "nimua")


@pytest.fixture
def run(monkeypatch: pytest.MonkeyPatch):
    def invoke(*argv: str) -> int:
        parser = argparse.ArgumentParser(prog="dmpjoin")
        hw_cli.register(parser.add_subparsers(dest="command"))
        args = parser.parse_args(list(argv))
        return int(args.handler(args))

    return invoke


@pytest.mark.parametrize("text", WORDS)
def test_letters_recorded_alone_join_at_speed(
    run, rest_folder: Path, tmp_path: Path, text: str
) -> None:
    """The pipeline property: through ``letters learn`` and ``write`` from the CLI, the
    lowest junction speed inside a pen-down stroke is at least half its median."""
    target = tmp_path / "set.json"
    assert run("letters", "learn", str(rest_folder), "-o", str(target)) == 0
    out = tmp_path / "out"
    assert run("write", text, "--letters", str(target), "-o", str(out), "--format", "csv") == 0
    summary = json.loads((out / "summary.json").read_text(encoding="utf-8"))
    assert summary["n_junctions"] >= 2
    assert summary["min_junction_speed_ratio"] >= 0.5


def test_without_the_automatic_points_they_join_from_rest(rest_folder: Path, tmp_path: Path):
    """The same letters with ``"entry": null, "exit": null`` join at almost no speed."""
    meta = json.loads((rest_folder / "letters.json").read_text(encoding="utf-8"))
    meta["glyphs"] = {c: {"entry": None, "exit": None} for c in "nimua"}
    copy = tmp_path / "nulls"
    copy.mkdir()
    for path in rest_folder.iterdir():
        (copy / path.name).write_bytes(path.read_bytes())
    (copy / "letters.json").write_text(json.dumps(meta), encoding="utf-8")
    assert quality(write("nin", learn_letters(copy))).min_junction_ratio < 0.2
    assert quality(write("nin", learn_letters(rest_folder))).min_junction_ratio >= 0.5


def _body_errors(text: str, folder: Path) -> list[tuple[str, float]]:
    """Largest distance (x-heights) between each written letter and its recorded shape,
    outside the connecting parts (the lead-in before the automatic entry, the lead-out
    after the exit, and the connectors): both ways, written samples of the letter to
    the recorded body and the body to the written stroke."""
    letters = learn_letters(folder)
    hw = write(text, letters)
    k = hw.layout.x_height / letters.x_height
    parts = {}
    for char in letters.letters:
        demo = recording.trim_rest(read_demonstration(folder / f"{char}.0.csv"))
        entry, exit_ = recording.join_points(demo)
        left = min(read_demonstration(p).y[:, 0].min() for p in folder.glob(f"{char}.*.csv"))
        y = demo.y - [left, BASELINE]
        parts[char] = (y[: entry + 1], y[entry : exit_ + 1], y[exit_:])
    lines, _, _ = _layout(text, letters, hw.layout.line_width / k, hw.layout.line_spacing / k)
    strokes = iter(hw.strokes)
    errors = []
    for line in lines:
        for word in line:
            runs = _runs(word, letters)
            mains = [(run, next(strokes)) for run in runs]
            for _ in range(sum(len(letters[p.char].extras) for run in runs for p in run)):
                next(strokes)
            for run, stroke in mains:
                prims, _ = _run_primitives(run, letters, "modified")
                t = stroke.trajectory.t
                bounds = np.concatenate([[t[0]], stroke.junction_times, [np.inf]])
                placed_letters = iter(run)
                for j, prim in enumerate(prims):
                    if "reference" in prim.info:  # a connector
                        continue
                    placed = next(placed_letters)
                    y = stroke.trajectory.y[(t >= bounds[j]) & (t < bounds[j + 1])]
                    lead_in, body, lead_out = ((q + placed.origin) * k for q in parts[placed.char])
                    d_body = polyline_distance(y, body)
                    d_lead = np.minimum(
                        polyline_distance(y, lead_in), polyline_distance(y, lead_out)
                    )
                    forward = d_body[d_body <= d_lead].max()
                    back = polyline_distance(body, y).max()
                    errors.append((placed.char, max(forward, back) / hw.layout.x_height))
    return errors


@pytest.mark.xfail(
    strict=False,
    reason="open: after a junction a letter can deviate by up to about 6 % of the "
    "x-height from its recorded shape (the target is 3 %); 'aua' meets it, 'minimum' "
    "(3.8 %) and 'nin ini' (5.8 %) do not",
)
@pytest.mark.parametrize("text", WORDS)
def test_letters_recorded_alone_keep_their_shape(rest_folder: Path, text: str) -> None:
    errors = _body_errors(text, rest_folder)
    assert max(e for _, e in errors) <= 0.03, errors


@pytest.mark.parametrize("text", WORDS)
def test_the_first_letter_of_a_word_keeps_its_shape(rest_folder: Path, text: str) -> None:
    """A letter with no neighbour on the left is its recording, to 1 % of the x-height."""
    assert _body_errors(text, rest_folder)[0][1] <= 0.01


def test_the_studio_letter_set_is_the_cli_one(run, rest_folder: Path, tmp_path: Path) -> None:
    target = tmp_path / "set.json"
    assert run("letters", "learn", str(rest_folder), "-o", str(target)) == 0
    a = write("nim", load_letters(target))
    b = write("nim", learn_letters(rest_folder))
    np.testing.assert_allclose(a.strokes[0].trajectory.y, b.strokes[0].trajectory.y, atol=1e-9)
