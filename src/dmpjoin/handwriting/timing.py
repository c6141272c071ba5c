"""From a polyline to a timed demonstration: spline path, human speed profile, stops.

A glyph of the font is a polyline. :func:`time_path` turns it into a demonstration as a
writer would produce it:

1. **Path.** The polyline is cut at its *cusps* (vertices where the direction turns by
   more than ``TimingModel.cusp_angle``, such as a retrace at the top of a stem), and
   each piece becomes an interpolating cubic spline through its vertices with
   centripetal parameters (no overshoot, no spurious loops). An end that joins a
   neighbour can be clamped to a given direction.
2. **Speed.** The speed along the path, as a multiple f of the gain ``A``, is

   * the two-thirds power law ``f = (kappa h)^(-1/3)`` (curvature kappa, x-height h):
     slow in tight bends, fast where the path is straight;
   * bounded by a tangential-acceleration ceiling: ``f^2`` changes by at most
     ``2 acceleration`` per x-height of path and falls to ``lo`` at every stop, so on a
     straight stem the speed rises and falls (``v^2 = v_0^2 + 2 a d``, with a rounded
     top) instead of sitting at a limit;
   * limited smoothly to ``speed_range = (lo, hi)``: ``(f^p + lo^p)^(1/p)`` and
     ``(f^-p + hi^-p)^(-1/p)`` with ``p = LIMIT_SHARPNESS``, limits that are approached,
     never reached (the former hard clip made every long stem a plateau);
   * times a bell per *elementary stroke*, ``1 - stroke_depth cos^2(pi u)``, u running
     from 0 to 1 between consecutive vertical turning points (local extrema of the
     height: the up- and down-strokes of handwriting) or stops, so a round bowl, of
     nearly constant curvature, still speeds up and slows down as a hand does;
   * smoothed along the path (a Gaussian of ``smoothing`` x-heights on ``log f``: the
     curvature of a spline through integer font points is noisy).

   Towards an end that joins a neighbour the speed blends smoothly (over ``blend``
   x-heights) into the junction speed, so that two letters meeting there move at the
   same velocity (such an end lies in the middle of the connecting up-stroke, where the
   stroke's bell is at its top).
3. **Stops.** At a cusp and at an end that does not join (the first and last letter of
   a word) the pen stops: time runs through a window ``w(t)`` that falls to 0 and
   rises back like ``3x^2 - 2x^3`` over ``stop_time`` seconds, so speed and
   acceleration are continuous and the pen is at rest there.
4. **Sampling.** Positions on the uniform grid of ``rate`` Hz (the duration is
   rounded up to whole samples by a tiny uniform slow-down); a stroke that stops rests
   ``hold`` seconds before the pen lifts. Boundary velocities are
   the exact velocities of the timed path: zero at a stop, the junction velocity at a
   joining end (data, not zero: docs/paper-notes.md, "Initial state").

Letters are timed and learned at ``speed``; the writer plays them back at
``writing_speed`` (a pure change of tau, exact for DMPs), so the DMPs' fixed time
constants (alpha_z, the gate) stay slow compared with the letters' features.

Step 1 is :mod:`.geometry`, step 2 :mod:`.speed` (with :class:`TimingModel` and the
references for the power law and the strokes), step 3 :mod:`.timewarp`; this module
puts them together and samples. The arc length at the sample times is a monotone cubic
(:class:`scipy.interpolate.PchipInterpolator`) through (steady time, arc length), so
the speed is continuous.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np
from numpy.typing import ArrayLike

from .._validation import FloatArray
from ..demonstration import Demonstration
from ..errors import InvalidParameterError
from .geometry import clean_polyline, find_cusps, smooth_paths
from .speed import TimingModel as TimingModel
from .speed import smooth_along, speed_factor, stroke_modulation
from .timewarp import steady_time, warp

#: Revision of the timing algorithm (part of the built-in letter cache's key): bump it
#: whenever :func:`time_path` times a path differently for the same parameters.
TIMING_REVISION = 2

#: Paths timed together as rows of one array by :func:`time_paths` (more rows gain nothing
#: and cost memory: each row is a dense path of about 50 samples per polyline point).
BATCH_ROWS = 64

#: Direction in which lower-case letters of the font cross the connecting line,
#: up and to the right at atan(3/2) = 56.3 degrees (x, y up).
JUNCTION_DIRECTION = np.array([2.0, 3.0]) / np.sqrt(13.0)


@dataclass(frozen=True)
class EndSpec:
    """How a path begins or ends.

    Parameters
    ----------
    moving : bool
        False: the pen is at rest there. True: it moves at the junction speed.
    direction : array of shape (2,), optional
        Direction of motion at a moving end (the spline is clamped to it); None keeps
        the path's own tangent.
    speed : float, optional
        Speed (mm/s) at a moving end; default the model's junction speed.
    """

    moving: bool
    direction: FloatArray | None = None
    speed: float | None = None


REST = EndSpec(False)


@dataclass(frozen=True)
class TimedPath:
    """A timed path: the demonstration and the smooth path it was sampled from.

    Parameters
    ----------
    demo : Demonstration
    smooth : array of shape (n_dense, 2)
        The smooth path densely sampled (mm).
    """

    demo: Demonstration
    smooth: FloatArray


def time_path(
    points: ArrayLike,
    model: TimingModel,
    gain: float,
    start: EndSpec = REST,
    end: EndSpec = REST,
) -> TimedPath:
    """Time a polyline (mm) as a writer would and sample it as a demonstration.

    Parameters
    ----------
    points : array of shape (n_points, 2)
        The polyline in mm.
    model : TimingModel
    gain : float
        ``A`` of the power law (mm/s), see :func:`power_law_gain`.
    start, end : EndSpec
        Rest, or moving (at the junction speed ``junction_speed * gain`` unless given,
        along a given direction or the path's own tangent).

    Returns
    -------
    TimedPath
        The demonstration (``t`` from 0, 2-D, boundary velocities exact) and the
        dense smooth path.

    Raises
    ------
    InvalidParameterError
        Fewer than two distinct points.
    """
    return time_paths([points], model, gain, [start], [end])[0]


def time_paths(
    paths: Sequence[ArrayLike],
    model: TimingModel,
    gain: float,
    starts: Sequence[EndSpec],
    ends: Sequence[EndSpec],
) -> list[TimedPath]:
    """:func:`time_path` of many polylines at once (the same results, path by path).

    Paths with the same number of points and the same cusps (e.g. every connector,
    :func:`~dmpjoin.handwriting.connectors.connector_paths`) go through the splines,
    the speed profile and the time integration together, as rows of arrays
    (``BATCH_ROWS`` at a time); only the smoothing along the path and the sampling,
    whose lengths differ, are done a path at a time.

    Parameters
    ----------
    paths : sequence of array of shape (n_points, 2)
    model : TimingModel
    gain : float
    starts, ends : sequence of EndSpec
        One per path.

    Returns
    -------
    list of TimedPath
        In the order of ``paths``.

    Raises
    ------
    InvalidParameterError
        A path with fewer than two distinct points, or ``starts``/``ends`` of another
        length than ``paths``.
    """
    return _time_all(paths, model, gain, starts, ends, sample=True)


def path_timings(
    paths: Sequence[ArrayLike],
    model: TimingModel,
    gain: float,
    starts: Sequence[EndSpec],
    ends: Sequence[EndSpec],
) -> list[tuple[float, float]]:
    """The duration and sample interval of each path as :func:`time_paths` times it
    (``demo.duration``, ``demo.dt``, the same floats), without sampling the paths:
    what a connector that meets the letters' accelerations takes from its power-law
    timing (:func:`~dmpjoin.handwriting.connectors.connector_paths`).

    Parameters and errors as for :func:`time_paths`.

    Returns
    -------
    list of (float, float)
        Seconds, in the order of ``paths``.
    """
    return _time_all(paths, model, gain, starts, ends, sample=False)


def _time_all(
    paths: Sequence[ArrayLike],
    model: TimingModel,
    gain: float,
    starts: Sequence[EndSpec],
    ends: Sequence[EndSpec],
    sample: bool,
) -> list[Any]:
    """:func:`time_paths` (``sample``) or :func:`path_timings`."""
    if not len(starts) == len(ends) == len(paths):
        raise InvalidParameterError("time_paths needs one start and one end per path")
    groups: dict[tuple[int, tuple[int, ...]], list[int]] = {}
    cleaned = []
    for k, points in enumerate(paths):
        pts = clean_polyline(np.asarray(points, dtype=float))
        if pts.ndim != 2 or pts.shape[1] != 2 or len(pts) < 2:
            raise InvalidParameterError("a path needs at least two distinct (x, y) points")
        cleaned.append(pts)
        groups.setdefault((len(pts), tuple(find_cusps(pts, model.cusp_angle))), []).append(k)
    out: list[Any] = [None] * len(paths)
    chunks = [
        (cusps, members[i : i + BATCH_ROWS])
        for (_, cusps), members in groups.items()
        for i in range(0, len(members), BATCH_ROWS)
    ]
    for cusps, members in chunks:
        timed = _time_group(
            np.stack([cleaned[k] for k in members]),
            list(cusps),
            model,
            gain,
            [starts[k] for k in members],
            [ends[k] for k in members],
            sample,
        )
        for k, item in zip(members, timed, strict=True):
            out[k] = item
    return [item for item in out if item is not None]


def _directions(specs: list[EndSpec]) -> FloatArray:
    """The clamped direction of each end, a row each (NaN: free)."""
    rows = np.full((len(specs), 2), np.nan)
    for k, spec in enumerate(specs):
        if spec.moving and spec.direction is not None:
            rows[k] = spec.direction
    return rows


def _end_velocity(spec: EndSpec, tangent: FloatArray, speed: float, stretch: float) -> FloatArray:
    """The velocity at an end: zero at rest, else ``speed / stretch`` along the given
    direction or the path's own ``tangent``."""
    if not spec.moving:
        return np.zeros(2)
    direction = tangent if spec.direction is None else np.asarray(spec.direction, dtype=float)
    return np.asarray(direction / np.linalg.norm(direction) * speed / stretch)


def _time_group(
    points: FloatArray,
    cusps: list[int],
    model: TimingModel,
    gain: float,
    starts: list[EndSpec],
    ends: list[EndSpec],
    sample: bool = True,
) -> list[Any]:
    """:func:`time_paths` of B polylines ``(B, m, 2)`` with the same cusps; without
    ``sample``, each one's ``(duration, dt)`` only (:func:`path_timings`)."""
    from scipy.interpolate import PchipInterpolator  # import dmpjoin.handwriting stays light

    dense, s, kappa, cusp_samples, tangents = smooth_paths(
        points, _directions(starts), _directions(ends), cusps
    )
    rows, n_dense = s.shape
    h = model.x_height
    moving_start = np.array([spec.moving for spec in starts])
    moving_end = np.array([spec.moving for spec in ends])
    stops = np.zeros((rows, n_dense), dtype=bool)
    stops[:, cusp_samples] = True
    stops[:, 0] |= ~moving_start
    stops[:, -1] |= ~moving_end
    factor = speed_factor(kappa, s, stops, model)
    factor = factor * stroke_modulation(
        dense[..., 1], s, cusp_samples, moving_start, moving_end, model
    )
    width = model.smoothing * h
    v = gain * np.stack(
        [smooth_along(f, x, width, cusp_samples) for f, x in zip(np.log(factor), s, strict=True)]
    )
    blend = model.blend * h
    for specs, moving, distance in (
        (starts, moving_start, s),
        (ends, moving_end, s[:, -1:] - s),
    ):
        target = np.array(
            [model.junction_speed * gain if spec.speed is None else spec.speed for spec in specs]
        )[:, None]
        x = np.clip(distance / blend, 0.0, 1.0)
        weight = 1.0 - (3 * x**2 - 2 * x**3)
        v = np.where(moving[:, None], v + weight * (target - v), v)
    v = np.maximum(v, 1e-3 * gain)
    # steady time along the path, split at the stops
    ds = np.diff(s, axis=1)
    tau = np.concatenate(
        [np.zeros((rows, 1)), np.cumsum(ds * 0.5 * (1.0 / v[:, 1:] + 1.0 / v[:, :-1]), axis=1)],
        axis=1,
    )
    bounds = [0, *cusp_samples, n_dense - 1]
    steady = np.diff(tau[:, bounds], axis=1)
    increasing = np.asarray((np.diff(tau, axis=1) > 0).all(axis=1))
    out: list[Any] = []
    for row in range(rows):
        start, end = starts[row], ends[row]
        stops_at = [
            (k > 0 or not start.moving, k < len(bounds) - 2 or not end.moving)
            for k in range(len(bounds) - 1)
        ]
        durations, ramps = warp(steady[row], stops_at, model.stop_time)
        total = float(durations.sum())
        n = max(4, int(np.ceil(total * model.rate - 1e-9)) + 1)
        stretch = (n - 1) / model.rate / total
        t = np.linspace(0.0, total, n)
        times = t * stretch
        # the pen rests a moment before it lifts: the learned primitive then ends at
        # rest too (least squares on positions alone leaves the end velocity free)
        extra = max(1, round(model.hold * model.rate)) if not end.moving and model.hold > 0 else 0
        if extra:
            times = np.concatenate([times, times[-1] + np.arange(1, extra + 1) / model.rate])
        if not sample:  # as Demonstration reads them from its (uniform) stamps
            span = times[-1] - times[0]
            out.append((float(span), float(span / (times.shape[0] - 1))))
            continue
        steady_t = steady_time(t, durations, ramps, stops_at, steady[row])
        steady_t[-1] = tau[row, -1]
        # arc length at the sample times: a monotone cubic through (tau, s), so that the
        # speed is continuous (linear interpolation would hold it constant between dense
        # points)
        knots, arc_lengths = tau[row], s[row]
        if not increasing[row]:
            keep = np.concatenate([[True], np.diff(knots) > 0])
            knots, arc_lengths = knots[keep], arc_lengths[keep]
        arc = PchipInterpolator(knots, arc_lengths)(np.clip(steady_t, 0.0, knots[-1]))
        path = dense[row]
        xy = np.column_stack(
            [np.interp(arc, s[row], path[:, 0]), np.interp(arc, s[row], path[:, 1])]
        )
        if extra:
            xy = np.concatenate([xy, np.repeat(xy[-1:], extra, axis=0)])
        demo = Demonstration(
            times,
            xy,
            start_velocity=_end_velocity(start, tangents[0][row], v[row, 0], stretch),
            end_velocity=_end_velocity(end, tangents[1][row], v[row, -1], stretch),
        )
        out.append(TimedPath(demo, path))
    return out


def power_law_gain(
    paths: list[FloatArray], model: TimingModel, ends: Literal["moving", "rest"] = "moving"
) -> float:
    """The gain ``A`` that gives the model's mean speed over ``paths`` (mm).

    Parameters
    ----------
    paths : list of array of shape (n_points, 2)
        Typically the main paths of the lower-case letters.
    model : TimingModel
    ends : {"moving", "rest"}, default="moving"
        Whether the paths are timed as joined letters (moving ends, along their own
        tangents) or alone.

    Returns
    -------
    float
        mm/s.
    """
    spec = EndSpec(ends == "moving")
    gain = model.speed
    for _ in range(20):
        length = duration = 0.0
        for path in paths:
            timed = time_path(path, model, gain, spec, spec)
            y = timed.demo.y
            length += float(np.linalg.norm(np.diff(y, axis=0), axis=1).sum())
            duration += timed.demo.duration
        mean = length / duration
        gain *= model.speed / mean
        if abs(mean / model.speed - 1.0) < 1e-4:
            break
    return gain
