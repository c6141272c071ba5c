"""Strokes recorded by a person: rest trimming and automatic entry and exit points.

A letter written alone on a tablet starts and ends at rest: the pen touches down, waits,
accelerates, writes, slows down and waits again before it lifts. Two things follow.

* **Rest trimming** (:func:`trim_rest`). The samples at the start and at the end where
  the pen does not move (speed below ``REST_SPEED`` times the stroke's typical speed,
  its 95th percentile while moving) carry no shape and only stretch the demonstration in time. They
  are removed; the first and last kept samples are the ones where the pen starts and
  stops moving, and their velocities (estimated from the data, small but not forced to
  zero) stay the boundary velocities of the demonstration. A stroke with no moving
  sample at all is an error.
* **Automatic entry and exit** (:func:`join_points`). Joined inside a word, a letter
  must already be moving at its first sample and still moving at its last, as if cut
  out of a word (READING-NOTES, last section). Cutting a letter recorded from rest where
  the pen is still accelerating keeps a low velocity at the cut, and the word slows
  down to it at every junction (the figure was 1-2 % of the median speed). The entry is
  therefore the first sample at which the pen reaches ``JOIN_SPEED`` times the
  stroke's median speed, the exit the last one. The parts before the entry and after
  the exit (the acceleration from rest and the slowing down to rest) are left out of
  the joined forms; the connector between two letters
  (:mod:`~dmpjoin.handwriting.connectors`) is timed from the velocities at the cuts, so
  the pen keeps its speed through the junction.

Both are pure functions of a :class:`~dmpjoin.Demonstration`; the user letter-set
loader (:mod:`~dmpjoin.handwriting.userset`) and the studio use them.
"""

from __future__ import annotations

import numpy as np

from .._validation import FloatArray
from ..demonstration import MIN_SAMPLES, Demonstration
from ..errors import InvalidDemonstrationError, InvalidParameterError

__all__ = [
    "JOIN_SPEED",
    "REST_SPEED",
    "cut",
    "join_points",
    "moving_span",
    "speed",
    "trim_rest",
    "typical_speed",
]

#: The pen is at rest below this fraction of the stroke's typical speed (:func:`typical_speed`).
REST_SPEED = 0.05
#: Automatic entry and exit: where the pen reaches this fraction of the median speed.
JOIN_SPEED = 0.75
#: Percentile of the speed that stands for the stroke's typical speed in rest trimming.
_TYPICAL_PERCENTILE = 95.0


def speed(demo: Demonstration) -> FloatArray:
    """Pen speed at every sample (units/s), from the demonstration's velocity.

    Returns
    -------
    array of shape (n_samples,)
    """
    return np.asarray(np.linalg.norm(demo.velocity, axis=1))


def typical_speed(v: FloatArray) -> float:
    """The 95th percentile of the speed over the samples that move at all (faster than
    1 % of the top speed), so that a long wait at rest does not lower it."""
    top = float(v.max())
    return float(np.percentile(v[v > 0.01 * top], _TYPICAL_PERCENTILE)) if top > 0 else 0.0


def _fraction(value: float, name: str) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float) or not 0 < value < 1:
        raise InvalidParameterError(f"{name} must be a number in (0, 1), got {value!r}")
    return float(value)


def moving_span(demo: Demonstration, rest_speed: float = REST_SPEED) -> tuple[int, int]:
    """First and last sample of the moving part (inclusive), see :func:`trim_rest`.

    Raises
    ------
    InvalidDemonstrationError
        Fewer than ``MIN_SAMPLES`` samples move.
    """
    rest_speed = _fraction(rest_speed, "rest_speed")
    v = speed(demo)
    threshold = rest_speed * typical_speed(v)
    moving = np.flatnonzero(v > threshold)
    if moving.size == 0 or moving[-1] - moving[0] + 1 < MIN_SAMPLES:
        raise InvalidDemonstrationError(
            f"the stroke barely moves: fewer than {MIN_SAMPLES} samples faster than "
            f"{threshold:.3g} units/s"
        )
    # keep the last sample at rest before the motion and the first one after it: the
    # pen's own boundary, with its (small) velocity as data
    first = max(int(moving[0]) - 1, 0)
    last = min(int(moving[-1]) + 1, demo.n_samples - 1)
    return first, last


def cut(demo: Demonstration, first: int, last: int) -> Demonstration:
    """The samples ``first..last`` (inclusive), time from 0, velocities at the cuts kept.

    Raises
    ------
    InvalidDemonstrationError
        Fewer than ``MIN_SAMPLES`` samples in the piece.
    """
    if last - first + 1 < MIN_SAMPLES:
        raise InvalidDemonstrationError(
            f"the piece between samples {first} and {last} has fewer than {MIN_SAMPLES} samples"
        )
    if (first, last) == (0, demo.n_samples - 1):
        return demo
    velocity = demo.velocity
    return Demonstration(
        demo.t[first : last + 1] - demo.t[first],
        demo.y[first : last + 1],
        velocity[first],
        velocity[last],
        demo.names,
    )


def trim_rest(demo: Demonstration, rest_speed: float = REST_SPEED) -> Demonstration:
    """The stroke without the at-rest parts at its start and end.

    Parameters
    ----------
    demo : Demonstration
    rest_speed : float, default=0.05
        Fraction of the stroke's 95th-percentile speed below which the pen is at rest.

    Returns
    -------
    Demonstration
        From the last sample at rest before the pen moves to the first one after it
        stops, time starting at 0; its boundary velocities are the data's there.

    Raises
    ------
    InvalidParameterError
        ``rest_speed`` outside (0, 1).
    InvalidDemonstrationError
        A stroke that barely moves.
    """
    first, last = moving_span(demo, rest_speed)
    return cut(demo, first, last)


def join_points(demo: Demonstration, join_speed: float = JOIN_SPEED) -> tuple[int, int]:
    """Automatic entry and exit samples of a stroke recorded from rest.

    Parameters
    ----------
    demo : Demonstration
        A stroke, rest-trimmed (:func:`trim_rest`).
    join_speed : float, default=0.75
        The entry is the first sample at which the speed reaches ``join_speed`` times
        the median speed, the exit the last one.

    Returns
    -------
    entry, exit : int
        Sample indices, ``entry < exit``.

    Raises
    ------
    InvalidParameterError
        ``join_speed`` outside (0, 1).
    InvalidDemonstrationError
        Fewer than ``MIN_SAMPLES`` samples between entry and exit.
    """
    join_speed = _fraction(join_speed, "join_speed")
    v = speed(demo)
    fast = np.flatnonzero(v >= join_speed * float(np.median(v)))
    entry, exit_ = int(fast[0]), int(fast[-1])
    if exit_ - entry + 1 < MIN_SAMPLES:
        raise InvalidDemonstrationError(
            f"the stroke is too short to join: {exit_ - entry + 1} samples between its "
            f"automatic entry and exit"
        )
    return entry, exit_
