"""Measure the libraries users would pick instead of dmpjoin, on the same data.

Competitors: ``movement_primitives`` 0.9.1 (``DMP``, ``DMPWithFinalVelocity``) and
``pydmps`` 0.2 (``DMPs_discrete``), each with its own default gains (``alpha_y=25``,
``beta_y=alpha_y/4`` in both). Every function returns plain numbers (and, where said,
the rolled-out positions) so that ``bench/run.py`` can tabulate them beside dmpjoin's.

Conventions, the same for every system:

- a demonstration is ``t`` of shape ``(n_samples,)`` in seconds and ``y`` of shape
  ``(n_samples, n_dims)`` (LASA: mm); ``t`` is shifted to start at 0 before learning,
  because movement_primitives gives garbage for time stamps that do not start at 0;
- a rollout is brought onto the demonstration's time grid (linear interpolation; the
  grids coincide for uniform demonstrations) before it is compared;
- RMSE is ``sqrt(mean_k ||y(t_k) - y_demo(t_k)||^2)`` over the demonstration's samples,
  the end error is ``||y(t_end) - y_demo(t_end)||`` at the demonstration's last time;
- velocities are ``np.gradient`` of positions over the demonstration's time stamps;
- times are ``time.perf_counter`` intervals, the minimum over ``repeats`` runs.

Run this file's functions through ``bench/check_others.py`` for a table over LASA.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any, TypeVar

import numpy as np

__all__ = [
    "MP_INTEGRATORS",
    "MP_KINDS",
    "mp_backends",
    "mp_fit_ms",
    "mp_reproduce",
    "mp_rollout_cost",
    "mp_simple_join",
    "mp_step_cost",
    "pydmps_reproduce",
    "pydmps_rollout_cost",
    "pydmps_simple_join",
]

#: movement_primitives DMP classes measured here.
MP_KINDS = ("DMP", "DMPWithFinalVelocity")
#: movement_primitives' compiled integrators (``"euler"``/``"rk4"`` are its Python twins).
MP_INTEGRATORS = ("euler-cython", "rk4-cython")

_R = TypeVar("_R")


# --------------------------------------------------------------------------- helpers


def _best_of(fn: Callable[[], _R], repeats: int) -> tuple[float, _R]:
    """Run ``fn`` ``repeats`` times; return the shortest time in seconds and the last result."""
    if repeats < 1:
        raise ValueError(f"repeats must be >= 1, got {repeats}")
    best = np.inf
    result: _R
    for _ in range(repeats):
        start = time.perf_counter()
        result = fn()
        best = min(best, time.perf_counter() - start)
    return float(best), result


def _as_demo(t: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Validate a demonstration; return ``t - t[0]`` (float64) and ``y`` as (n, n_dims)."""
    t = np.asarray(t, dtype=np.float64).reshape(-1)
    y = np.asarray(y, dtype=np.float64)
    if y.ndim == 1:
        y = y[:, None]
    if y.ndim != 2 or y.shape[0] != t.shape[0]:
        raise ValueError(f"t {t.shape} and y {y.shape} must be (n,) and (n, n_dims)")
    if t.shape[0] < 4:
        raise ValueError("a demonstration needs at least 4 samples")
    if not (np.all(np.isfinite(t)) and np.all(np.isfinite(y))):
        raise ValueError("t and y must be finite")
    if np.any(np.diff(t) <= 0):
        raise ValueError("t must be strictly increasing")
    return t - t[0], y


def _on_grid(t_src: Any, y_src: Any, t_dst: np.ndarray) -> np.ndarray:
    """Linearly interpolate ``y_src`` (n_src, n_dims) from ``t_src`` onto ``t_dst``."""
    t_src, y_src = np.asarray(t_src), np.asarray(y_src)
    return np.column_stack([np.interp(t_dst, t_src, y_src[:, d]) for d in range(y_src.shape[1])])


def _rmse(y: np.ndarray, y_demo: np.ndarray) -> float:
    return float(np.sqrt(np.mean(np.sum((y - y_demo) ** 2, axis=1))))


def _reproduction_stats(
    y_rollout: np.ndarray, y: np.ndarray, fit_s: float, rollout_s: float
) -> dict[str, Any]:
    """RMSE, end error (on the demonstration's grid) and times (ms) of one reproduction."""
    return {
        "rmse_mm": _rmse(y_rollout, y),
        "end_error_mm": float(np.linalg.norm(y_rollout[-1] - y[-1])),
        "fit_ms": 1e3 * fit_s,
        "rollout_ms": 1e3 * rollout_s,
    }


def _speed(t: np.ndarray, y: np.ndarray) -> np.ndarray:
    return np.asarray(np.linalg.norm(np.gradient(y, t, axis=0), axis=1))


def _check_kind(kind: str, integrator: str) -> None:
    if kind not in MP_KINDS:
        raise ValueError(f"kind must be one of {MP_KINDS}, got {kind!r}")
    from movement_primitives.dmp._dmp import DMP_STEP_FUNCTIONS

    if integrator not in DMP_STEP_FUNCTIONS:
        raise ValueError(
            f"integrator {integrator!r} not available; movement_primitives offers "
            f"{sorted(DMP_STEP_FUNCTIONS)} (the -cython ones only if dmp_fast compiled)"
        )


def _mp_new(kind: str, n_dims: int, duration: float, dt: float, n_kernels: int) -> Any:
    """A movement_primitives DMP with its default gains.

    ``execution_time`` and ``dt`` must be given: ``imitate`` ignores the demonstration's
    duration and would keep the default ``execution_time=1``.
    """
    from movement_primitives.dmp import DMP, DMPWithFinalVelocity

    cls = DMP if kind == "DMP" else DMPWithFinalVelocity
    return cls(n_dims, execution_time=duration, dt=dt, n_weights_per_dim=n_kernels)


def _mp_open_loop(dmp: Any, kind: str, integrator: str) -> tuple[np.ndarray, np.ndarray]:
    # DMPWithFinalVelocity has a single integrator (Python Euler with constraints).
    if kind == "DMP":
        return dmp.open_loop(step_function=integrator)  # type: ignore[no-any-return]
    return dmp.open_loop()  # type: ignore[no-any-return]


def _mp_for(t0: np.ndarray, y: np.ndarray, n_kernels: int, kind: str) -> Any:
    """An unfitted movement_primitives DMP lasting the demonstration, at its mean step."""
    duration = float(t0[-1])
    return _mp_new(kind, y.shape[1], duration, duration / (t0.shape[0] - 1), n_kernels)


def _mp_fit(t0: np.ndarray, y: np.ndarray, n_kernels: int, kind: str) -> Any:
    dmp = _mp_for(t0, y, n_kernels, kind)
    dmp.imitate(t0, y)
    return dmp


def _mp_rollout_on(dmp: Any, kind: str, integrator: str, grid: np.ndarray) -> np.ndarray:
    """Open-loop rollout of ``dmp`` brought onto ``grid`` (n_grid, n_dims)."""
    t_roll, y_roll = _mp_open_loop(dmp, kind, integrator)
    return _on_grid(t_roll, y_roll, grid)


def _pydmps_fit(y: np.ndarray, n_kernels: int) -> Any:
    """pydmps on its own normalised time: run time 1, ``dt = 1/(n_samples-1)``."""
    from pydmps.dmp_discrete import DMPs_discrete

    dmp = DMPs_discrete(n_dmps=y.shape[1], n_bfs=n_kernels, dt=1.0 / (y.shape[0] - 1))
    dmp.imitate_path(y_des=y.T.copy())
    return dmp


def _pydmps_rollout(dmp: Any, n_samples: int) -> np.ndarray:
    """Roll out ``n_samples - 1`` steps and prepend the start: one sample per demo sample.

    pydmps' ``rollout`` returns the state *after* each step; its default length
    ``int(1/dt)`` can drop a step, so the length is given explicitly.
    """
    y_track, _, _ = dmp.rollout(timesteps=n_samples - 1)
    return np.vstack([np.asarray(dmp.y0, dtype=np.float64)[None, :], y_track])


# --------------------------------------------------------------------------- backends


def mp_backends() -> dict[str, Any]:
    """Which movement_primitives integrators exist, and whether its Cython part compiled.

    Returns
    -------
    dict
        ``compiled`` (bool: ``movement_primitives.dmp_fast`` imports), ``module`` (path of
        the compiled module or ``""``), ``integrators`` (names accepted by
        ``DMP.open_loop(step_function=...)``/``DMP.step``), ``default`` (its default).
    """
    from movement_primitives.dmp import _dmp

    try:
        from movement_primitives import dmp_fast

        compiled, module = True, str(dmp_fast.__file__)
    except ImportError:
        compiled, module = False, ""
    return {
        "compiled": compiled,
        "module": module,
        "integrators": sorted(_dmp.DMP_STEP_FUNCTIONS),
        "default": _dmp.DEFAULT_DMP_STEP_FUNCTION,
    }


# --------------------------------------------------------------------------- reproduction


def mp_reproduce(
    t: np.ndarray,
    y: np.ndarray,
    n_kernels: int,
    kind: str = "DMP",
    integrator: str = "euler-cython",
    repeats: int = 3,
) -> dict[str, Any]:
    """Learn one demonstration with movement_primitives and roll it out open loop.

    Parameters
    ----------
    t : array of shape (n_samples,)
        Time stamps in seconds (shifted to start at 0 here).
    y : array of shape (n_samples, n_dims)
        Positions (LASA: mm).
    n_kernels : int
        ``n_weights_per_dim``.
    kind : {"DMP", "DMPWithFinalVelocity"}, default="DMP"
    integrator : {"euler-cython", "rk4-cython", "euler", "rk4"}, default="euler-cython"
        ``step_function`` of ``DMP.open_loop`` (movement_primitives' own default is
        ``"rk4-cython"``). Ignored for ``DMPWithFinalVelocity``, whose only integrator is a
        Python Euler loop.
    repeats : int, default=3
        Fit and rollout are each timed this many times; the minimum is reported.

    Returns
    -------
    dict
        ``rmse_mm``, ``end_error_mm``, ``fit_ms`` (construction + ``imitate``),
        ``rollout_ms`` (``open_loop``), ``n_rollout_samples`` (what ``open_loop``
        returned; ``np.arange(0, T + dt, dt)`` may give one more than the demonstration)
        and ``y_rollout`` (array of shape (n_samples, n_dims), on the demo's grid).

    Notes
    -----
    Default gains ``alpha_y=25``, ``beta_y=6.25``, phase reaching 0.01 at the end,
    kernel overlap 0.8, internal Euler step ``int_dt=0.001`` s. The primitive is built
    with ``execution_time=t[-1]-t[0]`` and ``dt=`` the mean sample interval.
    """
    _check_kind(kind, integrator)
    t0, y = _as_demo(t, y)
    fit_s, dmp = _best_of(lambda: _mp_fit(t0, y, n_kernels, kind), repeats)
    roll_s, (t_roll, y_roll) = _best_of(lambda: _mp_open_loop(dmp, kind, integrator), repeats)
    y_grid = _on_grid(t_roll, y_roll, t0)
    return {
        **_reproduction_stats(y_grid, y, fit_s, roll_s),
        "n_rollout_samples": len(t_roll),
        "y_rollout": y_grid,
    }


def pydmps_reproduce(
    t: np.ndarray, y: np.ndarray, n_kernels: int, repeats: int = 3
) -> dict[str, Any]:
    """Learn one demonstration with pydmps (``DMPs_discrete``) and roll it out.

    pydmps works on a normalised time with run time 1; it is given ``dt = 1/(n-1)`` so that
    its ``imitate_path`` samples the demonstration at its own samples 0..n-2 (the goal is
    the last), and rolled out for ``n - 1`` steps, which with the start prepended puts one
    rollout sample on each demonstration sample (time ``t_k = T k/(n-1)``).

    Parameters
    ----------
    t : array of shape (n_samples,)
        Time stamps in seconds; only their number and uniformity matter to pydmps.
    y : array of shape (n_samples, n_dims)
        Positions (LASA: mm).
    n_kernels : int
        ``n_bfs``.
    repeats : int, default=3

    Returns
    -------
    dict
        ``rmse_mm``, ``end_error_mm``, ``fit_ms`` (construction + ``imitate_path``),
        ``rollout_ms``, ``y_rollout`` (array of shape (n_samples, n_dims)).
    """
    _, y = _as_demo(t, y)
    n = y.shape[0]
    fit_s, dmp = _best_of(lambda: _pydmps_fit(y, n_kernels), repeats)
    roll_s, y_roll = _best_of(lambda: _pydmps_rollout(dmp, n), repeats)
    return {**_reproduction_stats(y_roll, y, fit_s, roll_s), "y_rollout": y_roll}


def mp_fit_ms(
    t: np.ndarray, y: np.ndarray, n_kernels: int, kind: str = "DMP", repeats: int = 5
) -> float:
    """Milliseconds of movement_primitives' ``imitate`` alone (construction not timed).

    Parameters
    ----------
    t : array of shape (n_samples,)
    y : array of shape (n_samples, n_dims)
    n_kernels : int
    kind : {"DMP", "DMPWithFinalVelocity"}, default="DMP"
    repeats : int, default=5

    Returns
    -------
    float
        Minimum over ``repeats`` of the time of ``dmp.imitate(t - t[0], y)``, in ms.
    """
    _check_kind(kind, "euler")
    t0, y = _as_demo(t, y)
    best = np.inf
    for _ in range(repeats):
        dmp = _mp_for(t0, y, n_kernels, kind)
        start = time.perf_counter()
        dmp.imitate(t0, y)
        best = min(best, time.perf_counter() - start)
    return 1e3 * float(best)


# --------------------------------------------------------------------------- cost per step


def _mp_random_dmp(n_kernels: int, n_steps: int, n_dims: int = 2) -> Any:
    """A DMP of 1 s with random weights, ``dt = 1/n_steps`` (cost does not depend on them)."""
    from movement_primitives.dmp import DMP

    rng = np.random.default_rng(0)
    dmp = DMP(n_dims, execution_time=1.0, dt=1.0 / n_steps, n_weights_per_dim=n_kernels)
    dmp.set_weights(100.0 * rng.standard_normal(n_dims * n_kernels))
    dmp.configure(start_y=np.zeros(n_dims), goal_y=np.ones(n_dims))
    return dmp


def mp_rollout_cost(
    n_kernels: int = 50, n_steps: int = 1000, integrator: str = "euler-cython", repeats: int = 3
) -> float:
    """Microseconds per step of movement_primitives' open-loop rollout of a 2-D DMP.

    The primitive lasts 1 s with ``dt = 1/n_steps`` and the default internal Euler step
    ``int_dt = 1 ms``, so Euler takes about one internal step per step for
    ``n_steps >= 1000`` (RK4 ignores ``int_dt``). Only ``open_loop`` is timed.

    Parameters
    ----------
    n_kernels : int, default=50
    n_steps : int, default=1000
    integrator : {"euler-cython", "rk4-cython", "euler", "rk4"}, default="euler-cython"
    repeats : int, default=3

    Returns
    -------
    float
        Minimum over ``repeats`` of the rollout time divided by the number of steps taken
        (``len(T) - 1`` of what ``open_loop`` returned).
    """
    _check_kind("DMP", integrator)
    dmp = _mp_random_dmp(n_kernels, n_steps)
    seconds, (t_roll, _) = _best_of(lambda: dmp.open_loop(step_function=integrator), repeats)
    return 1e6 * seconds / (len(t_roll) - 1)


def pydmps_rollout_cost(n_kernels: int = 50, n_steps: int = 1000, repeats: int = 3) -> float:
    """Microseconds per step of pydmps' ``rollout`` of a 2-D ``DMPs_discrete``.

    Parameters
    ----------
    n_kernels : int, default=50
    n_steps : int, default=1000
    repeats : int, default=3

    Returns
    -------
    float
        Minimum over ``repeats`` of ``rollout(timesteps=n_steps)`` time / ``n_steps``.
    """
    from pydmps.dmp_discrete import DMPs_discrete

    rng = np.random.default_rng(0)
    dmp = DMPs_discrete(
        n_dmps=2, n_bfs=n_kernels, dt=1.0 / n_steps, w=100.0 * rng.standard_normal((2, n_kernels))
    )
    seconds, _ = _best_of(lambda: dmp.rollout(timesteps=n_steps), repeats)
    return 1e6 * seconds / n_steps


def mp_step_cost(
    n_kernels: int = 50, n_calls: int = 1000, integrator: str = "rk4-cython", repeats: int = 3
) -> float:
    """Microseconds per call of movement_primitives' ``DMP.step`` (online execution).

    A 2-D DMP of 1 s with ``dt = 1/n_calls`` is stepped ``n_calls`` times from its start,
    feeding each output back as ``last_y, last_yd``, as a control loop would.

    Parameters
    ----------
    n_kernels : int, default=50
    n_calls : int, default=1000
    integrator : {"rk4-cython", "euler-cython", "rk4", "euler"}, default="rk4-cython"
        ``step_function`` (``"rk4-cython"`` is ``DMP.step``'s default).
    repeats : int, default=3

    Returns
    -------
    float
        Minimum over ``repeats`` of the loop's time / ``n_calls`` (Python loop included).
    """
    _check_kind("DMP", integrator)
    dmp = _mp_random_dmp(n_kernels, n_calls)

    def run() -> None:
        dmp.reset()
        y, yd = np.copy(dmp.start_y), np.copy(dmp.start_yd)
        for _ in range(n_calls):
            y, yd = dmp.step(y, yd, step_function=integrator)

    seconds, _ = _best_of(run, repeats)
    return 1e6 * seconds / n_calls


# --------------------------------------------------------------------------- simple joining


def _join_stats(
    t0: np.ndarray,
    y: np.ndarray,
    y_first: np.ndarray,
    y_second: np.ndarray,
    split: int,
    window: float,
) -> dict[str, Any]:
    """Statistics of the joined trajectory ``y_first[:split+1] ++ y_second[1:]``."""
    y_joined = np.vstack([y_first, y_second[1:]])
    speed = _speed(t0, y_joined)
    demo_speed = _speed(t0, y)
    half = max(1, round(window * len(t0)))
    lo, hi = max(0, split - half), min(len(t0), split + half + 1)
    return {
        "junction_error_mm": float(np.linalg.norm(y_joined[split] - y[split])),
        "speed_ratio": float(speed[lo:hi].min() / demo_speed[split]),
        "joined_rmse_mm": _rmse(y_joined, y),
        "y_joined": y_joined,
    }


def _split_index(n: int, split: int | None) -> int:
    split = (n - 1) // 2 if split is None else split
    if not 3 <= split <= n - 4:
        raise ValueError(f"split must leave at least 4 samples on each side, got {split}")
    return split


def mp_simple_join(
    t: np.ndarray,
    y: np.ndarray,
    n_kernels: int,
    kind: str = "DMP",
    integrator: str = "euler-cython",
    hand_over_velocity: bool = False,
    split: int | None = None,
    window: float = 0.05,
) -> dict[str, Any]:
    """Join two movement_primitives DMPs the simple way: second starts where first ended.

    The demonstration is split at sample ``split`` (default the middle, ``(n-1)//2``; 499
    for 1000 samples); both halves share that sample. Each half is learnt as its own
    primitive (time shifted to 0); the first is rolled out, the second is configured to
    start at the first's final position (and, with ``hand_over_velocity``, velocity)
    and rolled out; the two rollouts, each on its half's grid, are concatenated.

    Parameters
    ----------
    t : array of shape (n_samples,)
    y : array of shape (n_samples, n_dims)
    n_kernels : int
        Kernels per primitive.
    kind : {"DMP", "DMPWithFinalVelocity"}, default="DMP"
    integrator : str, default="euler-cython"
        As in :func:`mp_reproduce`; ignored for ``DMPWithFinalVelocity``.
    hand_over_velocity : bool, default=False
        ``DMPWithFinalVelocity`` only: start the second primitive with the first rollout's
        final velocity (``np.gradient`` at its last sample) instead of the velocity its
        own ``imitate`` set (0: its finite differences start at 0). ``DMP`` always starts
        at rest, so this is refused for it.
    split : int, optional
    window : float, default=0.05
        Half-width, as a fraction of ``n_samples``, of the neighbourhood of the junction
        searched for the lowest speed.

    Returns
    -------
    dict
        ``junction_error_mm`` (``||y_joined[split] - y_demo[split]||``), ``speed_ratio``
        (lowest speed of the joined trajectory within the window / the demonstration's
        speed at the junction sample), ``joined_rmse_mm`` (over the whole demonstration),
        ``y_joined`` (array of shape (n_samples, n_dims)).
    """
    _check_kind(kind, integrator)
    if hand_over_velocity and kind != "DMPWithFinalVelocity":
        raise ValueError("hand_over_velocity needs kind='DMPWithFinalVelocity'")
    t0, y = _as_demo(t, y)
    k = _split_index(len(t0), split)
    ta, ya = t0[: k + 1], y[: k + 1]
    tb, yb = t0[k:] - t0[k], y[k:]

    first = _mp_fit(ta, ya, n_kernels, kind)
    y_first = _mp_rollout_on(first, kind, integrator, ta)

    second = _mp_fit(tb, yb, n_kernels, kind)
    second.configure(start_y=y_first[-1].copy())
    if hand_over_velocity:
        second.configure(start_yd=np.gradient(y_first, ta, axis=0)[-1].copy())
    y_second = _mp_rollout_on(second, kind, integrator, tb)
    return _join_stats(t0, y, y_first, y_second, k, window)


def pydmps_simple_join(
    t: np.ndarray,
    y: np.ndarray,
    n_kernels: int,
    split: int | None = None,
    window: float = 0.05,
) -> dict[str, Any]:
    """Join two pydmps primitives the simple way: second starts where first ended.

    As :func:`mp_simple_join`; the second primitive's ``y0`` is set to the first rollout's
    final position after ``imitate_path`` (pydmps always starts at rest; its forcing term
    scales with ``goal - y0``, so moving ``y0`` also rescales the shape).

    Returns
    -------
    dict
        ``junction_error_mm``, ``speed_ratio``, ``joined_rmse_mm``, ``y_joined``.
    """
    t0, y = _as_demo(t, y)
    k = _split_index(len(t0), split)
    first = _pydmps_fit(y[: k + 1], n_kernels)
    y_first = _pydmps_rollout(first, k + 1)
    second = _pydmps_fit(y[k:], n_kernels)
    second.y0 = y_first[-1].copy()
    y_second = _pydmps_rollout(second, len(t0) - k)
    return _join_stats(t0, y, y_first, y_second, k, window)
