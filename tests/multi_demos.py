"""Demonstrations of one known movement, played several times (tests of several
demonstrations: test_learning_multi.py, test_distribution.py)."""

from __future__ import annotations

import numpy as np

from dmpjoin import Demonstration, ModifiedDMP, Primitive, fit

CFG = ModifiedDMP(n_kernels=12)


def resting_shape(n: int = 300) -> Demonstration:
    """A 2-D stroke that starts and ends at rest (minimum-jerk ramps plus a bump)."""
    t = np.linspace(0.0, 1.0, n)
    s = 10 * t**3 - 15 * t**4 + 6 * t**5
    bump = np.sin(np.pi * s) ** 2
    y = np.c_[20 * s + 4 * bump, 10 * np.sin(np.pi * s) + 3 * bump]
    return Demonstration(t, y)


def known_primitive() -> Primitive:
    """A known primitive whose rollout settles at its goal (it rests at both ends)."""
    return fit(resting_shape(), CFG, velocity_weight=1.0)


def played(
    p: Primitive, offset: np.ndarray, duration: float, noise: float, rng: np.random.Generator
) -> Demonstration:
    """``p`` translated by ``offset`` and played in ``duration`` seconds, plus noise.

    The noise is added to the inner samples: the end points are the start and goal of the
    goal function, whose errors would enter the weights by another route.
    """
    n = 300
    dt = duration / (n - 1)
    tr = p.rollout(
        dt=dt * (1 - 1e-12), start=p.start + offset, goal=p.goal + offset, duration=duration
    )
    y = np.array(tr.y)
    y[1:-1] += rng.normal(0.0, noise, y[1:-1].shape) if noise > 0 else 0.0
    return Demonstration(tr.t, y, start_velocity=tr.yd[0], end_velocity=tr.yd[-1])


def family(p: Primitive, rng: np.random.Generator, noise: float, n: int = 5) -> list[Demonstration]:
    """``n`` demonstrations with durations of geometric mean ``p.duration``."""
    factors = np.exp(np.linspace(-0.2, 0.2, n))
    return [played(p, rng.normal(0, 3, p.n_dims), p.duration * f, noise, rng) for f in factors]
