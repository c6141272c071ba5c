"""Connectors between letters and pen-up travel between strokes.

A **connector** bridges the exit of one letter and the entry of the next when they do not
meet (the letters built around an oval start at its top, not on the connecting line).
Its path is the minimum-jerk move (:func:`quintic`) from the exit to the entry that meets
the two letters' positions, velocities **and accelerations** there, so that the pen's
acceleration is continuous at both seams. The accelerations are those of the letters'
own rollouts at their ends (:func:`~dmpjoin.handwriting.plan.end_accelerations`); the
overlapping-kernel join keeps each part's forcing, so the joined rollout has them too.
Its duration starts from the two-thirds power-law timing of a cubic Hermite curve
between the two ends (:func:`~dmpjoin.handwriting.timing.time_paths`, vectorised over
the connectors) and is then chosen by :func:`connector_timing`: the quintic of lowest
peak acceleration among ``DURATION_FACTORS`` of it that stays within ``MAX_OFFSET``
chords of the chord (a letter that ends with a large acceleration would otherwise swing
its connector in a loop across the word; then only a share of the accelerations is
met). It is then learned as a primitive and joined like a letter.
:meth:`~dmpjoin.handwriting.letters.LetterSet.connectors` learns the ones a text needs
in one batch and keeps them in the set's explicit
:class:`~dmpjoin.handwriting.cache.ConnectorCache`.

Where the chord turns back from the exit's direction or from the next letter's
starting direction by more than ``CUSP_TURN``, the connector makes a cusp there
(:func:`cusp_connector`): the pen runs on ``CUSP_RUN`` x-heights and stops, or starts at
rest that far behind the entry and runs into the letter, as a person's up-stroke does
into the top of an ``a`` or a stem.

Measured (``bench/bench_legibility.py``): the largest seam acceleration over the 99th
percentile inside the letters went from 4.48 to 1.84 on UJIpenchars2 W01 and from 6.71
to 3.72 on the studio recordings (medians 1.15 -> 0.61 and 1.69 -> 0.53); the built-in
set's connectors from 2.33 to 1.42. With the cusps (and the letters' bend-timed ends,
:mod:`~dmpjoin.handwriting.forms`): W01 1.69 -> 0.91, studio 4.65 -> 0.95.

A connector does not **brake on** where a letter ends slowing down
(:func:`without_braking`): of the exit's acceleration it meets the part across the path
and, along it, only speeding up. A lead-out that slows in its last bend (W01's ``y``
hooking over at the top of its up-stroke, 2.2 -> 0.52 of the median speed in 45 ms)
ends decelerating with a stopping distance of 0.13-0.7 units where its connector has
3-8 to go: met in full, the quintic braked on, dipped to 0.35 of the median and sped up
again. That slowing down is the pen's slowing to rest, which the joined forms leave out;
the joined rollout is a DMP's, continuous in acceleration whatever the connector's
demonstration meets, and the peak near its seams is what the legibility measure checks.
W01's lowest junction speed 0.35 -> 0.59, largest seam 0.99 -> 1.16; LASA 1.18, studio
0.98.

**Travel** (pen up) is a minimum-jerk move, at rest at both ends, lasting
``TRAVEL_BASE + distance / (TRAVEL_SPEED_FACTOR * writing speed)``.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from .._validation import FloatArray
from ..demonstration import MIN_SAMPLES, Demonstration
from ..trajectory import Trajectory
from .geometry import angles
from .timing import EndSpec, TimedPath, TimingModel, path_timings, time_paths

#: Durations tried for a connector, as multiples of its power-law duration.
DURATION_FACTORS = np.geomspace(0.4, 2.5, 15)
#: Shares of the letters' end accelerations tried, in order, for a connector.
ACCELERATION_SHARES = (1.0, 0.5, 0.25, 0.0)
#: A connector stays within this many chords of its chord (the segment exit-entry).
MAX_OFFSET = 0.5
#: ... and no farther than this many x-heights (:func:`connector_paths`' ``x_height``).
MAX_REACH = 0.3
#: A connector between two moving letters does not slow below this share of the slower
#: letter's speed there.
MIN_SPEED = 0.0
#: Points along a candidate connector at which its offset and acceleration are taken.
OFFSET_SAMPLES = 64
#: Exit and entry closer than this (x-heights) meet: no connector.
MIN_CONNECTOR = 0.03
#: A letter end slower than this fraction of the power-law gain is at rest (a stop).
REST_SPEED = 0.05
#: A connector whose chord turns back by more than this (degrees) from the exit's
#: direction, or from the next letter's starting direction, makes a cusp there
#: (:func:`cusp_connector`); the legibility measure's cusp angle (``geometry.CUSP_ANGLE``).
CUSP_TURN = 90.0
#: ... the cusp this many x-heights beyond the exit (behind the entry), along the
#: letter's direction: over it the pen slows down to rest (runs up to the letter's speed).
CUSP_RUN = 0.35
#: Fixed part of a pen-up move (s, at the writing speed of the letter set).
TRAVEL_BASE = 0.1
#: Pen-up moves cover distance at this multiple of the writing speed.
TRAVEL_SPEED_FACTOR = 2.0


def without_braking(velocity: ArrayLike, acceleration: ArrayLike) -> FloatArray:
    """A letter's exit acceleration as its connector meets it: without its component
    against the velocity (the pen slowing down, module doc); unchanged at rest or when
    speeding up.

    Parameters
    ----------
    velocity, acceleration : array of shape (2,)

    Returns
    -------
    array of shape (2,)
    """
    v = np.asarray(velocity, dtype=float)
    a = np.asarray(acceleration, dtype=float)
    speed = float(np.linalg.norm(v))
    if speed == 0.0:
        return a
    along = float(a @ v) / speed
    return a - min(along, 0.0) * v / speed


def hermite(
    p0: ArrayLike, d0: ArrayLike, p1: ArrayLike, d1: ArrayLike, n: int = 24, tension: float = 1.0
) -> FloatArray:
    """Cubic Hermite curve from ``p0`` (direction ``d0``) to ``p1`` (direction ``d1``).

    Parameters
    ----------
    p0, p1 : array of shape (2,)
    d0, d1 : array of shape (2,)
        Directions (normalised here); the tangents are ``tension * chord`` long.
    n : int, default=24
        Number of points.

    Returns
    -------
    array of shape (n, 2)
    """
    a, b = np.asarray(p0, dtype=float), np.asarray(p1, dtype=float)
    chord = float(np.linalg.norm(b - a))
    m0 = np.asarray(d0, dtype=float)
    m1 = np.asarray(d1, dtype=float)
    m0 = m0 / np.linalg.norm(m0) * tension * chord
    m1 = m1 / np.linalg.norm(m1) * tension * chord
    u = np.linspace(0.0, 1.0, n)[:, None]
    h00 = 2 * u**3 - 3 * u**2 + 1
    h10 = u**3 - 2 * u**2 + u
    h01 = -2 * u**3 + 3 * u**2
    h11 = u**3 - u**2
    return np.asarray(h00 * a + h10 * m0 + h01 * b + h11 * m1)


def quintic(
    p0: ArrayLike,
    v0: ArrayLike,
    a0: ArrayLike,
    p1: ArrayLike,
    v1: ArrayLike,
    a1: ArrayLike,
    duration: float,
    n: int,
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """The minimum-jerk move from ``(p0, v0, a0)`` to ``(p1, v1, a1)`` in ``duration``.

    The quintic polynomial in time that matches position, velocity and acceleration at
    both ends (the minimum of the integrated squared jerk under those six conditions).

    Returns
    -------
    t, y, ydd : arrays of shape (n,), (n, 2), (n, 2)
    """
    a = np.asarray(p0, dtype=float)
    s = np.linspace(0.0, 1.0, n)
    v0_, a0_, v1_, a1_ = (np.asarray(x, dtype=float) for x in (v0, a0, v1, a1))
    d = np.asarray(p1, dtype=float) - a
    y, ydd = _quintic_rows(d, v0_, a0_, v1_, a1_, np.array([float(duration)]), s)
    return s * float(duration), a + y[0], ydd[0]


def _quintic_rows(
    d: FloatArray,
    v0: FloatArray,
    a0: FloatArray,
    v1: FloatArray,
    a1: FloatArray,
    durations: FloatArray,
    s: FloatArray,
) -> tuple[FloatArray, FloatArray]:
    """Positions (from the exit) and accelerations of the quintics of several durations
    (:func:`quintic`): ``d`` the displacement, ``v0``... of shape (2,), ``durations``
    (k,), ``s`` (n,) the normalised times; arrays of shape (k, n, 2)."""
    T = durations[:, None, None]
    va, vb = v0 * T, v1 * T
    aa, ab = a0 * T * T, a1 * T * T
    c3 = 10 * d - 6 * va - 4 * vb - 1.5 * aa + 0.5 * ab
    c4 = -15 * d + 8 * va + 7 * vb + 1.5 * aa - ab
    c5 = 6 * d - 3 * va - 3 * vb - 0.5 * aa + 0.5 * ab
    u = s[None, :, None]
    y = u * (va + u * (0.5 * aa + u * (c3 + u * (c4 + u * c5))))
    ydd = (aa + u * (6 * c3 + u * (12 * c4 + u * 20 * c5))) / (T * T)
    return y, ydd


def connector_timing(
    p0: FloatArray,
    v0: FloatArray,
    a0: FloatArray,
    p1: FloatArray,
    v1: FloatArray,
    a1: FloatArray,
    duration: float,
    reach: float = np.inf,
) -> tuple[float, float]:
    """The duration and the share of the letters' end accelerations of a connector.

    Among the durations ``DURATION_FACTORS`` times ``duration`` (the power-law timing of
    the Hermite path), the :func:`quintic` of lowest peak acceleration that stays within
    ``MAX_OFFSET`` chords (and ``reach``) of the chord and whose speed stays above
    ``MIN_SPEED`` of the slower end's: with the full end accelerations (``share`` 1:
    position, velocity and acceleration continuous at both seams) if one passes, else
    with the first of ``ACCELERATION_SHARES`` for which one does. A quintic that must
    meet a large end acceleration over a long time swings far out (a loop across the
    word), or slows down between two moving letters: that is what the bounds refuse.

    Returns
    -------
    duration : float
        Seconds.
    share : float
        The share of ``a0`` and ``a1`` the connector meets (1: all; 0: none, the
        quintic then starts and ends without acceleration, continuous in velocity only).
    """
    d = p1 - p0
    chord = float(np.linalg.norm(d))
    durations = duration * DURATION_FACTORS
    s = np.linspace(0.0, 1.0, OFFSET_SAMPLES)
    slowest = MIN_SPEED * min(float(np.linalg.norm(v0)), float(np.linalg.norm(v1)))
    bound = min(MAX_OFFSET * chord, reach)
    for share in ACCELERATION_SHARES:
        y, ydd = _quintic_rows(d, v0, share * a0, v1, share * a1, durations, s)
        u = np.clip(y @ d / max(chord * chord, 1e-300), 0.0, 1.0)
        offset = np.linalg.norm(y - u[..., None] * d, axis=2).max(axis=1)
        speed = np.linalg.norm(np.diff(y, axis=1), axis=2).min(axis=1)
        speed *= (OFFSET_SAMPLES - 1) / durations
        peak = np.linalg.norm(ydd, axis=2).max(axis=1)
        peak[(offset > bound) | (speed < slowest)] = np.inf
        best = int(np.argmin(peak))
        if np.isfinite(peak[best]):
            return float(durations[best]), share
    # none passes: the closest of those that meet no acceleration
    return float(durations[int(np.argmin(offset))]), 0.0


def _samples(duration: float, dt: float) -> int:
    """``duration`` in whole sample intervals, halves rounded up: a duration that is a
    multiple of the power-law timing (itself whole samples) often lies on a half, where
    Python's round would turn on the last bit (a saved and reloaded set then wrote
    another connector)."""
    return int(np.floor(duration / dt + 0.5 + 1e-9))


def _run_time(run: float, velocity: FloatArray, dt: float) -> float:
    """Seconds (whole samples) of a run of length ``run`` between rest and ``velocity``:
    the pen's mean speed over it is half that speed."""
    return max(2, _samples(2.0 * run / float(np.linalg.norm(velocity)), dt)) * dt


def cusp_connector(
    ends: tuple[FloatArray, ...],
    cusps: tuple[bool, bool],
    duration: float,
    dt: float,
    run: float,
    reach: float,
) -> tuple[FloatArray, FloatArray]:
    """A connector with a cusp at the exit, the entry or both (``cusps``).

    ``ends`` is ``(p0, v0, a0, p1, v1, a1)``. At a cusp the pen runs on ``run`` along
    the exit's direction and stops (at the exit), or starts at rest ``run`` behind the
    entry and runs into the letter (at the entry); between them the connector moves
    from rest to rest, or from a moving end to rest. Every part is a :func:`quintic`,
    so position, velocity and acceleration are continuous everywhere (at a cusp the
    pen is at rest without acceleration); a run lasts ``2 run / speed`` (its mean speed
    half the letter's) and meets the letter's ``(v, a)``; the middle part's duration
    is :func:`connector_timing`'s (``duration`` the power-law timing of the whole).

    Returns
    -------
    t, y : arrays of shape (n,), (n, 2)
        From 0, at ``dt``.
    """
    p0, v0, a0, p1, v1, a1 = ends
    rest = np.zeros_like(v0)
    parts = []
    start, stop = (p0, v0, a0), (p1, v1, a1)
    if cusps[0]:
        stopped = p0 + run * v0 / np.linalg.norm(v0)
        time = _run_time(run, v0, dt)
        parts.append(quintic(p0, v0, a0, stopped, rest, rest, time, _samples(time, dt) + 1)[1])
        start = (stopped, rest, rest)
    if cusps[1]:
        stop = (p1 - run * v1 / np.linalg.norm(v1), rest, rest)
    middle, share = connector_timing(*start, *stop, duration, reach)
    n = max(MIN_SAMPLES - 1, _samples(middle, dt))
    a_start, a_stop = share * start[2], share * stop[2]
    parts.append(quintic(start[0], start[1], a_start, stop[0], stop[1], a_stop, n * dt, n + 1)[1])
    if cusps[1]:
        time = _run_time(run, v1, dt)
        parts.append(quintic(stop[0], rest, rest, p1, v1, a1, time, _samples(time, dt) + 1)[1])
    y = np.concatenate([parts[0], *(part[1:] for part in parts[1:])])
    return np.arange(len(y), dtype=float) * dt, np.asarray(y, dtype=float)


def connector_paths(
    ends: Sequence[tuple[ArrayLike, ...]],
    model: TimingModel,
    gain: float,
    x_height: float = np.inf,
) -> list[TimedPath]:
    """The timed connectors from letters' exits to the next letters' entries, in one
    vectorised pass.

    Parameters
    ----------
    ends : sequence of (exit_point, exit_velocity, entry_point, entry_velocity[, a0, a1])
        Points in the letter set's units, velocities (units/s) there; they become the
        connector's boundary velocities (a velocity below ``REST_SPEED * gain`` is a
        stop). Without accelerations the connector is the power-law timed Hermite
        curve; with them (units/s^2), the :func:`quintic` of :func:`connector_timing`
        that meets them (``a1`` at the entry, ``a0`` at the exit
        :func:`without_braking`), sampled at the timed curve's interval.
    model : TimingModel
    gain : float
        Power-law gain of the letter set.
    x_height : float, optional
        The set's x-height: a connector that meets accelerations keeps within
        ``MAX_REACH`` of it from its chord (default no such bound).

    Returns
    -------
    list of TimedPath
        One per item of ``ends``, each as if timed alone (the paths are timed together
        by :func:`~dmpjoin.handwriting.timing.time_paths`, or by
        :func:`~dmpjoin.handwriting.timing.path_timings` where only the duration and
        the sample interval are taken: with accelerations).
    """
    paths, starts, stops = [], [], []

    def spec(velocity: FloatArray, direction: FloatArray) -> EndSpec:
        speed = float(np.linalg.norm(velocity))
        if speed < REST_SPEED * gain:
            return EndSpec(False)
        return EndSpec(True, direction / np.linalg.norm(direction), speed)

    accelerations = []
    for item in ends:
        exit_point, exit_velocity, entry_point, entry_velocity = item[:4]
        v0 = np.asarray(exit_velocity, dtype=float)
        v1 = np.asarray(entry_velocity, dtype=float)
        p0 = np.asarray(exit_point, dtype=float)
        p1 = np.asarray(entry_point, dtype=float)
        chord = p1 - p0
        d0 = v0 if np.linalg.norm(v0) > 0 else chord
        d1 = v1 if np.linalg.norm(v1) > 0 else chord
        paths.append(hermite(p0, d0, p1, d1))
        starts.append(spec(v0, d0))
        stops.append(spec(v1, d1))
        accelerations.append(item[4:6] if len(item) > 4 else None)
    # a connector that meets accelerations takes only the duration and the sample
    # interval of its power-law timed curve (path_timings: the curve is not sampled)
    plain = [k for k, acc in enumerate(accelerations) if acc is None]
    quick = [k for k, acc in enumerate(accelerations) if acc is not None]

    def each(timer: Any, rows: list[int]) -> dict[int, Any]:
        taken = [paths[k] for k in rows], [starts[k] for k in rows], [stops[k] for k in rows]
        return dict(zip(rows, timer(taken[0], model, gain, *taken[1:]), strict=True))

    timed, timings = each(time_paths, plain), each(path_timings, quick)
    out = []
    for k, (item, acc) in enumerate(zip(ends, accelerations, strict=True)):
        if acc is None:
            out.append(timed[k])
            continue
        timed_duration, dt = timings[k]
        p0, v0, p1, v1 = (np.asarray(x, dtype=float) for x in item[:4])
        a0, a1 = without_braking(v0, acc[0]), np.asarray(acc[1], dtype=float)
        reach = MAX_REACH * x_height
        slowest = REST_SPEED * gain
        cusps = (
            bool(np.linalg.norm(v0) >= slowest and angles(v0, p1 - p0) > CUSP_TURN),
            bool(np.linalg.norm(v1) >= slowest and angles(p1 - p0, v1) > CUSP_TURN),
        )
        if np.isfinite(x_height) and any(cusps):
            run = CUSP_RUN * x_height
            ends6 = (p0, v0, a0, p1, v1, a1)
            t, y = cusp_connector(ends6, cusps, timed_duration, dt, run, reach)
            out.append(TimedPath(Demonstration(t, y, v0, v1), y))
            continue
        duration, share = connector_timing(p0, v0, a0, p1, v1, a1, timed_duration, reach)
        # a whole number of the timed curve's sample intervals
        steps = max(MIN_SAMPLES - 1, _samples(duration, dt))
        duration = steps * dt
        t, y, _ = quintic(p0, v0, share * a0, p1, v1, share * a1, duration, steps + 1)
        demo = Demonstration(t, y, v0, v1)
        out.append(TimedPath(demo, y))
    return out


def travel(start: ArrayLike, end: ArrayLike, t0: float, duration: float, rate: float) -> Trajectory:
    """A minimum-jerk pen-up move, at rest at both ends.

    Parameters
    ----------
    start, end : array of shape (2,)
    t0 : float
        Start time (s).
    duration : float
        Seconds.
    rate : float
        Samples per second.

    Returns
    -------
    Trajectory
        From ``t0`` to ``t0 + duration`` (both ends included).
    """
    a, b = np.asarray(start, dtype=float), np.asarray(end, dtype=float)
    n = max(2, round(duration * rate) + 1)
    t = np.linspace(0.0, duration, n)
    x = (t / duration)[:, None]
    s = 10 * x**3 - 15 * x**4 + 6 * x**5
    sd = (30 * x**2 - 60 * x**3 + 30 * x**4) / duration
    sdd = (60 * x - 180 * x**2 + 120 * x**3) / duration**2
    delta = b - a
    return Trajectory(t0 + t, a + s * delta, sd * delta, sdd * delta)
