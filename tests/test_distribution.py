"""The distribution over primitives (:mod:`dmpjoin.distribution`,
:mod:`dmpjoin.learning_distribution`) and its JSON format."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from dmpjoin import (
    Demonstration,
    FileFormatError,
    InvalidDemonstrationError,
    InvalidParameterError,
    ModifiedDMP,
    Primitive,
    PrimitiveDistribution,
    fit,
    fit_distribution,
    join,
    load,
    save,
)
from dmpjoin.errors import DimensionMismatchError, UnsupportedVersionError
from dmpjoin.learning_distribution import banded_target, shrinkage_intensity
from multi_demos import CFG, family, known_primitive, resting_shape


@pytest.fixture(scope="module")
def truth() -> Primitive:
    """A known primitive whose rollout settles at its goal (it rests at both ends)."""
    return known_primitive()


# ---------------------------------------------------------------------------- distribution
@pytest.fixture(scope="module")
def dist(truth: Primitive) -> PrimitiveDistribution:
    return fit_distribution(family(truth, np.random.default_rng(7), noise=0.05, n=6), CFG)


def test_distribution_of_identical_demonstrations_has_no_spread() -> None:
    demo = resting_shape()
    d = fit_distribution([demo, demo, demo], CFG)
    assert np.all(d.covariance == 0)
    mean = d.mean()
    assert d.sample(1) == mean
    assert d.sample(np.random.default_rng(2), scale=3.0) == mean
    np.testing.assert_allclose(mean.weights, fit(demo, CFG).weights, rtol=1e-9, atol=1e-6)
    band = d.band()  # only what the primitive leaves unexplained: the fit's residual
    width = 2 * 4.302652729911275 * np.sqrt(d.residual_variance)  # t quantile, 2 dof
    np.testing.assert_allclose(band.upper - band.lower, np.broadcast_to(width, band.mean.shape))


def test_conditioning_on_the_means_own_start_and_goal_leaves_it_unchanged(
    dist: PrimitiveDistribution,
) -> None:
    conditioned = dist.condition(start=dist.start, goal=dist.goal)
    np.testing.assert_allclose(conditioned.mean_vector, dist.mean_vector, rtol=1e-10, atol=1e-10)
    assert conditioned.mean() == dist.mean()
    # ... and pins them: no spread left in start and goal
    index = np.r_[dist._start_index(), dist._goal_index()]
    assert np.all(conditioned.covariance[np.ix_(index, index)] == 0)


def test_conditioning_on_a_new_start_and_goal_moves_them_exactly(
    dist: PrimitiveDistribution,
) -> None:
    start, goal = dist.start + np.array([2.0, -1.0]), dist.goal + np.array([1.0, 1.5])
    c = dist.condition(start=start, goal=goal)
    np.testing.assert_array_equal(c.mean().start, start)
    np.testing.assert_array_equal(c.mean().goal, goal)
    for _ in range(3):
        s = c.sample(5)
        np.testing.assert_allclose(s.start, start, atol=1e-12)


def test_via_point_pulls_the_mean_through_it(dist: PrimitiveDistribution) -> None:
    mean = dist.mean().rollout()
    k = mean.t.shape[0] // 2
    target = mean.y[k] + np.array([1.0, -1.0])
    c = dist.condition(via=[(float(mean.t[k]), target)])
    after = c.mean().rollout()
    assert np.linalg.norm(after.y[k] - target) < 0.2 * np.linalg.norm(mean.y[k] - target)


def test_samples_spread_like_the_band(dist: PrimitiveDistribution) -> None:
    band = dist.band(0.95)
    np.testing.assert_allclose(
        band.mean, dist.mean().rollout(dt=dist.template.dt).y[: band.t.shape[0]], atol=1e-6
    )
    rng = np.random.default_rng(0)
    inside = []
    for _ in range(200):
        y = dist.sample(rng).rollout(duration=dist.duration, dt=dist.template.dt).y
        n = min(y.shape[0], band.t.shape[0])
        inside.append(np.mean((y[:n] >= band.lower[:n]) & (y[:n] <= band.upper[:n])))
    # the band also holds the fit residual and the mean's uncertainty: at least 95 %
    assert np.mean(inside) > 0.93
    assert np.all(band.upper > band.lower)


def test_sample_scale_zero_is_the_mean(dist: PrimitiveDistribution) -> None:
    assert dist.sample(3, scale=0.0) == dist.mean()
    assert dist.sample(3) == dist.sample(3)
    assert dist.sample(3) != dist.sample(4)


def test_sample_refuses_a_bad_seed_by_name(dist: PrimitiveDistribution) -> None:
    with pytest.raises(InvalidParameterError, match=r"rng must be a non-negative integer, got -1"):
        dist.sample(-1)
    with pytest.raises(InvalidParameterError, match="rng must be a non-negative integer"):
        dist.sample(np.int64(-3))
    for bad in (True, 1.5, "0"):
        with pytest.raises(TypeError, match="rng must be a non-negative integer or a numpy"):
            dist.sample(bad)  # type: ignore[arg-type]
    assert dist.sample(np.random.default_rng(5)) == dist.sample(5)  # a Generator or its seed


def _theta(p: Primitive) -> np.ndarray:
    """A sample's parameter vector (weights, start, goal, log duration)."""
    return np.concatenate(
        [p.weights.ravel(), p.segment_starts[0], p.segment_goals[0], [np.log(p.duration)]]
    )


def test_samples_have_the_covariance(dist: PrimitiveDistribution) -> None:
    rng = np.random.default_rng(7)
    thetas = np.array([_theta(dist.sample(rng)) for _ in range(4000)])
    sd = dist.std
    assert np.all(sd > 0)
    np.testing.assert_allclose(thetas.std(axis=0, ddof=1) / sd, 1.0, atol=0.06)
    error = (np.cov(thetas, rowvar=False) - dist.covariance) / np.outer(sd, sd)
    assert np.abs(error).max() < 0.1


def test_samples_are_continuous_in_the_covariance(dist: PrimitiveDistribution) -> None:
    """A covariance that differs by rounding draws the same samples to rounding, also
    where eigenvalues repeat (whose eigenvectors are arbitrary) and where a component has
    no spread (exactly the mean)."""
    variances = np.full(dist.n_params, 0.01)
    variances[dist.n_kernels * dist.n_dims] = 0.0  # the first start coordinate is fixed
    repeated = PrimitiveDistribution(
        dist.template, dist.mean_vector, np.diag(variances), dist.residual_variance, 3
    )
    noise = np.random.default_rng(1).standard_normal((dist.n_params, dist.n_params))
    for base in (repeated, dist):
        rounded = base.covariance * (1.0 + 1e-13 * (noise + noise.T))
        near = PrimitiveDistribution(
            base.template, base.mean_vector, rounded, base.residual_variance, 3
        )
        a, b = _theta(base.sample(5)), _theta(near.sample(5))
        np.testing.assert_allclose(a, b, rtol=0, atol=1e-9 * np.abs(a).max())
    assert repeated.sample(5).start[0] == repeated.mean().start[0]


def test_samples_join(dist: PrimitiveDistribution) -> None:
    parts = [dist.sample(i) for i in range(3)]
    joined = join(parts)
    assert joined.n_segments == 3


def test_distribution_errors(dist: PrimitiveDistribution) -> None:
    demo = resting_shape()
    with pytest.raises(InvalidDemonstrationError, match="needs at least 2 demonstration"):
        fit_distribution([demo], CFG)
    with pytest.raises(InvalidParameterError, match="level must be strictly between 0 and 1"):
        dist.band(level=1.0)
    with pytest.raises(InvalidParameterError, match="level must be finite and > 0"):
        dist.band(level=0.0)
    with pytest.raises(InvalidParameterError, match="outside the movement"):
        dist.condition(via=[(dist.duration * 1.5, dist.goal)])
    with pytest.raises(InvalidParameterError, match="via point 0's time must be finite"):
        dist.condition(via=[(-0.1, dist.goal)])
    with pytest.raises(InvalidParameterError, match="scale must be finite and >= 0"):
        dist.sample(0, scale=-1.0)
    with pytest.raises(InvalidParameterError, match="shrinkage must be in"):
        fit_distribution([demo, demo], CFG, shrinkage=1.5)
    with pytest.raises(DimensionMismatchError, match="different dimension"):
        fit_distribution([demo, Demonstration(demo.t, demo.y[:, 0])], CFG)
    with pytest.raises(InvalidParameterError, match="shrinkage_target must be 'diagonal' or"):
        fit_distribution([demo, demo], CFG, shrinkage_target="smooth")  # type: ignore[arg-type]


# ---------------------------------------------------------------------------- banded target
def varied_shapes(n: int, rng: np.random.Generator) -> list[Demonstration]:
    """Resting strokes whose bumps vary smoothly from one demonstration to the next."""
    t = np.linspace(0.0, 1.0, 300)
    s = 10 * t**3 - 15 * t**4 + 6 * t**5
    demos = []
    for _ in range(n):
        a, b, c = rng.normal(0.0, 1.0, 3)
        bump = a * np.sin(np.pi * s) ** 2 + b * np.sin(2 * np.pi * s) * np.sin(np.pi * s)
        y = np.c_[20 * s + 2 * bump, 10 * np.sin(np.pi * s) + 2 * c * bump]
        y[1:-1] += rng.normal(0.0, 0.002, y[1:-1].shape)  # inner samples: ends at rest
        demos.append(Demonstration(t, y, start_velocity=np.zeros(2), end_velocity=np.zeros(2)))
    return demos


def test_banded_target_recovers_an_autoregressive_structure() -> None:
    rng = np.random.default_rng(1)
    k, n_dims, rho = 12, 2, 0.8
    # weights of each dimension an AR(1) along the kernels, then start, goal, log duration
    w = np.empty((4000, k, n_dims))
    w[:, 0] = rng.normal(size=(4000, n_dims))
    for j in range(1, k):
        w[:, j] = rho * w[:, j - 1] + np.sqrt(1 - rho**2) * rng.normal(size=(4000, n_dims))
    samples = np.c_[w.reshape(4000, -1), rng.normal(size=(4000, 2 * n_dims + 1))]
    target = banded_target(samples, k, n_dims)
    lag = np.abs(np.arange(k)[:, None] - np.arange(k)[None, :])
    for d in range(n_dims):
        index = np.arange(k) * n_dims + d
        np.testing.assert_allclose(target[np.ix_(index, index)], rho**lag, atol=0.03)
    across = np.arange(k) * n_dims
    assert np.all(target[np.ix_(across, across + 1)] == 0)  # no target across dimensions
    tail = np.arange(k * n_dims, samples.shape[1])
    np.testing.assert_array_equal(target[np.ix_(tail, tail)], np.eye(tail.size))
    assert np.all(target[: k * n_dims, k * n_dims :] == 0)


def test_shrinkage_intensity_towards_a_target() -> None:
    samples = np.random.default_rng(2).normal(size=(6, 8))
    assert shrinkage_intensity(samples, np.eye(8)) == shrinkage_intensity(samples)
    itself = np.corrcoef(samples, rowvar=False)
    assert shrinkage_intensity(samples, itself) == 1.0  # the target is the data: all the way


def test_banded_shrinkage_gives_smoother_samples_and_a_wider_band() -> None:
    demos = varied_shapes(6, np.random.default_rng(4))
    cfg = ModifiedDMP(n_kernels=30)
    diagonal = fit_distribution(demos, cfg)
    banded = fit_distribution(demos, cfg, shrinkage_target="banded")
    assert banded.info["shrinkage_target"] == "banded"
    np.testing.assert_array_equal(banded.mean_vector, diagonal.mean_vector)
    np.testing.assert_array_equal(np.diag(banded.covariance), np.diag(diagonal.covariance))

    def roughness(d: PrimitiveDistribution) -> float:
        """Mean squared second difference of the sampled weights' deviations along kernels."""
        rng = np.random.default_rng(0)
        mean = d.mean().weights
        draws = [d.sample(rng).weights - mean for _ in range(300)]
        return float(np.mean([np.mean(np.diff(w, 2, axis=0) ** 2) for w in draws]))

    assert roughness(banded) < 0.7 * roughness(diagonal)
    wide, narrow = banded.band(0.95), diagonal.band(0.95)
    assert np.mean(wide.upper - wide.lower) > np.mean(narrow.upper - narrow.lower)


def test_banded_distribution_of_identical_demonstrations_has_no_spread() -> None:
    demo = resting_shape()
    d = fit_distribution([demo, demo, demo], CFG, shrinkage_target="banded")
    assert np.all(d.covariance == 0)
    assert d.sample(1) == d.mean()


# ---------------------------------------------------------------------------- JSON
def test_distribution_round_trips_through_json(dist: PrimitiveDistribution, tmp_path: Path) -> None:
    path = save(dist, tmp_path / "d.json")
    back = load(path)
    assert isinstance(back, PrimitiveDistribution)
    np.testing.assert_array_equal(back.mean_vector, dist.mean_vector)
    np.testing.assert_array_equal(back.covariance, dist.covariance)
    assert back.mean() == dist.mean()
    assert back.sample(9) == dist.sample(9)
    data = json.loads(path.read_text())
    assert data["format"] == "dmpjoin-distribution" and data["version"] == 1


def test_the_semi_definite_certificate_decides_as_the_eigenvalues() -> None:
    """The Cholesky certificate (distribution._semi_definite) against the plain test it
    stands for, the smallest eigenvalue >= -1e-9 max|cov|, on both sides of the bound."""
    from dmpjoin.distribution import _semi_definite

    rng = np.random.default_rng(3)
    decided = []
    for trial in range(60):
        p = int(rng.integers(3, 180))
        basis, _ = np.linalg.qr(rng.normal(size=(p, p)))
        values = np.sort(np.abs(rng.normal(size=p))) * 10.0 ** rng.uniform(-3, 3)
        values[: int(rng.integers(0, p))] = 0.0  # rank-deficient, as a few samples give
        cov = (basis * values) @ basis.T
        cov = 0.5 * (cov + cov.T)
        scale = float(np.abs(cov).max())
        # the lowest eigenvalue moved to 3, 1.5, 0.5 or 0.1 tolerances below zero
        shift = (3.0, 1.5, 0.5, 0.1)[trial % 4] * 1e-9 * scale
        cov -= (shift + values[0]) * np.outer(basis[:, 0], basis[:, 0])
        tolerance = 1e-9 * float(np.abs(cov).max())
        plain = float(np.linalg.eigvalsh(cov).min()) >= -tolerance
        assert _semi_definite(cov, tolerance) == plain
        decided.append(plain)
    assert any(decided) and not all(decided)


def test_distribution_json_errors(dist: PrimitiveDistribution, tmp_path: Path) -> None:
    path = save(dist, tmp_path / "d.json")
    data = json.loads(path.read_text())
    newer = dict(data, version=2)
    (tmp_path / "v2.json").write_text(json.dumps(newer))
    with pytest.raises(UnsupportedVersionError, match="newer than this dmpjoin reads"):
        load(tmp_path / "v2.json")
    broken = dict(data, covariance=data["covariance"][:-1])
    (tmp_path / "b.json").write_text(json.dumps(broken))
    with pytest.raises(FileFormatError, match="covariance must have shape"):
        load(tmp_path / "b.json")
    negative = dict(data, covariance=(-np.eye(len(data["mean"]))).tolist())
    (tmp_path / "n.json").write_text(json.dumps(negative))
    with pytest.raises(FileFormatError, match="positive semi-definite"):
        load(tmp_path / "n.json")
    missing = {k: v for k, v in data.items() if k != "mean"}
    (tmp_path / "m.json").write_text(json.dumps(missing))
    with pytest.raises(FileFormatError, match="missing field"):
        load(tmp_path / "m.json")
