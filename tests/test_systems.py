"""Goal functions and gates (Eqs. 3, 4, 7, 8, 20) against tests/reference.py."""

from __future__ import annotations

import itertools

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

import reference
from dmpjoin import systems
from strategies import seeds, taus


@settings(max_examples=60, deadline=None, derandomize=True)
@given(seed=seeds, m=st.integers(min_value=1, max_value=8), dims=st.integers(1, 3), tau=taus)
def test_piecewise_linear_goal_equals_the_reference(seed, m, dims, tau) -> None:
    rng = np.random.default_rng(seed)
    durations = rng.uniform(0.05, 1.0, m)
    starts, goals = rng.normal(size=(m, dims)), rng.normal(size=(m, dims))
    t = np.sort(rng.uniform(-0.2, tau * durations.sum() + 0.5, 300))
    got = systems.piecewise_linear_goal(t, durations, starts, goals, tau)
    expected = reference.piecewise_linear_goal(t, durations, starts, goals, tau)
    np.testing.assert_allclose(got, expected, rtol=0, atol=1e-12)


@settings(max_examples=60, deadline=None, derandomize=True)
@given(
    seed=seeds,
    duration=st.floats(0.1, 5.0),
    steepness=st.floats(0.5, 2000.0),
    tau=taus,
)
def test_sigmoid_gate_equals_the_reference(seed, duration, steepness, tau) -> None:
    t = np.random.default_rng(seed).uniform(-1.0, 3 * tau * duration, 200)
    got = systems.sigmoid_gate(t, duration, steepness, tau)
    expected = reference.sigmoid_gate(t, duration, steepness, tau)
    np.testing.assert_allclose(got, expected, rtol=1e-13, atol=1e-300)
    middle = systems.sigmoid_gate(np.array([tau * duration]), duration, steepness, tau)[0]
    assert abs(middle - 0.5) < 1e-12


def test_phase_and_delayed_goal_equal_the_reference() -> None:
    t = np.linspace(0, 3, 50)
    np.testing.assert_allclose(
        systems.exponential_decay(t, 2.0, 1.5), reference.exponential_phase(t, 2.0, 1.5), rtol=1e-15
    )
    s, g = np.array([1.0, -2.0]), np.array([3.0, 0.5])
    np.testing.assert_allclose(
        systems.delayed_goal(t, s, g, 4.0, 0.7),
        reference.delayed_goal(t, s, g, 4.0, 0.7),
        rtol=1e-14,
    )


@settings(max_examples=60, deadline=None, derandomize=True)
@given(
    seed=seeds,
    m=st.integers(min_value=1, max_value=40),
    dims=st.integers(1, 3),
    tau=taus,
    n_blocks=st.integers(min_value=1, max_value=30),
)
def test_the_goal_in_blocks_of_the_segments_they_reach_is_the_whole_goal(
    seed, m, dims, tau, n_blocks
) -> None:
    rng = np.random.default_rng(seed)
    durations = rng.uniform(0.05, 1.0, m)
    starts, goals = rng.normal(size=(m, dims)), rng.normal(size=(m, dims))
    ends = np.cumsum(durations)
    # samples exactly at segment ends too (they belong to the segment that ends there)
    t = np.sort(np.concatenate([rng.uniform(0, tau * ends[-1] + 0.3, 400), tau * ends]))
    whole = systems.piecewise_linear_goal(t, durations, starts, goals, tau)
    cuts = np.unique(np.concatenate([[0, t.shape[0]], rng.integers(1, t.shape[0], n_blocks)]))
    for a, b in itertools.pairwise(cuts):
        near = systems.reached_segments(ends, t[a] / tau, t[b - 1] / tau)
        part = systems.piecewise_linear_goal(
            t[a:b], durations[near], starts[near], goals[near], tau, segment_ends=ends[near]
        )
        if m > 1:  # the same operations on the same numbers
            np.testing.assert_array_equal(part, whole[a:b])
        else:  # the whole goal took the one-segment branch (x * (1 / T) for x / T)
            np.testing.assert_allclose(part, whole[a:b], rtol=0, atol=1e-15)
