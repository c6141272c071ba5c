"""The time warp of a stop (step 3 of :mod:`.timing`).

At a cusp and at an end that does not join the pen stops: time runs through a window
``w(t)`` that falls to 0 and rises back like ``3x^2 - 2x^3`` over a ramp of ``stop_time``
seconds, so speed and acceleration are continuous and the pen is at rest there.
:func:`warp` gives the real duration of each interval between stops, and
:func:`steady_time` the steady (unwarped) time reached at real times.
"""

from __future__ import annotations

import numpy as np

from .._validation import FloatArray


def _smoothstep_integral(x: FloatArray) -> FloatArray:
    """Integral of ``3u^2 - 2u^3`` from 0 to ``x`` (clipped to [0, 1]), plus x - 1 beyond."""
    c = np.clip(x, 0.0, 1.0)
    return np.asarray(c**3 - 0.5 * c**4 + np.maximum(x - 1.0, 0.0))


def warp(
    steady: FloatArray, stops_at: list[tuple[bool, bool]], ramp: float
) -> tuple[FloatArray, FloatArray]:
    """Real-time breakpoints of the intervals between stops, and their ramp lengths.

    Interval ``i`` lasts ``steady[i]`` seconds at steady speed and ramps in/out as
    ``stops_at[i]`` says. Returns the real durations and the ramp lengths used.
    """
    durations = np.empty(len(steady))
    ramps = np.empty(len(steady))
    for i, (d_tau, (ramp_in, ramp_out)) in enumerate(zip(steady, stops_at, strict=True)):
        k = int(ramp_in) + int(ramp_out)
        if k == 0:
            durations[i], ramps[i] = d_tau, ramp
        elif k * ramp / 2 <= d_tau:
            durations[i], ramps[i] = d_tau + k * ramp / 2, ramp
        else:
            ramps[i] = 2 * d_tau / k
            durations[i] = k * ramps[i]
    return durations, ramps


def steady_time(
    t: FloatArray,
    durations: FloatArray,
    ramps: FloatArray,
    stops_at: list[tuple[bool, bool]],
    steady: FloatArray,
) -> FloatArray:
    """Steady time reached at real times ``t`` (the integral of the window w)."""
    begins = np.concatenate([[0.0], np.cumsum(durations)[:-1]])
    offsets = np.concatenate([[0.0], np.cumsum(steady)[:-1]])
    index = np.clip(np.searchsorted(begins, t, side="right") - 1, 0, len(durations) - 1)
    local = np.clip(t - begins[index], 0.0, durations[index])
    r = ramps[index]
    ramp_in = np.array([a for a, _ in stops_at])[index]
    ramp_out = np.array([b for _, b in stops_at])[index]
    # integral of w over [0, local]: w = ramp-in * flat * ramp-out
    value = np.where(ramp_in, _smoothstep_integral(local / r) * r, local)
    # subtract the deficit of the falling ramp near the end
    from_end = durations[index] - local
    deficit_out = np.where(
        ramp_out, np.clip(r - from_end, 0.0, r) - _fall_integral(from_end / r) * r, 0.0
    )
    return np.asarray(offsets[index] + np.minimum(value - deficit_out, steady[index]))


def _fall_integral(x: FloatArray) -> FloatArray:
    """Integral of the window over the last part of a falling ramp, from x to 1 (x in units)."""
    c = np.clip(x, 0.0, 1.0)
    return np.asarray(0.5 - (c**3 - 0.5 * c**4))
