"""Connectors timed and learned in batches: the same results as one at a time, an explicit cache."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest
from scipy.interpolate import CubicSpline

from dmpjoin.errors import InvalidParameterError
from dmpjoin.handwriting import LetterSet, write
from dmpjoin.handwriting import connectors as connectors_module
from dmpjoin.handwriting import letters as letters_module
from dmpjoin.handwriting.cache import ConnectorCache
from dmpjoin.handwriting.connectors import connector_paths
from dmpjoin.handwriting.font import font_glyphs
from dmpjoin.handwriting.geometry import spline_pieces
from dmpjoin.handwriting.plan import end_accelerations
from dmpjoin.handwriting.timing import (
    BATCH_ROWS,
    JUNCTION_DIRECTION,
    EndSpec,
    TimingModel,
    path_timings,
    time_path,
    time_paths,
)
from dmpjoin.handwriting.userset import learn_letters
from recorded import make_folder


@pytest.fixture(scope="module")
def hand(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A recorded hand (letters from rest): its exits and entries need connectors."""
    return make_folder(tmp_path_factory.mktemp("hand") / "hand", "naoue", samples=2, variation=0.03)


def _junctions(letters: LetterSet) -> list[tuple[np.ndarray, ...]]:
    """Every pair of joining letters, in the forms a word gives them."""
    ends = []
    for a in letters.letters.values():
        for b in letters.letters.values():
            if a.joins_right and b.joins_left:
                p, q = a.primitive("initial", "modified"), b.primitive("final", "modified")
                ends.append(
                    (
                        p.goal,
                        p.end_velocity,
                        a.advance * np.array([1.0, 0]) + q.start,
                        q.start_velocity,
                        end_accelerations(p)[1],
                        end_accelerations(q)[0],
                    )
                )
    return ends


def test_the_batched_spline_is_scipys() -> None:
    rng = np.random.default_rng(3)
    points = np.cumsum(rng.normal(size=(3, 9, 2)), axis=1)
    start = np.array([[1.0, 0.0], [np.nan, np.nan], [0.6, 0.8]])
    end = np.array([[np.nan, np.nan], [0.0, 1.0], [0.6, -0.8]])
    pos, d1, d2 = spline_pieces(points, start, end, 12)
    for row in range(3):
        knots = np.concatenate(
            [[0.0], np.cumsum(np.sqrt(np.linalg.norm(np.diff(points[row], axis=0), axis=1)))]
        )
        step = np.sqrt(np.linalg.norm(points[row, 1] - points[row, 0]))
        last = np.sqrt(np.linalg.norm(points[row, -1] - points[row, -2]))
        bc = (
            (2, np.zeros(2)) if np.isnan(start[row, 0]) else (1, start[row] * step),
            (2, np.zeros(2)) if np.isnan(end[row, 0]) else (1, end[row] * last),
        )
        spline = CubicSpline(knots, points[row], bc_type=bc)
        u = np.concatenate(
            [(knots[:-1, None] + np.diff(knots)[:, None] * np.arange(12) / 12).ravel(), knots[-1:]]
        )
        np.testing.assert_allclose(pos[row], spline(u), rtol=0, atol=1e-12)
        np.testing.assert_allclose(d1[row], spline(u, 1), rtol=0, atol=1e-12)
        np.testing.assert_allclose(d2[row], spline(u, 2), rtol=0, atol=1e-11)


def test_time_paths_equal_time_path_path_by_path() -> None:
    model = TimingModel()
    glyphs = font_glyphs("anoxt.")
    paths, starts, ends = [], [], []
    for glyph in glyphs.values():
        for path in glyph.paths:
            for a, b in ((False, False), (True, True), (True, False)):
                paths.append(path * 10)
                starts.append(EndSpec(a, JUNCTION_DIRECTION if a else None))
                ends.append(EndSpec(b))
    # and many paths of the same length and no cusp, timed together (across BATCH_ROWS)
    rng = np.random.default_rng(0)
    for k in range(BATCH_ROWS + 6):
        t = np.linspace(0.0, 1.0, 24)[:, None]
        paths.append(np.hstack([t * 8, np.sin(3 * t + k) * rng.uniform(1, 4)]))
        starts.append(EndSpec(bool(k % 2), np.array([1.0, 0.5]) if k % 3 else None, 30.0))
        ends.append(EndSpec(bool(k % 5)))
    batch = time_paths(paths, model, 40.0, starts, ends)
    assert len(batch) == len(paths)
    for path, start, end, timed in zip(paths, starts, ends, batch, strict=True):
        alone = time_path(path, model, 40.0, start, end)
        np.testing.assert_array_equal(timed.demo.t, alone.demo.t)
        np.testing.assert_array_equal(timed.demo.y, alone.demo.y)
        np.testing.assert_array_equal(timed.demo.velocity, alone.demo.velocity)
        np.testing.assert_array_equal(timed.smooth, alone.smooth)
    with pytest.raises(InvalidParameterError, match="one start and one end per path"):
        time_paths(paths, model, 40.0, starts[:-1], ends)
    with pytest.raises(InvalidParameterError, match="at least two distinct"):
        time_paths([paths[0], np.ones((3, 2))], model, 40.0, starts[:2], ends[:2])


def test_path_timings_are_the_timed_demonstrations_duration_and_interval() -> None:
    model = TimingModel()
    rng = np.random.default_rng(5)
    paths, starts, ends = [], [], []
    for k in range(BATCH_ROWS + 9):  # moving and resting ends (a rest holds), cusps
        n = 5 + k % 4
        points = np.cumsum(rng.normal(size=(n, 2)) + np.array([1.0, 0.0]), axis=0)
        if k % 7 == 0:
            points[-1] = points[-3]  # turns back: a cusp
        paths.append(points * 5)
        starts.append(EndSpec(bool(k % 2), np.array([0.6, 0.8]) if k % 3 else None))
        ends.append(EndSpec(bool(k % 5), None, 25.0 if k % 4 else None))
    timed = time_paths(paths, model, 40.0, starts, ends)
    timings = path_timings(paths, model, 40.0, starts, ends)
    assert len(timings) == len(paths)
    assert {bool(spec.moving) for spec in ends} == {False, True}
    for path, (duration, dt) in zip(timed, timings, strict=True):
        assert duration == path.demo.duration and dt == path.demo.dt
    with pytest.raises(InvalidParameterError, match="one start and one end per path"):
        path_timings(paths, model, 40.0, starts[:-1], ends)


def test_connector_paths_are_those_of_sampled_timing(hand: Path, monkeypatch) -> None:
    # the reference: each connector from the power-law curve sampled (time_paths)
    letters = learn_letters(hand)
    ends = [e for e in _junctions(letters) if np.linalg.norm(e[2] - e[0]) > 0.1]
    plain = ends[:3] + [e[:4] for e in ends[:3]]  # with accelerations and without
    fast = connector_paths(plain, letters.timing, letters.gain, letters.x_height)

    def sampled(paths, model, gain, starts, stops):
        return [(p.demo.duration, p.demo.dt) for p in time_paths(paths, model, gain, starts, stops)]

    monkeypatch.setattr(connectors_module, "path_timings", sampled)
    slow = connector_paths(plain, letters.timing, letters.gain, letters.x_height)
    for a, b in zip(fast, slow, strict=True):
        np.testing.assert_array_equal(a.demo.t, b.demo.t)
        np.testing.assert_array_equal(a.demo.y, b.demo.y)
        np.testing.assert_array_equal(a.demo.velocity, b.demo.velocity)
        np.testing.assert_array_equal(a.smooth, b.smooth)


def test_connector_paths_time_each_as_alone(hand: Path) -> None:
    letters = learn_letters(hand)
    ends = [e for e in _junctions(letters) if np.linalg.norm(e[2] - e[0]) > 0.1]
    assert len(ends) > 10
    batch = connector_paths(ends, letters.timing, letters.gain)
    for item, timed in zip(ends, batch, strict=True):
        alone = connector_paths([item], letters.timing, letters.gain)[0]
        np.testing.assert_array_equal(timed.demo.y, alone.demo.y)
        np.testing.assert_array_equal(timed.demo.velocity, alone.demo.velocity)


def test_connectors_are_learned_once_per_geometry_and_kind(hand: Path, monkeypatch) -> None:
    letters = learn_letters(hand)
    ends = _junctions(letters)
    timed: list[int] = []
    real = letters_module.connector_paths

    def spy(items, *args):  # how many connectors are timed, in how many calls
        timed.append(len(items))
        return real(items, *args)

    monkeypatch.setattr(letters_module, "connector_paths", spy)
    assert len(letters.connector_cache) == 0
    links = letters.connectors(ends + ends, "modified")
    assert len(links) == 2 * len(ends)
    assert len(timed) == 1 and 0 < timed[0] <= len(ends)
    geometries = len(letters.connector_cache)
    assert timed[0] <= geometries <= len(ends)
    # asked again (or another kind of the same junctions): nothing is timed again
    assert letters.connectors(ends, "modified") == links[: len(ends)]
    original = letters.connectors(ends, "original")
    assert len(timed) == 1 and len(letters.connector_cache) == geometries
    # each equals the connector learned alone, by a set with an empty cache
    fresh = dataclasses.replace(letters, connector_cache=ConnectorCache())
    for item, link, other in zip(ends, links[: len(ends)], original, strict=True):
        alone = {kind: fresh.connectors([item], kind)[0] for kind in ("modified", "original")}
        if link is None:
            assert alone["modified"] is None and alone["original"] is None and other is None
            continue
        assert alone["modified"] is not None and alone["original"] is not None
        assert other is not None
        np.testing.assert_array_equal(link.weights, alone["modified"].weights)
        np.testing.assert_array_equal(other.weights, alone["original"].weights)
        np.testing.assert_array_equal(link.info["reference"], alone["modified"].info["reference"])
        assert other.kind == "original" and link.kind == "modified"
    # the first junction of each geometry is timed from its own (unrounded) ends
    seen = set()
    for item, link in zip(ends, links, strict=False):
        step = letters_module.ACCELERATION_KEY * letters.speed**2 / letters.x_height
        key = letters_module._connector_key(*letters_module.connector_ends(*item), step=step)
        if link is None or key in seen:
            continue
        seen.add(key)
        exit_point, exit_velocity, entry_point, entry_velocity, *acc = item
        path = connector_paths(
            [(np.zeros(2), exit_velocity, entry_point - exit_point, entry_velocity, *acc)],
            letters.timing,
            letters.gain,
            letters.x_height,
        )[0]
        np.testing.assert_array_equal(link.info["reference"], path.smooth)


def test_the_cache_is_bounded_and_can_be_cleared(hand: Path) -> None:
    letters = dataclasses.replace(learn_letters(hand), connector_cache=ConnectorCache(max_size=5))
    ends = _junctions(letters)
    links = letters.connectors(ends, "modified")
    assert len(links) == len(ends)  # all answered, although more than the cache keeps
    assert len(letters.connector_cache) == 5
    letters.connector_cache.clear()
    assert len(letters.connector_cache) == 0


def test_a_set_that_does_not_remember(hand: Path) -> None:
    @dataclasses.dataclass(frozen=True)
    class Forgetful(LetterSet):
        remembers_connectors = False

    base = learn_letters(hand)
    forgetful = Forgetful(**{f.name: getattr(base, f.name) for f in dataclasses.fields(LetterSet)})
    a = write("noun", forgetful)
    assert len(forgetful.connector_cache) == 0
    np.testing.assert_array_equal(
        a.strokes[0].trajectory.y, write("noun", base).strokes[0].trajectory.y
    )


def test_write_is_the_same_with_a_cold_or_warm_cache(hand: Path) -> None:
    letters = learn_letters(hand)
    text = "noun one neon\nanon aeon"
    cold = write(text, letters, variation=0.5, seed=4)
    assert len(letters.connector_cache) > 0
    warm = write(text, letters, variation=0.5, seed=4)
    for a, b in zip(cold.strokes, warm.strokes, strict=True):
        np.testing.assert_array_equal(a.trajectory.y, b.trajectory.y)
        np.testing.assert_array_equal(a.reference, b.reference)
