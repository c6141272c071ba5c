"""Learning the weights from a demonstration: least squares, the delta rule (Eq. 11), LWR.

Because the forcing term depends on time only and Eqs. 1–2 are linear, the learned
positions are affine in the weights: ``y = y_free + G W``, where ``y_free`` is the
response to the goal function and the initial state, and column ``i`` of ``G`` is the
response to kernel ``i``'s forcing ``v psi_i / sum psi``. All three methods use this:
``"lstsq"`` solves it exactly, ``"delta"`` iterates the paper's rule on it (each
iteration is exactly a rollout), ``"lwr"`` fits the target forcing term kernel by kernel.
The demonstration's start velocity is the initial state (docs/paper-notes.md, "Initial
state"). The linear response and its least squares are :mod:`dmpjoin.response`, which
learning from several demonstrations and the distribution share.
"""

from __future__ import annotations

import warnings
from collections.abc import Sequence
from typing import Any, Literal

import numpy as np

from . import _native, dynamics, limits
from ._config import check_config
from ._validation import FloatArray, positive_float
from .demonstration import Demonstration
from .dynamics import response_peak_time
from .errors import DivergenceWarning, InvalidParameterError
from .primitive import Config, ModifiedDMP, Primitive, derived_from
from .response import LinearResponse, design_matrix, least_squares

__all__ = ["METHODS", "fit"]

METHODS = ("lstsq", "delta", "lwr")
Method = Literal["lstsq", "delta", "lwr"]

#: The delta rule stops when its error has grown for this many iterations in a row
#: and exceeds its best value by DIVERGENCE_FACTOR.
DIVERGENCE_PATIENCE = 5
DIVERGENCE_FACTOR = 1.5


@_native.with_engine
def fit(
    demo: Demonstration | Sequence[Demonstration],
    config: Config | None = None,
    method: Method = "lstsq",
    *,
    ridge: float = 0.0,
    learning_rate: float = 0.1,
    n_iter: int | None = None,
    error_lag: float | None = None,
    velocity_weight: float = 0.0,
    start_velocity: Literal["data", "zero"] = "data",
    engine: str | None = None,
) -> Primitive:
    """Learn a primitive from a demonstration.

    Parameters
    ----------
    demo : Demonstration or sequence of Demonstration
        Several demonstrations of one movement (same dimension; durations, starts and
        goals may differ) are learned jointly into one primitive, by least squares only
        (:func:`learning_multi.fit_several`); a sequence of one is that demonstration.
    config : ModifiedDMP or OriginalDMP, optional
        Default ``ModifiedDMP()``. Rates given per sample are converted with the
        demonstration's sample interval.
    method : {"lstsq", "delta", "lwr"}, default="lstsq"
        ``"lstsq"``: exact least squares of the positions through the linear response
        (optionally with a ridge term). ``"delta"``: the paper's delta rule (Eq. 11).
        ``"lwr"``: locally weighted regression on the target forcing term (the classic
        Schaal/Ijspeert fit; any kind, the baseline users of the original DMP know).
    ridge : float, default=0.0
        lstsq only: ``ridge * mean(diag(G^T G))`` is added to the normal equations.
    velocity_weight : float, default=0.0
        lstsq only: also fit the demonstration's velocities, their errors weighted by
        ``velocity_weight`` times the system's response time (0.08 s at the default gains,
        :func:`dynamics.response_peak_time`) so that they count in position units. 0 fits
        positions only; about 1 also pins the velocity at the ends (a letter that ends at
        rest then stops there too), at a small cost in position accuracy.
    learning_rate : float, default=0.1
        Delta rule mu in its scale-free form
        ``Delta w_i = mu * alpha_z * beta_z * [gamma(k_i) - y(k_i)]``, ``k_i`` the sample
        at kernel i's centre (docs/paper-notes.md on Eq. 11): mu = 1 would cancel a static
        error in one iteration, so the paper's mu = 0.1 converges with any gains.
    n_iter : int, optional
        Delta rule iterations L; default 100 (modified) or 500 (original), the paper's.
    error_lag : float, optional
        Delta rule: seconds after kernel i's centre at which its error is read. Default:
        the time at which the position response to a push of the forcing term peaks
        (:func:`dynamics.response_peak_time`, 0.08 s for alpha_z = 25). Eq. 11 reads the
        error at the centre itself, which works for the paper's fast gains (about one
        sample of lag); with gains per second a push shows up in y that much later, and
        for short movements the literal rule (``error_lag=0``) stalls or diverges.
    start_velocity : {"data", "zero"}, default="data"
        ``"data"`` starts learning at the demonstration's start velocity (a letter cut out
        of a word is already moving); ``"zero"`` assumes rest (the classic assumption).
    engine : {"compiled", "numpy"}, optional
        The engine of this call (:func:`dmpjoin.engine.use`); default the one in force.

    Returns
    -------
    Primitive
        With ``info`` holding the method, the training RMSE and, for the delta rule,
        the iterations run and whether it stopped on divergence.

    Warns
    -----
    DivergenceWarning
        The delta rule's error grew: it stops and returns the best weights it saw.

    Raises
    ------
    InvalidParameterError
        Unknown method, or invalid learning parameters.
    ResourceLimitError
        More kernels than ``limits.max_kernels``, or a response matrix above
        ``limits.max_fit_cells`` (:func:`dmpjoin.limits.check_fit`).
    TypeError
        ``demo`` is not a Demonstration.
    """
    if isinstance(demo, Sequence) and not isinstance(demo, str | bytes):
        from . import learning_multi  # it builds on this module

        demos = learning_multi.as_demonstrations(demo)
        if len(demos) > 1:
            return learning_multi.fit_several(
                demos,
                config,
                method,
                ridge=ridge,
                velocity_weight=velocity_weight,
                start_velocity=start_velocity,
            )
        demo = demos[0]
    if not isinstance(demo, Demonstration):
        raise TypeError(f"fit expects a Demonstration, got {type(demo).__name__}")
    config = check_config(ModifiedDMP() if config is None else config)
    limits.check_fit(demo.n_samples, demo.n_dims, config.n_kernels)
    if method not in METHODS:
        raise InvalidParameterError(f"unknown method {method!r}; use one of {METHODS}")
    if start_velocity not in ("data", "zero"):
        raise InvalidParameterError("start_velocity must be 'data' or 'zero'")
    weight = positive_float(velocity_weight, "velocity_weight", allow_zero=True)
    system = design_matrix(
        demo, config, start_velocity=start_velocity, velocity=method == "lstsq" and weight > 0
    )
    template, cfg = system.template, system.template.config
    if method == "lstsq":
        ridge = positive_float(ridge, "ridge", allow_zero=True)
        if weight > 0:
            scale = weight * response_peak_time(cfg.alpha_z, cfg.effective_beta_z, cfg.tau)
            weights = least_squares(system, demo.y, ridge, demo.velocity, scale)
        else:
            weights = least_squares(system, demo.y, ridge)
        info: dict[str, Any] = {"velocity_weight": weight} if weight > 0 else {}
    elif method == "delta":
        default_iter = cfg.signals.delta_iterations
        weights, info = _delta(
            system,
            demo.y,
            template,
            positive_float(learning_rate, "learning_rate"),
            _check_iterations(default_iter if n_iter is None else n_iter),
            None if error_lag is None else positive_float(error_lag, "error_lag", allow_zero=True),
        )
    else:
        weights = _lwr(template, demo)
        info = {}
    residual = system.positions(weights) - demo.y
    info.update(
        method=method,
        rmse=float(np.sqrt(np.vdot(residual, residual) / residual.shape[0])),
        start_velocity=start_velocity,
    )
    if not np.all(np.isfinite(weights)):
        raise InvalidParameterError(f"{method} produced non-finite weights")
    return derived_from(template, weights=weights, info=info)


def _check_iterations(n_iter: Any) -> int:
    if isinstance(n_iter, bool) or not isinstance(n_iter, int | np.integer) or n_iter < 1:
        raise InvalidParameterError(f"n_iter must be a positive integer, got {n_iter!r}")
    return int(n_iter)


def _centre_samples(template: Primitive, n_samples: int, lag: float) -> np.ndarray:
    """Sample index k_i at each kernel's centre (Eq. 11), ``lag`` seconds later."""
    fraction = template.config.signals.centre_fractions(template)
    index = fraction * (n_samples - 1) + lag / template.dt
    return np.clip(np.rint(index).astype(int), 0, n_samples - 1)


def _delta(
    system: LinearResponse,
    target: FloatArray,
    template: Primitive,
    learning_rate: float,
    n_iter: int,
    error_lag: float | None,
) -> tuple[FloatArray, dict[str, Any]]:
    cfg = template.config
    rate = learning_rate * cfg.alpha_z * cfg.effective_beta_z
    if error_lag is None:
        error_lag = response_peak_time(cfg.alpha_z, cfg.effective_beta_z, cfg.tau)
    samples = _centre_samples(template, target.shape[0], error_lag)
    weights = np.zeros((template.n_kernels, target.shape[1]))
    best, best_error, growing, previous = weights.copy(), np.inf, 0, np.inf
    errors: list[float] = []
    diverged = False
    for _ in range(n_iter):
        y = system.positions(weights)
        error = float(np.sqrt(np.mean(np.sum((target - y) ** 2, axis=1))))
        errors.append(error)
        if not np.isfinite(error):
            diverged = True
            break
        if error < best_error:
            best, best_error = weights.copy(), error
        growing = growing + 1 if error > previous else 0
        previous = error
        if growing >= DIVERGENCE_PATIENCE and error > DIVERGENCE_FACTOR * best_error:
            diverged = True
            break
        weights = weights + rate * (target[samples] - y[samples])
    else:
        final = float(np.sqrt(np.mean(np.sum((target - system.positions(weights)) ** 2, axis=1))))
        if final <= best_error:
            best, best_error = weights, final
    if diverged:
        warnings.warn(
            f"delta rule diverged after {len(errors)} of {n_iter} iterations "
            f"(error grew from {best_error:.3g} to {errors[-1]:.3g}); returning the best "
            "weights seen. Lower learning_rate, widen the kernels or use method='lstsq'.",
            DivergenceWarning,
            stacklevel=3,
        )
    info = {"n_iter": len(errors), "diverged": diverged, "errors": errors, "error_lag": error_lag}
    return best, info


def _lwr(template: Primitive, demo: Demonstration) -> FloatArray:
    """Locally weighted regression of the target forcing ``f_target ~ w_i v`` per kernel.

    Each kernel's samples are weighted by its normalised activation
    (:meth:`Primitive.kernel_matrix`).
    """
    cfg = template.config
    t = demo.t - demo.t[0]
    yd = demo.velocity
    ydd = np.gradient(yd, demo.dt, axis=0, edge_order=2)
    r = template.goal_function(t)
    f_target = dynamics.forcing_from_motion(
        r, demo.y, yd, ydd, cfg.alpha_z, cfg.effective_beta_z, cfg.tau
    )
    v = template.gate(t)
    psi = template.kernel_matrix(t)
    numerator = (psi * v[:, None]).T @ f_target
    denominator = (psi * v[:, None] ** 2).sum(axis=0)[:, None]
    return np.asarray(numerator / np.maximum(denominator, np.finfo(float).tiny))
