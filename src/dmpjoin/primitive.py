"""The learned Primitive (plain data), and the hyper-parameters it re-exports.

A :class:`Primitive` holds values only: weights, centres, widths, goal segments and
boundary velocities. Its methods are thin: each signal comes from its kind
(``config.signals``, :mod:`dmpjoin._kinds`, which composes :mod:`~dmpjoin.systems` for the
goal and gate and :mod:`~dmpjoin.kernels` for the basis), :mod:`~dmpjoin.dynamics` for
Eqs. 1–2 and :mod:`~dmpjoin.engine` for the recurrence; a long grid is evaluated block by
block (:mod:`dmpjoin.blocks`). :class:`ModifiedDMP` and :class:`OriginalDMP` live in
:mod:`dmpjoin._config` and are imported from here.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from . import _native, dynamics, limits
from ._config import DEFAULT_GATE_STEEPNESS as DEFAULT_GATE_STEEPNESS
from ._config import Config, ModifiedDMP, OriginalDMP, check_config
from ._validation import (
    FloatArray,
    as_float_array,
    as_vector,
    copied,
    fields_equal,
    frozen,
    positive_float,
)
from .blocks import Blocks
from .engine import run_recurrence
from .errors import InvalidParameterError, ShapeMismatchError
from .trajectory import Trajectory, trusted_trajectory

__all__ = ["Config", "ModifiedDMP", "OriginalDMP", "Primitive"]

#: Default steps per block of :meth:`Primitive.simulate` (its ``block`` argument): 2^15
#: samples make each temporary 256 kB, cache-sized (docs/concepts.md has the timings).
ROLLOUT_BLOCK = 1 << 15


@dataclass(frozen=True, eq=False)
class Primitive:
    """A learned movement primitive: configuration, kernels, weights and boundary values.

    Made by :func:`dmpjoin.fit` and :func:`dmpjoin.join`; never changed in place (use
    :func:`dataclasses.replace`). A joined primitive is an ordinary primitive with
    ``m > 1`` goal segments (Eq. 20).

    Parameters
    ----------
    config : ModifiedDMP or OriginalDMP
        Rates per second.
    weights : array of shape (n_kernels, n_dims)
    centres : array of shape (n_kernels,)
        Along the kind's kernel axis: normalised time (modified, non-decreasing) or the
        phase (original, decreasing).
    widths : array of shape (n_kernels,)
        ``sigma_i``, each kernel's standard deviation along that axis, for both kinds
        (the original DMP's ``h_i`` of Eq. 6 is ``1 / (2 sigma_i^2)``; files of format
        version 1, which stored ``h_i``, are converted when loaded).
    segment_durations : array of shape (m,)
        ``T_j`` in seconds at ``tau = 1``.
    segment_starts, segment_goals : array of shape (m, n_dims)
        ``s_j``, ``g_j`` of the goal function.
    start_velocity, end_velocity : array of shape (n_dims,)
        Velocities of the demonstration at its ends (units per second at ``config.tau``).
    dt : float
        Sample interval of the demonstration, the default rollout step.
    names : tuple of str
    info : dict
        How it was made (free-form). The primitive keeps its own copy, as it copies its
        arrays: a primitive derived from another (:meth:`moved`,
        :func:`dataclasses.replace`) shares nothing with it.
    """

    config: Config
    weights: FloatArray
    centres: FloatArray
    widths: FloatArray
    segment_durations: FloatArray
    segment_starts: FloatArray
    segment_goals: FloatArray
    start_velocity: FloatArray
    end_velocity: FloatArray
    dt: float
    names: tuple[str, ...] = ()
    info: dict[str, Any] = field(default_factory=dict, compare=False)

    def __eq__(self, other: object) -> bool:
        """Equal when every compared field is equal (arrays by value)."""
        return fields_equal(self, other)

    __hash__ = None  # type: ignore[assignment]

    def __post_init__(self) -> None:
        check_config(self.config)
        if self.config.rate_unit != "second":
            raise InvalidParameterError("a Primitive's config must have rates per second")
        weights = as_float_array(self.weights, "weights")
        if weights.ndim == 1:
            weights = weights[:, None]
        n_kernels, n_dims = weights.shape
        durations = as_float_array(self.segment_durations, "segment_durations").reshape(-1)
        m = durations.shape[0]
        if m < 1 or np.any(durations <= 0):
            raise InvalidParameterError("segment durations must be positive")
        checks = {
            "centres": (n_kernels,),
            "widths": (n_kernels,),
            "segment_starts": (m, n_dims),
            "segment_goals": (m, n_dims),
            "start_velocity": (n_dims,),
            "end_velocity": (n_dims,),
        }
        for name, shape in checks.items():
            value = as_float_array(getattr(self, name), name)
            value = value.reshape(shape) if value.size == int(np.prod(shape)) else value
            if value.shape != shape:
                raise ShapeMismatchError(f"{name} must have shape {shape}, got {value.shape}")
            object.__setattr__(self, name, frozen(value))
        if np.any(self.widths <= 0):
            raise InvalidParameterError("kernel widths must be positive")
        object.__setattr__(self, "weights", frozen(weights))
        object.__setattr__(self, "segment_durations", frozen(durations))
        self.config.signals.check(self)
        object.__setattr__(self, "dt", positive_float(self.dt, "dt"))
        names = tuple(self.names) or tuple(f"x{i}" for i in range(n_dims))
        if len(names) != n_dims:
            raise ShapeMismatchError(f"{len(names)} names for {n_dims} dimension(s)")
        object.__setattr__(self, "names", names)
        if not isinstance(self.info, dict):
            raise TypeError(f"info must be a dict, got {type(self.info).__name__}")
        object.__setattr__(self, "info", copied(self.info))

    # ------------------------------------------------------------------ properties
    @property
    def kind(self) -> str:
        """``"modified"`` or ``"original"``."""
        return self.config.kind

    @property
    def n_dims(self) -> int:
        """Number of dimensions."""
        return int(self.weights.shape[1])

    @property
    def n_kernels(self) -> int:
        """Number of kernels (``m * n`` for a joined primitive)."""
        return int(self.weights.shape[0])

    @property
    def n_segments(self) -> int:
        """Number of joined primitives, m."""
        return int(self.segment_durations.shape[0])

    @property
    def start(self) -> FloatArray:
        """Start position s, shape (n_dims,)."""
        return self.segment_starts[0]

    @property
    def goal(self) -> FloatArray:
        """Goal (end point) g, shape (n_dims,)."""
        return self.segment_goals[-1]

    @property
    def base_duration(self) -> float:
        """T' (sum of the segment durations) in seconds at tau = 1."""
        durations = self.segment_durations
        return float(durations[0] if durations.shape[0] == 1 else durations.sum())

    @property
    def duration(self) -> float:
        """Movement time ``tau T`` in seconds at the configured tau."""
        return self.config.tau * self.base_duration

    @property
    def junction_times(self) -> FloatArray:
        """Times of the junctions between joined segments (s, at the configured tau)."""
        return self._junction_times(self.config.tau)

    # ------------------------------------------------------------------ signals
    def goal_function(self, t: ArrayLike, tau: float | None = None) -> FloatArray:
        """Goal function r(t), shape (n_steps, n_dims) (Eqs. 3, 7, 20)."""
        times = np.asarray(t, dtype=float)
        return self.config.signals.goal(self, times, self._tau(tau), None)

    def gate(self, t: ArrayLike, tau: float | None = None) -> FloatArray:
        """Gate v(t): sigmoid (Eq. 8) or exponential phase (Eq. 4), shape (n_steps,)."""
        times = np.asarray(t, dtype=float)
        return self.config.signals.gate(self, times, self._tau(tau), self.base_duration)

    def kernel_matrix(self, t: ArrayLike, tau: float | None = None) -> FloatArray:
        """Normalised kernels ``psi_i / sum_j psi_j`` on ``t``, shape (n_steps, n_kernels)."""
        times = np.asarray(t, dtype=float).reshape(-1)
        return self.config.signals.kernel_matrix(self, times, self._tau(tau))

    def basis(self, t: ArrayLike, tau: float | None = None) -> FloatArray:
        """``v(t) psi_i(t) / sum_j psi_j(t)``, shape (n_steps, n_kernels).

        The forcing term is ``alpha_w * basis @ weights`` (Eqs. 5, 9).
        """
        return self.basis_rows(t, tau).T

    def basis_rows(
        self, t: ArrayLike, tau: float | None = None, out: FloatArray | None = None
    ) -> FloatArray:
        """:meth:`basis` transposed, a row per kernel: shape (n_kernels, n_steps).

        ``out``, an array of that shape (any strides), receives it instead of a new array.
        """
        times = np.asarray(t, dtype=float).reshape(-1)
        return self.config.signals.basis_rows(self, times, self._tau(tau), out)

    def forcing(
        self, t: ArrayLike, tau: float | None = None, alpha_w: float | None = None
    ) -> FloatArray:
        """Forcing term f(t), shape (n_steps, n_dims) (Eq. 5 or Eq. 9)."""
        times = np.asarray(t, dtype=float).reshape(-1)
        return self.config.signals.forcing(self, times, self._tau(tau), self.base_duration, alpha_w)

    def system_input(
        self, t: ArrayLike, tau: float | None = None, alpha_w: float | None = None
    ) -> FloatArray:
        """Input ``u = alpha_z beta_z r + f`` of Eqs. 1–2, shape (n_steps, n_dims).

        On a long sorted grid, :class:`~dmpjoin.blocks.Blocks` gives it block by block.
        """
        times = np.asarray(t, dtype=float).reshape(-1)
        return self._input(times, self._tau(tau), alpha_w)

    def _tau(self, tau: float | None) -> float:
        return self.config.tau if tau is None else tau

    def _input(self, times: FloatArray, tau: float, alpha_w: float | None) -> FloatArray:
        """:meth:`system_input` on the array ``times``, every segment and kernel searched."""
        cfg, signals = self.config, self.config.signals
        r = signals.goal(self, times, tau, None)
        f = signals.forcing(self, times, tau, self.base_duration, alpha_w)
        return dynamics.system_input(r, f, cfg.alpha_z, cfg.effective_beta_z)

    # ------------------------------------------------------------------ generalisation
    def moved(self, start: ArrayLike | None = None, goal: ArrayLike | None = None) -> Primitive:
        """The primitive with a new start and/or goal; the weights are unchanged.

        The goal function gains a ramp, linear in time, from ``start - s`` at 0 to
        ``goal - g`` at T' (so translating both translates the movement exactly, and a
        single segment ramps from the new start to the new goal, Eq. 7). With
        ``alpha_w = 1`` this stretches or squeezes the shape (Section II-A).
        """
        if start is None and goal is None:
            return self
        new_start = self.start if start is None else as_vector(start, self.n_dims, "start")
        new_goal = self.goal if goal is None else as_vector(goal, self.n_dims, "goal")
        if self.n_segments == 1:  # Eq. 7: the ramp runs from the new start to the new goal
            return derived_from(
                self, segment_starts=new_start[None, :], segment_goals=new_goal[None, :]
            )
        shift_start = new_start - self.start
        ramp = new_goal - self.goal - shift_start
        ends = np.cumsum(self.segment_durations) / self.base_duration
        begins = ends - self.segment_durations / self.base_duration
        starts = self.segment_starts + shift_start + begins[:, None] * ramp
        goals = self.segment_goals + shift_start + ends[:, None] * ramp
        return derived_from(self, segment_starts=starts, segment_goals=goals)

    # ------------------------------------------------------------------ rollout
    def resolve_tau(self, duration: float | None, tau: float | None) -> float:
        """The tau of a rollout given an optional movement ``duration`` or ``tau``."""
        if duration is not None and tau is not None:
            raise InvalidParameterError("give duration or tau, not both")
        if duration is not None:
            return positive_float(duration, "duration") / self.base_duration
        return self.config.tau if tau is None else positive_float(tau, "tau")

    def initial_velocity(self, start_velocity: ArrayLike | None, tau: float) -> FloatArray:
        """Scaled initial velocity ``z0 = tau ydot(0)``, shape (n_dims,).

        Default: the demonstration's (at ``config.tau``), which scales with the change of
        tau; else ``tau * start_velocity``.
        """
        if start_velocity is None:
            return np.asarray(self.config.tau * self.start_velocity)
        return tau * as_vector(start_velocity, self.n_dims, "start_velocity")

    def rollout(
        self,
        dt: float | None = None,
        start: ArrayLike | None = None,
        goal: ArrayLike | None = None,
        duration: float | None = None,
        tau: float | None = None,
        start_velocity: ArrayLike | None = None,
        extra_time: float = 0.0,
        *,
        integrator: str | None = None,
        alpha_w: float | None = None,
        engine: str | None = None,
    ) -> Trajectory:
        """Integrate the primitive open loop, vectorised (no Python loop over steps).

        Parameters
        ----------
        dt : float, optional
            Step in seconds; default the demonstration's sample interval. The grid is
            ``linspace(0, tau T + extra_time, n)`` with ``n`` the nearest whole number of
            steps, so the last sample is exactly at the end.
        start, goal : array of shape (n_dims,), optional
            New start and goal (see :meth:`moved`).
        duration : float, optional
            Movement time in seconds (sets ``tau = duration / T``).
        tau : float, optional
            Temporal scaling; default ``config.tau``. Not together with ``duration``.
        start_velocity : array of shape (n_dims,), optional
            Initial velocity (units/s). Default: the demonstration's, scaled by the
            change of tau. Pass 0 to start at rest.
        extra_time : float, default=0.0
            Seconds past the end, to show convergence to the goal.
        integrator : {"exact", "euler"}, optional
            Default ``config.integrator``.
        alpha_w : float, optional
            Forcing scale (modified DMP), default ``config.alpha_w``.
        engine : {"compiled", "numpy"}, optional
            The recurrence and kernel engine of this call; default the one in force
            (:func:`dmpjoin.engine.use`, else ``DMPJOIN_ENGINE``).

        Returns
        -------
        Trajectory
            ``t`` (n,), ``y``, ``yd``, ``ydd`` (n, n_dims).

        Raises
        ------
        UnstableStepError
            Euler with a step that is too large; the message gives the safe bound.
        ResourceLimitError
            More samples than ``limits.max_samples`` (:func:`dmpjoin.limits.check_rollout`).
        InvalidParameterError, ShapeMismatchError
            Invalid arguments.
        MissingDependencyError
            ``engine="compiled"`` when it is not built.
        """
        tau_run, t = self.rollout_grid(dt, duration, tau, extra_time, alpha_w)
        z0 = self.initial_velocity(start_velocity, tau_run)
        moved = self.moved(start, goal)
        return moved.simulate(t, tau_run, z0, integrator, alpha_w, engine=engine)

    def rollout_grid(
        self, dt: float | None = None, duration: float | None = None, tau: float | None = None,
        extra_time: float = 0.0, alpha_w: float | None = None,
    ) -> tuple[float, FloatArray]:  # fmt: skip
        """:meth:`rollout`'s tau and grid ``linspace(0, tau T + extra_time, n)``, bit for bit,
        ``n`` the whole number of steps that keeps every step <= ``dt`` (limits checked)."""
        tau_run = self.resolve_tau(duration, tau)
        step = self.dt if dt is None else positive_float(dt, "dt")
        span = tau_run * self.base_duration
        total = span + positive_float(extra_time, "extra_time", allow_zero=True)
        limits.check_rollout(total, step, span, alpha_w=alpha_w)
        n_steps = max(2, math.ceil(total / step - 1e-9) + 1)  # 1e-9: rounding slack
        t = np.arange(n_steps, dtype=np.float64)
        t *= total / (n_steps - 1)
        t[-1] = total
        return tau_run, t

    def simulate(
        self,
        t: FloatArray,
        tau: float,
        z0: FloatArray,
        integrator: str | None = None,
        alpha_w: float | None = None,
        *,
        block: int = ROLLOUT_BLOCK,
        engine: str | None = None,
    ) -> Trajectory:
        """Eqs. 1–2 from ``(start, z0)`` on the evenly spaced grid ``t`` (from 0), open loop.

        Parameters
        ----------
        t : array of shape (n_steps,), n_steps >= 2
        tau : float
        z0 : array of shape (n_dims,)
            Scaled initial velocity ``tau * ydot(0)``.
        integrator : {"exact", "euler"}, optional
        alpha_w : float, optional
        block : int, default=ROLLOUT_BLOCK
            Steps per block. A longer grid is run block by block: goal, gate, forcing,
            input and recurrence of one block (``block + 1`` samples, sharing its end
            sample with the next), the state carried over. Every temporary then stays
            the size of a block (it stays in cache), and each block searches only the
            goal segments and kernels it reaches, so the cost is linear in the number
            of samples. The result equals one block's to rounding (~1e-15 relative);
            a grid of at most ``block + 1`` samples is one call of each function
            (:class:`~dmpjoin.blocks.Blocks` evaluates the blocks).
        engine : {"compiled", "numpy"}, optional
            As for :meth:`rollout`.

        Raises
        ------
        InvalidParameterError
            ``block`` not a positive integer.
        """
        if isinstance(block, bool) or not isinstance(block, int | np.integer) or block < 1:
            raise InvalidParameterError(f"block must be a positive integer, got {block!r}")
        if engine is not None:
            with _native.scoped(engine):
                return self.simulate(t, tau, z0, integrator, alpha_w, block=block)
        cfg = self.config
        beta_z = cfg.effective_beta_z
        disc = dynamics.discretise(
            cfg.alpha_z, beta_z, tau, float(t[1] - t[0]), integrator or cfg.integrator
        )
        n_steps = t.shape[0]
        if n_steps <= block + 1:  # one block: the engine's rows, transposed
            u_rows = np.ascontiguousarray(self._input(t, tau, alpha_w).T)
            y_rows, z_rows = run_recurrence(disc, self.start, z0, u_rows)
            assert z_rows is not None
            ydd_rows = dynamics.acceleration(u_rows, y_rows, z_rows, cfg.alpha_z, beta_z, tau)
            z_rows *= 1.0 / tau
            return trusted_trajectory(t, y_rows.T, z_rows.T, ydd_rows.T, self._junction_times(tau))
        blocks = Blocks(self, tau, grid=t)
        y, yd, ydd = (np.empty((self.n_dims, n_steps)) for _ in range(3))  # a row per dim
        state = (self.start, z0)
        a = 0
        while True:
            b = min(n_steps, a + block + 1)
            u_rows = np.ascontiguousarray(blocks.system_input(t[a:b], alpha_w).T)
            y_rows, z_rows = run_recurrence(disc, state[0], state[1], u_rows)
            assert z_rows is not None
            ydd[:, a:b] = dynamics.acceleration(u_rows, y_rows, z_rows, cfg.alpha_z, beta_z, tau)
            y[:, a:b] = y_rows
            np.multiply(z_rows, 1.0 / tau, out=yd[:, a:b])
            if b == n_steps:
                break
            state, a = (y_rows[:, -1], z_rows[:, -1]), b - 1
        return trusted_trajectory(t, y.T, yd.T, ydd.T, self._junction_times(tau))

    def _junction_times(self, tau: float) -> FloatArray:
        if self.segment_durations.shape[0] == 1:
            return np.empty(0)
        return np.asarray(tau * np.cumsum(self.segment_durations)[:-1])

    def __repr__(self) -> str:
        """Kind, shape, duration and segments; not the arrays."""
        return (
            f"Primitive(kind={self.kind!r}, n_dims={self.n_dims}, n_kernels={self.n_kernels}, "
            f"n_segments={self.n_segments}, duration={self.duration:.6g} s, dt={self.dt:.6g} s, "
            f"names={self.names!r})"
        )


def derived(**values: Any) -> Primitive:
    """A primitive from values this package derived from validated inputs (no checks).

    Missing optional fields take their defaults; arrays are frozen, not copied (they
    are this package's own); ``info`` is copied. Users go through the validating
    constructor :class:`Primitive`.
    """
    new = object.__new__(Primitive)
    for item in dataclasses.fields(Primitive):
        if item.name in values:
            value = values[item.name]
        elif item.default_factory is not dataclasses.MISSING:
            value = item.default_factory()
        else:
            value = item.default
        if isinstance(value, np.ndarray):
            value = frozen(np.asarray(value, dtype=np.float64))
        new.__dict__[item.name] = value
    new.__dict__["info"] = copied(new.info)
    return new


def derived_from(primitive: Primitive, **changes: Any) -> Primitive:
    """:func:`dataclasses.replace` without re-validation, for values derived here.

    Only for changes this package computes from already valid fields (same shapes,
    finite values); arrays are frozen (the frozen arrays of ``primitive`` are shared, as
    read-only values may be), ``info`` is copied: the new primitive's own. Users go
    through the validating constructor.
    """
    new = object.__new__(Primitive)
    new.__dict__.update(primitive.__dict__)
    for name, value in changes.items():
        if isinstance(value, np.ndarray):
            value = frozen(np.asarray(value, dtype=np.float64))
        new.__dict__[name] = value
    new.__dict__["info"] = copied(new.info)
    return new
