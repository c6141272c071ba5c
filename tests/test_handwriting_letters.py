"""Glyph geometry, the timing model, connectors, letter-set files and the letter cache."""

from __future__ import annotations

import dataclasses
import json
import logging
from pathlib import Path

import numpy as np
import pytest

from dmpjoin.errors import FileFormatError, InvalidParameterError, UnsupportedVersionError
from dmpjoin.handwriting import LetterCacheWarning, LetterSet, builtin_letters, write
from dmpjoin.handwriting import builtin as builtin_module
from dmpjoin.handwriting.builtin import CACHE_ENV, cache_dir
from dmpjoin.handwriting.cache import LETTER_SETS
from dmpjoin.handwriting.connectors import connector_paths, hermite, travel
from dmpjoin.handwriting.font import BUILTIN_CHARACTERS, CONNECT_HEIGHT, font_glyphs
from dmpjoin.handwriting.letterformat import (
    letters_from_dict,
    letters_to_dict,
    load_letters,
    save_letters,
)
from dmpjoin.handwriting.timing import (
    JUNCTION_DIRECTION,
    EndSpec,
    TimingModel,
    power_law_gain,
    time_path,
)


# --------------------------------------------------------------------------- font
def test_every_builtin_character_has_a_glyph() -> None:
    shapes = font_glyphs()
    assert set(BUILTIN_CHARACTERS) | {" "} == set(shapes)
    assert shapes[" "].paths == () and shapes[" "].advance > 0
    for char in BUILTIN_CHARACTERS:
        assert shapes[char].paths and shapes[char].advance > 0


def test_lower_case_letters_join_on_the_connecting_line() -> None:
    shapes = font_glyphs()
    for char in "abcdefghijklmnopqrstuvwxyz":
        shape = shapes[char]
        assert shape.joins_left and shape.joins_right
        # every letter leaves at its right side on the connecting line
        assert shape.exit == pytest.approx([shape.advance, CONNECT_HEIGHT], abs=1e-9)
        # joined on the left, every letter but e starts at its left side on the line
        entry = shape.main_path(joined_left=True)[0]
        if char != "e":
            assert entry == pytest.approx([0.0, CONNECT_HEIGHT], abs=0.05)
    for char in "AZ09.!":
        assert not shapes[char].joins_left and not shapes[char].joins_right


def test_retraced_entry_adds_no_ink() -> None:
    from dmpjoin.handwriting.quality import polyline_distance

    shape = font_glyphs()["a"]
    joined = shape.main_path(joined_left=True)
    assert len(joined) > len(shape.paths[0])
    assert polyline_distance(joined, shape.paths[0]).max() < 0.05


def test_every_joined_letter_writes_its_whole_path() -> None:
    """Joined on the left, a letter's main path still draws every point of the glyph's
    (the e started at the top of its eye, leaving its bar out, until it no longer did)."""
    from dmpjoin.handwriting.quality import polyline_distance

    shapes = font_glyphs()
    for char in "abcdefghijklmnopqrstuvwxyz":
        shape = shapes[char]
        joined = shape.main_path(joined_left=True)
        assert polyline_distance(shape.paths[0], joined).max() < 1e-9, char


def test_extras_are_dots_and_crossings() -> None:
    shapes = font_glyphs()
    counts = {c: len(shapes[c].paths) - 1 for c in "ijtxabH"}
    assert counts == {"i": 1, "j": 1, "t": 1, "x": 1, "a": 0, "b": 0, "H": 1}
    dot = shapes["i"].paths[1]
    assert np.ptp(dot, axis=0).max() < 0.25
    # the dot is above the x-height, the body below it
    assert dot[:, 1].min() > 1.0 > shapes["i"].paths[0][:, 1].max() - 0.1


# --------------------------------------------------------------------------- timing
@pytest.fixture(scope="module")
def model() -> TimingModel:
    return TimingModel()


def _circle(radius: float, turns: float = 0.75, n: int = 80) -> np.ndarray:
    angle = np.linspace(0, 2 * np.pi * turns, n)
    return radius * np.column_stack([np.cos(angle), np.sin(angle)])


def test_rest_ends_are_at_rest_and_sampled_at_200_hz(model: TimingModel) -> None:
    demo = time_path(_circle(5.0), model, 40.0).demo
    assert demo.dt == pytest.approx(1 / 200)
    assert demo.start_velocity == pytest.approx([0, 0])
    assert demo.end_velocity == pytest.approx([0, 0])
    speed = np.linalg.norm(demo.velocity, axis=1)
    assert speed[1] < 0.1 * speed.max()
    # the pen rests `hold` seconds before it lifts
    hold = round(model.hold * model.rate)
    assert np.ptp(demo.y[-hold - 1 :], axis=0).max() == pytest.approx(0.0, abs=1e-12)


def test_moving_ends_move_at_the_junction_velocity(model: TimingModel) -> None:
    gain = 40.0
    spec = EndSpec(True, JUNCTION_DIRECTION)
    path = font_glyphs("l")["l"].paths[0] * model.x_height
    demo = time_path(path, model, gain, spec, spec).demo
    # the duration is rounded up to whole samples: a slow-down below one sample
    expected = JUNCTION_DIRECTION * model.junction_speed * gain
    slack = 1.0 / (model.rate * demo.duration)
    assert demo.start_velocity == pytest.approx(expected, rel=slack)
    assert demo.end_velocity == pytest.approx(expected, rel=slack)
    # the recorded boundary velocity agrees with the samples
    numeric = (demo.y[1] - demo.y[0]) / demo.dt
    assert numeric == pytest.approx(demo.start_velocity, rel=0.05)


def test_speed_follows_the_two_thirds_power_law(model: TimingModel) -> None:
    # the power-law part alone: without the bell of each up- and down-stroke, and far
    # from the smooth speed limits
    model = dataclasses.replace(model, stroke_depth=0.0, speed_range=(0.01, 100.0))
    spec = EndSpec(True)
    speeds = []
    for radius in (2.0, 16.0):
        demo = time_path(_circle(radius, turns=3.0, n=400), model, 40.0, spec, spec).demo
        speed = np.linalg.norm(demo.velocity, axis=1)
        middle = speed[len(speed) // 3 : 2 * len(speed) // 3]
        speeds.append(float(np.median(middle)))
    # v ~ kappa^(-1/3): eight times the radius, twice the speed
    assert speeds[1] / speeds[0] == pytest.approx(2.0, rel=0.02)


def test_the_pen_stops_at_a_cusp(model: TimingModel) -> None:
    path = np.array([[0.0, 0.0], [0.0, 10.0], [0.2, 0.0]])  # up and back down
    demo = time_path(path, model, 40.0).demo
    speed = np.linalg.norm(demo.velocity, axis=1)
    top = int(np.argmax(demo.y[:, 1]))
    assert speed[top] < 0.05 * speed.max()
    assert 0.3 < top / demo.n_samples < 0.7


def test_power_law_gain_gives_the_mean_speed(model: TimingModel) -> None:
    shapes = font_glyphs("abc")
    paths = [shapes[c].paths[0] * model.x_height for c in "abc"]
    gain = power_law_gain(paths, model)
    length = duration = 0.0
    for path in paths:
        demo = time_path(path, model, gain, EndSpec(True), EndSpec(True)).demo
        length += float(np.linalg.norm(np.diff(demo.y, axis=0), axis=1).sum())
        duration += demo.duration
    # each path's duration is rounded up to whole samples (module doc, step 4): the mean
    # speed can be met to within one sample per path, and 1e-4 of the gain's iteration
    rounding = len(paths) / (model.rate * duration)
    assert length / duration == pytest.approx(model.speed, rel=rounding + 1e-4)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"speed": 0.0}, "speed must be finite and > 0"),
        ({"speed_range": (2.0, 1.0)}, "speed_range must be 0 < lo < hi"),
        ({"cusp_angle": 190.0}, r"cusp_angle must be in \(0, 180\)"),
        ({"hold": -1.0}, "hold must be finite and >= 0"),
    ],
)
def test_invalid_timing_model(kwargs: dict, message: str) -> None:
    with pytest.raises(InvalidParameterError, match=message):
        TimingModel(**kwargs)


def test_a_path_needs_two_points(model: TimingModel) -> None:
    with pytest.raises(InvalidParameterError, match="at least two distinct"):
        time_path(np.array([[1.0, 1.0], [1.0, 1.0]]), model, 40.0)


# --------------------------------------------------------------------------- connectors
def test_hermite_meets_its_ends_and_tangents() -> None:
    curve = hermite([0, 0], [1, 0], [10, 5], [0, 1], n=201)
    assert curve[0] == pytest.approx([0, 0]) and curve[-1] == pytest.approx([10, 5])
    start, end = curve[1] - curve[0], curve[-1] - curve[-2]
    assert start[1] == pytest.approx(0.0, abs=1e-3) and start[0] > 0
    assert end[0] == pytest.approx(0.0, abs=1e-3) and end[1] > 0


def test_connector_moves_with_the_letters_at_both_ends(model: TimingModel) -> None:
    v0, v1 = np.array([20.0, 30.0]), np.array([-35.0, 5.0])
    demo = connector_paths([([0, 0], v0, [6, 4], v1)], model, 40.0)[0].demo
    assert demo.y[0] == pytest.approx([0, 0]) and demo.y[-1] == pytest.approx([6, 4])
    assert demo.start_velocity == pytest.approx(v0, rel=0.02)
    assert demo.end_velocity == pytest.approx(v1, rel=0.02)


def test_travel_is_a_minimum_jerk_move() -> None:
    move = travel([0, 0], [30, -40], 2.0, 0.5, 200.0)
    assert move.t[0] == 2.0 and move.t[-1] == pytest.approx(2.5)
    assert move.speed[[0, -1]] == pytest.approx([0, 0])
    # peak speed of a minimum-jerk move: 1.875 distance / duration, at half time
    assert move.speed.max() == pytest.approx(1.875 * 50 / 0.5, rel=1e-3)


def test_letters_share_connectors(letters: LetterSet) -> None:
    # "aoa" holds every pair of "oa oa": the second text learns no connector (on its own
    # as well as after other tests, which share the session's letter set)
    write("aoa", letters)
    before = len(letters.connector_cache)
    assert before > 0
    write("oa oa", letters)
    assert len(letters.connector_cache) == before


# --------------------------------------------------------------------------- files
def test_letter_set_round_trip(letters: LetterSet, tmp_path: Path) -> None:
    path = save_letters(letters, tmp_path / "set.json")
    loaded = load_letters(path)
    assert loaded.characters == letters.characters
    for char in "aT.":
        for form, kinds in letters[char].forms.items():
            for kind, p in kinds.items():
                q = loaded[char].forms[form][kind]
                assert np.array_equal(p.weights, q.weights)
                assert np.array_equal(p.segment_durations, q.segment_durations)
    # speeds are stored in x-heights/s (version 2): times the x-height, each is back
    # within an ulp, so the writing agrees to rounding
    assert loaded.speed == pytest.approx(letters.speed, rel=1e-15)
    assert loaded.gain == pytest.approx(letters.gain, rel=1e-15)
    a = write("demo", letters).strokes[0].trajectory
    b = write("demo", loaded).strokes[0].trajectory
    np.testing.assert_allclose(a.y, b.y, rtol=0, atol=1e-12 * letters.x_height)


def _set_dict(letters: LetterSet) -> dict:
    small = LetterSet(
        name="small",
        letters={c: letters[c] for c in "ab"},
        x_height=letters.x_height,
        speed=letters.speed,
        space=letters.space,
        timing=letters.timing,
        gain=letters.gain,
    )
    return json.loads(json.dumps(letters_to_dict(small)))


@pytest.mark.parametrize(
    ("change", "error", "message"),
    [
        (lambda d: d.update(format="other"), FileFormatError, "not a dmpjoin letter set"),
        (lambda d: d.update(version=99), UnsupportedVersionError, "version 99 is newer"),
        (lambda d: d.update(version="1"), FileFormatError, "invalid format version"),
        (lambda d: d.pop("letters"), FileFormatError, "missing field 'letters'"),
        (lambda d: d.update(x_height=-1), FileFormatError, r"x_height must lie in \(0"),
        (lambda d: d["letters"]["a"].update(joins=[True]), FileFormatError, "two booleans"),
        (lambda d: d["letters"]["a"].pop("forms"), FileFormatError, "missing field 'forms'"),
        (
            lambda d: d["letters"]["a"]["forms"]["medial"].update(spline={}),
            FileFormatError,
            "unknown kind 'spline'",
        ),
        (
            lambda d: d["letters"]["a"]["forms"]["medial"]["modified"].update(weights="x"),
            FileFormatError,
            "weights must be a rectangular array of numbers",
        ),
        (lambda d: d["letters"].update(ab=d["letters"]["a"]), FileFormatError, "character key"),
        (lambda d: d["letters"]["a"].update(advance=-2), FileFormatError, "advance must lie in"),
    ],
)
def test_malformed_letter_sets(
    letters: LetterSet, change: object, error: type, message: str
) -> None:
    data = _set_dict(letters)
    change(data)  # type: ignore[operator]
    with pytest.raises(error, match=message):
        letters_from_dict(data, "set.json")


def test_load_letters_errors(tmp_path: Path) -> None:
    with pytest.raises(FileNotFoundError, match="no such letter set"):
        load_letters(tmp_path / "missing.json")
    bad = tmp_path / "bad.json"
    bad.write_text("{not json", encoding="utf-8")
    with pytest.raises(FileFormatError, match="malformed or truncated JSON"):
        load_letters(bad)
    write_target = tmp_path / "list.json"
    write_target.write_text("[]", encoding="utf-8")
    with pytest.raises(FileFormatError, match="expected a JSON object"):
        load_letters(write_target)


# --------------------------------------------------------------------------- cache
def _cache_file(directory: Path) -> Path:
    files = sorted(directory.glob("letters-*.json"))
    assert len(files) == 1, files
    return files[0]


def test_cache_is_rebuilt_after_corruption(
    fast_build: list[int], tmp_path: Path, caplog: pytest.LogCaptureFixture
) -> None:
    first = builtin_letters(cache=tmp_path)
    path = _cache_file(tmp_path)
    path.write_bytes(b"\x00garbage{{{")
    LETTER_SETS.clear()
    with (
        caplog.at_level(logging.WARNING, logger="dmpjoin.handwriting"),
        pytest.warns(LetterCacheWarning, match=r"is corrupt .*; rebuilding it"),
    ):
        rebuilt = builtin_letters(cache=tmp_path)
    assert fast_build == [1, 1]
    assert f"letter cache {path} is corrupt" in caplog.text
    assert rebuilt.characters == first.characters
    # the file was rewritten, is valid again and is read back without a rebuild
    load_letters(path)
    LETTER_SETS.clear()
    again = builtin_letters(cache=tmp_path)
    assert fast_build == [1, 1]
    assert np.array_equal(
        again["a"].forms["medial"]["modified"].weights,
        first["a"].forms["medial"]["modified"].weights,
    )


@pytest.fixture
def fast_build(letters: LetterSet, monkeypatch: pytest.MonkeyPatch) -> list[int]:
    """Replace the (slow) builder by the session's set, counting the builds."""
    calls: list[int] = []

    def build(*args: object, **kwargs: object) -> LetterSet:
        calls.append(1)
        return letters

    monkeypatch.setattr(builtin_module, "build_builtin", build)
    LETTER_SETS.clear()
    return calls


@pytest.mark.parametrize(
    ("damage", "message"),
    [
        (lambda text: text[: len(text) // 2], "corrupt"),
        (lambda text: text.replace('"build_revision":', '"build_revision":-7,"x":'), "stale"),
        (lambda text: text.replace('"letters":{', '"letters":{"é":{},', 1), "corrupt"),
        (lambda text: "[]", "stale"),
    ],
)
def test_stale_or_damaged_cache_is_never_trusted(
    fast_build: list[int], tmp_path: Path, damage: object, message: str
) -> None:
    builtin_letters(cache=tmp_path)
    assert fast_build == [1]
    path = _cache_file(tmp_path)
    path.write_text(damage(path.read_text(encoding="utf-8")), encoding="utf-8")  # type: ignore[operator]
    LETTER_SETS.clear()
    with pytest.warns(LetterCacheWarning, match=message):
        builtin_letters(cache=tmp_path)
    assert fast_build == [1, 1]
    LETTER_SETS.clear()
    builtin_letters(cache=tmp_path)  # valid again: read, not rebuilt
    assert fast_build == [1, 1]


def test_memory_cache_and_use_cache_false(fast_build: list[int], tmp_path: Path) -> None:
    a = builtin_letters(cache=tmp_path)
    b = builtin_letters(cache=tmp_path)
    assert a is b and fast_build == [1]
    builtin_letters(cache=tmp_path / "unused", use_cache=False)
    assert not (tmp_path / "unused").exists() and fast_build == [1, 1]


def test_cache_key_depends_on_the_parameters(fast_build: list[int], tmp_path: Path) -> None:
    builtin_letters(cache=tmp_path)
    builtin_letters(TimingModel(speed=30.0), cache=tmp_path)
    assert len(list(tmp_path.glob("letters-*.json"))) == 2


def test_cache_dir_from_argument_env_or_platform(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    assert cache_dir(tmp_path) == tmp_path
    monkeypatch.setenv(CACHE_ENV, str(tmp_path / "env"))
    assert cache_dir() == tmp_path / "env"
    monkeypatch.delenv(CACHE_ENV)
    import platformdirs

    assert cache_dir() == Path(platformdirs.user_cache_dir("dmpjoin"))


def test_unwritable_cache_still_gives_letters(
    fast_build: list[int], tmp_path: Path, caplog: pytest.LogCaptureFixture
) -> None:
    blocker = tmp_path / "file"
    blocker.write_text("", encoding="utf-8")
    with caplog.at_level(logging.WARNING, logger="dmpjoin.handwriting"):
        letters = builtin_letters(cache=blocker / "sub")
    assert "cannot write the letter cache" in caplog.text
    assert "a" in letters
