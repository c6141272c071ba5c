"""Goal functions (Eqs. 3, 7, 20) and gates (Eqs. 4, 8): open-loop functions of time.

Every function here is written in terms of ``t / tau``, so ``tau`` is an exact
temporal scaling of the whole system. These are the only places the equations are
written; rollout, :class:`~dmpjoin.Stepper`, learning and joining all call them.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from ._validation import FloatArray

__all__ = [
    "delayed_goal",
    "exponential_decay",
    "piecewise_linear_goal",
    "reached_segments",
    "sigmoid_gate",
]


def piecewise_linear_goal(
    t: FloatArray,
    segment_durations: FloatArray,
    segment_starts: FloatArray,
    segment_goals: FloatArray,
    tau: float = 1.0,
    *,
    segment_ends: FloatArray | None = None,
) -> FloatArray:
    """Piecewise-linear goal function r (Eq. 7 for one segment, Eq. 20 for several).

    Segment j ramps from ``s_j`` to ``g_j`` over ``[O_j, O_j + T_j]`` (``O_j`` the sum
    of the earlier durations, times ``tau``); after the last segment ``r`` holds ``g_m``.
    As docs/paper-notes.md reads Eq. 7, the ramp reaches ``g_j`` at the segment's last
    sample (``T_j`` is the time of the last sample, the paper's ``T - Delta_t``).

    Parameters
    ----------
    t : array of shape (n_steps,)
        Time in seconds.
    segment_durations : array of shape (m,)
        ``T_j`` in seconds (at tau = 1).
    segment_starts, segment_goals : array of shape (m, n_dims)
        ``s_j`` and ``g_j``.
    tau : float, default=1.0
    segment_ends : array of shape (m,), optional
        ``O_j + T_j`` (at tau = 1), the cumulative sum of all segments' durations. Given,
        the segments may be consecutive ones of a longer goal function (those that
        :func:`reached_segments` finds for ``t``): a rollout evaluated block by block
        passes each block the segments it reaches, with their ends from the whole sum,
        so every block computes what one call over the whole grid would.

    Returns
    -------
    array of shape (n_steps, n_dims)
    """
    # built a row per dimension (long inner loops; a (n, 2) broadcast is ~3x slower) and
    # returned as its transpose, shape (n_steps, n_dims)
    if segment_ends is None and segment_durations.shape[0] == 1:  # no search for the segment
        fraction = np.divide(t, tau, dtype=np.float64)
        fraction *= 1.0 / segment_durations[0]
        np.maximum(fraction, 0.0, out=fraction)  # clip to [0, 1] (two ufuncs: no wrapper)
        np.minimum(fraction, 1.0, out=fraction)
        r = np.multiply.outer(segment_goals[0] - segment_starts[0], fraction)
        r += segment_starts[0][:, None]
        return np.asarray(r.T)
    s = np.asarray(t, dtype=np.float64) / tau
    ends = np.cumsum(segment_durations) if segment_ends is None else segment_ends
    j = np.searchsorted(ends[:-1], s, side="left")  # the segment of each sample
    fraction = s - np.take(ends - segment_durations, j)
    fraction /= np.take(segment_durations, j)
    np.clip(fraction, 0.0, 1.0, out=fraction)
    r = np.take(segment_starts.T, j, axis=1)
    r += fraction * np.take((segment_goals - segment_starts).T, j, axis=1)
    return np.asarray(r.T)


def reached_segments(segment_ends: FloatArray, s_first: float, s_last: float) -> slice:
    """The goal segments that samples from ``s_first`` to ``s_last`` (``t / tau``) fall in.

    Parameters
    ----------
    segment_ends : array of shape (m,)
        Cumulative sum of the segment durations (at tau = 1).
    s_first, s_last : float
        The first and last sample of a sorted block, divided by tau as
        :func:`piecewise_linear_goal` divides them.

    Returns
    -------
    slice
        Consecutive segments; with their ends (``segment_ends=segment_ends[slice]``)
        :func:`piecewise_linear_goal` puts every sample of the block in the segment a
        search over all ``m`` would (a sample at ``O_j + T_j`` belongs to segment j).
        Two binary searches: a long rollout's blocks never search all segments.
    """
    inner = segment_ends[:-1]
    first = int(np.searchsorted(inner, s_first, side="left"))
    return slice(first, int(np.searchsorted(inner, s_last, side="left")) + 1)


def sigmoid_gate(
    t: FloatArray, duration: ArrayLike, steepness: ArrayLike, tau: float = 1.0
) -> FloatArray:
    """Sigmoidal decay ``v(t) = 1 / (1 + exp(alpha_v^s (t / tau - T)))`` (Eq. 8).

    Eq. 8 is garbled in the text; this is the logistic function centred at ``tau T``
    (docs/paper-notes.md): ``v(0) ~ 1``, ``v(tau T) = 0.5``, ``v -> 0`` after.

    Parameters
    ----------
    t : array of shape (n_steps,)
    duration : float or array of shape (n_steps,)
        T in seconds (at tau = 1); an array gives each sample its own (joining's refit).
    steepness : float or array of shape (n_steps,)
        ``alpha_v^s`` per second.
    tau : float, default=1.0

    Returns
    -------
    array of shape (n_steps,)
    """
    z = np.asarray(t, dtype=np.float64) / tau
    z = np.asarray(np.multiply(np.subtract(z, duration), steepness))
    np.minimum(z, 700.0, out=z)  # exp(700) is finite; v is 0 to double precision there
    np.exp(z, out=z)
    z += 1.0
    return np.asarray(np.reciprocal(z, out=z))


def exponential_decay(t: FloatArray, alpha_v: float, tau: float = 1.0) -> FloatArray:
    """Exponential decay (phase) ``v(t) = exp(-alpha_v^e t / tau)``, the solution of Eq. 4.

    Parameters
    ----------
    t : array of shape (n_steps,)
    alpha_v : float
        ``alpha_v^e`` per second.
    tau : float, default=1.0
    """
    return np.asarray(np.exp(-alpha_v * t / tau))


def delayed_goal(
    t: FloatArray, start: FloatArray, goal: FloatArray, alpha_g: float, tau: float = 1.0
) -> FloatArray:
    """Delayed goal ``r(t) = g + (s - g) exp(-alpha_g t / tau)``, the solution of Eq. 3.

    Parameters
    ----------
    t : array of shape (n_steps,)
    start, goal : array of shape (n_dims,)
    alpha_g : float
        Per second.
    tau : float, default=1.0

    Returns
    -------
    array of shape (n_steps, n_dims)
    """
    decay = np.exp(-alpha_g * t / tau)[:, None]
    return np.asarray(goal + (start - goal) * decay)
