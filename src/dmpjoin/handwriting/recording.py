"""Strokes recorded by a person: jitter, rest trimming and automatic entry and exit points.

A letter written alone on a tablet starts and ends at rest: the pen touches down, waits,
accelerates, writes, slows down and waits again before it lifts. Its positions jitter
(a hand, a digitiser's resolution). Three things follow.

* **Jitter** (:func:`denoise`, the first step of :func:`trim_rest`). Learned as it is,
  jitter of 0.75 % of the x-height (standard deviation) puts noise of about 33 % of
  the median speed into the sample-to-sample velocity; the primitives reproduce part of it,
  and the written words dip to 2-21 % of their median speed at the junctions (the
  boundary velocities and the automatic points themselves were found well: their
  smoothing already averages the jitter out). So the jitter is measured
  (:func:`noise_level`) and, where it would put more than ``VELOCITY_NOISE`` of the
  median speed into that velocity, the positions are replaced by a local cubic fit
  whose window grows with the measured jitter (:func:`smoothing_window`), up to
  ``MAX_SMOOTHING`` seconds. A clean recording is kept sample for sample.
* **Rest trimming** (:func:`trim_rest`). The samples at the start and at the end where
  the pen stays where it touched down (lifted), within ``REST_RADIUS`` of the stroke's
  extent, its positions averaged over ``SMOOTHING`` seconds so that the jitter of a
  pen held still does not count as motion, carry no shape and only stretch the
  demonstration in time. They are removed; the first and last kept samples are the
  last ones at rest, and their velocities (:func:`smoothed_velocity`, small but not
  forced to zero) stay the boundary velocities of the demonstration. A stroke that
  never leaves its touch-down point is an error.
* **Automatic entry and exit** (:func:`join_points`). Joined inside a word, a letter
  must already be moving at its first sample and still moving at its last, as if cut
  out of a word (READING-NOTES, last section). Cut where the pen is still accelerating,
  it keeps a low velocity at the cut, and the word slows down to it at every junction
  (the figure was 1-2 % of the median speed). The entry is therefore where the pen has
  reached ``JOIN_SPEED`` times the stroke's median speed and then its first speed
  peak (where it stops accelerating), the exit likewise from the end. The parts before
  the entry and after the exit (the acceleration from rest and the slowing down to
  rest) are left out of the joined forms; the connector between two letters
  (:mod:`~dmpjoin.handwriting.connectors`) is timed from the velocities at the cuts, so
  the pen keeps its speed through the junction.

All are pure functions of a :class:`~dmpjoin.Demonstration`; the user letter-set
loader (:mod:`~dmpjoin.handwriting.userset`) and the studio use them.
"""

from __future__ import annotations

import functools

import numpy as np

from .._validation import FloatArray, frozen
from ..demonstration import MIN_SAMPLES, Demonstration
from ..errors import InvalidDemonstrationError, InvalidParameterError

#: The pen is at rest within this fraction of the stroke's extent of where it touched down.
REST_RADIUS = 0.01
#: The pen is at rest while its speed is at most this fraction of its median speed while
#: it moves (where :func:`moving_span` stops following the speed down into the rest).
REST_SPEED = 0.001
#: Automatic entry and exit: where the pen reaches this fraction of the median speed.
JOIN_SPEED = 0.75
#: ... and then on to the speed's first peak, but not beyond this fraction of the length.
MAX_CLIMB = 0.15
#: Seconds over which positions are averaged to estimate the pen's speed.
SMOOTHING = 0.05
#: A jittery recording is smoothed until its velocity's noise is at most this fraction
#: of the pen's median speed while it moves (:func:`denoise`).
VELOCITY_NOISE = 0.1
#: ... but over no more than this many seconds (the limit: heavier jitter stays).
MAX_SMOOTHING = 0.15
#: Samples of the local cubic fit whose residuals measure the jitter (:func:`noise_level`).
NOISE_WINDOW = 7


@functools.lru_cache(maxsize=128)
def _cubic_weights(window: int, deriv: int) -> tuple[FloatArray, FloatArray, FloatArray]:
    """The weights of :func:`_local_cubic` at a unit sample interval: the centre's (to
    convolve with) and, for each of the first and the last ``window // 2`` samples, the
    cubic fitted over the first (last) ``window`` samples at that sample
    (``scipy.signal.savgol_coeffs`` with ``pos``), as rows to multiply them by."""
    from scipy.signal import savgol_coeffs

    half = window // 2
    centre = savgol_coeffs(window, 3, deriv=deriv)
    head = np.array([savgol_coeffs(window, 3, deriv=deriv, pos=i, use="dot") for i in range(half)])
    tail = np.array(
        [
            savgol_coeffs(window, 3, deriv=deriv, pos=window - half + i, use="dot")
            for i in range(half)
        ]
    )
    return frozen(centre), frozen(head), frozen(tail)


def _local_cubic(y: FloatArray, window: int, dt: float, deriv: int = 0) -> FloatArray:
    """Savitzky-Golay filter of the columns of ``y``: a cubic fitted over ``window``
    samples around each, its value (``deriv=0``) or its first derivative (``deriv=1``,
    units/s); at the ends, the cubic fitted over the first and the last ``window``
    samples. The same as ``scipy.signal.savgol_filter(y, window, 3, deriv=deriv,
    delta=dt, axis=0, mode="interp")`` (to rounding; tests/test_recording_jitter.py),
    with the weights computed once per window instead of a polynomial fit of both ends
    at every call (Learn calls it about a thousand times for 26 glyphs x 3 samples)."""
    from scipy.ndimage import convolve1d

    y = np.asarray(y, dtype=float)
    if len(y) < window:
        from scipy.signal import savgol_filter  # its own message for a short stroke

        return np.asarray(savgol_filter(y, window, 3, deriv=deriv, delta=dt, axis=0, mode="interp"))
    centre, head, tail = _cubic_weights(window, deriv)
    scale = 1.0 / dt**deriv
    out = convolve1d(y, centre * scale, axis=0, mode="nearest")
    half = window // 2
    out[:half] = (head * scale) @ y[:window]
    out[len(y) - half :] = (tail * scale) @ y[len(y) - window :]
    return np.asarray(out)


def _base_window(demo: Demonstration) -> int:
    """Odd number of samples in about ``SMOOTHING`` seconds (at least 5)."""
    return max(5, 2 * round(SMOOTHING / demo.dt / 2) + 1)


def smoothed_velocity(demo: Demonstration) -> FloatArray:
    """Velocity from a local cubic fit over ``SMOOTHING`` seconds (units/s).

    A Savitzky-Golay derivative (``scipy.signal.savgol_filter``, cubic, window of about
    ``SMOOTHING`` seconds): exact for a path that is locally cubic in time, so a clean
    recording keeps its velocity, while the jitter of a pen held still (a fraction of a
    pixel, several percent of the writing speed in raw differences) is averaged out.
    Strokes too short for the window keep the demonstration's own velocity.

    Returns
    -------
    array of shape (n_samples, n_dims)
    """
    window = _base_window(demo)
    if demo.n_samples < window:
        return np.asarray(demo.velocity)
    return _local_cubic(demo.y, window, demo.dt, deriv=1)


def noise_level(demo: Demonstration) -> float:
    """Standard deviation of the jitter on the positions (units, per coordinate).

    Returns
    -------
    float
        0 for a stroke shorter than ``NOISE_WINDOW`` + 2 samples.

    Notes
    -----
    The residuals ``r`` of a local cubic fit over ``NOISE_WINDOW`` samples
    (:func:`_local_cubic`) carry the jitter and almost nothing of a pen path sampled
    a hundred times a second or more (the fit is exact for a locally cubic path). For
    white noise of standard deviation ``s`` a residual has variance
    ``s**2 (1 - c0)``, ``c0`` the fit's weight of the sample itself; the median of
    ``|r|`` over all coordinates and samples but the ends gives
    ``s = median|r| / 0.6745 / sqrt(1 - c0)``, robust to the few samples at a sharp
    turn. A clean synthetic recording gives about 0.01 % of its x-height; resampled
    irregular stamps (:class:`~dmpjoin.Demonstration`) smooth white jitter a little, so
    the estimate is up to 25 % below the jitter added before resampling.
    """
    half = NOISE_WINDOW // 2
    if demo.n_samples < NOISE_WINDOW + 2:
        return 0.0
    residual = demo.y - _local_cubic(demo.y, NOISE_WINDOW, demo.dt)
    c0 = float(_cubic_weights(NOISE_WINDOW, 0)[0][half])
    return float(np.median(np.abs(residual[half:-half])) / 0.6745 / np.sqrt(1.0 - c0))


def smoothing_window(demo: Demonstration) -> int:
    """Samples of the local cubic fit that takes the jitter out of a recording.

    Returns
    -------
    int
        1 when the recording needs no smoothing: the jitter (:func:`noise_level`) puts
        noise of at most ``VELOCITY_NOISE`` times the pen's median speed into the
        velocity from one sample to the next. Otherwise the smallest odd window (at least 5
        samples) whose fitted velocity has noise at most that, but no longer than
        ``MAX_SMOOTHING`` seconds.

    Notes
    -----
    The median speed is :func:`speed`'s over the moving part (:func:`moving_span`);
    the noise of a fitted velocity is ``sqrt(n_dims) s |h|``, ``s`` the jitter and
    ``h`` the fit's derivative weights (``scipy.signal.savgol_coeffs``); from one
    sample to the next ``|h| = sqrt(2) / dt``. A stroke that barely moves needs none.
    """
    sigma = noise_level(demo)
    if sigma == 0.0:
        return 1
    try:
        first, last = moving_span(demo)
    except InvalidDemonstrationError:
        return 1
    allowed = VELOCITY_NOISE * float(np.median(speed(demo)[first : last + 1]))
    scale = np.sqrt(demo.n_dims) * sigma
    if scale * np.sqrt(2.0) / demo.dt <= allowed:
        return 1
    longest = min(
        max(5, 2 * int(MAX_SMOOTHING / demo.dt / 2) + 1),
        demo.n_samples - (1 - demo.n_samples % 2),
    )
    window = 5
    while window < longest:
        gain = float(np.linalg.norm(_cubic_weights(window, 1)[0])) / demo.dt
        if scale * gain <= allowed:
            break
        window += 2
    return min(window, longest)


def denoise(demo: Demonstration) -> Demonstration:
    """The recording with its jitter smoothed out, or ``demo`` itself if it has none.

    Positions come from a local cubic fit over :func:`smoothing_window` samples (the
    same time stamps), boundary velocities from its derivative at the ends. A clean
    recording is returned as it is.

    Returns
    -------
    Demonstration
    """
    window = smoothing_window(demo)
    if window < 5:
        return demo
    velocity = _local_cubic(demo.y, window, demo.dt, deriv=1)
    return Demonstration(
        demo.t, _local_cubic(demo.y, window, demo.dt), velocity[0], velocity[-1], demo.names
    )


def speed(demo: Demonstration) -> FloatArray:
    """Pen speed at every sample (units/s), from :func:`smoothed_velocity`.

    Returns
    -------
    array of shape (n_samples,)
    """
    return np.asarray(np.linalg.norm(smoothed_velocity(demo), axis=1))


def smooth_speed(demo: Demonstration) -> FloatArray:
    """:func:`speed` averaged once more over ``SMOOTHING`` seconds: its peaks are the
    movement's, not a jittery pen's (:func:`join_points` looks for them).

    Returns
    -------
    array of shape (n_samples,)
    """
    return _moving_average(speed(demo)[:, None], max(1, round(SMOOTHING / demo.dt)))[:, 0]


def _fraction(value: float, name: str) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float) or not 0 < value < 1:
        raise InvalidParameterError(f"{name} must be a number in (0, 1), got {value!r}")
    return float(value)


def _moving_average(y: FloatArray, k: int) -> FloatArray:
    """Centred moving average of the columns of ``y`` over ``k`` samples (ends held)."""
    if k == 1:
        return np.asarray(y)
    kernel = np.ones(k) / k
    padded = np.pad(y, ((k // 2, k - 1 - k // 2), (0, 0)), mode="edge")
    return np.column_stack(
        [np.convolve(padded[:, d], kernel, mode="valid") for d in range(y.shape[1])]
    )


def _averaged(demo: Demonstration) -> FloatArray:
    """Positions averaged over about ``SMOOTHING`` seconds (centred; ends held)."""
    return _moving_average(demo.y, max(1, round(SMOOTHING / demo.dt)))


def moving_span(demo: Demonstration, rest_radius: float = REST_RADIUS) -> tuple[int, int]:
    """First and last sample of the moving part (inclusive), see :func:`trim_rest`.

    Raises
    ------
    InvalidParameterError
        ``rest_radius`` outside (0, 1).
    InvalidDemonstrationError
        Fewer than ``MIN_SAMPLES`` samples move.
    """
    rest_radius = _fraction(rest_radius, "rest_radius")
    y = _averaged(demo)
    radius = rest_radius * float(np.linalg.norm(np.ptp(y, axis=0)))
    left_start = np.flatnonzero(np.linalg.norm(y - y[0], axis=1) > radius)
    left_end = np.flatnonzero(np.linalg.norm(y - y[-1], axis=1) > radius)
    if left_start.size == 0 or left_end.size == 0:
        raise InvalidDemonstrationError("the stroke barely moves: it never leaves where it began")
    # back from where the pen leaves the rest radius while its speed falls, to the last
    # sample at rest (the pen's own boundary: its velocity is data). The smoothed speed
    # at rest is not exactly zero (1e-9 to 1e-5 of the moving speed, still falling
    # towards the rest's far end): without the floor the cut would follow it into the
    # rest by an arbitrary amount (up to 140 ms), different for every sample of a glyph.
    v = speed(demo)
    floor = REST_SPEED * float(np.median(v[left_start[0] : left_end[-1] + 1]))
    first = _climb(-v, int(left_start[0]), -1, 0, below=-floor)
    last = _climb(-v, int(left_end[-1]), 1, demo.n_samples - 1, below=-floor)
    if last - first + 1 < MIN_SAMPLES or demo.t[last] - demo.t[first] < 2 * SMOOTHING:
        raise InvalidDemonstrationError(
            f"the stroke barely moves: it moves for {demo.t[last] - demo.t[first]:.3f} s, "
            f"less than {2 * SMOOTHING:g} s"
        )
    return first, last


def cut(demo: Demonstration, first: int, last: int) -> Demonstration:
    """The samples ``first..last`` (inclusive), time from 0, with the velocities there
    (:func:`smoothed_velocity`) as boundary velocities.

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
    velocity = smoothed_velocity(demo)
    return Demonstration(
        demo.t[first : last + 1] - demo.t[first],
        demo.y[first : last + 1],
        velocity[first],
        velocity[last],
        demo.names,
    )


def trim_rest(
    demo: Demonstration, rest_radius: float = REST_RADIUS, *, strict: bool = True
) -> Demonstration:
    """The stroke without the at-rest parts at its start and end, its jitter smoothed
    out first (:func:`denoise`; a clean recording keeps its samples).

    Parameters
    ----------
    demo : Demonstration
    rest_radius : float, default=0.01
        The pen is at rest while it stays within this fraction of the stroke's extent
        (the diagonal of its bounding box) of where it touched down (lifted), its
        positions averaged over ``SMOOTHING`` seconds. The cut is then moved back
        (forward) while the speed falls, down to ``REST_SPEED`` times its median while
        the pen moves: a recording of its rest whose smoothed speed is not exactly zero
        is cut where the pen starts (stops), the same way for every sample.
    strict : bool, default=True
        False returns a stroke that barely moves (a dot tapped with the pen: too little
        motion to tell from rest) as it is, instead of raising.

    Returns
    -------
    Demonstration
        From the last sample at rest before the pen moves to the first one after it
        stops, time starting at 0; its boundary velocities are the data's there.

    Raises
    ------
    InvalidParameterError
        ``rest_radius`` outside (0, 1).
    InvalidDemonstrationError
        A stroke that barely moves (with ``strict``).
    """
    smooth = denoise(demo)
    try:
        first, last = moving_span(smooth, rest_radius)
    except InvalidDemonstrationError:
        if strict:
            raise
        return demo
    return cut(smooth, first, last)


def arc_length(y: FloatArray) -> FloatArray:
    """Arc length along a path at each of its points (from 0), shape (n_points,)."""
    steps = np.linalg.norm(np.diff(np.asarray(y, dtype=float), axis=0), axis=1)
    return np.concatenate([[0.0], np.cumsum(steps)])


def _climb(v: FloatArray, start: int, step: int, stop: int, below: float = np.inf) -> int:
    """From ``start``, move by ``step`` while ``v`` keeps rising and is ``< below``, not
    past ``stop``."""
    i = start
    while i != stop and v[i] < below and v[i + step] > v[i]:
        i += step
    return i


def join_points(demo: Demonstration, join_speed: float = JOIN_SPEED) -> tuple[int, int]:
    """Automatic entry and exit samples of a stroke recorded from rest.

    Parameters
    ----------
    demo : Demonstration
        A stroke, rest-trimmed (:func:`trim_rest`).
    join_speed : float, default=0.75
        The pen must have reached ``join_speed`` times its median speed.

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

    Notes
    -----
    With ``v`` the speed (:func:`speed`, averaged once more over ``SMOOTHING``
    seconds): the entry is the first sample where
    ``v >= join_speed * median(v)``, moved on while ``v`` still rises (to the speed's
    first peak, where the pen stops accelerating along its path) but not beyond
    ``MAX_CLIMB`` of the stroke's length; the exit likewise from the end. Cut at a
    speed peak, the tangential acceleration is about zero on both sides of a junction;
    cut while the pen still accelerates (decelerates, at the exit) the joined word meets
    a jump in acceleration there, and the next letter carries the transient (up to 6 % of
    the x-height from its recorded shape, against 2-3 % cut at the peak).
    """
    join_speed = _fraction(join_speed, "join_speed")
    v = smooth_speed(demo)
    fast = np.flatnonzero(v >= join_speed * float(np.median(v)))
    entry, exit_ = int(fast[0]), int(fast[-1])
    arc = arc_length(demo.y)
    reach = MAX_CLIMB * float(arc[-1])
    entry = _climb(v, entry, 1, max(entry, int(np.searchsorted(arc, arc[entry] + reach)) - 1))
    exit_ = _climb(v, exit_, -1, min(exit_, int(np.searchsorted(arc, arc[exit_] - reach)) + 1))
    if exit_ - entry + 1 < MIN_SAMPLES:
        raise InvalidDemonstrationError(
            f"the stroke is too short to join: {exit_ - entry + 1} samples between its "
            f"automatic entry and exit"
        )
    return entry, exit_
