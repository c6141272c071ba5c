"""The recurrence engine against the plain loop of tests/reference.py."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import reference
from dmpjoin.dynamics import discretise, euler_max_step
from dmpjoin.engine import BLOCK, padded_steps, run_recurrence
from dmpjoin.errors import ShapeMismatchError
from strategies import integrators, seeds, taus


@settings(max_examples=80, deadline=None, derandomize=True)
@given(
    seed=seeds,
    n_rows=st.integers(min_value=1, max_value=7),
    n_steps=st.integers(min_value=1, max_value=5 * BLOCK + 3),
    dt=st.floats(min_value=1e-4, max_value=0.05),
    tau=taus,
    integrator=integrators,
)
def test_engine_equals_the_loop(seed, n_rows, n_steps, dt, tau, integrator) -> None:
    rng = np.random.default_rng(seed)
    alpha_z = 25.0
    if integrator == "euler":  # stay inside Euler's stability bound
        dt = min(dt, 0.5 * euler_max_step(alpha_z, alpha_z / 4, tau))
    disc = discretise(alpha_z, alpha_z / 4, tau, dt, integrator)
    u = rng.normal(scale=100.0, size=(n_rows, n_steps))
    y0, z0 = rng.normal(size=n_rows), rng.normal(size=n_rows)
    y, z = run_recurrence(disc, y0, z0, u)
    step = reference.discretise(alpha_z, alpha_z / 4, tau, dt, integrator)
    y_ref, z_ref = reference.recurrence(step, y0, z0, u.T)
    # rounding of a stable linear map: a few ulps of the state's size per step
    size = 1.0 + np.abs(y_ref).max() + np.abs(z_ref).max()
    tolerance = 64 * np.finfo(float).eps * size * max(1, n_steps) ** 0.5
    np.testing.assert_allclose(y, y_ref.T, rtol=0, atol=tolerance)
    np.testing.assert_allclose(z, z_ref.T, rtol=0, atol=tolerance)
    y_only, none = run_recurrence(disc, y0, z0, u, velocity=False)
    assert none is None
    np.testing.assert_array_equal(y_only, y)
    # the inputs in the first columns of out, the positions written over them
    buffer = np.full((n_rows, padded_steps(n_steps)), np.nan)
    buffer[:, :n_steps] = u
    y_in, z_in = run_recurrence(disc, y0, z0, buffer[:, :n_steps], out=buffer)
    assert np.shares_memory(y_in, buffer)
    np.testing.assert_array_equal(y_in, y)
    np.testing.assert_array_equal(z_in, z)


def test_discretisation_matches_scipy_expm() -> None:
    for tau, dt in [(1.0, 0.001), (0.5, 0.03), (2.0, 1.0), (1.0, 50.0)]:
        ours = discretise(25.0, 6.25, tau, dt)
        ref = reference.discretise(25.0, 6.25, tau, dt, "exact")
        np.testing.assert_allclose(ours.phi, ref.phi, rtol=1e-13, atol=1e-15)
        # G0 = Gamma_a - Gamma_b cancels at huge steps: compare to the size of the terms
        size = float(np.abs(ref.g0).max() + np.abs(ref.g1).max())
        np.testing.assert_allclose(ours.g0, ref.g0, rtol=0, atol=1e-12 * size)
        np.testing.assert_allclose(ours.g1, ref.g1, rtol=0, atol=1e-12 * size)


def test_out_of_the_wrong_shape_or_layout_raises() -> None:
    disc = discretise(25.0, 6.25, 1.0, 0.01, "exact")
    u = np.zeros((3, 40))
    with pytest.raises(ShapeMismatchError, match=r"out must be C-contiguous of shape \(3, 64\)"):
        run_recurrence(disc, np.zeros(3), np.zeros(3), u, out=np.empty((3, 40)))
    with pytest.raises(ShapeMismatchError, match="out must be C-contiguous"):
        run_recurrence(disc, np.zeros(3), np.zeros(3), u, out=np.empty((64, 3)).T)
