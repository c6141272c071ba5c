"""Hyper-parameters (ModifiedDMP, OriginalDMP) and the learned Primitive (plain data).

A :class:`Primitive` holds values only: weights, centres, widths, goal segments and
boundary velocities. Its methods are thin: each signal comes from the module that
writes its equation (:mod:`~dmpjoin.systems` for the goal and gate, :mod:`~dmpjoin.kernels`
for the basis, :mod:`~dmpjoin.dynamics` for Eqs. 1–2, :mod:`~dmpjoin.engine` for the
recurrence).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Any, ClassVar, Literal, TypeVar

import numpy as np
from numpy.typing import ArrayLike

from . import dynamics, engine, kernels, limits, systems
from ._validation import FloatArray, as_float_array, as_vector, fields_equal, frozen, positive_float
from .dynamics import INTEGRATORS
from .errors import InvalidParameterError, ShapeMismatchError
from .trajectory import Trajectory

__all__ = ["Config", "ModifiedDMP", "OriginalDMP", "Primitive"]

RateUnit = Literal["second", "sample", "duration"]

#: Default sigmoid steepness alpha_v^s, per second. The gate falls from 0.99 to 0.01
#: within 92 ms around T and is below 5e-5 at T + 0.1 s, so the end point is reached
#: (|g - y| small) a few tenths of a second after T, set by alpha_z (see README).
DEFAULT_GATE_STEEPNESS = 100.0
#: Default steps per block of :meth:`Primitive.simulate` (its ``block`` argument): 2^15
#: samples make each temporary 256 kB, cache-sized (docs/concepts.md has the timings).
ROLLOUT_BLOCK = 1 << 15


def _check_gains(alpha_z: float, beta_z: float | None, tau: float, integrator: str) -> None:
    positive_float(alpha_z, "alpha_z")
    positive_float(tau, "tau")
    if integrator not in INTEGRATORS:
        raise InvalidParameterError(f"unknown integrator {integrator!r}; use one of {INTEGRATORS}")
    if beta_z is not None:
        positive_float(beta_z, "beta_z")


def _effective_beta_z(alpha_z: float, beta_z: float | None) -> float:
    return alpha_z / 4.0 if beta_z is None else float(beta_z)


def _check_n_kernels(n_kernels: Any) -> None:
    if isinstance(n_kernels, bool) or not isinstance(n_kernels, int | np.integer):
        raise TypeError(f"n_kernels must be an integer, got {n_kernels!r}")
    if n_kernels < 1:
        raise InvalidParameterError(f"n_kernels must be >= 1, got {n_kernels}")


RATE_UNITS = ("second", "sample", "duration")


def _check_unit(rate_unit: str) -> None:
    if rate_unit not in RATE_UNITS:
        raise InvalidParameterError(f"rate_unit must be one of {RATE_UNITS}, got {rate_unit!r}")


_ConfigT = TypeVar("_ConfigT", "ModifiedDMP", "OriginalDMP")


def _rates_per_second(
    config: _ConfigT, fields: tuple[str, ...], dt: float, duration: float | None
) -> _ConfigT:
    """``config`` with its rate ``fields`` converted from ``config.rate_unit`` to per second.

    Parameters
    ----------
    config : ModifiedDMP or OriginalDMP
    fields : tuple of str
        Names of the rates (1/s, 1/sample or 1/movement).
    dt : float
        Sample interval of the demonstration (s), for ``"sample"``.
    duration : float, optional
        Its duration T (s), for ``"duration"``.
    """
    if config.rate_unit == "second":
        return config
    if config.rate_unit == "sample":
        scale = 1.0 / dt
    elif duration is None:
        raise InvalidParameterError("rates per duration need the movement's duration")
    else:
        scale = 1.0 / duration
    rates = {name: getattr(config, name) * scale for name in fields}
    return dataclasses.replace(config, rate_unit="second", **rates)


@dataclass(frozen=True)
class ModifiedDMP:
    """Hyper-parameters of the modified DMP (Eqs. 1, 2, 7–10).

    Parameters
    ----------
    n_kernels : int, default=15
        n, Gaussian kernels evenly spaced in normalised time.
    sigma : float, optional
        Kernel width in normalised time. None (kept as given) means 0.05 for n = 15 and
        ``0.7 / (n - 1)`` otherwise, so neighbouring kernels overlap as in the paper;
        :attr:`effective_sigma` is the value used.
    alpha_z : float, default=25.0
        Per second.
    beta_z : float, optional
        None (kept as given) means ``alpha_z / 4`` of the current ``alpha_z`` (critically
        damped); :attr:`effective_beta_z` is the value used.
    tau : float, default=1.0
        Temporal scaling: a rollout lasts ``tau * T``.
    alpha_w : float, default=1.0
        Scale of the forcing term (Eq. 9): 1 stretches or squeezes the shape when start
        or goal change; other values scale it.
    gate_steepness : float, default=100.0
        ``alpha_v^s`` of the sigmoid gate (Eq. 8), in ``rate_unit``.
    rate_unit : {"second", "sample", "duration"}, default="second"
        Unit of ``gate_steepness``. ``"sample"`` takes the paper's per-sample values
        and converts them with the demonstration's sample interval when fitting;
        ``"duration"`` is per movement (the rate divided by the demonstration's T).
    integrator : {"exact", "euler"}, default="exact"
    """

    n_kernels: int = 15
    sigma: float | None = None
    alpha_z: float = 25.0
    beta_z: float | None = None
    tau: float = 1.0
    alpha_w: float = 1.0
    gate_steepness: float = DEFAULT_GATE_STEEPNESS
    rate_unit: RateUnit = "second"
    integrator: str = "exact"

    kind: ClassVar[str] = "modified"

    def __post_init__(self) -> None:
        _check_n_kernels(self.n_kernels)
        _check_gains(self.alpha_z, self.beta_z, self.tau, self.integrator)
        if self.sigma is not None:
            positive_float(self.sigma, "sigma")
        positive_float(self.gate_steepness, "gate_steepness")
        _check_unit(self.rate_unit)
        if not np.isfinite(self.alpha_w):
            raise InvalidParameterError(f"alpha_w must be finite, got {self.alpha_w!r}")

    @property
    def effective_sigma(self) -> float:
        """The kernel width used: ``sigma``, or the default for ``n_kernels`` when None."""
        return kernels.default_sigma(self.n_kernels) if self.sigma is None else self.sigma

    @property
    def effective_beta_z(self) -> float:
        """The ``beta_z`` used: as given, or ``alpha_z / 4`` (critically damped) when None."""
        return _effective_beta_z(self.alpha_z, self.beta_z)

    def per_second(self, dt: float, duration: float | None = None) -> ModifiedDMP:
        """The same configuration with rates per second (see :func:`_rates_per_second`)."""
        return _rates_per_second(self, ("gate_steepness",), dt, duration)


@dataclass(frozen=True)
class OriginalDMP:
    """Hyper-parameters of the original DMP (Eqs. 1–6): delayed goal, exponential phase.

    Parameters
    ----------
    n_kernels : int, default=15
        n, Gaussian kernels in phase, centred at the phase of evenly spaced times.
    h : float or None, default=150.0
        Kernel width in phase (Eq. 6), the paper's value. None sets each kernel's width
        from the distance to its neighbour in phase, ``h_i = 1 / (2 (0.7 dc_i)^2)``, so
        neighbours overlap as the modified DMP's do (kernels at evenly spaced times crowd
        together in phase, where one fixed h leaves the early ones apart).
    alpha_z : float, default=25.0
        Per second.
    beta_z : float, optional
        None means ``alpha_z / 4`` (:attr:`effective_beta_z`).
    tau : float, default=1.0
    alpha_v : float, default=0.1
        ``alpha_v^e`` of the exponential decay (Eq. 4), in ``rate_unit``. The paper uses
        0.1 (steep) and 0.02 (shallow) per sample at 200 Hz.
    alpha_g : float, default=0.1
        Rate of the delayed goal (Eq. 3), in ``rate_unit`` (Fig. 1: 0.1 per sample).
    rate_unit : {"second", "sample", "duration"}, default="sample"
        ``"duration"``: per movement, e.g. ``alpha_v=4.6`` makes the phase 0.01 at T (the
        classic choice, whatever the movement's length).
    integrator : {"exact", "euler"}, default="exact"
    """

    n_kernels: int = 15
    h: float | None = 150.0
    alpha_z: float = 25.0
    beta_z: float | None = None
    tau: float = 1.0
    alpha_v: float = 0.1
    alpha_g: float = 0.1
    rate_unit: RateUnit = "sample"
    integrator: str = "exact"

    kind: ClassVar[str] = "original"

    def __post_init__(self) -> None:
        _check_n_kernels(self.n_kernels)
        _check_gains(self.alpha_z, self.beta_z, self.tau, self.integrator)
        if self.h is not None:
            positive_float(self.h, "h")
        positive_float(self.alpha_v, "alpha_v")
        positive_float(self.alpha_g, "alpha_g")
        _check_unit(self.rate_unit)

    @property
    def effective_beta_z(self) -> float:
        """The ``beta_z`` used: as given, or ``alpha_z / 4`` (critically damped) when None."""
        return _effective_beta_z(self.alpha_z, self.beta_z)

    def per_second(self, dt: float, duration: float | None = None) -> OriginalDMP:
        """The same configuration with rates per second (see :func:`_rates_per_second`)."""
        return _rates_per_second(self, ("alpha_v", "alpha_g"), dt, duration)

    @classmethod
    def classic(cls, n_kernels: int = 15, **kwargs: Any) -> OriginalDMP:
        """The usual textbook setting: phase 0.01 at T, goal as fast, widths from spacing.

        ``alpha_v = alpha_g = -ln(0.01)`` per movement duration and ``h=None``; other
        keywords as for the constructor.
        """
        rate = float(-np.log(0.01))
        settings: dict[str, Any] = {"alpha_v": rate, "alpha_g": rate, "rate_unit": "duration"}
        settings.update(h=None, **kwargs)
        return cls(n_kernels=n_kernels, **settings)


Config = ModifiedDMP | OriginalDMP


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
        In normalised time (modified) or in phase (original).
    widths : array of shape (n_kernels,)
        ``sigma_i`` in normalised time (modified) or ``h_i`` (original).
    segment_durations : array of shape (m,)
        ``T_j`` in seconds at ``tau = 1``.
    segment_starts, segment_goals : array of shape (m, n_dims)
        ``s_j``, ``g_j`` of the goal function.
    start_velocity, end_velocity : array of shape (n_dims,)
        Velocities of the demonstration at its ends (units per second at ``config.tau``).
    dt : float
        Sample interval of the demonstration, the default rollout step.
    names : tuple of str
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
        if not isinstance(self.config, ModifiedDMP | OriginalDMP):
            raise TypeError(f"config must be ModifiedDMP or OriginalDMP, got {self.config!r}")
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
        if isinstance(self.config, OriginalDMP) and m != 1:
            raise InvalidParameterError("an original DMP has exactly one goal segment")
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
        if np.any(np.diff(self.centres) < 0) and isinstance(self.config, ModifiedDMP):
            raise InvalidParameterError("kernel centres must be non-decreasing in time")
        object.__setattr__(self, "weights", frozen(weights))
        object.__setattr__(self, "segment_durations", frozen(durations))
        object.__setattr__(self, "dt", positive_float(self.dt, "dt"))
        names = tuple(self.names) or tuple(f"x{i}" for i in range(n_dims))
        if len(names) != n_dims:
            raise ShapeMismatchError(f"{len(names)} names for {n_dims} dimension(s)")
        object.__setattr__(self, "names", names)

    @classmethod
    def _trusted(cls, **values: Any) -> Primitive:
        """A primitive from values this package derived from validated inputs (no checks).

        Missing optional fields take their defaults; arrays are frozen, not copied.
        """
        new = object.__new__(cls)
        for item in dataclasses.fields(cls):
            if item.name in values:
                value = values[item.name]
            elif item.default_factory is not dataclasses.MISSING:
                value = item.default_factory()
            else:
                value = item.default
            if isinstance(value, np.ndarray):
                value = frozen(np.asarray(value, dtype=np.float64))
            new.__dict__[item.name] = value
        return new

    def _replace_trusted(self, **changes: Any) -> Primitive:
        """:func:`dataclasses.replace` without re-validation, for values derived here.

        Only for changes this module computes from already valid fields (same shapes,
        finite values); arrays are frozen. Users go through the validating constructor.
        """
        new = object.__new__(Primitive)
        new.__dict__.update(self.__dict__)
        for name, value in changes.items():
            if isinstance(value, np.ndarray):
                value = frozen(np.asarray(value, dtype=np.float64))
            new.__dict__[name] = value
        return new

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
        return self._goal(np.asarray(t, dtype=float), self.config.tau if tau is None else tau)

    def _goal(self, times: FloatArray, tau: float, ends: FloatArray | None = None) -> FloatArray:
        """:meth:`goal_function` on ``times``; with ``ends``, a sorted block of them.

        ``ends`` (the cumulative segment durations) makes the block search only the
        segments it reaches (:func:`~dmpjoin.systems.reached_segments`).
        """
        if isinstance(self.config, OriginalDMP):
            return systems.delayed_goal(times, self.start, self.goal, self.config.alpha_g, tau)
        durations, starts, goals = self.segment_durations, self.segment_starts, self.segment_goals
        if ends is None:
            return systems.piecewise_linear_goal(times, durations, starts, goals, tau)
        near = systems.reached_segments(ends, times[0] / tau, times[-1] / tau)
        return systems.piecewise_linear_goal(
            times, durations[near], starts[near], goals[near], tau, segment_ends=ends[near]
        )

    def gate(self, t: ArrayLike, tau: float | None = None) -> FloatArray:
        """Gate v(t): sigmoid (Eq. 8) or exponential phase (Eq. 4), shape (n_steps,)."""
        tau = self.config.tau if tau is None else tau
        return self._gate(np.asarray(t, dtype=float), tau, self.base_duration)

    def _gate(self, times: FloatArray, tau: float, base: float) -> FloatArray:
        """:meth:`gate` on ``times``; ``base`` is :attr:`base_duration` (:meth:`_forcing`)."""
        if isinstance(self.config, OriginalDMP):
            return systems.exponential_decay(times, self.config.alpha_v, tau)
        return systems.sigmoid_gate(times, base, self.config.gate_steepness, tau)

    def _kernel_x(self, t: FloatArray, tau: float, base: float) -> FloatArray:
        """Where the kernels are evaluated (a new array); ``base`` is :attr:`base_duration`.

        Modified DMP: normalised time ``t / (tau T)``, held at 1 after the end (Eq. 10).
        Original DMP: the phase (Eq. 4).
        """
        if isinstance(self.config, OriginalDMP):
            return self._gate(t, tau, base)
        x = t * (1.0 / (tau * base))
        return np.minimum(x, 1.0, out=x)

    def _kernel_layout(self) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Centres, widths ``sigma_i`` and weights along :meth:`_kernel_x`, centres increasing.

        The original DMP's in reverse order, with ``sigma_i = 1 / sqrt(2 h_i)`` (Eq. 6).
        """
        if isinstance(self.config, OriginalDMP):
            return self.centres[::-1], np.sqrt(0.5 / self.widths[::-1]), self.weights[::-1]
        return self.centres, self.widths, self.weights

    def kernel_matrix(self, t: ArrayLike, tau: float | None = None) -> FloatArray:
        """Normalised kernels ``psi_i / sum_j psi_j`` on ``t``, shape (n_steps, n_kernels)."""
        times = np.asarray(t, dtype=float).reshape(-1)
        x = self._kernel_x(times, self.config.tau if tau is None else tau, self.base_duration)
        centres, sigmas, _ = self._kernel_layout()
        matrix = kernels.kernel_matrix(x, centres, sigmas)
        return matrix[:, ::-1] if isinstance(self.config, OriginalDMP) else matrix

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
        tau = self.config.tau if tau is None else tau
        base = self.base_duration
        x = self._kernel_x(times, tau, base)
        centres, sigmas, _ = self._kernel_layout()
        reverse = isinstance(self.config, OriginalDMP)  # centres in increasing phase
        into = None if out is None else (out[::-1] if reverse else out)
        rows = kernels.kernel_rows(x, centres, sigmas, into, scale=self._gate(times, tau, base))
        return rows[::-1] if reverse else rows

    def forcing(
        self, t: ArrayLike, tau: float | None = None, alpha_w: float | None = None
    ) -> FloatArray:
        """Forcing term f(t), shape (n_steps, n_dims) (Eq. 5 or Eq. 9)."""
        times = np.asarray(t, dtype=float).reshape(-1)
        tau = self.config.tau if tau is None else tau
        return self._forcing(times, tau, alpha_w, self.base_duration)

    def _forcing(
        self,
        times: FloatArray,
        tau: float,
        alpha_w: float | None,
        base: float,
        bands: kernels.Bands | None = None,
    ) -> FloatArray:
        """:meth:`forcing` on ``times``; with ``bands``, a sorted block of them.

        ``base`` is :attr:`base_duration`, summed once by the caller (a long rollout's
        blocks and a :class:`~dmpjoin.Stepper`'s chunks share it). ``bands`` (of
        :meth:`_kernel_layout`'s kernels) makes the block evaluate only the kernels it
        reaches (:meth:`~dmpjoin.kernels.Bands.near`).
        """
        x = self._kernel_x(times, tau, base)
        centres, sigmas, weights = self._kernel_layout()
        if isinstance(self.config, ModifiedDMP):
            scale = self._gate(times, tau, base)
            factor = self.config.alpha_w if alpha_w is None else alpha_w
            if factor != 1.0:
                scale *= factor
        else:  # the phase is both the kernels' axis and the gate (Eq. 5)
            scale = x
        if bands is not None:
            low, high = (x[0], x[-1]) if x[0] <= x[-1] else (x[-1], x[0])
            near, _ = bands.near(float(low), float(high))
            centres, sigmas, weights = centres[near], sigmas[near], weights[near]
        return kernels.kernel_sums(x, centres, sigmas, weights, scale=scale)

    def system_input(
        self, t: ArrayLike, tau: float | None = None, alpha_w: float | None = None
    ) -> FloatArray:
        """Input ``u = alpha_z beta_z r + f`` of Eqs. 1–2, shape (n_steps, n_dims)."""
        times = np.asarray(t, dtype=float).reshape(-1)
        tau = self.config.tau if tau is None else tau
        return self._input(times, tau, alpha_w, self.base_duration)

    def _input(
        self,
        times: FloatArray,
        tau: float,
        alpha_w: float | None,
        base: float,
        ends: FloatArray | None = None,
        bands: kernels.Bands | None = None,
    ) -> FloatArray:
        """:meth:`system_input` on ``times`` (a sorted block of them with ``ends``, ``bands``).

        ``base`` is :attr:`base_duration` (:meth:`_forcing`).
        """
        cfg = self.config
        r = self._goal(times, tau, ends)
        f = self._forcing(times, tau, alpha_w, base, bands)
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
            return self._replace_trusted(
                segment_starts=new_start[None, :], segment_goals=new_goal[None, :]
            )
        shift_start = new_start - self.start
        ramp = new_goal - self.goal - shift_start
        ends = np.cumsum(self.segment_durations) / self.base_duration
        begins = ends - self.segment_durations / self.base_duration
        starts = self.segment_starts + shift_start + begins[:, None] * ramp
        goals = self.segment_goals + shift_start + ends[:, None] * ramp
        return self._replace_trusted(segment_starts=starts, segment_goals=goals)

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
        """
        tau_run = self.resolve_tau(duration, tau)
        step = self.dt if dt is None else positive_float(dt, "dt")
        extra = positive_float(extra_time, "extra_time", allow_zero=True)
        total = tau_run * self.base_duration + extra
        limits.check_rollout(total, step, tau_run * self.base_duration, alpha_w=alpha_w)
        # the whole number of steps that keeps every step <= dt (1e-9: rounding slack)
        n_steps = max(2, math.ceil(total / step - 1e-9) + 1)
        t = np.arange(n_steps, dtype=np.float64)  # linspace(0, total, n_steps), bit for bit
        t *= total / (n_steps - 1)
        t[-1] = total
        z0 = self.initial_velocity(start_velocity, tau_run)
        return self.moved(start, goal).simulate(t, tau_run, z0, integrator, alpha_w)

    def simulate(
        self,
        t: FloatArray,
        tau: float,
        z0: FloatArray,
        integrator: str | None = None,
        alpha_w: float | None = None,
        *,
        block: int = ROLLOUT_BLOCK,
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
            a grid of at most ``block + 1`` samples is one call of each function.

        Raises
        ------
        InvalidParameterError
            ``block`` not a positive integer.
        """
        if isinstance(block, bool) or not isinstance(block, int | np.integer) or block < 1:
            raise InvalidParameterError(f"block must be a positive integer, got {block!r}")
        cfg = self.config
        beta_z = cfg.effective_beta_z
        disc = dynamics.discretise(
            cfg.alpha_z, beta_z, tau, float(t[1] - t[0]), integrator or cfg.integrator
        )
        n_steps = t.shape[0]
        base = self.base_duration  # T', summed once for every block
        if n_steps <= block + 1:  # one block: the engine's rows, transposed
            u_rows = np.ascontiguousarray(self._input(t, tau, alpha_w, base).T)
            y_rows, z_rows = engine.run_recurrence(disc, self.start, z0, u_rows)
            assert z_rows is not None
            ydd_rows = dynamics.acceleration(u_rows, y_rows, z_rows, cfg.alpha_z, beta_z, tau)
            z_rows *= 1.0 / tau
            return Trajectory._trusted(t, y_rows.T, z_rows.T, ydd_rows.T, self._junction_times(tau))
        ends_x = self._kernel_x(t[[0, -1]], tau, base)
        ends, bands = self._block_search(float(ends_x.min()), float(ends_x.max()))
        y, yd, ydd = (np.empty((self.n_dims, n_steps)) for _ in range(3))  # a row per dim
        state = (self.start, z0)
        a = 0
        while True:
            b = min(n_steps, a + block + 1)
            u_rows = np.ascontiguousarray(self._input(t[a:b], tau, alpha_w, base, ends, bands).T)
            y_rows, z_rows = engine.run_recurrence(disc, state[0], state[1], u_rows)
            assert z_rows is not None
            ydd[:, a:b] = dynamics.acceleration(u_rows, y_rows, z_rows, cfg.alpha_z, beta_z, tau)
            y[:, a:b] = y_rows
            np.multiply(z_rows, 1.0 / tau, out=yd[:, a:b])
            if b == n_steps:
                break
            state, a = (y_rows[:, -1], z_rows[:, -1]), b - 1
        return Trajectory._trusted(t, y.T, yd.T, ydd.T, self._junction_times(tau))

    def _block_search(self, x_low: float, x_high: float) -> tuple[FloatArray | None, kernels.Bands]:
        """Set up once what each block of a long sorted grid searches (:meth:`_input`).

        Parameters
        ----------
        x_low, x_high : float
            The least and greatest :meth:`_kernel_x` of the whole grid.

        Returns
        -------
        ends : array of shape (m,) or None
            The segments' cumulative durations (None when the goal needs no search: one
            segment, or the original DMP's delayed goal).
        bands : kernels.Bands
            The bands of :meth:`_kernel_layout`'s kernels.
        """
        many = isinstance(self.config, ModifiedDMP) and self.n_segments > 1
        ends = np.cumsum(self.segment_durations) if many else None
        centres, sigmas, _ = self._kernel_layout()
        return ends, kernels.Bands(centres, sigmas, x_low, x_high)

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
