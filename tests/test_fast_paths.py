"""The fast paths agree with the general ones: uniform tiles, blocked recurrence, chunks.

Each fast path computes the same mathematical object as a slower, simpler one; these tests
compare them on inputs chosen to reach their edges (grids that do not divide into tiles,
offsets, clipped tails, singular steps), with tolerances from the arithmetic: rounding of
the expanded exponent (~1e-13), of the block products (~1e-13 of the state), or the band
truncation (kernels below exp(-BAND^2 / 2) of their peak, about 2e-10).
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.special import expit, softmax

from dmpjoin import (
    Demonstration,
    ModifiedDMP,
    Primitive,
    _workspace,
    fit,
    join,
    joining,
    primitive,
    systems,
)
from dmpjoin.dynamics import discretise, simulate_rows
from dmpjoin.kernels import BAND, KernelLayout, default_sigma, modified_centres

#: Relative error of the normalised kernels left by the band (2 n exp(-BAND^2/2 + 0.26)).
BAND_ERROR = 2 * 50 * np.exp(-(BAND**2) / 2 + 0.26)


def dense_normalised(x: np.ndarray, centres: np.ndarray, sigma: float) -> np.ndarray:
    return softmax(-0.5 * ((x[:, None] - centres[None, :]) / sigma) ** 2, axis=1)


# ---------------------------------------------------------------------------- uniform tiles
@pytest.mark.parametrize("n_kernels", [2, 15, 50])
@pytest.mark.parametrize(("n_steps", "x0"), [(50, 0.0), (1000, 0.0), (777, 0.13), (20001, 0.0)])
def test_uniform_tiles_equal_the_dense_softmax(n_kernels: int, n_steps: int, x0: float) -> None:
    centres = modified_centres(n_kernels)
    sigma = default_sigma(n_kernels)
    layout = KernelLayout(centres, np.full(n_kernels, sigma))
    step = (1.0 - x0) / (n_steps - 1)
    tiles = layout.uniform_tiles(x0, step, n_steps)
    if step > 1.0 / (n_kernels - 1):
        assert tiles is None  # fewer samples than kernels: the general path
        return
    assert tiles is not None
    x = x0 + step * np.arange(n_steps)
    values = np.random.default_rng(0).normal(size=(n_kernels, 3))
    sums = tiles.weighted_sums(np.concatenate([values, np.ones((n_kernels, 1))], axis=1))
    normalised = sums[:, :3] / sums[:, 3:]
    expected = dense_normalised(x, centres, sigma) @ values
    scale = np.abs(values).max()
    np.testing.assert_allclose(normalised, expected, rtol=0, atol=BAND_ERROR * scale)
    np.testing.assert_allclose(tiles.row_sums(), sums[:, 3], rtol=1e-13)
    rows = np.empty((n_kernels, n_steps))
    tiles.scatter_rows(rows, 1.0 / tiles.row_sums())
    np.testing.assert_allclose(rows.T, dense_normalised(x, centres, sigma), rtol=0, atol=BAND_ERROR)


def test_uniform_tiles_refuse_what_they_cannot_do() -> None:
    centres = modified_centres(15)
    layout = KernelLayout(centres, np.full(15, 0.05))
    assert layout.uniform_tiles(0.0, 0.5 / 999, 1000) is not None
    assert layout.uniform_tiles(0.0, 1.0 / 999, 1001) is None  # runs past the last centre
    assert layout.uniform_tiles(-0.1, 1.0 / 999, 100) is None  # starts before the first
    joined = np.concatenate([centres * 0.4, 0.4 + centres * 0.6])
    widths = np.concatenate([np.full(15, 0.02), np.full(15, 0.03)])
    assert KernelLayout(joined, widths).uniform_tiles(0.0, 1e-4, 1000) is None
    narrow = KernelLayout(centres, np.full(15, 1e-4))  # rows would need the underflow shift
    assert narrow.uniform_tiles(0.0, 1e-4, 1000) is None


def test_rollout_forcing_equals_the_general_tiles(modified: Primitive) -> None:
    # the rollout's even grid takes the uniform tiles; forcing() on a slightly uneven copy
    # of the same times takes the general tiles
    trajectory = modified.rollout(extra_time=0.3)
    t = trajectory.t.copy()
    fast = modified.forcing(t)
    t[1:-1] += 1e-7 * modified.dt * np.sin(np.arange(t.shape[0] - 2))
    general = modified.forcing(t)
    scale = np.abs(general).max()
    np.testing.assert_allclose(fast, general, rtol=0, atol=1e-6 * scale)


def test_fitted_basis_equals_the_dense_softmax(modified: Primitive) -> None:
    t = np.arange(201) * modified.dt
    gate = modified.gate(t)
    x = t / modified.base_duration
    expected = dense_normalised(x, modified.centres, float(modified.widths[0])) * gate[:, None]
    np.testing.assert_allclose(modified.basis(t), expected, rtol=0, atol=BAND_ERROR)


# ---------------------------------------------------------------------------- the gate
def test_gate_on_sorted_times_skips_only_where_it_is_exactly_one() -> None:
    t = np.linspace(0.0, 3.0, 30001)
    for steepness in (5.0, 100.0, 1e4):
        fast = systems.sigmoid_gate(t, 2.0, steepness, 1.3, sorted_times=True)
        full = expit(-steepness * (t / 1.3 - 2.0))
        np.testing.assert_array_equal(fast, full)
        skipped = t < 1.3 * (2.0 - systems.GATE_SATURATION / steepness)
        assert np.all(full[skipped] == 1.0)  # expit itself rounds to 1 there


# ---------------------------------------------------------------------------- blocked recurrence
@pytest.mark.parametrize(("integrator", "dt"), [("exact", 0.00245), ("euler", 0.002)])
@pytest.mark.parametrize("n_steps", [2, 3, 37, 1000, 1237])
def test_blocked_recurrence_equals_the_filter(integrator: str, dt: float, n_steps: int) -> None:
    rng = np.random.default_rng(n_steps)
    disc = discretise(25.0, 6.25, 1.0, dt, integrator)
    u = rng.normal(size=(40, n_steps)) * 100
    y0, z0 = rng.normal(size=40), rng.normal(size=40)
    y_ref, z_ref = simulate_rows(disc, y0, z0, u)  # no `out`: the compiled filter
    out = (np.empty((40, n_steps)), np.empty((40, n_steps)))
    y, z = simulate_rows(disc, y0, z0, u, out=out)  # many rows: the blocked products
    assert y is out[0] and z is out[1]
    assert z_ref is not None
    np.testing.assert_allclose(y, y_ref, rtol=0, atol=1e-12 * np.abs(y_ref).max())
    np.testing.assert_allclose(z, z_ref, rtol=0, atol=1e-12 * np.abs(z_ref).max())


def test_singular_euler_step_still_agrees() -> None:
    # h alpha_z = 1 makes Phi singular: the filter then starts at k = 2
    disc = discretise(25.0, 6.25, 1.0, 1.0 / 25.0, "euler")
    rng = np.random.default_rng(3)
    u = rng.normal(size=(2, 50))
    y, z = simulate_rows(disc, np.ones(2), np.zeros(2), u)
    x = np.stack([np.ones(2), np.zeros(2)])
    for k in range(49):
        x = disc.phi @ x + np.outer(disc.g0, u[:, k]) + np.outer(disc.g1, u[:, k + 1])
    assert z is not None
    np.testing.assert_allclose(y[:, -1], x[0], rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(z[:, -1], x[1], rtol=1e-10, atol=1e-12)


# ---------------------------------------------------------------------------- scratch buffers
def test_scratch_reuses_one_buffer_per_name_and_grows() -> None:
    first = _workspace.scratch("test-buffer", (10, 4))
    again = _workspace.scratch("test-buffer", (5, 8))
    assert np.shares_memory(first, again)
    bigger = _workspace.scratch("test-buffer", (100, 4))
    assert bigger.shape == (100, 4)
    other = _workspace.scratch("another-buffer", (10, 4))
    assert not np.shares_memory(bigger, other)
    huge = _workspace.scratch("test-buffer", (_workspace.MAX_SCRATCH_ENTRIES + 1,))
    assert not np.shares_memory(huge, bigger)


def test_large_outputs_are_ordinary_arrays(monkeypatch: pytest.MonkeyPatch) -> None:
    small = _workspace.output_array((3, 4))
    assert small.shape == (3, 4) and small.flags.writeable
    monkeypatch.setattr(_workspace, "LARGE_OUTPUT_BYTES", 64)
    large = _workspace.output_array((100, 3))
    other = _workspace.output_array((100, 3))
    assert large.shape == (100, 3) and large.dtype == np.float64 and large.flags.writeable
    large[...] = 1.5
    other[...] = -2.0
    assert not np.shares_memory(large, other)
    np.testing.assert_array_equal(large.T @ np.ones(100), np.full(3, 150.0))


def test_fits_in_a_row_do_not_share_results(demo: Demonstration, long_demo: Demonstration) -> None:
    # learning uses scratch space; what it returns must not point into it
    first = fit(demo, ModifiedDMP(n_kernels=30))
    weights = first.weights.copy()
    expected = first.rollout().y.copy()
    fit(long_demo, ModifiedDMP(n_kernels=40))
    np.testing.assert_array_equal(first.weights, weights)
    np.testing.assert_array_equal(first.rollout().y, expected)


# ---------------------------------------------------------------------------- chunks
def test_refit_in_chunks_equals_one_pass(halves, monkeypatch: pytest.MonkeyPatch) -> None:
    whole = join(list(halves))
    monkeypatch.setattr(joining, "REFIT_CHUNK", 37)
    chunked = join(list(halves))
    # the two kernels at the junction share a centre, so the split of weight between them
    # is ill-conditioned (held by the ridge); the movement they make is not
    y_whole, y_chunked = whole.rollout().y, chunked.rollout().y
    np.testing.assert_allclose(y_chunked, y_whole, rtol=0, atol=1e-9 * np.abs(y_whole).max())


def test_uncached_rollout_equals_the_cached_one(modified: Primitive, monkeypatch) -> None:
    cached = modified.rollout(extra_time=0.2)
    monkeypatch.setattr(primitive, "FORCING_CACHE_STEPS", 10)  # forcing computed into u
    fresh = dataclass_copy(modified).rollout(extra_time=0.2)
    np.testing.assert_allclose(fresh.y, cached.y, rtol=0, atol=1e-12)
    np.testing.assert_allclose(fresh.ydd, cached.ydd, rtol=1e-12, atol=1e-9)


@pytest.mark.parametrize("integrator", ["exact", "euler"])
def test_long_rollout_blocks_equal_one_block(
    joined: Primitive, monkeypatch: pytest.MonkeyPatch, integrator: str
) -> None:
    whole = joined.rollout(extra_time=0.1, integrator=integrator)
    monkeypatch.setattr(primitive, "ROW_BLOCK", 64)
    monkeypatch.setattr(primitive, "FORCING_CACHE_STEPS", 10)  # as for a long sequence
    monkeypatch.setattr(_workspace, "LARGE_OUTPUT_BYTES", 0)  # outputs as memory maps
    calls = []
    streamed = primitive.Primitive._integrate_in_blocks
    monkeypatch.setattr(
        primitive.Primitive,
        "_integrate_in_blocks",
        lambda self, *args: calls.append(1) or streamed(self, *args),
    )
    blocked = dataclass_copy(joined).rollout(extra_time=0.1, integrator=integrator)
    assert calls  # the block-by-block path ran
    # other tiles hold other kernels beyond the band: the band's truncation, ~1e-11 here
    scale = np.abs(whole.y).max()
    np.testing.assert_allclose(blocked.y, whole.y, rtol=0, atol=1e-9 * scale)
    np.testing.assert_allclose(blocked.yd, whole.yd, rtol=0, atol=1e-8 * np.abs(whole.yd).max())


def test_singular_step_falls_back_from_blocks(modified: Primitive, monkeypatch) -> None:
    # Euler at h alpha_z = 1 has a singular step matrix: no filter state to carry
    dt = 1.0 / 25.0
    whole = modified.rollout(dt=dt, integrator="euler", extra_time=2.0)
    monkeypatch.setattr(primitive, "ROW_BLOCK", 8)
    monkeypatch.setattr(primitive, "FORCING_CACHE_STEPS", 4)
    fallback = dataclass_copy(modified).rollout(dt=dt, integrator="euler", extra_time=2.0)
    np.testing.assert_allclose(fallback.y, whole.y, rtol=0, atol=1e-10)


def test_derived_values_follow_new_weights(modified: Primitive) -> None:
    t = modified.rollout().t
    before = modified.forcing(t)
    doubled = modified._replace_trusted(weights=2 * modified.weights)
    np.testing.assert_allclose(doubled.forcing(t), 2 * before, rtol=1e-12, atol=1e-12)


def dataclass_copy(p: Primitive) -> Primitive:
    """The same primitive without its caches."""
    import dataclasses

    return dataclasses.replace(p)
