"""Learning the distribution over primitives that several demonstrations span.

Each demonstration gives one parameter vector theta
(:class:`~dmpjoin.distribution.PrimitiveDistribution`): its own weights are learned by
least squares on its own response in the shared model of :mod:`learning_multi` (its
start, goal, start velocity and ``tau_i = D_i / T``), its start and goal are its first
and last sample, its duration ``D_i``. The Gaussian ``N(mu, Sigma)`` over them is
estimated with shrinkage, because 3 to 10 demonstrations leave a sample covariance of
rank at most ``n - 1`` in hundreds of dimensions: ``Sigma = (1 - lambda) S + lambda
diag(S)``, ``S`` the sample covariance and ``lambda`` the Schäfer–Strimmer (2005)
estimate of the optimal intensity for the diagonal target (:func:`shrinkage_intensity`:
the sample correlations are shrunk towards 0, the variances kept); with
``shrinkage_target="banded"`` the correlations are shrunk instead towards a smooth
structure in which neighbouring kernels of one dimension co-vary
(:func:`banded_target`). Reference: Schäfer and Strimmer, Stat. Appl. Genet. Mol. Biol.
4(1), 2005.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Literal

import numpy as np

from . import limits
from ._config import check_config
from ._validation import FloatArray, positive_float
from .demonstration import Demonstration
from .distribution import PrimitiveDistribution
from .errors import InvalidParameterError
from .learning_multi import as_demonstrations, multi_response
from .primitive import Config, ModifiedDMP
from .response import ResponseArrays, least_squares

__all__ = ["banded_target", "fit_distribution", "shrinkage_intensity"]


def shrinkage_intensity(samples: FloatArray, target: FloatArray | None = None) -> float:
    """Schäfer–Strimmer intensity for shrinking sample correlations towards a target.

    ``lambda = sum_{i != j} Var(r_ij) / sum_{i != j} (r_ij - t_ij)^2`` on the
    standardised samples, clipped to [0, 1]; components without spread are left out. 0
    when fewer than two components vary.

    Parameters
    ----------
    samples : array of shape (n, p)
        One row per observation, n >= 2.
    target : array of shape (p, p), optional
        Target correlations ``t_ij`` (ones on the diagonal); default the identity (the
        correlations shrunk towards 0, Schäfer and Strimmer's target "D").
    """
    n, p = samples.shape
    sd = samples.std(axis=0, ddof=1)
    varying = sd > 0
    if n < 2 or np.count_nonzero(varying) < 2:
        return 0.0
    r, variance = _correlations(samples, sd, varying)
    t = np.eye(p) if target is None else np.asarray(target, dtype=float)
    t = t[np.ix_(varying, varying)]
    off = ~np.eye(r.shape[0], dtype=bool)
    denominator = float(np.sum((r - t)[off] ** 2))
    if denominator == 0.0:
        return 1.0
    return float(np.clip(np.sum(variance[off]) / denominator, 0.0, 1.0))


def _correlations(
    samples: FloatArray, sd: FloatArray, varying: np.ndarray
) -> tuple[FloatArray, FloatArray]:
    """Sample correlations of the varying components and their estimated variances."""
    n = samples.shape[0]
    x = (samples[:, varying] - samples[:, varying].mean(axis=0)) / sd[varying]
    products = x[:, :, None] * x[:, None, :]  # (n, p, p), small: n <= tens
    mean_product = products.mean(axis=0)
    r = mean_product * (n / (n - 1))
    variance = ((products - mean_product) ** 2).sum(axis=0) * (n / (n - 1) ** 3)
    return r, variance


def banded_target(samples: FloatArray, n_kernels: int, n_dims: int) -> FloatArray:
    """Smooth target correlations: neighbouring kernels of one dimension co-vary.

    Between the weights of kernels k and l of dimension d the target correlation is
    ``rho_d^|k - l|`` (a first-order autoregressive structure along the kernels),
    ``rho_d`` the mean sample correlation of neighbouring kernels' weights of that
    dimension, clipped to [0, 1); every other pair (other dimensions, start, goal,
    duration) has target 0.

    Parameters
    ----------
    samples : array of shape (n, p)
        Stacked ``theta`` (:class:`~dmpjoin.distribution.PrimitiveDistribution`),
        ``p >= n_kernels * n_dims``.
    n_kernels, n_dims : int
    """
    p = samples.shape[1]
    target = np.eye(p)
    sd = samples.std(axis=0, ddof=1)
    lag = np.abs(np.arange(n_kernels)[:, None] - np.arange(n_kernels)[None, :])
    for d in range(n_dims):
        index = np.arange(n_kernels) * n_dims + d
        varying = sd[index] > 0
        pairs = varying[:-1] & varying[1:]
        if samples.shape[0] < 2 or not np.any(pairs):
            continue
        x = samples[:, index[:-1][pairs]], samples[:, index[1:][pairs]]
        a, b = ((v - v.mean(axis=0)) / v.std(axis=0, ddof=1) for v in x)
        rho = float(np.clip(np.mean(np.sum(a * b, axis=0) / (samples.shape[0] - 1)), 0.0, 0.999))
        target[np.ix_(index, index)] = rho**lag
    return target


def fit_distribution(
    demos: Sequence[Demonstration],
    config: Config | None = None,
    *,
    ridge: float = 0.0,
    shrinkage: float | Literal["auto"] = "auto",
    shrinkage_target: Literal["diagonal", "banded"] = "diagonal",
    start_velocity: Literal["data", "zero"] = "data",
) -> PrimitiveDistribution:
    """The distribution over primitives that several demonstrations span.

    Parameters
    ----------
    demos : sequence of Demonstration
        At least 2, of the same dimension; durations, starts and goals may differ.
    config : ModifiedDMP or OriginalDMP, optional
        Default ``ModifiedDMP()``.
    ridge : float, default=0.0
        Ridge of each demonstration's least squares (as in :func:`dmpjoin.fit`).
    shrinkage : float in [0, 1] or "auto", default="auto"
        ``lambda`` of ``Sigma = D ((1 - lambda) R + lambda R_T) D`` (``S = D R D`` the
        sample covariance, ``D`` its standard deviations, ``R_T`` the target
        correlations); "auto" estimates it (:func:`shrinkage_intensity`).
    shrinkage_target : {"diagonal", "banded"}, default="diagonal"
        ``R_T``: "diagonal", the identity (correlations shrunk towards 0); "banded",
        :func:`banded_target` (neighbouring kernels co-vary: smooth samples and a wider,
        better calibrated band; docs/concepts.md has the measured trade-off).
    start_velocity : {"data", "zero"}, default="data"

    Returns
    -------
    PrimitiveDistribution

    Raises
    ------
    InvalidDemonstrationError
        Fewer than 2 demonstrations.
    DimensionMismatchError
        Demonstrations of different dimension.
    InvalidParameterError
        Invalid ``ridge``, ``shrinkage``, ``shrinkage_target`` or ``start_velocity``.
    """
    items = as_demonstrations(demos, minimum=2)
    if shrinkage_target not in ("diagonal", "banded"):
        raise InvalidParameterError(
            f"shrinkage_target must be 'diagonal' or 'banded', got {shrinkage_target!r}"
        )
    config = check_config(ModifiedDMP() if config is None else config)
    limits.check_fit(sum(d.n_samples for d in items), items[0].n_dims, config.n_kernels)
    if start_velocity not in ("data", "zero"):
        raise InvalidParameterError("start_velocity must be 'data' or 'zero'")
    ridge = positive_float(ridge, "ridge", allow_zero=True)
    if not (shrinkage == "auto" or isinstance(shrinkage, int | float)):
        raise InvalidParameterError(
            f"shrinkage must be 'auto' or a number in [0, 1], got {shrinkage!r}"
        )
    response = multi_response(items, config, start_velocity)
    thetas, residuals = [], []
    for y, g, demo in zip(response.y_free, response.gain, items, strict=True):
        weights = least_squares(ResponseArrays(y, g), demo.y, ridge)
        residuals.append(np.mean((y + g @ weights - demo.y) ** 2, axis=0))
        thetas.append(
            np.concatenate([weights.ravel(), demo.y[0], demo.y[-1], [np.log(demo.duration)]])
        )
    samples = np.array(thetas)
    target = (
        banded_target(samples, response.template.n_kernels, response.template.n_dims)
        if shrinkage_target == "banded"
        else np.eye(samples.shape[1])
    )
    if shrinkage == "auto":
        intensity = shrinkage_intensity(samples, target)
    else:
        intensity = float(shrinkage)
        if not 0.0 <= intensity <= 1.0:
            raise InvalidParameterError(f"shrinkage must be in [0, 1], got {shrinkage!r}")
    mean = samples.mean(axis=0)
    same = np.all(samples == samples[0], axis=0)
    mean[same] = samples[0, same]  # no spread: exactly that value, not its rounded mean
    deviations = samples - mean
    sample_cov = deviations.T @ deviations / (len(items) - 1)
    sd = np.sqrt(np.diag(sample_cov))
    cov = (1.0 - intensity) * sample_cov + intensity * target * np.outer(sd, sd)
    cov[np.diag_indices_from(cov)] = np.diag(sample_cov)
    return PrimitiveDistribution(
        template=response.template,
        mean_vector=mean,
        covariance=cov,
        residual_variance=np.mean(residuals, axis=0),
        n_demos=len(items),
        shrinkage=intensity,
        info={"durations": [d.duration for d in items], "shrinkage_target": shrinkage_target},
    )
