"""The transformation system (Eqs. 1–2): discretisations and the vectorised linear rollout.

With state ``x = (y, z)`` per dimension and input ``u(t) = alpha_z beta_z r(t) + f(t)``,
Eqs. 1–2 read ``tau xdot = A x + B u`` with ``A = [[0, 1], [-alpha_z beta_z, -alpha_z]]``
and ``B = [0, 1]``. Because ``r`` and ``f`` depend on time only, a rollout is a linear
recurrence ``x[k+1] = Phi x[k] + G0 u[k] + G1 u[k+1]``, evaluated here as a
second-order IIR filter in compiled code (scipy's ``lfilter`` routine) for a few rows,
or as blocked matrix products for many rows (learning's kernel responses): no Python
loop over steps, dimensions or kernels.

Integrators
-----------
``"exact"`` (default)
    Exact discretisation of the linear system with the input linear between samples
    (first-order hold): stable for every step size, exact for piecewise-linear input.
``"euler"``
    The paper's semi-implicit Euler: ``z += dt/tau * (alpha_z (beta_z (r - y) - z) + f)``,
    then ``y += dt/tau * z``. First order; unstable above a step size it reports.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np
from scipy import linalg, signal

from ._validation import FloatArray, frozen
from ._workspace import scratch
from .errors import InvalidParameterError, UnstableStepError

__all__ = [
    "INTEGRATORS",
    "Discretisation",
    "FilterStream",
    "discretise",
    "euler_max_step",
    "response_peak_time",
    "simulate",
    "simulate_rows",
]

INTEGRATORS = ("exact", "euler")


@dataclass(frozen=True, eq=False)
class Discretisation:
    """One step of the transformation system: ``x' = Phi x + G0 u + G1 u_next``.

    Attributes
    ----------
    phi : array of shape (2, 2)
    g0, g1 : array of shape (2,)
    dt : float
        Step in seconds.
    integrator : str
    """

    phi: FloatArray
    g0: FloatArray
    g1: FloatArray
    dt: float
    integrator: str

    @functools.cached_property
    def filter_coefficients(self) -> tuple[FloatArray, FloatArray, float, float]:
        """``(numerators (3, 2), denominator (3,), trace, determinant)`` of the recurrence."""
        tr = float(np.trace(self.phi))
        det = float(np.linalg.det(self.phi))
        shifted = self.phi - tr * np.eye(2)
        numerators = np.stack([self.g1, self.g0 + shifted @ self.g1, shifted @ self.g0])
        return numerators, np.array([1.0, -tr, det]), tr, det

    @functools.cached_property
    def first_step(self) -> FloatArray:
        """``[Phi | G0 | G1]``, shape (2, 4): ``x[1]`` from ``s = (y0, z0, u[0], u[1])``."""
        return np.column_stack([self.phi, self.g0, self.g1])

    @functools.cached_property
    def filter_states(self) -> FloatArray:
        """Maps from ``s = (y0, z0, u[0], u[1])`` to each state component's filter state.

        Shape (2, 2, 4): ``[component] @ s`` starts the filter of ``y`` (0) or ``z`` (1).
        It runs from k = 0 with zero inputs before it; its state is that of the outputs
        ``x[-1]``, ``x[-2]`` for which the recurrence gives ``x[0]`` and ``x[1]``
        (transposed direct form II). Every term is linear in ``s``. Needs a non-singular
        ``Phi`` (``det != 0``).
        """
        numerators, a, tr, det = self.filter_coefficients
        e_u0, e_u1 = np.eye(4)[2], np.eye(4)[3]
        states = np.empty((2, 2, 4))
        for component in (0, 1):
            b = numerators[:, component]
            e_x0 = np.eye(4)[component]
            x_m1 = (tr * e_x0 + b[0] * e_u1 + b[1] * e_u0 - self.first_step[component]) / det
            x_m2 = (tr * x_m1 + b[0] * e_u0 - e_x0) / det
            states[component] = np.stack([-a[1] * x_m1 - a[2] * x_m2, -a[2] * x_m1])
        return states


def euler_max_step(alpha_z: float, beta_z: float, tau: float = 1.0) -> float:
    """Largest step (s) at which the semi-implicit Euler step is stable.

    Notes
    -----
    With ``h = dt / tau`` the step matrix has trace ``2 - h alpha_z - h^2 alpha_z beta_z``
    and determinant ``1 - h alpha_z``; Jury's conditions give ``h alpha_z < 2`` and
    ``alpha_z beta_z h^2 + 2 alpha_z h - 4 < 0``.
    """
    k = alpha_z * beta_z
    root = (-alpha_z + np.sqrt(alpha_z**2 + 4.0 * k)) / k if k > 0 else np.inf
    return float(tau * min(2.0 / alpha_z, root))


@functools.lru_cache(maxsize=64)
def response_peak_time(alpha_z: float, beta_z: float, tau: float = 1.0) -> float:
    """Time (s) at which the position response to a short push of the forcing term peaks.

    The impulse response of Eqs. 1–2 from f to y; for the critically damped default it is
    ``tau / omega`` with ``omega = alpha_z / 2`` (0.08 s for alpha_z = 25).
    """
    roots = np.roots([tau**2, alpha_z * tau, alpha_z * beta_z])
    p1, p2 = roots[0], roots[1]
    if abs(p1.imag) > 1e-12:
        sigma, omega_d = -p1.real, abs(p1.imag)
        return float(np.arctan2(omega_d, sigma) / omega_d)
    a, b = sorted((float(p1.real), float(p2.real)))
    if np.isclose(a, b, rtol=1e-9):
        return float(-1.0 / a)
    return float(np.log(b / a) / (a - b))


@functools.lru_cache(maxsize=256)
def discretise(
    alpha_z: float, beta_z: float, tau: float, dt: float, integrator: str = "exact"
) -> Discretisation:
    """Discretise Eqs. 1–2 for step ``dt`` (seconds).

    Parameters
    ----------
    alpha_z, beta_z : float
        Gains (per second).
    tau : float
        Temporal scaling.
    dt : float
        Step size in seconds.
    integrator : {"exact", "euler"}, default="exact"

    Raises
    ------
    UnstableStepError
        ``integrator="euler"`` with a step at or above :func:`euler_max_step`.
    InvalidParameterError
        Unknown integrator.

    Notes
    -----
    Results are cached (the arguments are plain floats), so repeated rollouts with the
    same step do not recompute the matrix exponential.
    """
    a = np.array([[0.0, 1.0], [-alpha_z * beta_z, -alpha_z]]) / tau
    b = np.array([0.0, 1.0]) / tau
    if integrator == "exact":
        m = np.zeros((4, 4))
        m[:2, :2] = a
        m[:2, 2] = b
        m[2, 3] = 1.0 / dt
        e = linalg.expm(m * dt)
        phi, gamma_a, gamma_b = e[:2, :2], e[:2, 2], e[:2, 3]
        return Discretisation(
            frozen(phi), frozen(gamma_a - gamma_b), frozen(gamma_b), dt, integrator
        )
    if integrator == "euler":
        limit = euler_max_step(alpha_z, beta_z, tau)
        if dt >= limit:
            raise UnstableStepError(
                f"semi-implicit Euler is unstable at dt = {dt:.6g} s for alpha_z = {alpha_z:g}, "
                f"beta_z = {beta_z:g}, tau = {tau:g}: use dt < {limit:.6g} s "
                f"or integrator='exact' (stable at any step)"
            )
        h = dt / tau
        step_z = np.array([[1.0, 0.0], [-h * alpha_z * beta_z, 1.0 - h * alpha_z]])
        step_y = np.array([[1.0, h], [0.0, 1.0]])
        phi = step_y @ step_z
        g0 = step_y @ np.array([0.0, h])
        return Discretisation(frozen(phi), frozen(g0), frozen(np.zeros(2)), dt, integrator)
    raise InvalidParameterError(f"unknown integrator {integrator!r}; use one of {INTEGRATORS}")


def simulate(
    disc: Discretisation,
    y0: FloatArray,
    z0: FloatArray,
    u: FloatArray,
    *,
    velocity: bool = True,
) -> tuple[FloatArray, FloatArray | None]:
    """Run the linear recurrence for every dimension (and every column) at once.

    Time-first wrapper of :func:`simulate_rows`: ``u`` of shape (n_steps, n_cols); ``y``
    and ``z`` come back with that shape (transposed views of the rows).

    Parameters
    ----------
    disc : Discretisation
    y0, z0 : array of shape (n_cols,)
        Initial position and scaled velocity ``z = tau * ydot``.
    u : array of shape (n_steps, n_cols)
        Input ``alpha_z beta_z r + f`` on the grid.
    velocity : bool, default=True
        False skips ``z`` (learning needs positions only) and returns ``None`` for it.

    Returns
    -------
    y, z : arrays of shape (n_steps, n_cols)
    """
    y, z = simulate_rows(disc, y0, z0, np.ascontiguousarray(u.T), velocity=velocity)
    return y.T, (None if z is None else z.T)


def simulate_rows(
    disc: Discretisation,
    y0: FloatArray,
    z0: FloatArray,
    u: FloatArray,
    *,
    velocity: bool = True,
    out: tuple[FloatArray, FloatArray | None] | None = None,
) -> tuple[FloatArray, FloatArray | None]:
    """The linear recurrence on rows: one time series per row, every row at once.

    Parameters
    ----------
    disc : Discretisation
    y0, z0 : array of shape (n_cols,)
        Initial position and scaled velocity ``z = tau * ydot``.
    u : array of shape (n_cols, n_steps), C-contiguous
        Input ``alpha_z beta_z r + f`` on the grid, a row per dimension or column.
    velocity : bool, default=True
        False skips ``z`` and returns ``None`` for it.
    out : tuple of arrays of shape (n_cols, n_steps), optional
        Where to write ``y`` and ``z`` (``z``'s may be None without ``velocity``); they
        are then what is returned.

    Returns
    -------
    y, z : arrays of shape (n_cols, n_steps)

    Notes
    -----
    Many rows (learning: one per kernel) go by :func:`_blocked`, a few matrix products;
    a few rows (a rollout) by the compiled filter below.

    Notes
    -----
    By Cayley–Hamilton, for k >= 2 each state component obeys
    ``x[k] = tr x[k-1] - det x[k-2] + N2 u[k] + N1 u[k-1] + N0 u[k-2]`` with
    ``N2 = G1``, ``N1 = G0 + (Phi - tr I) G1`` and ``N0 = (Phi - tr I) G0``: a
    second-order IIR filter (compiled, along each row) whose state is set from ``x[0]``
    and ``x[1]``; one pass for ``y``, one for ``z``.
    """
    n_cols, n_steps = u.shape
    if out is not None and n_cols >= BLOCKED_MIN_ROWS and 2 <= n_steps <= BLOCKED_MAX_STEPS:
        x0 = np.empty((n_cols, 2))
        x0[:, 0], x0[:, 1] = y0, z0
        targets = (out[0], out[1] if velocity else None)
        _blocked(disc, x0, u, targets)
        return targets
    y, z = _simulate_rows(disc, y0, z0, u, velocity)
    if out is None:
        return y, z
    out[0][...] = y
    if z is not None and out[1] is not None:
        out[1][...] = z
        return out[0], out[1]
    return out[0], None


def _simulate_rows(
    disc: Discretisation, y0: FloatArray, z0: FloatArray, u: FloatArray, velocity: bool
) -> tuple[FloatArray, FloatArray | None]:
    """:func:`simulate_rows` by the compiled filter."""
    n_cols, n_steps = u.shape
    if n_steps == 1:
        y1 = np.asarray(y0, dtype=float).reshape(n_cols, 1)
        return y1.copy(), (
            np.asarray(z0, dtype=float).reshape(n_cols, 1).copy() if velocity else None
        )
    stream = FilterStream.create(disc, y0, z0, u)
    if stream is not None:
        return stream.run(u, velocity)
    # a singular step matrix (Euler at h alpha_z = 1): each filter starts at k = 2
    s = _first_inputs(y0, z0, u)
    x1 = disc.first_step @ s
    numerators, a, _, _ = disc.filter_coefficients
    outputs: list[FloatArray] = []
    for component in (0, 1) if velocity else (0,):
        out = _filter_from_two(numerators[:, component], a, u, s[component], x1[component])
        out[:, 0], out[:, 1] = s[component], x1[component]
        outputs.append(out)
    return outputs[0], (outputs[1] if velocity else None)


def _first_inputs(y0: FloatArray, z0: FloatArray, u: FloatArray) -> FloatArray:
    """``s = (y0, z0, u[0], u[1])``, shape (4, n_cols): the first step is linear in it."""
    s = np.empty((4, u.shape[0]))
    s[0], s[1] = y0, z0
    s[2], s[3] = u[:, 0], u[:, 1]
    return s


class FilterStream:
    """The recurrence over consecutive blocks of input, its filter state carried along.

    One block holding the whole input is :func:`simulate_rows`' filter path; long rollouts
    filter each block while it is in cache, and nothing as long as the whole sequence is
    needed but the outputs. The first block must hold at least two samples. Needs a
    non-singular ``Phi`` (see :meth:`create`).
    """

    def __init__(
        self, disc: Discretisation, y0: FloatArray, z0: FloatArray, first: FloatArray
    ) -> None:
        s = _first_inputs(y0, z0, first)
        self._head = (s, disc.first_step @ s)  # x[0] (as s[:2]) and x[1]
        numerators, self._a, _, _ = disc.filter_coefficients
        self._b = (numerators[:, 0], numerators[:, 1])
        self._state = [s.T @ disc.filter_states[c].T for c in (0, 1)]
        self._started = False

    @classmethod
    def create(
        cls, disc: Discretisation, y0: FloatArray, z0: FloatArray, first: FloatArray
    ) -> FilterStream | None:
        """A stream, or None when the step matrix is singular (no such filter state)."""
        if abs(disc.filter_coefficients[3]) <= 1e-12:
            return None
        return cls(disc, y0, z0, first)

    def run(self, u: FloatArray, velocity: bool = True) -> tuple[FloatArray, FloatArray | None]:
        """Positions and scaled velocities (None without ``velocity``) for the next block."""
        outputs = []
        for component in (0, 1) if velocity else (0,):
            out, self._state[component] = _filter(
                self._b[component], self._a, u, self._state[component]
            )
            if not self._started:
                out[:, 0], out[:, 1] = self._head[0][component], self._head[1][component]
            outputs.append(out)
        self._started = True
        return outputs[0], (outputs[1] if velocity else None)


#: The blocked recurrence (:func:`_blocked`) is used for at least this many rows ...
BLOCKED_MIN_ROWS = 16
#: ... and at most this many samples (beyond, the filter is as fast and needs no set-up).
BLOCKED_MAX_STEPS = 5000


@dataclass(frozen=True, eq=False)
class _BlockOperators:
    """Matrices that run the recurrence ``length`` samples at a time (:func:`_blocked`).

    Within a block starting at state ``s``, position and velocity are
    ``P s + T u_block`` (``P`` rows of ``Phi^j``, ``T`` lower triangular: the response to
    the block's inputs); the next block starts at ``A s + E u_block + G1 u_next`` with
    ``A = Phi^length``; all block starts follow at once from ``s_0`` and the ``e`` terms
    through ``carry_start`` and ``carry``.
    """

    length: int
    n_blocks: int
    response: FloatArray  # (2, length, length): T for y and z
    free: FloatArray  # (2, length, 2): P for y and z
    to_end: FloatArray  # (2, length): E
    carry_start: FloatArray  # (2 n_blocks, 2): A^b
    carry: FloatArray  # (2 n_blocks, 2 n_blocks): A^(b - 1 - b') below the block diagonal


@functools.lru_cache(maxsize=64)
def _block_operators(disc: Discretisation, length: int, n_blocks: int) -> _BlockOperators:
    """The matrices of :class:`_BlockOperators` for ``disc`` (cached per step and size)."""
    powers = np.empty((length + 1, 2, 2))
    powers[0] = np.eye(2)
    for j in range(1, length + 1):
        powers[j] = disc.phi @ powers[j - 1]
    through_g0 = powers @ disc.g0  # Phi^d G0, (length + 1, 2)
    through_g1 = powers @ disc.g1
    # x[j] = Phi^j s + sum_{m=0}^{j} (Phi^(j-1-m) G0 [m < j] + Phi^(j-m) G1 [m > 0]) u[m]
    row, m = np.meshgrid(np.arange(length), np.arange(length), indexing="ij")
    lag = row - m
    response = np.where((lag >= 1)[..., None], through_g0[np.maximum(lag - 1, 0)], 0.0)
    response += np.where(((m >= 1) & (lag >= 0))[..., None], through_g1[np.maximum(lag, 0)], 0.0)
    to_end = through_g0[length - 1 - np.arange(length)].T.copy()
    to_end[:, 1:] += through_g1[length - np.arange(1, length)].T
    step = powers[length]
    carry_powers = np.empty((n_blocks, 2, 2))
    carry_powers[0] = np.eye(2)
    for b in range(1, n_blocks):
        carry_powers[b] = step @ carry_powers[b - 1]
    carry = np.zeros((n_blocks, 2, n_blocks, 2))
    for b in range(1, n_blocks):
        carry[b, :, :b, :] = carry_powers[b - 1 :: -1][:b].transpose(1, 0, 2)
    return _BlockOperators(
        length,
        n_blocks,
        np.ascontiguousarray(response.transpose(2, 0, 1)),
        np.ascontiguousarray(powers[:length].transpose(1, 0, 2)),
        to_end,
        carry_powers.reshape(2 * n_blocks, 2),
        carry.reshape(2 * n_blocks, 2 * n_blocks),
    )


def _blocked(
    disc: Discretisation,
    x0: FloatArray,
    u: FloatArray,
    out: tuple[FloatArray, FloatArray | None],
) -> None:
    """The recurrence for many rows as a few matrix products, ``length`` samples per block.

    ``x0`` of shape (n_rows, 2) holds each row's ``(y0, z0)``; ``u`` (n_rows, n_steps);
    positions (and velocities, when ``out[1]`` is given) are written into ``out``. About
    ``2 n_steps^(1/3)`` samples per block balances the block products against the carry
    between blocks. Exact to rounding (the same linear map as the filter).
    """
    n_rows, n_steps = u.shape
    length = max(4, round(2.0 * n_steps ** (1.0 / 3.0)))
    n_blocks = -(-n_steps // length)
    ops = _block_operators(disc, length, n_blocks)
    n_padded = length * n_blocks
    if n_padded == n_steps:
        padded = u
    else:  # later samples never reach earlier outputs: zeros are harmless
        padded = scratch("blocked_input", (n_rows, n_padded))
        padded[:, :n_steps] = u
        padded[:, n_steps:] = 0.0
    blocks = padded.reshape(n_rows * n_blocks, length)
    ends = (blocks @ ops.to_end.T).reshape(n_rows, n_blocks, 2)
    ends[:, :-1, :] += padded[:, length::length, None] * disc.g1
    starts = x0 @ ops.carry_start.T
    starts += ends.reshape(n_rows, 2 * n_blocks) @ ops.carry.T
    starts = starts.reshape(n_rows * n_blocks, 2)
    from_starts = scratch("blocked_free", (n_rows * n_blocks, length))
    for component, target in enumerate(out):
        if target is None:
            continue
        whole = target if n_padded == n_steps else scratch("blocked_output", (n_rows, n_padded))
        result = whole.reshape(n_rows * n_blocks, length)
        np.matmul(blocks, ops.response[component].T, out=result)
        np.matmul(starts, ops.free[component].T, out=from_starts)
        result += from_starts
        if whole is not target:
            target[...] = whole[:, :n_steps]


def _filter_from_two(
    b: FloatArray, a: FloatArray, u: FloatArray, x0: FloatArray, x1: FloatArray
) -> FloatArray:
    """The filter along rows started at k = 2 from the known outputs ``x[0]``, ``x[1]``."""
    out = np.empty(u.shape)
    if u.shape[1] > 2:
        zi = np.empty((u.shape[0], 2))
        zi[:, 0] = b[1] * u[:, 1] + b[2] * u[:, 0] - a[1] * x1 - a[2] * x0
        zi[:, 1] = b[2] * u[:, 1] - a[2] * x1
        out[:, 2:] = _filter(b, a, np.ascontiguousarray(u[:, 2:]), zi)[0]
    return out


def _filter(
    b: FloatArray, a: FloatArray, u: FloatArray, zi: FloatArray
) -> tuple[FloatArray, FloatArray]:
    """``scipy.signal.lfilter`` along the last axis from state ``zi``: outputs, final state."""
    if _LINEAR_FILTER is not None:  # the compiled routine itself: lfilter's checks cost more
        out, final = _LINEAR_FILTER(b, a, u, -1, zi)
    else:  # pragma: no cover - a scipy without it
        out, final = signal.lfilter(b, a, u, axis=-1, zi=zi)
    return np.asarray(out), np.asarray(final)


try:  # scipy's own compiled filter, which lfilter calls after checking its arguments
    from scipy.signal._sigtools import _linear_filter as _LINEAR_FILTER
except ImportError:  # pragma: no cover - a scipy without it: the public function
    _LINEAR_FILTER = None
