"""Joined forms of a recorded letter: the whole letter, its ends re-timed to be moving.

A letter recorded alone starts and stops at rest. Written inside a word it must already
be moving at its first sample and still moving at its last. Cutting the stroke where
the pen has reached its speed (:func:`~dmpjoin.handwriting.recording.join_points`) does
that, but the part before the cut is lost from the word, and for a letter that starts
with its body (``a c d g o q``), at its top (``b h k l t``) or ends in a descender
(``g j p q y``) that part *is* the letter: measured on UJIpenchars2 (writer W01), only
91.9 % of the letters in words kept 90 % of their shape, and the medial ``m`` 78 %.

So every joined form keeps the **whole path** of the rest-trimmed stroke and only its
*timing* changes (:func:`moving_ends`): from the start to the automatic entry (the
pen's acceleration from rest), the pen runs along the same path at the speed it has at
the entry, and likewise from the exit to the end. Nothing of the ink is left out; what
is left out is the acceleration from rest and the slowing down to rest, as the issue
allows. The entry and exit lie at a speed peak, so the speed and the tangential
acceleration (zero there) are continuous where the re-timed part meets the recorded
one. In its bends the re-timed part slows down (:func:`_bend_timed`: its acceleration
within the recorded stroke's median acceleration, down to ``MIN_BEND_SPEED`` of its median
speed, ``MIN_CUSP_SPEED`` at a cusp): run at full speed, the studio ``d``'s stem turning
into its exit stroke made 4.1 times the letters' 99th percentile of acceleration at its
seam, LASA's ``c`` (a sharp turn first) 6.9 (docs/concepts.md, "Seams"). The boundary
velocity of a moving end is the velocity of the re-timed positions there (their
one-sided second-order difference), so the connector from the previous letter arrives
in the letter's own starting direction and the primitive starts in the state its
positions have. (Taken along the monotone cubic's end tangent instead, it was up to 50
degrees off the positions on LASA's letters: the cubic's end slope extrapolates the
next turn. A DMP started so swings back within its first kernels, and the seam into
LASA's ``z`` peaked at 2.02 times the letters' 99th percentile of acceleration; 1.18
now.)

Positions along the path come from a monotone cubic (``scipy.interpolate.
PchipInterpolator``) of each coordinate over arc length, so the re-timed part follows
the recorded points without overshoot; the recorded part is interpolated in time.
"""

from __future__ import annotations

import functools
from typing import Any

import numpy as np

from .._validation import FloatArray
from ..demonstration import MIN_SAMPLES, Demonstration
from ..errors import InvalidDemonstrationError
from . import recording
from .geometry import CUSP_ANGLE, CUSP_REACH, turns

#: The re-timed ends pass through points at least this many times the stroke's residual
#: jitter (:func:`~dmpjoin.handwriting.recording.noise_level` of the denoised stroke)
#: apart. On letters recorded with jitter of 0.25-0.75 % of the x-height
#: (tests/test_recording_jitter.py), the written letters stayed within 3 % of the
#: x-height of the clean recordings with 40 (4: up to 4.0 %; 10: 3.2 %; 25: 3.2 % at
#: 0.75 %); a clean recording's residual is about 0.01 % of the x-height, so its knots
#: are its samples.
KNOT_SPACING = 40.0
#: ... but at most this fraction of the stroke's extent (a coarse recording, such as
#: UJIpenchars2's, has residuals that are its curvature, not jitter).
MAX_KNOT_SPACING = 0.02
#: A lead-in that turns back by more than this (degrees) starts after the turn: the hook
#: a pen makes as it lands is part of its acceleration from rest (and a lead-out's
#: flick as it lifts, of its slowing down).
HOOK_ANGLE = 90.0
#: The pen slows where a re-timed end bends: its acceleration across the path (and along
#: it, as it slows and speeds up again) stays within this percentile of the recorded
#: stroke's own acceleration (:func:`_bend_timed`).
BEND_PERCENTILE = 50.0
#: ... the bend measured as the path's turn between chords of this fraction of the
#: stroke's extent,
BEND_SPAN = 0.025
#: ... or of this many times the stroke's residual jitter if longer (so that jitter
#: does not read as bends: it turns a chord by about its size over the chord's).
BEND_NOISE = 20.0
#: ... and the pen never slower there than this share of the recorded stroke's median
#: speed,
MIN_BEND_SPEED = 0.7
#: ... or this share at a cusp (``geometry.CUSP_ANGLE``, the legibility measure's): a
#: person's pen slows down most there.
MIN_CUSP_SPEED = 0.2
#: Points along a re-timed end at which its bends and speed are taken.
BEND_SAMPLES = 200


def _knots(points: FloatArray, spacing: float) -> list[int]:
    """Indices of the points kept at least ``spacing`` apart (both ends always kept)."""
    kept = [0]
    for i in range(1, len(points) - 1):
        if np.linalg.norm(points[i] - points[kept[-1]]) >= max(spacing, 1e-12):
            kept.append(i)
    if np.linalg.norm(points[-1] - points[kept[-1]]) < max(spacing, 1e-12) and len(kept) > 1:
        kept.pop()
    kept.append(len(points) - 1)
    return kept


def _turns(knots: FloatArray) -> list[int]:
    """Knots (indices) where the path turns back by more than ``HOOK_ANGLE``."""
    if len(knots) < 3:
        return []
    d = np.diff(knots, axis=0)
    d = d / np.linalg.norm(d, axis=1)[:, None]
    cos = np.einsum("ij,ij->i", d[:-1], d[1:])
    return [int(i) + 1 for i in np.flatnonzero(cos < np.cos(np.radians(HOOK_ANGLE)))]


def _path(points: FloatArray, spacing: float, head: bool) -> Any:
    """A monotone cubic (``PchipInterpolator``) of the positions over arc length through
    the knots (:func:`_knots`), without a hook: for the lead-in (``head``) the part
    before its last turn back, for the lead-out the part after its first."""
    from scipy.interpolate import PchipInterpolator

    kept = _knots(points, spacing)
    turns = _turns(points[kept])
    if turns:
        kept = kept[turns[-1] :] if head else kept[: turns[0] + 1]
    if len(kept) < 2:
        kept = [0, len(points) - 1]
    knots = points[kept]
    return PchipInterpolator(recording.arc_length(knots), knots, axis=0)


def _end_velocity(first: FloatArray, dt: float) -> FloatArray:
    """The velocity at the first of three samples ``dt`` apart (the one-sided
    second-order difference): the velocity of the re-timed positions themselves."""
    return np.asarray((-3.0 * first[0] + 4.0 * first[1] - first[2]) / (2.0 * dt))


def _bend_timed(
    path: Any, speed: float, median: float, limit: float, span: float, reach: float, head: bool
) -> tuple[FloatArray, FloatArray]:
    """Arc lengths along a re-timed end and the times the pen reaches them.

    The pen runs at ``speed`` where the end meets the recorded stroke (the last point of
    a lead-in, ``head``, the first of a lead-out) and slows in the bends so that its
    acceleration across the path, ``v**2 * curvature``, stays within ``limit``: the
    speed is capped at ``sqrt(limit / curvature)``, the curvature being the turn
    between the chords ``span`` of arc length before and after a point over ``span``
    (:func:`~dmpjoin.handwriting.geometry.turns`; chords, not tangents: jitter turns
    the tangents, hardly the chords), but not below ``MIN_BEND_SPEED`` of the stroke's
    ``median`` speed, ``MIN_CUSP_SPEED`` at a cusp (a turn of more than
    ``geometry.CUSP_ANGLE`` over ``reach``). It changes along the path by at most
    ``limit`` (``v**2`` by at most ``2 limit`` per unit length: a forward and a backward
    pass of running minima).

    Returns
    -------
    s, t : arrays of shape (BEND_SAMPLES,)
        Arc lengths from the end's first point and the times (from 0) at them.
    """
    length = float(path.x[-1])
    s = np.linspace(0.0, length, BEND_SAMPLES)
    here = np.asarray(path(s), dtype=float)
    cap = np.sqrt(limit * span / np.maximum(np.radians(turns(here, span)), 1e-300))
    cusp = turns(here, reach) > CUSP_ANGLE
    floor = np.minimum(np.where(cusp, MIN_CUSP_SPEED, MIN_BEND_SPEED) * median, speed)
    v2 = np.clip(cap, floor, speed) ** 2
    v2[-1 if head else 0] = speed**2
    forward = np.minimum.accumulate(v2 - 2 * limit * s) + 2 * limit * s
    backward = np.minimum.accumulate((v2 + 2 * limit * s)[::-1])[::-1] - 2 * limit * s
    v = np.sqrt(np.maximum(np.minimum(forward, backward), floor.min() ** 2))
    v[-1 if head else 0] = speed
    dt = np.diff(s) * 0.5 * (1.0 / v[1:] + 1.0 / v[:-1])
    return s, np.concatenate([[0.0], np.cumsum(dt)])


class MovingEnds:
    """:func:`moving_ends` of one stroke, for several pairs of ends: what the forms of a
    letter share (the pen's speed, the knot spacing, the path in time, each lead-in and
    lead-out) is computed once, not once per form.

    Parameters
    ----------
    demo : Demonstration
        As for :func:`moving_ends`.
    x_height : float, optional
        As for :func:`moving_ends`.
    """

    def __init__(self, demo: Demonstration, x_height: float | None = None) -> None:
        self.demo = demo
        self.x_height = x_height
        self._heads: dict[int, Any] = {}
        self._tails: dict[int, Any] = {}

    @functools.cached_property
    def _speed(self) -> FloatArray:
        return recording.speed(self.demo)

    @functools.cached_property
    def _spacing(self) -> float:
        # the re-timed ends follow the path through knots at least a few jitter
        # amplitudes apart: where the pen was slow, jitter would otherwise be a zig-zag
        # run at speed
        spacing = KNOT_SPACING * recording.noise_level(self.demo)
        return min(spacing, MAX_KNOT_SPACING * self._extent)

    @functools.cached_property
    def _extent(self) -> float:
        return float(np.linalg.norm(np.ptp(np.asarray(self.demo.y), axis=0)))

    @functools.cached_property
    def _acceleration(self) -> FloatArray:
        velocity = recording.smoothed_velocity(self.demo)
        return np.linalg.norm(np.gradient(velocity, np.asarray(self.demo.t), axis=0), axis=1)

    def _bends(self, first: int, last: int) -> tuple[float, float, float, float]:
        """What :func:`_bend_timed` needs of the recorded part ``first..last``: its median
        speed and acceleration (``BEND_PERCENTILE``), the chord ``span`` and the cusp
        ``reach``."""
        median = float(np.median(self._speed[first : last + 1]))
        limit = float(np.percentile(self._acceleration[first : last + 1], BEND_PERCENTILE))
        span = max(BEND_SPAN * self._extent, BEND_NOISE * recording.noise_level(self.demo))
        reach = CUSP_REACH * (self._extent if self.x_height is None else self.x_height)
        return median, limit, span, reach

    @functools.cached_property
    def _in_time(self) -> Any:
        from scipy.interpolate import PchipInterpolator

        return PchipInterpolator(np.asarray(self.demo.t), np.asarray(self.demo.y), axis=0)

    def _head(self, first: int) -> Any:
        if first not in self._heads:
            self._heads[first] = _path(np.asarray(self.demo.y)[: first + 1], self._spacing, True)
        return self._heads[first]

    def _tail(self, last: int) -> Any:
        if last not in self._tails:
            self._tails[last] = _path(np.asarray(self.demo.y)[last:], self._spacing, False)
        return self._tails[last]

    def __call__(self, entry: int | None, exit_: int | None) -> Demonstration:
        """:func:`moving_ends` of the stroke with these ends."""
        demo = self.demo
        n = demo.n_samples
        first = 0 if entry is None else int(entry)
        last = n - 1 if exit_ is None else int(exit_)
        if not 0 <= first < last <= n - 1 or n < MIN_SAMPLES:
            raise InvalidDemonstrationError(
                f"cannot re-time the stroke's ends: entry {entry} and exit {exit_} of {n} samples"
            )
        if (first, last) == (0, n - 1):
            return demo
        t = np.asarray(demo.t)
        v_in = float(self._speed[first])
        v_out = float(self._speed[last])
        head = self._head(first) if first > 0 else None
        tail = self._tail(last) if last < n - 1 else None
        bends = self._bends(first, last)
        timed_in = _bend_timed(head, v_in, *bends, True) if head is not None else None
        timed_out = _bend_timed(tail, v_out, *bends, False) if tail is not None else None
        lead_in = float(timed_in[1][-1]) if timed_in is not None else 0.0
        lead_out = float(timed_out[1][-1]) if timed_out is not None else 0.0
        middle = float(t[last] - t[first])
        total = lead_in + middle + lead_out
        m = max(MIN_SAMPLES, round(total / demo.dt) + 1)
        grid = np.linspace(0.0, total, m)
        out = np.empty((m, demo.n_dims))
        before = grid < lead_in
        after = grid > lead_in + middle
        between = ~before & ~after
        out[between] = self._in_time(np.clip(t[first] + grid[between] - lead_in, t[first], t[last]))
        start_velocity = np.asarray(demo.velocity[0])
        end_velocity = np.asarray(demo.velocity[-1])
        if head is not None and timed_in is not None:
            s, at = timed_in
            out[before] = head(np.interp(grid[before], at, s))
            start_velocity = _end_velocity(out[:3], grid[1] - grid[0])
        if tail is not None and timed_out is not None:
            s, at = timed_out
            out[after] = tail(np.interp(grid[after] - lead_in - middle, at, s))
            end_velocity = -_end_velocity(out[::-1][:3], grid[1] - grid[0])
        return Demonstration(grid, out, start_velocity, end_velocity, demo.names)


def moving_ends(
    demo: Demonstration, entry: int | None, exit_: int | None, x_height: float | None = None
) -> Demonstration:
    """The whole stroke, re-timed to move at its first sample (``entry`` given) and at
    its last (``exit_`` given).

    Parameters
    ----------
    demo : Demonstration
        A stroke recorded from rest to rest, rest-trimmed
        (:func:`~dmpjoin.handwriting.recording.trim_rest`).
    entry, exit_ : int or None
        Samples (:func:`~dmpjoin.handwriting.recording.join_points`) up to which (from
        which) the pen runs at its speed there; None keeps that end as recorded (at rest).
    x_height : float, optional
        The letter set's x-height in the stroke's units, the scale of a cusp
        (``geometry.CUSP_REACH``); default the stroke's extent.

    Returns
    -------
    Demonstration
        The same path, at the demonstration's own sample interval: samples ``0..entry``
        replaced by the path from the start to the entry at the entry's speed (slower in
        its bends, :func:`_bend_timed`), samples
        ``exit_..`` by the path from the exit to the end at the exit's speed, the rest
        as recorded (shifted in time). Its boundary velocities are those speeds along
        the path's tangents there (a rest end keeps the recorded velocity).

    Raises
    ------
    InvalidDemonstrationError
        ``entry`` not before ``exit_``, or a stroke of fewer than ``MIN_SAMPLES``
        samples.

    See Also
    --------
    MovingEnds : the same for several pairs of ends of one stroke (a letter's forms).
    """
    return MovingEnds(demo, x_height)(entry, exit_)
