"""Letters recorded with a jittery pen still join: the jitter is measured and smoothed out.

Jitter is white noise on every sample (at rest too) with a standard deviation given as a
fraction of the x-height (0.25 % is a quarter of a pixel at the studio's 100 px guide),
added like ``test_studio_letters.test_jittery_recordings_still_join`` does. The shape is
compared with the same letters recorded without jitter: what the person wrote.
"""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest

import recorded
from dmpjoin import Demonstration
from dmpjoin.errors import InvalidParameterError
from dmpjoin.handwriting import LetterSet, quality, recording, write
from dmpjoin.handwriting.quality import polyline_distance
from dmpjoin.handwriting.userset import learn_letters
from recorded import X_HEIGHT, make_folder, record
from test_studio_letters import WORDS, _body_errors

#: Jitter levels (standard deviation, fraction of the x-height).
LEVELS = (0.0, 0.0025, 0.005, 0.0075, 0.01)


def _jittery(table: np.ndarray, level: float, seed: int, shift: int = 17) -> np.ndarray:
    noisy = table.copy()
    rng = np.random.default_rng(seed + shift)
    noisy[:, 1:] += rng.normal(0.0, level * X_HEIGHT, noisy[:, 1:].shape)
    return noisy


def _demo(table: np.ndarray) -> Demonstration:
    return Demonstration(table[:, 0], table[:, 1:])


def _folder(root: Path, level: float, shift: int = 17) -> Path:
    """``make_folder`` of "nimua" with jitter of ``level`` on every sample (seeded by
    the sample's seed plus ``shift``)."""

    def jittery(*args: object, **kwargs: object) -> np.ndarray:
        seed = kwargs.get("seed", 0)
        assert isinstance(seed, int)
        return _jittery(record(*args, **kwargs), level, seed, shift)  # type: ignore[arg-type]

    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(recorded, "record", jittery)
        return make_folder(root, "nimua")


@pytest.fixture(scope="module")
def clean_folder(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return _folder(tmp_path_factory.mktemp("clean") / "hand", 0.0)


@pytest.fixture(scope="module", params=LEVELS, ids=lambda v: f"jitter {100 * v:g}%")
def learned(
    request: pytest.FixtureRequest, tmp_path_factory: pytest.TempPathFactory
) -> Iterator[tuple[float, Path, LetterSet]]:
    level = float(request.param)
    folder = _folder(tmp_path_factory.mktemp("jitter") / "hand", level)
    yield level, folder, learn_letters(folder)


def _shape_errors(
    text: str, letters: LetterSet, jittery: Path, clean: Path
) -> list[tuple[str, float]]:
    """``_body_errors`` of the letters learned from a jittery recording against the
    same letters recorded without jitter (same time stamps, jitter only on the
    positions). Every joined form is the whole letter, so no automatic cut point (one
    sample at the pen's speed is about 6 % of the x-height) decides what is compared."""
    return _body_errors(text, clean, letters)


@pytest.mark.parametrize("char", "nimua")
@pytest.mark.parametrize("level", [0.001, 0.0025, 0.005, 0.0075, 0.01])
def test_noise_level_measures_the_jitter(char: str, level: float) -> None:
    """Within 30 % of the jitter added (the resampling of the irregular time stamps
    smooths white noise a little, so the estimate is low rather than high)."""
    table = record(char)
    sigma = recording.noise_level(_demo(_jittery(table, level, 0)))
    assert 0.7 * level * X_HEIGHT <= sigma <= 1.05 * level * X_HEIGHT


@pytest.mark.parametrize("char", "nimua")
def test_a_clean_recording_is_kept_as_it_is(char: str) -> None:
    demo = _demo(record(char))
    assert recording.noise_level(demo) < 0.0002 * X_HEIGHT
    assert recording.smoothing_window(demo) == 1
    assert recording.denoise(demo) is demo
    # and trimmed as before: its own samples
    trimmed = recording.trim_rest(demo)
    first, _ = recording.moving_span(demo)
    np.testing.assert_array_equal(trimmed.y, demo.y[first : first + trimmed.n_samples])


def test_the_smoothing_follows_the_jitter() -> None:
    """More jitter, a longer fit; never longer than ``MAX_SMOOTHING``."""
    table = record("n")
    windows = [recording.smoothing_window(_demo(_jittery(table, v, 0))) for v in LEVELS]
    assert windows[0] == 1
    assert (np.diff(windows) >= 0).all()
    assert windows[-1] > windows[1] >= 5
    dt = _demo(table).dt
    huge = recording.smoothing_window(_demo(_jittery(table, 0.2, 0)))
    assert huge * dt <= recording.MAX_SMOOTHING + dt
    assert huge == max(5, 2 * int(recording.MAX_SMOOTHING / dt / 2) + 1)


@pytest.mark.parametrize("level", [0.0025, 0.005, 0.0075, 0.01])
def test_denoised_velocity_is_the_pens(level: float) -> None:
    """The velocity of the denoised recording is that of the pen without jitter, to about
    ``VELOCITY_NOISE`` of the median speed while it moves; the raw (central) differences
    are further off, twice as far from 0.75 % on."""
    table = record("m")
    clean = _demo(table)
    noisy = _demo(_jittery(table, level, 0))
    smooth = recording.denoise(noisy)
    assert smooth is not noisy and np.array_equal(smooth.t, noisy.t)
    first, last = recording.moving_span(clean)
    truth = recording.smoothed_velocity(clean)[first : last + 1]
    median = float(np.median(np.linalg.norm(truth, axis=1)))

    def rms(velocity: np.ndarray) -> float:
        error = np.linalg.norm(velocity[first : last + 1] - truth, axis=1)
        return float(np.sqrt(np.mean(error**2))) / median

    assert rms(smooth.velocity) <= 1.5 * recording.VELOCITY_NOISE
    assert rms(noisy.velocity) >= (2.0 if level >= 0.0075 else 1.2) * rms(smooth.velocity)
    # the positions stay on the pen's path: well within 3 % of the x-height
    assert polyline_distance(smooth.y, clean.y).max() <= 0.02 * X_HEIGHT


@pytest.mark.parametrize("window", [5, 7, 9, 15, 31])
@pytest.mark.parametrize("deriv", [0, 1])
def test_local_cubic_is_savgol_filter(window: int, deriv: int) -> None:
    """The local cubic fit with its weights computed once (recording._local_cubic) is
    scipy's Savitzky-Golay filter with polynomial ends, the plain reference."""
    from scipy.signal import savgol_filter

    rng = np.random.default_rng(window + 100 * deriv)
    dt = 1.0 / 160.0
    for n in (window, window + 1, 200):
        y = np.cumsum(rng.normal(size=(n, 2)), axis=0)
        expected = savgol_filter(y, window, 3, deriv=deriv, delta=dt, axis=0, mode="interp")
        got = recording._local_cubic(y, window, dt, deriv)
        np.testing.assert_allclose(got, expected, rtol=0, atol=1e-10 * np.abs(expected).max())
    with pytest.raises(ValueError):
        recording._local_cubic(np.zeros((window - 1, 2)), window, dt, deriv)


def test_denoise_leaves_short_and_still_strokes() -> None:
    t = np.linspace(0.0, 1.0, 50)
    short = Demonstration(t[:6], np.column_stack([t[:6], t[:6] ** 2]))
    assert recording.noise_level(short) == 0.0
    assert recording.denoise(short) is short


def test_jittery_rest_errors_still_raise() -> None:
    demo = _demo(_jittery(record("n"), 0.0075, 0))
    with pytest.raises(InvalidParameterError, match=r"rest_radius must be a number in \(0, 1\)"):
        recording.trim_rest(demo, rest_radius=0.0)
    with pytest.raises(InvalidParameterError, match=r"join_speed must be a number in \(0, 1\)"):
        recording.join_points(recording.trim_rest(demo), join_speed=1.0)


@pytest.mark.parametrize("text", WORDS)
def test_jittery_letters_join_at_speed_and_keep_their_shape(
    learned: tuple[float, Path, LetterSet], clean_folder: Path, text: str
) -> None:
    """At every jitter level up to 1 % of the x-height the lowest junction speed is at
    least half the stroke's median; up to 0.75 % each letter stays within 3 % of the
    x-height of the same letter recorded without jitter, over the middle 80 % of its
    arc length.
    At 1 % the shape is the limit: 2.8-3.8 % over three jitter seeds
    (bench/bench_jitter.py, docs/studio.md "Pen jitter"), held here at 4 % (without
    the smoothing: 4.7 % and written letters nowhere near their recorded bodies)."""
    level, folder, letters = learned
    ratio = quality(write(text, letters)).min_junction_ratio
    errors = _shape_errors(text, letters, folder, clean_folder)
    assert ratio >= 0.5, (level, ratio)
    assert max(e for _, e in errors) <= (0.03 if level <= 0.0075 else 0.04), (level, errors)
