"""Tempo and speed profile of the built-in letters (issue 11, part 4).

Each bound is the issue's, measured on "dmp demo" and a lower-case pangram written with
the defaults: at least 1.5 letters/s, no speed plateau (within ±1 % of a constant,
rest excepted) longer than 30 ms, junction speed at least 30 % of the stroke's median,
mean distance from the font at most 3 % of the x-height.
"""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import numpy as np
import pytest

from dmpjoin.errors import InvalidParameterError
from dmpjoin.handwriting import Handwriting, LetterSet, quality, write
from dmpjoin.handwriting.quality import longest_plateau
from dmpjoin.handwriting.timing import TimingModel, time_path
from dmpjoin.penpath import PenStroke
from dmpjoin.trajectory import Trajectory

TEXTS = ("dmp demo", "the quick brown fox jumps over the lazy dog")
MIN_TEMPO = 1.5  # letters/s
MAX_PLATEAU = 0.030  # s
MIN_JUNCTION_RATIO = 0.30
MAX_PATH_ERROR = 0.03  # x-heights


@pytest.fixture(scope="module")
def written(letters: LetterSet) -> dict[str, Handwriting]:
    return {text: write(text, letters) for text in TEXTS}


@pytest.mark.parametrize("text", TEXTS)
def test_default_tempo_is_human(written: dict[str, Handwriting], text: str) -> None:
    hw = written[text]
    # the whole time, pen-up travel and extra strokes included
    assert quality(hw).letters_per_second == pytest.approx(len(text.replace(" ", "")) / hw.duration)
    assert quality(hw).letters_per_second >= MIN_TEMPO


@pytest.mark.parametrize("text", TEXTS)
def test_no_speed_plateau(written: dict[str, Handwriting], text: str) -> None:
    assert quality(written[text]).longest_plateau <= MAX_PLATEAU


@pytest.mark.parametrize("text", TEXTS)
def test_junctions_keep_moving_and_path_follows_the_font(
    written: dict[str, Handwriting], text: str
) -> None:
    q = quality(written[text])
    assert q.n_junctions > 0
    assert q.min_junction_ratio >= MIN_JUNCTION_RATIO
    assert q.font_distance <= MAX_PATH_ERROR


def test_speed_option_sets_the_tempo(letters: LetterSet, written: dict[str, Handwriting]) -> None:
    text = TEXTS[0]
    base = written[text]
    writing = letters.timing.writing_speed
    assert writing is not None
    slow = write(text, letters, speed=writing / 2)
    # tau is exact time scaling: half the speed, twice the time
    assert slow.duration == pytest.approx(2 * base.duration, rel=0.01)


@pytest.mark.parametrize("tempo", [1.0, 2.5])
@pytest.mark.parametrize("text", [*TEXTS, "Hello, World! 12 o'clock"])
def test_tempo_option_gives_letters_per_second(letters: LetterSet, text: str, tempo: float) -> None:
    hw = write(text, letters, tempo=tempo)
    # within a sample per stroke of rounding
    assert quality(hw).letters_per_second == pytest.approx(tempo, rel=0.005)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"tempo": 0.0}, "tempo must be finite and > 0"),
        ({"tempo": float("nan")}, "tempo must be finite and > 0"),
        ({"tempo": 2.0, "speed": 100.0}, "speed or the tempo, not both"),
        ({"tempo": 1e9}, r"tempo 1e\+09 letters/s is too fast .*\(at most 50\)"),
        ({"speed": 1e6}, r"speed 1e\+06 mm/s is too fast .*\(at most 50\)"),
    ],
)
def test_bad_tempo(letters: LetterSet, kwargs: dict, match: str) -> None:
    with pytest.raises(InvalidParameterError, match=match):
        write("dmp", letters, **kwargs)


def test_cli_tempo(
    letter_cache: Path,
    tmp_path: Path,
    monkeypatch: pytest.MonkeyPatch,
    capsys: pytest.CaptureFixture[str],
) -> None:
    from dmpjoin.cli import main

    monkeypatch.setenv("DMPJOIN_CACHE_DIR", str(letter_cache))
    out = tmp_path / "out"
    assert main(["write", "dmp", "-o", str(out), "--format", "csv", "--tempo", "2"]) == 0
    summary = json.loads((out / "summary.json").read_text(encoding="utf-8"))
    assert summary["duration_s"] == pytest.approx(3 / 2.0, rel=0.005)
    assert "(2.00 letters/s)" in capsys.readouterr().out
    assert main(["write", "dmp", "-o", str(out), "--tempo", "-2"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("dmpjoin: error: ") and err.count("\n") == 1
    assert "tempo must be finite and > 0" in err
    # argparse refuses both at once (usage error, exit status 2)
    with pytest.raises(SystemExit) as exit_info:
        main(["write", "dmp", "-o", str(out), "--tempo", "2", "--speed", "100"])
    assert exit_info.value.code == 2
    assert "not allowed with argument" in capsys.readouterr().err


@pytest.mark.parametrize("length", [1.0, 3.0, 6.0])
def test_a_straight_stroke_speeds_up_and_slows_down(length: float) -> None:
    """No plateau on a straight line (where the clipped power law was flat)."""
    model = TimingModel()
    assert model.writing_speed is not None
    h = model.x_height
    path = np.array([[0.0, 0.0], [0.3 * length * h, length * h]])
    demo = time_path(path, model, 40.0).demo
    speed = np.linalg.norm(demo.velocity, axis=1)
    inside = speed[speed > 0.05 * speed.max()]
    peak = int(np.argmax(inside))
    # single-peaked: up to the top, then down (to the rounding of the samples)
    noise = 1e-3 * inside.max()
    assert np.all(np.diff(inside[: peak + 1]) > -noise)
    assert np.all(np.diff(inside[peak:]) < noise)
    assert 0.3 < peak / inside.size < 0.7
    # below the smooth upper limit, never at it
    assert inside.max() < model.speed_range[1] * 40.0
    # and no plateau once written at the default speed (time shrinks by speed / writing)
    k = model.speed / model.writing_speed
    written = Trajectory(demo.t * k, demo.y, demo.velocity / k, np.zeros_like(demo.y))
    assert longest_plateau(PenStroke(written, "l")) <= MAX_PLATEAU


def _stroke(speed: np.ndarray, dt: float = 0.005) -> PenStroke:
    t = np.arange(speed.size) * dt
    x = np.concatenate([[0.0], np.cumsum(0.5 * (speed[1:] + speed[:-1]) * dt)])
    y = np.column_stack([x, np.zeros_like(x)])
    yd = np.column_stack([speed, np.zeros_like(speed)])
    return PenStroke(Trajectory(t, y, yd, np.zeros_like(y)), "x", np.zeros((0, 2)))


def _band(level: float, peak: float, duration: float) -> float:
    """Time a sine bell of ``peak`` over ``duration`` spends above ``level``."""
    return duration * (1.0 - 2.0 * np.arcsin(min(level / peak, 1.0)) / np.pi)


def test_longest_plateau_of_a_bell_and_of_a_clipped_bell() -> None:
    dt, duration = 0.001, 0.4
    t = np.arange(round(duration / dt) + 1) * dt
    bell = 100.0 * np.sin(np.pi * t / duration)
    ratio = 0.99 / 1.01
    # within ±1 % of a constant c: from 0.99 c to 1.01 c, the top of the bell
    assert longest_plateau(_stroke(bell, dt)) == pytest.approx(
        _band(100.0 * ratio, 100.0, duration), abs=2 * dt
    )
    clipped = np.minimum(bell, 80.0)  # a hard clip
    assert longest_plateau(_stroke(clipped, dt)) == pytest.approx(
        _band(80.0 * ratio, 100.0, duration), abs=2 * dt
    )
    # rest at both ends of a stroke is no plateau
    rest = np.concatenate([np.zeros(100), bell, np.zeros(100)])
    assert longest_plateau(_stroke(rest, dt)) == pytest.approx(
        longest_plateau(_stroke(bell, dt)), abs=dt
    )


def test_stroke_depth_must_be_below_one() -> None:
    with pytest.raises(InvalidParameterError, match="stroke_depth must be in"):
        TimingModel(stroke_depth=1.0)
    with pytest.raises(InvalidParameterError, match="writing_speed"):
        TimingModel(writing_speed=-1.0)
    with pytest.raises(InvalidParameterError, match="acceleration"):
        TimingModel(acceleration=0.0)


def test_cache_key_changes_with_the_timing() -> None:
    from dmpjoin.handwriting.builtin import _builtin_key

    base = _builtin_key(TimingModel(), 30.0, "ab")
    other = _builtin_key(dataclasses.replace(TimingModel(), stroke_depth=0.2), 30.0, "ab")
    assert base != other
    assert "timing_revision" in base


def test_a_letter_set_file_without_writing_speed_is_written_at_its_own_speed(
    letters: LetterSet,
) -> None:
    from dmpjoin.handwriting.letterformat import letters_from_dict, letters_to_dict
    from dmpjoin.handwriting.writer import default_speed

    data = json.loads(json.dumps(letters_to_dict(letters)))
    # stored in x-heights/s (format version 2)
    assert data["timing"]["writing_speed"] == letters.timing.writing_speed / letters.x_height
    loaded = letters_from_dict(data)
    assert default_speed(loaded) == letters.timing.writing_speed
    # a file written before the field existed
    del data["timing"]["writing_speed"]
    older = letters_from_dict(data)
    assert older.timing.writing_speed is None
    assert default_speed(older) == letters.speed
