"""Several demonstrations, one primitive: the joint fit (:mod:`dmpjoin.learning_multi`)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from dmpjoin import (
    Demonstration,
    InvalidDemonstrationError,
    InvalidParameterError,
    ModifiedDMP,
    OriginalDMP,
    Primitive,
    fit,
    fit_distribution,
)
from dmpjoin.errors import DimensionMismatchError, ZeroLengthMovementError
from dmpjoin.learning_multi import multi_response
from dmpjoin.response import LinearResponse
from multi_demos import CFG, family, known_primitive, played, resting_shape


@pytest.fixture(scope="module")
def truth() -> Primitive:
    """A known primitive whose rollout settles at its goal (it rests at both ends)."""
    return known_primitive()


# ---------------------------------------------------------------------------- fit
def test_fit_of_one_demonstration_in_a_list_is_fit_of_it() -> None:
    demo = resting_shape()
    assert fit([demo], CFG) == fit(demo, CFG)
    assert fit((demo,), CFG, velocity_weight=1.0) == fit(demo, CFG, velocity_weight=1.0)


def test_joint_machinery_with_one_demonstration_matches_the_single_fit() -> None:
    demo = resting_shape()
    response = multi_response([demo], CFG)
    single = LinearResponse(fit(demo, CFG), demo.t - demo.t[0])
    np.testing.assert_allclose(response.gain[0], single.gain_matrix, rtol=1e-12, atol=1e-12)
    assert response.template.duration == pytest.approx(demo.duration, rel=1e-14)


@settings(
    max_examples=8, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(seed=st.integers(0, 2**32 - 1), noise=st.sampled_from([0.01, 0.05, 0.2]))
def test_noisy_demonstrations_of_a_known_primitive_recover_its_weights(
    truth: Primitive, seed: int, noise: float
) -> None:
    rng = np.random.default_rng(seed)
    demos = family(truth, rng, noise)
    p = fit(demos, CFG)
    assert p.duration == pytest.approx(truth.duration, rel=1e-12)
    # the least-squares weights' standard errors from the noise: sigma^2 (sum G_i^T G_i / n_i)^-1
    # with each demonstration's rows scaled by 1 / sqrt(n_i), as fit weighs them
    response = multi_response(demos, CFG)
    normal = sum(g.T @ g / g.shape[0] for g in response.gain)
    scale = sum(1.0 / g.shape[0] for g in response.gain) / len(demos)
    covariance = noise**2 * np.linalg.inv(normal) * scale
    stderr = np.sqrt(np.diag(covariance))[:, None]
    # bias: without noise the weights come back to 2e-6 of their size (the truth's rollout
    # ends a little short of the goal it was learned with)
    bias = 1e-5 * float(np.abs(truth.weights).max())
    assert np.all(np.abs(p.weights - truth.weights) <= 5 * stderr + bias)


def test_several_demonstrations_each_played_with_their_own_boundary_values(
    truth: Primitive,
) -> None:
    rng = np.random.default_rng(3)
    demos = family(truth, rng, noise=0.0)
    p = fit(demos, CFG)
    extent = float(np.ptp(truth.rollout().y, axis=0).max())
    assert p.info["n_demos"] == 5
    for demo, error in zip(demos, p.info["rmse_per_demo"], strict=True):
        tr = p.rollout(
            dt=demo.dt * (1 - 1e-12), start=demo.y[0], goal=demo.y[-1], duration=demo.duration
        )
        assert tr.y.shape == demo.y.shape
        measured = float(np.sqrt(np.mean(np.sum((tr.y - demo.y) ** 2, axis=1))))
        assert measured == pytest.approx(error, rel=1e-6, abs=1e-9)
        assert error < 2e-3 * extent
    # one demonstration alone (the mean shape) reproduces the others worse
    single = fit(demos[0], CFG)
    far = demos[-1]
    tr = single.rollout(
        dt=far.dt * (1 - 1e-12), start=far.y[0], goal=far.y[-1], duration=far.duration
    )
    assert np.sqrt(np.mean(np.sum((tr.y - far.y) ** 2, axis=1))) > 2 * p.info["rmse_per_demo"][-1]


def test_joint_fit_of_an_original_dmp(truth: Primitive) -> None:
    rng = np.random.default_rng(4)
    demos = family(truth, rng, noise=0.0)
    p = fit(demos, OriginalDMP.classic(30))
    assert p.kind == "original"
    extent = float(np.ptp(truth.rollout().y, axis=0).max())
    assert max(p.info["rmse_per_demo"]) < 2e-2 * extent


def test_fit_errors(truth: Primitive) -> None:
    demo = resting_shape()
    other = Demonstration(demo.t, np.c_[demo.y, demo.y[:, :1]])
    with pytest.raises(DimensionMismatchError, match=r"different dimension \(n_dims: 2, 3\)"):
        fit([demo, other], CFG)
    with pytest.raises(InvalidDemonstrationError, match="at least 1 demonstration"):
        fit([], CFG)
    with pytest.raises(TypeError, match="demonstration 1 is a ndarray"):
        fit([demo, demo.y], CFG)
    with pytest.raises(InvalidParameterError, match="jointly by least squares"):
        fit([demo, demo], CFG, method="delta")
    renamed = Demonstration(demo.t, demo.y, names=("a", "b"))
    with pytest.raises(InvalidDemonstrationError, match="names its dimensions"):
        fit([demo, renamed], CFG)
    with pytest.raises(ZeroLengthMovementError, match="does not move"):
        fit([demo, Demonstration(demo.t, np.ones_like(demo.y))], CFG)


def test_joint_fit_equals_the_stacked_least_squares_with_velocities(truth: Primitive) -> None:
    """Grouped normal equations (demos of equal length share G) against a plain solve."""
    rng = np.random.default_rng(11)
    demos = family(truth, rng, noise=0.05, n=4)
    short = played(truth, np.zeros(2), truth.duration * 0.9, 0.05, rng)
    short = Demonstration(short.t[::2], short.y[::2])  # another sample count: its own G
    demos.append(short)
    p = fit(demos, CFG, velocity_weight=0.5)
    response = multi_response(demos, CFG, velocity=True)
    cfg = response.template.config
    from dmpjoin.dynamics import response_peak_time

    s = 0.5 * response_peak_time(cfg.alpha_z, cfg.effective_beta_z, cfg.tau)
    rows, rhs = [], []
    for i, d in enumerate(demos):
        c = 1.0 / np.sqrt(d.n_samples)
        assert response.yd_free is not None and response.velocity_gain is not None
        rows += [c * response.gain[i], c * s * response.velocity_gain[i]]
        rhs += [c * (d.y - response.y_free[i]), c * s * (d.velocity - response.yd_free[i])]
    expected, *_ = np.linalg.lstsq(np.concatenate(rows), np.concatenate(rhs), rcond=None)
    np.testing.assert_allclose(p.weights, expected, rtol=1e-7, atol=1e-7 * np.abs(expected).max())


def _recorded_samples(char: str, trim: bool) -> list[Demonstration]:
    """Three samples of ``char`` written from rest (tests/recorded.py), rest kept or trimmed."""
    from dmpjoin.handwriting import recording
    from recorded import record

    demos = []
    for seed in range(3):
        table = record(char, seed=seed, variation=0.05, rest=0.1 + 0.2 * seed)
        demo = Demonstration(table[:, 0], table[:, 1:])
        demos.append(recording.trim_rest(demo) if trim else demo)
    return demos


def _played_error(p: Primitive, demo: Demonstration) -> float:
    """RMSE of ``p`` played with the demonstration's start, goal, duration, start velocity."""
    played = p.rollout(
        dt=demo.dt,
        start=demo.y[0],
        goal=demo.y[-1],
        duration=demo.duration,
        start_velocity=demo.start_velocity,
    ).y
    n = min(len(played), demo.n_samples)
    return float(np.sqrt(np.mean(np.sum((played[:n] - demo.y[:n]) ** 2, axis=1))))


@pytest.mark.parametrize("trim", [False, True])
@pytest.mark.parametrize("char", ["n", "a", "o"])
def test_joint_fit_of_samples_from_rest_is_as_good_as_the_mean_of_single_fits(
    char: str, trim: bool
) -> None:
    """Samples that start and end at rest: the joint fit reproduces each as well as the
    mean of the per-sample fits does (the reported 25 % miss of the x-height)."""
    from recorded import X_HEIGHT

    demos = _recorded_samples(char, trim)
    cfg = ModifiedDMP(n_kernels=30, rate_unit="second")
    joint = fit(demos, cfg)
    mean = fit_distribution(demos, cfg).mean()
    for demo, reported in zip(demos, joint.info["rmse_per_demo"], strict=True):
        assert _played_error(joint, demo) == pytest.approx(reported, rel=1e-6, abs=1e-9)
        assert reported <= _played_error(mean, demo) + 0.002 * X_HEIGHT


@pytest.mark.parametrize("stretch", [1.05, 1.3, 2.0])
@pytest.mark.parametrize("char", ["n", "a"])
def test_joint_fit_of_a_resting_sample_at_two_tempos_is_the_single_fit(
    char: str, stretch: float
) -> None:
    """One recorded sample and a copy played ``stretch`` times slower are the same
    movement at two temporal scalings: the joint fit reproduces both as the single fit
    reproduces the sample."""
    demo = _recorded_samples(char, trim=True)[0]
    slow = Demonstration(
        demo.t * stretch, demo.y, demo.velocity[0] / stretch, demo.velocity[-1] / stretch
    )
    cfg = ModifiedDMP(n_kernels=30, rate_unit="second")
    single = fit(demo, cfg).info["rmse"]
    for error in fit([demo, slow], cfg).info["rmse_per_demo"]:
        assert error <= 1.05 * single
