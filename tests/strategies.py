"""Hypothesis strategies for the property tests: random primitives, grids and scalings."""

from __future__ import annotations

import numpy as np
from hypothesis import strategies as st

from dmpjoin import ModifiedDMP, OriginalDMP, Primitive
from dmpjoin.kernels import default_sigma, modified_centres, phase_centres, phase_widths

seeds = st.integers(min_value=0, max_value=2**31 - 1)
n_kernels = st.integers(min_value=1, max_value=40)
n_dims = st.integers(min_value=1, max_value=3)
durations = st.floats(min_value=0.2, max_value=2.0)
taus = st.floats(min_value=0.5, max_value=2.0)
integrators = st.sampled_from(["exact", "euler"])


def modified_primitive(
    seed: int, n: int, dims: int, duration: float, sigma_ratio: float = 1.0
) -> Primitive:
    """A modified DMP with random weights, start, goal and start velocity."""
    rng = np.random.default_rng(seed)
    sigma = default_sigma(n) * sigma_ratio
    return Primitive(
        config=ModifiedDMP(n_kernels=n, sigma=sigma),
        weights=rng.normal(scale=200.0, size=(n, dims)),
        centres=modified_centres(n),
        widths=np.full(n, sigma),
        segment_durations=[duration],
        segment_starts=rng.normal(size=(1, dims)),
        segment_goals=rng.normal(size=(1, dims)),
        start_velocity=rng.normal(size=dims),
        end_velocity=np.zeros(dims),
        dt=duration / 200,
    )


def original_primitive(seed: int, n: int, dims: int, duration: float) -> Primitive:
    """An original DMP (phase kernels, delayed goal) with random weights."""
    rng = np.random.default_rng(seed)
    cfg = OriginalDMP(
        n_kernels=n, alpha_v=4.6 / duration, alpha_g=4.6 / duration, rate_unit="second"
    )
    centres = phase_centres(n, cfg.alpha_v, duration)
    return Primitive(
        config=cfg,
        weights=rng.normal(scale=200.0, size=(n, dims)),
        centres=centres,
        widths=phase_widths(centres, None),
        segment_durations=[duration],
        segment_starts=rng.normal(size=(1, dims)),
        segment_goals=rng.normal(size=(1, dims)),
        start_velocity=rng.normal(size=dims),
        end_velocity=np.zeros(dims),
        dt=duration / 200,
    )


def scale(p: Primitive) -> float:
    """Size of a primitive's positions: the start, goal and the forcing's static response."""
    cfg = p.config
    static = float(np.abs(p.weights).max()) / (cfg.alpha_z * cfg.effective_beta_z)
    return float(np.abs(p.segment_starts).max() + np.abs(p.segment_goals).max()) + static + 1.0
