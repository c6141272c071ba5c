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
one. The boundary velocity of a moving end is that speed along the path's own
tangent, so the connector from the previous letter arrives in the letter's own
starting direction.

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


def _along(path: Any, at: float, speed: float) -> FloatArray:
    """``speed`` along a path's tangent at arc length ``at``."""
    d = np.asarray(path.derivative()(at), dtype=float)
    norm = float(np.linalg.norm(d))
    return d / norm * speed if norm > 0 else np.zeros_like(d)


class MovingEnds:
    """:func:`moving_ends` of one stroke, for several pairs of ends: what the forms of a
    letter share (the pen's speed, the knot spacing, the path in time, each lead-in and
    lead-out) is computed once, not once per form.

    Parameters
    ----------
    demo : Demonstration
        As for :func:`moving_ends`.
    """

    def __init__(self, demo: Demonstration) -> None:
        self.demo = demo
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
        extent = float(np.linalg.norm(np.ptp(np.asarray(self.demo.y), axis=0)))
        return min(KNOT_SPACING * recording.noise_level(self.demo), MAX_KNOT_SPACING * extent)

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
        lead_in = head.x[-1] / v_in if head is not None else 0.0
        lead_out = tail.x[-1] / v_out if tail is not None else 0.0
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
        if head is not None:
            out[before] = head(grid[before] * v_in)
            start_velocity = _along(head, 0.0, v_in)
        if tail is not None:
            out[after] = tail(np.minimum((grid[after] - lead_in - middle) * v_out, tail.x[-1]))
            end_velocity = _along(tail, float(tail.x[-1]), v_out)
        return Demonstration(grid, out, start_velocity, end_velocity, demo.names)


def moving_ends(demo: Demonstration, entry: int | None, exit_: int | None) -> Demonstration:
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

    Returns
    -------
    Demonstration
        The same path, at the demonstration's own sample interval: samples ``0..entry``
        replaced by the path from the start to the entry at the entry's speed, samples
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
    return MovingEnds(demo)(entry, exit_)
