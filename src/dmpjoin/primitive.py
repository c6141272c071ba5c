"""Hyper-parameters (ModifiedDMP, OriginalDMP) and the learned, frozen Primitive."""

from __future__ import annotations

import dataclasses
import functools
import math
from collections.abc import Iterator
from dataclasses import dataclass, field
from typing import Any, ClassVar, Literal, TypeVar

import numpy as np
from numpy.typing import ArrayLike

from . import kernels, limits, systems
from ._validation import FloatArray, as_float_array, as_vector, fields_equal, frozen, positive_float
from ._workspace import output_array, scratch
from .dynamics import INTEGRATORS, Discretisation, FilterStream, discretise, simulate_rows
from .errors import InvalidParameterError, ShapeMismatchError
from .trajectory import Trajectory

__all__ = ["Config", "ModifiedDMP", "OriginalDMP", "Primitive"]

RateUnit = Literal["second", "sample", "duration"]

#: Default sigmoid steepness alpha_v^s, per second. The gate falls from 0.99 to 0.01
#: within 92 ms around T and is below 5e-5 at T + 0.1 s, so the end point is reached
#: (|g - y| small) a few tenths of a second after T, set by alpha_z (see README).
DEFAULT_GATE_STEEPNESS = 100.0
#: Forcing terms of up to this many samples are cached per rollout grid (a few per
#: primitive), so repeated rollouts with new start, goal or start velocity reuse them.
FORCING_CACHE_STEPS = 200_000
#: Samples per block of the element-wise work in a rollout and of the kernel evaluation
#: (keeps temporaries small and in cache however long the sequence).
ROW_BLOCK = 1 << 15
FORCING_CACHE_SIZE = 4
#: Values a primitive derives from its fields on first use (dropped by ``_replace_trusted``).
DERIVED = ("_weights_and_ones", "_kernel_layout", "base_duration")
NO_JUNCTIONS = frozen(np.zeros(0))


def _even_grid(n_steps: int, total: float) -> FloatArray:
    """``linspace(0, total, n_steps)`` as ``arange * step``, the last sample exactly ``total``."""
    spacing = total / (n_steps - 1)
    if n_steps <= ROW_BLOCK:
        t = np.arange(n_steps, dtype=np.float64)
        t *= spacing
    else:  # a long grid goes into its output array block by block
        t = output_array((n_steps,))
        for a in range(0, n_steps, ROW_BLOCK):
            b = min(n_steps, a + ROW_BLOCK)
            np.multiply(np.arange(a, b, dtype=np.float64), spacing, out=t[a:b])
    t[-1] = total
    return t


def _even_step(t: FloatArray) -> float | None:
    """The step of an evenly spaced grid (to 1e-9 of a step), else None."""
    if t.shape[0] < 2:
        return None
    step = float(t[-1] - t[0]) / (t.shape[0] - 1)
    if step <= 0 or float(np.abs(np.diff(t) - step).max()) > 1e-9 * step:
        return None
    return step


def _check_gains(alpha_z: float, beta_z: float | None, tau: float, integrator: str) -> float:
    positive_float(alpha_z, "alpha_z")
    positive_float(tau, "tau")
    if integrator not in INTEGRATORS:
        raise InvalidParameterError(f"unknown integrator {integrator!r}; use one of {INTEGRATORS}")
    return alpha_z / 4.0 if beta_z is None else positive_float(beta_z, "beta_z")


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
        Kernel width in normalised time. Default 0.05 for n = 15 and ``0.7 / (n - 1)``
        otherwise, so neighbouring kernels overlap as in the paper.
    alpha_z : float, default=25.0
        Per second.
    beta_z : float, optional
        Default ``alpha_z / 4`` (critically damped).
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
        object.__setattr__(
            self, "beta_z", _check_gains(self.alpha_z, self.beta_z, self.tau, self.integrator)
        )
        if self.sigma is None:
            object.__setattr__(self, "sigma", kernels.default_sigma(self.n_kernels))
        positive_float(self.sigma, "sigma")
        positive_float(self.gate_steepness, "gate_steepness")
        _check_unit(self.rate_unit)
        if not np.isfinite(self.alpha_w):
            raise InvalidParameterError(f"alpha_w must be finite, got {self.alpha_w!r}")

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
        Default ``alpha_z / 4``.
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
        object.__setattr__(
            self, "beta_z", _check_gains(self.alpha_z, self.beta_z, self.tau, self.integrator)
        )
        if self.h is not None:
            positive_float(self.h, "h")
        positive_float(self.alpha_v, "alpha_v")
        positive_float(self.alpha_g, "alpha_g")
        _check_unit(self.rate_unit)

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
        object.__setattr__(self, "_forcing_cache", {})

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
        new.__dict__["_forcing_cache"] = {}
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
        new.__dict__["_forcing_cache"] = {}
        for name in DERIVED:  # computed from the old fields
            new.__dict__.pop(name, None)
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

    @functools.cached_property
    def base_duration(self) -> float:
        """T' (sum of the segment durations) in seconds at tau = 1."""
        return float(self.segment_durations.sum())

    @property
    def duration(self) -> float:
        """Movement time ``tau T`` in seconds at the configured tau."""
        return self.config.tau * self.base_duration

    @property
    def junction_times(self) -> FloatArray:
        """Times of the junctions between joined segments (s, at the configured tau)."""
        return np.asarray(self.config.tau * np.cumsum(self.segment_durations)[:-1])

    # ------------------------------------------------------------------ signals
    def goal_function(self, t: FloatArray, tau: float | None = None) -> FloatArray:
        """Goal function r(t), shape (n_steps, n_dims) (Eqs. 3, 7, 20)."""
        tau = self.config.tau if tau is None else tau
        if isinstance(self.config, OriginalDMP):
            return systems.delayed_goal(t, self.start, self.goal, self.config.alpha_g, tau)
        return systems.piecewise_linear_goal(
            t, self.segment_durations, self.segment_starts, self.segment_goals, tau
        )

    def gate(self, t: FloatArray, tau: float | None = None) -> FloatArray:
        """Gate v(t): sigmoid (Eq. 8) or exponential phase (Eq. 4), shape (n_steps,)."""
        tau = self.config.tau if tau is None else tau
        if isinstance(self.config, OriginalDMP):
            return systems.exponential_decay(t, self.config.alpha_v, tau)
        return systems.sigmoid_gate(t, self.base_duration, self.config.gate_steepness, tau)

    def _sorted_gate(self, t: FloatArray, tau: float) -> FloatArray:
        """Modified DMP only: :meth:`gate` on non-decreasing ``t`` (evaluated where below 1)."""
        assert isinstance(self.config, ModifiedDMP)
        steepness = self.config.gate_steepness
        return systems.sigmoid_gate(t, self.base_duration, steepness, tau, sorted_times=True)

    def _unsorted(self, t: FloatArray) -> np.ndarray | None:
        """The sorting permutation of ``t`` when it is not non-decreasing, else None."""
        times = np.asarray(t, dtype=float).reshape(-1)
        if times.size > 1 and np.any(np.diff(times) < 0):
            return np.argsort(times, kind="stable")
        return None

    def kernel_matrix(self, t: FloatArray, tau: float | None = None) -> Any:
        """Normalised kernels on ``t``: sparse (modified, banded) or dense (original).

        Shape (n_steps, n_kernels). The modified DMP's normalised time is held at 1 after
        the end (kernels keep their values at T; the gate then removes the forcing).
        """
        tau = self.config.tau if tau is None else tau
        order = self._unsorted(t)
        if order is not None:  # banded evaluation walks time forwards: sort, then restore
            return self.kernel_matrix(np.asarray(t)[order], tau)[np.argsort(order)]
        if isinstance(self.config, OriginalDMP):
            return kernels.phase_kernels(self.gate(t, tau), self.centres, self.widths)
        x = np.minimum(t / (tau * self.base_duration), 1.0)
        return kernels.normalised_time_kernels(x, self.centres, self.widths)

    def basis(self, t: FloatArray, tau: float | None = None) -> FloatArray:
        """Dense ``v(t) psi_i(t) / sum_j psi_j(t)``, shape (n_steps, n_kernels).

        The forcing term is ``alpha_w * basis @ weights`` (Eqs. 5, 9).
        """
        times = np.asarray(t, dtype=float)
        order = self._unsorted(times)
        if order is not None:
            return self.basis(times[order], tau)[np.argsort(order)]
        rows = np.empty((self.n_kernels, times.shape[0]))
        self._basis_rows(times, self.config.tau if tau is None else tau, rows)
        return rows.T

    def _basis_rows(self, t: FloatArray, tau: float, out: FloatArray) -> None:
        """:meth:`basis` on non-decreasing ``t``, transposed: ``out`` (n_kernels, n_steps)."""
        if isinstance(self.config, OriginalDMP):
            gate = self.gate(t, tau)
            out[...] = (kernels.phase_kernels(gate, self.centres, self.widths) * gate[:, None]).T
            return
        gate = self._sorted_gate(t, tau)
        batches = list(self._kernel_batches(t, tau, _even_step(t)))
        if len(batches) > 1 or not isinstance(batches[0], kernels.UniformTiles):
            out.fill(0.0)  # the general tiles write their own entries only
        for batch in batches:
            rows = slice(batch.r0, batch.r0 + batch.n_rows)
            batch.scatter_rows(out[:, rows], gate[rows] / batch.row_sums())

    def time_kernels(self, t: FloatArray, tau: float | None = None) -> tuple[Any, FloatArray]:
        """Modified DMP only: banded kernels and row sums (:func:`kernels.time_kernels`)."""
        tau = self.config.tau if tau is None else tau
        x = np.minimum(t / (tau * self.base_duration), 1.0)
        return kernels.time_kernels(x, self.centres, self.widths)

    def forcing(
        self, t: FloatArray, tau: float | None = None, alpha_w: float | None = None
    ) -> FloatArray:
        """Forcing term f(t), shape (n_steps, n_dims) (Eq. 5 or Eq. 9)."""
        tau = self.config.tau if tau is None else tau
        order = self._unsorted(t)
        if order is not None:
            return self.forcing(np.asarray(t)[order], tau, alpha_w)[np.argsort(order)]
        times = np.asarray(t, dtype=float)
        return self._forcing_rows(times, tau, alpha_w, _even_step(times)).T

    def _forcing_rows(
        self,
        t: FloatArray,
        tau: float,
        alpha_w: float | None,
        step: float | None = None,
        out: FloatArray | None = None,
    ) -> FloatArray:
        """:meth:`forcing` on non-decreasing times, a row per dimension: (n_dims, n_steps).

        ``step``: the times are evenly spaced by it (the fast kernel evaluation); ``out``:
        where to write it.
        """
        if isinstance(self.config, OriginalDMP):
            gate = self.gate(t, tau)
            psi = kernels.phase_kernels(gate, self.centres, self.widths)
            values = (gate[:, None] * (psi @ self.weights)).T
            if out is None:
                return np.ascontiguousarray(values)
            out[...] = values
            return out
        scale = self.config.alpha_w if alpha_w is None else alpha_w
        n_dims = self.n_dims
        f = np.empty((n_dims, t.shape[0])) if out is None else out
        for batch in self._kernel_batches(t, tau, step):
            sums = batch.weighted_sums(self._weights_and_ones).T
            rows = slice(batch.r0, batch.r0 + batch.n_rows)
            gate = self._sorted_gate(t[rows], tau)
            gate *= scale
            gate /= sums[n_dims]
            np.multiply(sums[:n_dims], gate, out=f[:, rows])
        return f

    def kernel_tiles(
        self, t: FloatArray, tau: float | None = None
    ) -> Iterator[kernels.KernelTiles]:
        """Modified DMP only: the kernels on non-decreasing ``t`` tile by tile.

        :meth:`kernels.KernelLayout.tiles` on normalised time (held at 1 after the end), in
        chunks of ``ROW_BLOCK`` samples so that no temporary is as long as a long sequence;
        each batch's ``r0`` counts from the start of ``t``.
        """
        tau = self.config.tau if tau is None else tau
        scale = 1.0 / (tau * self.base_duration)
        for c0 in range(0, t.shape[0], ROW_BLOCK):
            x = t[c0 : c0 + ROW_BLOCK] * scale
            np.minimum(x, 1.0, out=x)
            for batch in self._kernel_layout.tiles(x):
                yield batch._replace(r0=batch.r0 + c0)

    @functools.cached_property
    def _kernel_layout(self) -> kernels.KernelLayout:
        """The modified DMP's kernels with their evaluation set-up (derived, see DERIVED)."""
        return kernels.KernelLayout(self.centres, self.widths)

    @functools.cached_property
    def _weights_and_ones(self) -> FloatArray:
        """The weights with a column of ones: one product gives sum psi w and sum psi."""
        return np.concatenate([self.weights, np.ones((self.n_kernels, 1))], axis=1)

    def _kernel_batches(
        self, t: FloatArray, tau: float, step: float | None
    ) -> Iterator[kernels.KernelTiles | kernels.UniformTiles]:
        """Kernels on non-decreasing ``t`` in batches with grid rows ``r0 .. r0 + n_rows``.

        On an evenly spaced grid (``step``) the part up to ``tau T`` goes the fast way
        (:meth:`kernels.KernelLayout.uniform_tiles`); the rest, where normalised time is
        held at 1, and any other grid go by :meth:`kernel_tiles`.
        """
        end = tau * self.base_duration
        inside = 0
        if step is not None and t.shape[0] > 1:
            inside = t.shape[0] if t[-1] <= end else int(np.searchsorted(t, end, side="right"))
            fast = self._kernel_layout.uniform_tiles(float(t[0]) / end, step / end, inside)
            if fast is None:
                inside = 0
            else:
                yield fast
        if inside < t.shape[0]:
            for batch in self.kernel_tiles(t[inside:], tau):
                yield batch._replace(r0=batch.r0 + inside)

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
        shift_start = new_start - self.start
        ramp = new_goal - self.goal - shift_start
        if self.n_segments == 1:  # Eq. 7: the ramp runs from the new start to the new goal
            starts = (self.segment_starts + shift_start)[None, 0]
            goals = (self.segment_goals + shift_start + ramp)[None, 0]
        else:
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
        t = _even_grid(n_steps, total)
        # long grids are not cached: their forcing is computed into the integration's input
        forcing = (
            self._grid_forcing(t, tau_run, alpha_w) if n_steps <= FORCING_CACHE_STEPS else None
        )
        moved = self.moved(start, goal)
        if start_velocity is None:
            z0 = self.config.tau * self.start_velocity
        else:
            z0 = tau_run * as_vector(start_velocity, self.n_dims, "start_velocity")
        return moved._integrate(t, tau_run, z0, integrator, forcing, alpha_w)

    def _grid_forcing(self, t: FloatArray, tau: float, alpha_w: float | None) -> FloatArray:
        """The forcing term on a rollout grid, (n_dims, n_steps), cached per grid.

        f depends on time only, not on start, goal or initial state, so rollouts that
        change only those (the usual case) reuse it. The cache holds a few read-only
        arrays of at most ``FORCING_CACHE_STEPS`` samples.
        """
        key = (t.shape[0], float(t[-1]), float(tau), alpha_w)
        cache: dict[tuple[Any, ...], FloatArray] = self._forcing_cache  # type: ignore[attr-defined]
        if key in cache:
            return cache[key]
        step = float(t[1] - t[0]) if t.shape[0] > 1 else None  # rollout grids are even
        forcing = frozen(self._forcing_rows(t, tau, alpha_w, step))
        if t.shape[0] <= FORCING_CACHE_STEPS:
            if len(cache) >= FORCING_CACHE_SIZE:
                cache.pop(next(iter(cache)))
            cache[key] = forcing
        return forcing

    def _integrate(
        self,
        t: FloatArray,
        tau: float,
        z0: FloatArray,
        integrator: str | None,
        f: FloatArray | None,
        alpha_w: float | None = None,
    ) -> Trajectory:
        """Integrate on the even grid ``t``; ``f`` the forcing rows, or None (long grid)."""
        cfg = self.config
        assert cfg.beta_z is not None
        disc = discretise(
            cfg.alpha_z, cfg.beta_z, tau, float(t[1] - t[0]), integrator or cfg.integrator
        )
        gain = cfg.alpha_z * cfg.beta_z
        n_steps = t.shape[0]
        if f is None:  # a long grid, not cached: block by block where the step allows it
            streamed = self._integrate_in_blocks(t, tau, z0, disc, alpha_w)
            if streamed is not None:
                return streamed
            f = self._forcing_rows(t, tau, alpha_w, float(t[1] - t[0]))
        # a row per dimension: the element-wise work runs along time
        u = np.empty((self.n_dims, n_steps))
        if self.n_segments == 1 and isinstance(cfg, ModifiedDMP):
            # Eq. 7: r = s + x (g - s), x = min(t / (tau T), 1); u = alpha_z beta_z r + f
            x = t * (1.0 / (tau * self.base_duration))
            np.minimum(x, 1.0, out=x)
            np.multiply.outer(gain * (self.goal - self.start), x, out=u)
            u += (gain * self.start)[:, None]
            u += f
        else:  # in blocks of samples, so long sequences stay in cache
            for a in range(0, n_steps, ROW_BLOCK):
                b = min(n_steps, a + ROW_BLOCK)
                block = self.goal_function(t[a:b], tau).T
                block *= gain
                block += f[:, a:b]
                u[:, a:b] = block
        y, z = simulate_rows(disc, self.start, z0, u)
        assert z is not None
        # Eq. 1 solved for the acceleration: (u - alpha_z beta_z y - alpha_z z) / tau^2
        ydd = u  # reuse the buffer
        for a in range(0, n_steps, ROW_BLOCK):
            b = min(n_steps, a + ROW_BLOCK)
            block = ydd[:, a:b]
            block -= gain * y[:, a:b]
            block -= cfg.alpha_z * z[:, a:b]
        ydd *= 1.0 / tau**2
        z *= 1.0 / tau
        # made here and handed over read-only: time-first views of the rows, no copies
        return Trajectory._trusted(t, y.T, z.T, ydd.T, self._junction_times(tau))

    def _junction_times(self, tau: float) -> FloatArray:
        if self.n_segments == 1:
            return NO_JUNCTIONS
        return np.asarray(tau * np.cumsum(self.segment_durations)[:-1])

    def _integrate_in_blocks(
        self,
        t: FloatArray,
        tau: float,
        z0: FloatArray,
        disc: Discretisation,
        alpha_w: float | None,
    ) -> Trajectory | None:
        """:meth:`_integrate` for a long grid, ``ROW_BLOCK`` samples at a time.

        Forcing, input, filter and acceleration of each block are computed while it is in
        cache (the filter's state carried from block to block), so only the outputs are as
        long as the sequence. None when the step matrix is singular.
        """
        cfg = self.config
        assert cfg.beta_z is not None
        gain = cfg.alpha_z * cfg.beta_z
        n_steps, n_dims = t.shape[0], self.n_dims
        step = float(t[1] - t[0])
        y, z, ydd = (output_array((n_dims, n_steps)) for _ in range(3))
        u = scratch("rollout_input", (n_dims, ROW_BLOCK))
        stream: FilterStream | None = None
        for a in range(0, n_steps, ROW_BLOCK):
            b = min(n_steps, a + ROW_BLOCK)
            block = u[:, : b - a]
            self._forcing_rows(t[a:b], tau, alpha_w, step, out=block)
            block += gain * self.goal_function(t[a:b], tau).T
            if stream is None:
                stream = FilterStream.create(disc, self.start, z0, block[:, :2])
                if stream is None:
                    return None
            y_block, z_block = stream.run(block)
            assert z_block is not None
            y[:, a:b], z[:, a:b] = y_block, z_block
            # Eq. 1 solved for the acceleration: (u - alpha_z beta_z y - alpha_z z) / tau^2
            block -= gain * y_block
            block -= cfg.alpha_z * z_block
            np.multiply(block, 1.0 / tau**2, out=ydd[:, a:b])
        z *= 1.0 / tau
        return Trajectory._trusted(t, y.T, z.T, ydd.T, self._junction_times(tau))
