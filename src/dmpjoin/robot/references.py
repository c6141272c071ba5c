"""Shared pieces of the robots' references: path and option checks, the control grid, pen
masks, pen-lift ramps."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike

from dmpjoin.errors import (
    InvalidParameterError,
    NonFiniteError,
    NonIncreasingTimeError,
    ShapeMismatchError,
)


def mask_runs(mask: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """First and last index of every run of nonzero samples.

    Parameters
    ----------
    mask : array of shape (n,)
        Flags (bool, or numbers truncated to ``int8``).

    Returns
    -------
    starts, ends : array of int, shape (n_runs,)
        Run ``i`` is ``mask[starts[i] : ends[i] + 1]``.
    """
    flag = mask.astype(np.int8)
    starts = np.flatnonzero(np.diff(flag, prepend=0) == 1)
    ends = np.flatnonzero(np.diff(flag, append=0) == -1)
    return starts, ends


def validate_path(
    t: ArrayLike, xy_mm: ArrayLike, pen: ArrayLike
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    try:
        times = np.asarray(t, dtype=float)
        points = np.asarray(xy_mm, dtype=float)
        pen_raw = np.asarray(pen, dtype=float)
    except (TypeError, ValueError) as error:
        raise TypeError(f"t, xy_mm and pen must be numeric arrays: {error}") from None
    if times.ndim != 1 or times.size < 2:
        raise ShapeMismatchError(f"t must have shape (n,) with n >= 2, got {times.shape}")
    n = times.size
    if points.shape != (n, 2):
        raise ShapeMismatchError(f"xy_mm must have shape ({n}, 2) to match t, got {points.shape}")
    if pen_raw.shape != (n,):
        raise ShapeMismatchError(f"pen must have shape ({n},) to match t, got {pen_raw.shape}")
    for name, value in (("t", times), ("xy_mm", points), ("pen", pen_raw)):
        if not np.all(np.isfinite(value)):
            raise NonFiniteError(f"{name} holds NaN or infinite values")
    if np.any(np.diff(times) <= 0):
        index = int(np.argmax(np.diff(times) <= 0))
        raise NonIncreasingTimeError(
            f"t must increase strictly; t[{index + 1}] = {times[index + 1]} follows "
            f"t[{index}] = {times[index]}"
        )
    if not np.all((pen_raw == 0) | (pen_raw == 1)):
        raise InvalidParameterError("pen must hold only 0 (pen up) and 1 (pen down)")
    return times, points, pen_raw.astype(bool)


def smoothstep(u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Quintic ramp 0→1 on [0, 1] (zero velocity and acceleration at both ends) and its slope."""
    u = np.clip(u, 0.0, 1.0)
    value = u**3 * (10.0 - 15.0 * u + 6.0 * u**2)
    slope = 30.0 * u**2 * (1.0 - u) ** 2
    return value, slope


def pen_reference(
    tc: np.ndarray,
    down: np.ndarray,
    z_down: float,
    z_up: float,
    lift_time: float,
    min_hop: float,
) -> tuple[np.ndarray, np.ndarray]:
    """Pen-lift reference (position, velocity) on the control grid from the pen-down mask.

    A gap shorter than two full ramps gets ramps of half its length, and a lower hop
    (height scaled by the squared ramp-time ratio, so the peak acceleration stays that of
    a full lift, but at least ``min_hop`` above the pressed position).
    """
    z = np.full(tc.shape, z_down)
    zd = np.zeros(tc.shape)
    starts, ends = mask_runs(~down)
    amplitude = z_up - z_down
    for a, b in zip(starts, ends, strict=True):
        t_lift = tc[a - 1] if a > 0 else -math.inf
        t_land = tc[b + 1] if b + 1 < len(tc) else math.inf
        span = t_land - t_lift
        h = min(lift_time, span / 2.0) if math.isfinite(span) else lift_time
        hop = min(amplitude, max(amplitude * (h / lift_time) ** 2, min_hop))
        seg = tc[a : b + 1]
        rise, rise_slope = (
            smoothstep((seg - t_lift) / h)
            if math.isfinite(t_lift)
            else (np.ones_like(seg), np.zeros_like(seg))
        )
        fall, fall_slope = (
            smoothstep((t_land - seg) / h)
            if math.isfinite(t_land)
            else (np.ones_like(seg), np.zeros_like(seg))
        )
        rising = rise <= fall
        z[a : b + 1] = z_down + hop * np.where(rising, rise, fall)
        zd[a : b + 1] = hop * np.where(rising, rise_slope, -fall_slope) / h
    return z, zd


def pen_down_mask(t: np.ndarray, pen: np.ndarray, tc: np.ndarray) -> np.ndarray:
    """Control samples inside a pen-down run of input samples (a one-sample dot gets one)."""
    down = np.zeros(tc.shape, dtype=bool)
    starts, ends = mask_runs(pen)
    eps = 1e-9 * max(1.0, float(np.abs(t).max()))
    first = np.searchsorted(tc, t[starts] - eps, side="left")
    last = np.searchsorted(tc, t[ends] + eps, side="right") - 1
    for a, b, ta in zip(first, last, t[starts], strict=True):
        if b < a:
            a = b = int(np.argmin(np.abs(tc - ta)))
        down[a : b + 1] = True
    return down


def check_positive(name: str, value: float, *, allow_zero: bool = False) -> float:
    try:
        number = float(value)
    except (TypeError, ValueError):
        raise TypeError(f"{name} must be a number, got {value!r}") from None
    if not math.isfinite(number) or number < 0 or (number == 0 and not allow_zero):
        raise InvalidParameterError(
            f"{name} must be finite and {'>= 0' if allow_zero else '> 0'}, got {value!r}"
        )
    return number


@dataclass(frozen=True)
class RunOptions:
    """The rate, pen and timing options both arms check the same way (validated).

    Parameters
    ----------
    control_rate_hz : float
    physics_substeps : int
    ink_threshold_mm, lift_mm, press_mm, lift_time_s, lead_in_s, lead_out_s : float
        As documented by :func:`dmpjoin.robot.simulate_writing` and
        :func:`dmpjoin.robot.panda_sim.simulate_panda`.
    """

    control_rate_hz: float
    physics_substeps: int
    ink_threshold_mm: float
    lift_mm: float
    press_mm: float
    lift_time_s: float
    lead_in_s: float
    lead_out_s: float


def check_run_options(
    *,
    control_rate_hz: float,
    min_rate_hz: float,
    physics_substeps: int,
    ink_threshold_mm: float,
    lift_mm: float,
    press_mm: float,
    lift_time_s: float,
    lead_in_s: float,
    lead_out_s: float,
    max_press_mm: float,
) -> RunOptions:
    """Validate the rate, pen and timing options of a writing simulation.

    Raises
    ------
    InvalidParameterError
        ``control_rate_hz`` is below ``min_rate_hz``, ``physics_substeps`` is not a positive
        integer, a value is not finite and positive (``press_mm``, ``lead_in_s`` and ``lead_out_s``
        may be 0), ``lift_mm`` is not between ``ink_threshold_mm`` and 30 mm, or
        ``press_mm`` is above ``max_press_mm``.
    TypeError
        A value is not a number.
    """
    rate = check_positive("control_rate_hz", control_rate_hz)
    if rate < min_rate_hz:
        raise InvalidParameterError(
            f"control_rate_hz must be at least {min_rate_hz:g}, got {control_rate_hz}"
        )
    if not isinstance(physics_substeps, int | np.integer) or physics_substeps < 1:
        raise InvalidParameterError(
            f"physics_substeps must be a positive integer, got {physics_substeps!r}"
        )
    threshold = check_positive("ink_threshold_mm", ink_threshold_mm)
    lift = check_positive("lift_mm", lift_mm)
    if not threshold < lift < 30.0:
        raise InvalidParameterError(
            f"lift_mm must lie between ink_threshold_mm ({threshold}) and 30 mm, got {lift_mm}"
        )
    press = check_positive("press_mm", press_mm, allow_zero=True)
    if press > max_press_mm:
        raise InvalidParameterError(f"press_mm must be at most {max_press_mm} mm, got {press_mm}")
    return RunOptions(
        control_rate_hz=rate,
        physics_substeps=int(physics_substeps),
        ink_threshold_mm=threshold,
        lift_mm=lift,
        press_mm=press,
        lift_time_s=check_positive("lift_time_s", lift_time_s),
        lead_in_s=check_positive("lead_in_s", lead_in_s, allow_zero=True),
        lead_out_s=check_positive("lead_out_s", lead_out_s, allow_zero=True),
    )


def control_grid(
    times: np.ndarray,
    points: np.ndarray,
    pen_down: np.ndarray,
    *,
    rate_hz: float,
    lead_in_s: float,
    lead_out_s: float,
    interpolation: Literal["pchip", "c2"],
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The path on a uniform control grid at least ``rate_hz`` fine, held still before and after.

    Parameters
    ----------
    times, points, pen_down : arrays of shape (n,), (n, d), (n,)
        The validated path (:func:`validate_path`).
    rate_hz : float
        Smallest control rate; the grid spans ``[t[0] - lead_in_s, t[-1] + lead_out_s]``.
    lead_in_s, lead_out_s : float
    interpolation : {"pchip", "c2"}
        ``"pchip"``: shape-preserving, C¹ (nothing overshoots at a corner of the input
        path, but the acceleration jumps at every sample and PCHIP's slope limiting at each
        local extremum of a coordinate raises it); ``"c2"``: a cubic spline at rest at both
        ends (C², so the acceleration an arm must follow is the path's own: on "dmp" at
        300 mm/s its peak is 47 m/s² where PCHIP's is 102 m/s²).

    Returns
    -------
    tc : array of shape (m,)
    reference : array of shape (m, d)
    down : array of bool, shape (m,)
        :func:`pen_down_mask` on the grid.
    """
    from scipy.interpolate import CubicSpline, PchipInterpolator

    t_start, t_end = times[0] - lead_in_s, times[-1] + lead_out_s
    n = math.ceil((t_end - t_start) * rate_hz - 1e-9) + 1
    tc = np.linspace(t_start, t_end, n)
    inside = np.clip(tc, times[0], times[-1])
    if interpolation == "pchip":
        reference = PchipInterpolator(times, points, axis=0)(inside)
    else:
        reference = CubicSpline(times, points, axis=0, bc_type="clamped")(inside)
    return tc, reference, pen_down_mask(times, pen_down, tc)
