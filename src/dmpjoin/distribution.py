"""The distribution over primitives that several demonstrations span (ProMP-style).

Parameters of one movement instance, stacked into one vector (ProMPs' weight-space
Gaussian, with the DMP's own boundary values added)::

    theta = [W.ravel() (n_kernels * n_dims, kernel-major), start (n_dims), goal (n_dims),
             log duration (1)]

Each demonstration gives one theta, and the Gaussian ``N(mu, Sigma)`` over them is
estimated with shrinkage (:func:`~dmpjoin.learning_distribution.fit_distribution`).
Positions are affine in theta at a fixed duration, so conditioning (on a start, a goal,
positions at given times or a duration) is exact Gaussian conditioning, and the band is
computed in closed form. Reference: Paraschos et al., "Probabilistic movement
primitives" (NIPS 2013).
"""

from __future__ import annotations

import dataclasses
import functools
import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import ArrayLike

from ._strict import TIME_RANGE
from ._validation import (
    FloatArray,
    as_float_array,
    as_vector,
    frozen,
    positive_float,
    random_generator,
)
from .errors import InvalidParameterError, ShapeMismatchError
from .primitive import Primitive, derived_from
from .response import LinearResponse

#: Largest ``scale`` of :meth:`PrimitiveDistribution.sample`, in standard deviations:
#: beyond it a Gaussian fitted to a few demonstrations says nothing (and durations
#: ``exp(mu + scale * sigma z)`` vanish or overflow).
MAX_SAMPLE_SCALE = 10.0

__all__ = ["Band", "PrimitiveDistribution"]


class Band(NamedTuple):
    """A pointwise band of positions: ``t`` (n_steps,), ``mean``, ``lower``, ``upper``
    (n_steps, n_dims)."""

    t: FloatArray
    mean: FloatArray
    lower: FloatArray
    upper: FloatArray


def _check_level(level: Any) -> float:
    value = positive_float(level, "level")
    if not 0.0 < value < 1.0:
        raise InvalidParameterError(f"level must be strictly between 0 and 1, got {level!r}")
    return value


def _semi_definite(cov: FloatArray, tolerance: float) -> bool:
    """Whether the symmetric ``cov`` has no eigenvalue below ``-tolerance``.

    A Cholesky factorisation of ``cov + (tolerance / 2) I`` is the certificate: it
    succeeds only when the smallest eigenvalue is above ``-tolerance / 2`` up to rounding
    of order ``p u ||cov||`` (``u`` the unit roundoff), far inside the other half of the
    tolerance for ``tolerance = 1e-9 max|cov|`` and any p below 10^5, so a success means
    the eigenvalue test passes. It costs a third of the eigenvalues
    (``numpy.linalg.eigvalsh``), which decide when it fails.
    """
    shifted = cov.copy()
    shifted.flat[:: cov.shape[0] + 1] += 0.5 * tolerance
    try:
        np.linalg.cholesky(shifted)
        return True
    except np.linalg.LinAlgError:
        return float(np.linalg.eigvalsh(cov).min()) >= -tolerance


@dataclass(frozen=True, eq=False)
class PrimitiveDistribution:
    """A Gaussian over primitives: weights, start, goal and log duration (module docstring).

    Made by :func:`~dmpjoin.fit_distribution`; never changed in place. Every method that conditions
    returns a new distribution.

    Parameters
    ----------
    template : Primitive
        The shared model: kernels, configuration (``tau`` the configured one), duration
        ``T`` at ``config.tau`` (the geometric mean of the demonstrations'), mean boundary
        velocities. Its weights, start and goal are not used (the mean vector holds them).
    mean_vector : array of shape (p,)
        ``mu``, ``p = n_kernels * n_dims + 2 n_dims + 1``.
    covariance : array of shape (p, p)
        ``Sigma``, symmetric positive semi-definite.
    residual_variance : array of shape (n_dims,)
        Mean squared distance of the demonstrations from their own fits, per dimension:
        what no primitive of this model reproduces (added to the band and to the noise of
        a via point).
    n_demos : int
        Demonstrations it was estimated from (the band's predictive factor ``1 + 1/n``).
    shrinkage : float
        The ``lambda`` used.
    """

    template: Primitive
    mean_vector: FloatArray
    covariance: FloatArray
    residual_variance: FloatArray
    n_demos: int
    shrinkage: float = 0.0
    info: dict[str, Any] = field(default_factory=dict, compare=False)

    def __post_init__(self) -> None:
        if not isinstance(self.template, Primitive):
            raise TypeError(f"template must be a Primitive, got {type(self.template).__name__}")
        if self.template.n_segments != 1:
            raise InvalidParameterError("a distribution's template must have one segment")
        p = self.n_params
        mean = as_float_array(self.mean_vector, "mean_vector").reshape(-1)
        if mean.shape != (p,):
            raise ShapeMismatchError(f"mean_vector must have shape ({p},), got {mean.shape}")
        cov = as_float_array(self.covariance, "covariance")
        if cov.shape != (p, p):
            raise ShapeMismatchError(f"covariance must have shape ({p}, {p}), got {cov.shape}")
        scale = max(float(np.abs(cov).max()), np.finfo(float).tiny)
        if float(np.abs(cov - cov.T).max()) > 1e-9 * scale:
            raise InvalidParameterError("covariance must be symmetric")
        cov = 0.5 * (cov + cov.T)
        if not _semi_definite(cov, 1e-9 * scale):
            raise InvalidParameterError("covariance must be positive semi-definite")
        residual = as_vector(self.residual_variance, self.template.n_dims, "residual_variance")
        if np.any(residual < 0):
            raise InvalidParameterError("residual_variance must be >= 0")
        n = self.n_demos
        if isinstance(n, bool) or not isinstance(n, int | np.integer) or n < 1:
            raise InvalidParameterError(f"n_demos must be a positive integer, got {n!r}")
        shrink = float(self.shrinkage)
        if not 0.0 <= shrink <= 1.0:
            raise InvalidParameterError(f"shrinkage must be in [0, 1], got {self.shrinkage!r}")
        object.__setattr__(self, "mean_vector", frozen(mean))
        object.__setattr__(self, "covariance", frozen(cov))
        object.__setattr__(self, "residual_variance", frozen(residual))
        object.__setattr__(self, "n_demos", int(n))
        object.__setattr__(self, "shrinkage", shrink)

    # ------------------------------------------------------------------ layout
    @property
    def n_dims(self) -> int:
        """Number of dimensions."""
        return self.template.n_dims

    @property
    def n_kernels(self) -> int:
        """Number of kernels."""
        return self.template.n_kernels

    @property
    def n_params(self) -> int:
        """Length p of theta."""
        return self.n_kernels * self.n_dims + 2 * self.n_dims + 1

    def _start_index(self) -> slice:
        k = self.n_kernels * self.n_dims
        return slice(k, k + self.n_dims)

    def _goal_index(self) -> slice:
        k = self.n_kernels * self.n_dims + self.n_dims
        return slice(k, k + self.n_dims)

    @property
    def start(self) -> FloatArray:
        """Mean start, shape (n_dims,)."""
        return np.array(self.mean_vector[self._start_index()])

    @property
    def goal(self) -> FloatArray:
        """Mean goal, shape (n_dims,)."""
        return np.array(self.mean_vector[self._goal_index()])

    @property
    def duration(self) -> float:
        """Mean (geometric) duration in seconds."""
        return float(np.exp(self.mean_vector[-1]))

    @property
    def std(self) -> FloatArray:
        """Standard deviations of theta, shape (p,)."""
        return np.sqrt(np.diag(self.covariance))

    # ------------------------------------------------------------------ primitives
    def _primitive(self, theta: FloatArray) -> Primitive:
        """The primitive of one parameter vector (duration set through T, tau kept)."""
        t = self.template
        d, k = self.n_dims, self.n_kernels
        duration = float(np.exp(theta[-1]))
        base = duration / t.config.tau
        ratio = t.base_duration / base  # velocities of the same shape played in a new time
        return derived_from(
            t,
            weights=np.array(theta[: k * d].reshape(k, d)),
            segment_starts=np.array(theta[self._start_index()])[None],
            segment_goals=np.array(theta[self._goal_index()])[None],
            segment_durations=np.array([base]),
            start_velocity=t.start_velocity * ratio,
            end_velocity=t.end_velocity * ratio,
            info={"from": "distribution"},
        )

    def mean(self) -> Primitive:
        """The mean primitive (weights, start, goal and duration at ``mu``)."""
        return self._primitive(self.mean_vector)

    @functools.cached_property
    def _factor(self) -> FloatArray:
        """``L = D R^(1/2)`` with ``L L^T = Sigma``: a continuous function of ``Sigma``.

        ``D`` holds the standard deviations of the components that vary, ``R`` their
        correlations and ``R^(1/2)`` its symmetric square root (eigenvalues below 0, from
        rounding, count as 0); components without spread get zero rows. Unlike the
        eigenvectors themselves (arbitrary within a repeated eigenvalue), the symmetric
        root is unique, so a covariance that differs by rounding (a JSON round trip, a
        refit an ulp apart) draws the same samples to rounding; scaling by ``D`` first
        keeps weights (hundreds) and the log duration (hundredths) apart.
        """
        sd = np.sqrt(np.maximum(np.diag(self.covariance), 0.0))
        varying = sd > 0
        factor = np.zeros(self.covariance.shape)
        if not varying.any():
            return factor
        spread = sd[varying]
        corr = self.covariance[np.ix_(varying, varying)] / np.outer(spread, spread)
        values, vectors = np.linalg.eigh(corr)
        root = (vectors * np.sqrt(np.maximum(values, 0.0))) @ vectors.T
        factor[np.ix_(varying, varying)] = spread[:, None] * root
        return factor

    def sample(self, rng: np.random.Generator | int | None = None, scale: float = 1.0) -> Primitive:
        """Draw one primitive: ``theta = mu + scale * L z``, ``z`` standard normal.

        Parameters
        ----------
        rng : numpy Generator or int seed, optional
            A seed is a non-negative integer (:func:`numpy.random.default_rng`).
        scale : float, default=1.0
            Spread of the draw in standard deviations: 0 gives the mean, 1 a draw from
            the estimated distribution; at most ``MAX_SAMPLE_SCALE`` (10).

        Returns
        -------
        Primitive
            An ordinary primitive (roll out, join, save). Its duration is set through its
            T at the configured tau, so samples join with each other and with primitives
            of the same gains.

        Raises
        ------
        InvalidParameterError
            A negative or non-finite ``scale``, one above ``MAX_SAMPLE_SCALE``, a draw whose
            duration falls outside ``_strict.TIME_RANGE``, or a negative integer ``rng``
            seed.
        TypeError
            An ``rng`` that is not None, an integer or a numpy Generator.

        Notes
        -----
        ``L = D R^(1/2)``: ``D`` the standard deviations, ``R^(1/2)`` the symmetric square
        root of the correlations, a continuous function of ``Sigma`` (a covariance that
        differs by rounding draws the same samples to rounding).
        """
        spread = positive_float(scale, "scale", allow_zero=True)
        if spread > MAX_SAMPLE_SCALE:
            raise InvalidParameterError(
                f"scale must be at most MAX_SAMPLE_SCALE = {MAX_SAMPLE_SCALE:g} standard "
                f"deviations, got {scale!r}"
            )
        generator = random_generator(rng, "rng")
        z = generator.standard_normal(self.n_params)
        theta = self.mean_vector + spread * (self._factor @ z)
        low, high = TIME_RANGE
        if not math.log(low) <= float(theta[-1]) <= math.log(high):
            raise InvalidParameterError(
                f"the drawn duration {math.exp(min(float(theta[-1]), 700.0)):.3g} s lies "
                f"outside {TIME_RANGE} s; draw with a smaller scale (got {scale!r})"
            )
        return self._primitive(theta)

    # ------------------------------------------------------------------ responses
    def _responses(self, t: FloatArray, tau: float) -> tuple[FloatArray, FloatArray]:
        """Positions on ``t`` at temporal scaling ``tau`` as a linear map of theta.

        Returns ``A`` of shape (n_steps, n_kernels + 2), the rows ``[G, a_s, a_g]`` shared
        by every dimension (dimension d's theta entries are its weights, start and goal),
        and ``a_v`` (n_steps,), the response to the template's start velocity.
        """
        t0 = self.template
        cfg = dataclasses.replace(t0.config, tau=tau)
        # three unit "dimensions": start 1, goal 1, start velocity 1 at config.tau
        unit = derived_from(
            t0,
            config=cfg,
            weights=np.zeros((self.n_kernels, 3)),
            segment_starts=np.array([[1.0, 0.0, 0.0]]),
            segment_goals=np.array([[0.0, 1.0, 0.0]]),
            start_velocity=np.array([0.0, 0.0, t0.config.tau / tau]),
            end_velocity=np.zeros(3),
            names=("s", "g", "v"),
        )
        system = LinearResponse(unit, t)
        free = np.array(system.y_free)
        rows = np.concatenate([system.gain_matrix, free[:, :2]], axis=1)
        return rows, free[:, 2]

    def _dimension_index(self, d: int) -> np.ndarray:
        """theta indices of dimension d: its weights, start and goal (the rows' order)."""
        k, n = self.n_kernels, self.n_dims
        return np.concatenate([np.arange(k) * n + d, [k * n + d, k * n + n + d]])

    def _grid(self, duration: float, dt: float | None) -> FloatArray:
        step = self.template.dt if dt is None else positive_float(dt, "dt")
        n_steps = max(2, math.ceil(duration / step - 1e-9) + 1)
        return np.linspace(0.0, duration, n_steps)

    # ------------------------------------------------------------------ conditioning
    def condition(
        self,
        start: ArrayLike | None = None,
        goal: ArrayLike | None = None,
        via: Sequence[tuple[float, ArrayLike]] | None = None,
        duration: float | None = None,
    ) -> PrimitiveDistribution:
        """Gaussian conditioning on a start, a goal, positions at given times, a duration.

        Parameters
        ----------
        start, goal : array of shape (n_dims,), optional
            Exact: the result's start (goal) is this, with no spread; weights correlated
            with it move with it.
        via : sequence of (time, position), optional
            Positions the movement passes at ``time`` seconds (``0 <= time <= duration``,
            the duration being the conditioned one, else the mean), observed with the
            noise ``residual_variance``.
        duration : float, optional
            Exact duration in seconds.

        Raises
        ------
        InvalidParameterError
            A via time outside the movement, a non-positive duration.
        ShapeMismatchError
            Positions of the wrong size.
        """
        rows: list[FloatArray] = []
        values: list[FloatArray] = []
        noise: list[FloatArray] = []
        p = self.n_params
        if duration is not None:
            row = np.zeros((1, p))
            row[0, -1] = 1.0
            rows.append(row)
            values.append(np.array([np.log(positive_float(duration, "duration"))]))
            noise.append(np.zeros(1))
        for name, index, value in (
            ("start", self._start_index(), start),
            ("goal", self._goal_index(), goal),
        ):
            if value is not None:
                rows.append(np.eye(p)[index])
                values.append(as_vector(value, self.n_dims, name))
                noise.append(np.zeros(self.n_dims))
        result = self._update(rows, values, noise) if rows else self
        return result._condition_via(via) if via else result

    def _update(
        self, rows: list[FloatArray], values: list[FloatArray], noise: list[FloatArray]
    ) -> PrimitiveDistribution:
        """Condition on ``H theta = o`` with independent noise variances ``R``."""
        h = np.concatenate(rows)
        o = np.concatenate(values)
        r = np.concatenate(noise)
        sigma = self.covariance
        innovation = h @ sigma @ h.T + np.diag(r)
        gain = sigma @ h.T @ np.linalg.pinv(innovation, rcond=1e-12, hermitian=True)
        mean = self.mean_vector + gain @ (o - h @ self.mean_vector)
        cov = sigma - gain @ h @ sigma
        cov = 0.5 * (cov + cov.T)
        exact = r == 0
        if np.any(exact):  # an exact observation pins its entries (a pure selection row)
            for row, value in zip(h[exact], o[exact], strict=True):
                index = int(np.argmax(row))
                mean[index] = value
                cov[index, :] = 0.0
                cov[:, index] = 0.0
        return dataclasses.replace(self, mean_vector=mean, covariance=cov)

    def _condition_via(self, via: Sequence[tuple[float, ArrayLike]]) -> PrimitiveDistribution:
        duration = self.duration
        times, points = [], []
        for number, item in enumerate(via):
            try:
                time, point = item
            except (TypeError, ValueError):
                raise InvalidParameterError(
                    f"via point {number} must be a (time, position) pair, got {item!r}"
                ) from None
            moment = positive_float(time, f"via point {number}'s time", allow_zero=True)
            if moment > duration * (1 + 1e-12):
                raise InvalidParameterError(
                    f"via point {number} at t = {moment:g} s is outside the movement "
                    f"(0 to {duration:g} s)"
                )
            times.append(moment)
            points.append(as_vector(point, self.n_dims, f"via point {number}'s position"))
        grid = self._grid(duration, None)
        tau = duration / self.template.base_duration
        a, a_v = self._responses(grid, tau)
        at = np.array([np.interp(times, grid, column) for column in a.T]).T  # (n_via, k + 2)
        av = np.interp(times, grid, a_v)
        rows, values, noise = [], [], []
        v0 = self.template.start_velocity
        for d in range(self.n_dims):
            row = np.zeros((len(times), self.n_params))
            row[:, self._dimension_index(d)] = at
            rows.append(row)
            values.append(np.array([point[d] for point in points]) - av * v0[d])
            noise.append(np.full(len(times), max(float(self.residual_variance[d]), 1e-12)))
        return self._update(rows, values, noise)

    # ------------------------------------------------------------------ band
    def band(
        self,
        level: float = 0.95,
        start: ArrayLike | None = None,
        goal: ArrayLike | None = None,
        duration: float | None = None,
        dt: float | None = None,
    ) -> Band:
        """Pointwise ``level`` band of the positions of a new instance of the movement.

        Conditioned on ``start``, ``goal`` and ``duration`` when given (default duration:
        the mean). At each time and in each dimension, ``mean +- q sqrt(v)``: the textbook
        prediction interval of a new draw from a Gaussian whose mean and covariance were
        estimated from n demonstrations, ``q`` the Student-t quantile of ``(1 + level) / 2``
        with ``n - 1`` degrees of freedom and ``v`` the predictive variance
        ``(1 + 1/n) a^T Sigma_d a + residual_variance_d`` (``a`` the response of the
        position to dimension d's weights, start and goal).

        Parameters
        ----------
        level : float, default=0.95
            In (0, 1).
        start, goal : array of shape (n_dims,), optional
        duration : float, optional
            Seconds.
        dt : float, optional
            Step of the time grid; default the demonstrations' mean sample interval.

        Returns
        -------
        Band
            ``t``, ``mean``, ``lower``, ``upper``.

        Raises
        ------
        InvalidParameterError
            ``level`` outside (0, 1), a non-positive ``duration`` or ``dt``.
        """
        level = _check_level(level)
        dist = self.condition(start=start, goal=goal, duration=duration)
        from scipy import special  # only the band needs it (import dmpjoin stays light)

        quantile = float(special.stdtrit(max(dist.n_demos - 1, 1), 0.5 + 0.5 * level))
        length = dist.duration
        t = dist._grid(length, dt)
        a, a_v = dist._responses(t, length / dist.template.base_duration)
        mean = np.empty((t.shape[0], dist.n_dims))
        spread = np.empty_like(mean)
        factor = 1.0 + 1.0 / dist.n_demos
        for d in range(dist.n_dims):
            index = dist._dimension_index(d)
            mean[:, d] = a @ dist.mean_vector[index] + a_v * dist.template.start_velocity[d]
            block = dist.covariance[np.ix_(index, index)]
            variance = factor * np.einsum("ij,jk,ik->i", a, block, a)
            spread[:, d] = np.sqrt(np.maximum(variance, 0.0) + dist.residual_variance[d])
        spread *= quantile
        return Band(t, mean, mean - spread, mean + spread)
