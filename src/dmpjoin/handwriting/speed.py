"""The speed model of handwriting: the writer's motor model and the speed along a path
(step 2 of :mod:`.timing`).

:class:`TimingModel` holds the parameters. :func:`speed_factor` is the two-thirds power
law bounded by a tangential-acceleration ceiling (:func:`acceleration_ceiling`) and
limited smoothly to ``speed_range``; :func:`stroke_modulation` puts a bell on every
elementary stroke; :func:`smooth_along` smooths the result along the path.

Notes
-----
The two-thirds power law (Lacquaniti, Terzuolo and Viviani 1983) relates angular
velocity and curvature as ``A = K C^(2/3)``, that is tangential speed ``v = K kappa^(-1/3)``.
Segmenting handwriting into strokes at the zeros of the vertical velocity is the usual
practice of handwriting analysis (e.g. Teulings and Maarse 1984); each such stroke has
a single-peaked speed profile.
"""

from __future__ import annotations

import dataclasses
import itertools
from dataclasses import dataclass

import numpy as np

from .._validation import FloatArray, positive_float
from ..errors import InvalidParameterError

#: Exponent p of the smooth speed limits (:func:`speed_factor`).
LIMIT_SHARPNESS = 4.0
#: Exponent q of the smooth minimum of the forward and backward acceleration bounds
#: (:func:`acceleration_ceiling`).
CEILING_SHARPNESS = 2.0


@dataclass(frozen=True)
class TimingModel:
    """How a path is timed (the writer's motor model), at the letter set's own scale.

    Parameters
    ----------
    x_height : float, default=10.0
        Height h of a lower-case x (mm) in which the paths are given.
    speed : float, default=40.0
        Mean pen-down speed (mm/s) at which the letters are timed and learned; the gain
        ``A`` is set to give it over the lower-case alphabet.
    writing_speed : float or None, default=150.0
        Mean pen-down speed (mm/s) at which :func:`~dmpjoin.handwriting.write` writes by
        default: 150 mm/s at the 10 mm x-height is about 1.8 letters/s on lower-case
        text, an adult's copying tempo. None: ``speed``. Time-like parameters below
        (``stop_time``, ``hold``) are at ``speed`` and shrink by
        ``speed / writing_speed`` when written.
    speed_range : tuple of float, default=(0.35, 2.0)
        Smooth lower and upper limits (lo, hi) of the speed factor (:mod:`.timing`, step 2);
        the power-law factor of a bend of radius h is 1, 0.35 that of a radius of h / 23,
        2.0 that of 8 h.
    junction_speed : float, default=0.35
        Speed where letters join, as a multiple of the gain ``A`` (so the speed of a
        bend of radius h).
    blend : float, default=1.0
        Length, in x-heights, over which the speed blends into the junction speed.
        With 0.5 and 0.3 the speed of the connecting up-stroke fell into the junction
        and rose out of it within a few hundredths of a second: the built-in set's
        peak acceleration near its seams was 2.4 times the 99th percentile inside its
        letters; with 0.35 and 1.0 it is 0.81, the lowest junction speed 0.75 of the
        stroke's median (``bench/bench_legibility.py``; 0.5 and 1.0: 1.71, 0.4 and 1.0:
        1.20).
    smoothing : float, default=0.12
        Width (x-heights) of the Gaussian that smooths the speed factor along the
        path (the curvature of a spline through integer font points is noisy).
    stop_time : float, default=0.2
        Seconds to come to rest, or to leave it, at a stop.
    acceleration : float, default=0.7
        Tangential-acceleration ceiling in units of ``A^2 / h``: ``f^2`` (f the speed
        over ``A``) changes by at most twice this per x-height of path.
    stroke_depth : float, default=0.5
        Depth of the bell of each elementary stroke, in [0, 1): the speed factor is
        ``1 - stroke_depth`` at a vertical turning point and 1 between two.
    cusp_angle : float, default=100.0
        Turning angle (degrees) at a vertex above which the pen stops (a cusp).
    hold : float, default=0.1
        Seconds the pen rests at the end of a stroke that stops, before it lifts.
    rate : float, default=200.0
        Sampling rate of the demonstrations (Hz), that of the paper's tablet.
    """

    x_height: float = 10.0
    speed: float = 40.0
    writing_speed: float | None = 150.0
    speed_range: tuple[float, float] = (0.35, 2.0)
    junction_speed: float = 0.35
    blend: float = 1.0
    smoothing: float = 0.12
    stop_time: float = 0.2
    acceleration: float = 0.7
    stroke_depth: float = 0.5
    cusp_angle: float = 100.0
    hold: float = 0.1
    rate: float = 200.0

    def __post_init__(self) -> None:
        for name in (
            "x_height",
            "speed",
            "junction_speed",
            "blend",
            "smoothing",
            "stop_time",
            "acceleration",
            "rate",
        ):
            positive_float(getattr(self, name), name)
        positive_float(self.hold, "hold", allow_zero=True)
        if self.writing_speed is not None:
            positive_float(self.writing_speed, "writing_speed")
        if not 0 <= self.stroke_depth < 1:
            raise InvalidParameterError(f"stroke_depth must be in [0, 1), got {self.stroke_depth}")
        lo, hi = (float(v) for v in self.speed_range)
        if not 0 < lo < hi:
            raise InvalidParameterError(f"speed_range must be 0 < lo < hi, got {self.speed_range}")
        object.__setattr__(self, "speed_range", (lo, hi))
        if not 0 < self.cusp_angle < 180:
            raise InvalidParameterError(f"cusp_angle must be in (0, 180), got {self.cusp_angle}")

    def as_dict(self) -> dict[str, object]:
        """The parameters as plain JSON values."""
        data = dataclasses.asdict(self)
        data["speed_range"] = list(self.speed_range)
        return data


def smooth_along(
    log_factor: FloatArray, s: FloatArray, width: float, cusps: list[int]
) -> FloatArray:
    """``exp`` of ``log_factor`` smoothed by a Gaussian of ``width`` along arc length.

    Each piece between cusps is smoothed on its own (a stop is a stop). The curvature
    of a spline through integer font points is noisy; the smoothing gives the
    bell-shaped speed profiles of real strokes.
    """
    out = np.empty_like(log_factor)
    bounds = [0, *cusps, len(s) - 1]
    for a, b in itertools.pairwise(bounds):
        seg_s, seg = s[a : b + 1], log_factor[a : b + 1]
        length = seg_s[-1] - seg_s[0]
        n = max(8, int(np.ceil(length / (width / 8))) + 1)
        grid = np.linspace(seg_s[0], seg_s[-1], n)
        values = np.interp(grid, seg_s, seg)
        step = grid[1] - grid[0]
        half = int(np.ceil(3 * width / step))
        kernel = np.exp(-0.5 * (np.arange(-half, half + 1) * step / width) ** 2)
        padded = np.pad(values, half, mode="edge")
        smooth = np.convolve(padded, kernel / kernel.sum(), mode="valid")
        out[a : b + 1] = np.interp(seg_s, grid, smooth)
    return np.asarray(np.exp(out))


def acceleration_ceiling(
    factor: FloatArray, x: FloatArray, stops: FloatArray, rate: float, floor: float
) -> FloatArray:
    """The power-law factor bounded so that its square changes by at most ``2 rate`` per
    x-height of path, and falls to ``floor`` at every stop (mask ``stops``), along the
    last axis.

    ``w = factor**2`` is the squared speed in units of ``A**2``; ``dw/dx <= 2 rate`` (x the
    arc length in x-heights) bounds the tangential acceleration by ``rate A**2 / h``, as
    ``d(v**2)/ds = 2 a``. The bound is ``min_j (c_j + 2 rate |x_i - x_j|)`` over every
    sample j (``c_j`` its own ``w``): one running minimum forward (how fast the pen can
    be, having sped up since the last slow point) and one backward (how fast it may be,
    to slow down in time for the next). The two are combined by the smooth minimum
    ``(F^-q + B^-q)^(-1/q)``, ``q = CEILING_SHARPNESS``, so that where they cross, at the
    top of a straight stroke, the speed has a rounded peak instead of a corner.
    """
    w = factor**2
    w = np.where(stops, np.minimum(w, floor**2), w)
    slope = 2.0 * rate * x
    forward = slope + np.minimum.accumulate(w - slope, axis=-1)
    backward = -slope + np.minimum.accumulate((w + slope)[..., ::-1], axis=-1)[..., ::-1]
    q = CEILING_SHARPNESS
    return np.asarray(np.sqrt((forward**-q + backward**-q) ** (-1.0 / q)))


def speed_factor(
    kappa: FloatArray, s: FloatArray, stops: FloatArray, model: TimingModel
) -> FloatArray:
    """Speed over the gain ``A`` along the path, before smoothing (:mod:`.timing`, step 2).

    The two-thirds power law ``(kappa h)^(-1/3)``, bounded by the acceleration ceiling
    (:func:`acceleration_ceiling`), then limited smoothly to ``speed_range``:
    ``(f^p + lo^p)^(1/p)`` from below and ``(f^-p + hi^-p)^(-1/p)`` from above with
    ``p = LIMIT_SHARPNESS``. Neither limit is ever reached, so the speed never stays
    constant where the path is straight.
    """
    h = model.x_height
    lo, hi = model.speed_range
    factor = np.cbrt(1.0 / np.maximum(kappa * h, 1e-9))
    factor = acceleration_ceiling(factor, s / h, stops, model.acceleration, lo)
    p = LIMIT_SHARPNESS
    factor = (factor**p + lo**p) ** (1.0 / p)
    return np.asarray((factor**-p + hi**-p) ** (-1.0 / p))


def stroke_modulation(
    y: FloatArray,
    s: FloatArray,
    cusps: list[int],
    open_start: FloatArray,
    open_end: FloatArray,
    model: TimingModel,
) -> FloatArray:
    """A bell per elementary stroke: ``1 - depth * cos^2(pi u)``, u in [0, 1] across it.

    An elementary stroke runs between consecutive *vertical turning points* (where the
    path's height has a local extremum, the usual segmentation of handwriting into up-
    and down-strokes) or stops; the factor is ``1 - depth`` at its ends and 1 in its
    middle, with zero slope at both. A stroke that ends at a moving end (a junction,
    which lies in the middle of the connecting up-stroke) is half a bell: it rises to 1
    at that end. ``y``, ``s``: ``(B, N)``, a path per row; ``open_start``, ``open_end``:
    ``(B,)`` booleans, whether each path's ends are moving.
    """
    rows, n = s.shape
    index = np.broadcast_to(np.arange(n), (rows, n))
    sign = np.sign(np.diff(y, axis=1))
    # carry the last non-zero direction through flat runs (the first one before it),
    # then find where it flips
    nonzero = sign != 0
    last = np.maximum.accumulate(np.where(nonzero, index[:, :-1], -1), axis=1)
    last = np.where(last < 0, np.argmax(nonzero, axis=1)[:, None], last)
    sign = np.take_along_axis(sign, last, axis=1)
    bound = np.zeros((rows, n), dtype=bool)
    bound[:, [0, *cusps, n - 1]] = True
    bound[:, 1:-1] |= sign[:, 1:] * sign[:, :-1] < 0
    # each sample's stroke: from the last bound at or before it (the last sample: the
    # last stroke's) to the next bound after it
    starts = bound.copy()
    starts[:, -1] = False
    a = np.maximum.accumulate(np.where(starts, index, 0), axis=1)
    after = np.where(bound, index, n - 1)[:, ::-1]
    b = np.concatenate(
        [np.minimum.accumulate(after[:, :-1], axis=1)[:, ::-1], np.full((rows, 1), n - 1)],
        axis=1,
    )
    stroke = np.cumsum(starts, axis=1) - 1
    s_a = np.take_along_axis(s, a, axis=1)
    span = np.take_along_axis(s, b, axis=1) - s_a
    # u runs 0 -> 1 across a stroke; an open (moving) end is the bell's top, u = 1/2
    u0 = np.where((stroke == 0) & open_start[:, None], 0.5, 0.0)
    u1 = np.where((stroke == stroke[:, -1:]) & open_end[:, None], 0.5, 1.0)
    with np.errstate(invalid="ignore", divide="ignore"):
        u = np.where(span > 0, u0 + (u1 - u0) * (s - s_a) / span, 0.0)
    return np.asarray(1.0 - model.stroke_depth * np.cos(np.pi * u) ** 2)
