"""Shared fixtures of the core test suite: smooth demonstrations and fitted primitives.

Everything here is deterministic (``np.random.default_rng(seed)``) and built in memory;
nothing downloads. Primitives are frozen, so session-scoped fixtures are safe to share.
"""

from __future__ import annotations

import os
import tempfile
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest

# tests never touch the user's letter cache: one temporary cache for the session
os.environ.setdefault("DMPJOIN_CACHE_DIR", tempfile.mkdtemp(prefix="dmpjoin-test-cache-"))

from dmpjoin import Demonstration, ModifiedDMP, OriginalDMP, Primitive, fit, join
from dmpjoin.handwriting import LetterSet, builtin_letters

#: Sample interval of the paper's tablet (200 Hz).
DT = 0.005


def smooth_curve(t: np.ndarray, n_dims: int, seed: int) -> np.ndarray:
    """A smooth, moving curve of shape (len(t), n_dims): a drift plus a few sinusoids.

    Every frequency is at most 1.5 oscillations per second, so 15 kernels per second
    resolve it; the drift guarantees that start and goal differ.
    """
    rng = np.random.default_rng(seed)
    s = t / t[-1]
    y = np.outer(s, rng.uniform(1.0, 3.0, n_dims))
    for _ in range(3):
        amplitude = rng.uniform(0.2, 1.0, n_dims)
        frequency = rng.uniform(0.3, 1.5, n_dims)
        phase = rng.uniform(0, 2 * np.pi, n_dims)
        y += amplitude * np.sin(2 * np.pi * frequency * t[:, None] + phase)
    return y


def make_demo(
    duration: float = 1.0, n_dims: int = 2, seed: int = 0, dt: float = DT
) -> Demonstration:
    """A smooth demonstration of ``duration`` seconds sampled every ``dt``."""
    n = round(duration / dt) + 1
    t = np.linspace(0.0, duration, n)
    return Demonstration(t, smooth_curve(t, n_dims, seed))


def extent(demo: Demonstration) -> float:
    """Largest per-dimension range of a demonstration (the size of the movement)."""
    return float(np.ptp(demo.y, axis=0).max())


@pytest.fixture(scope="session")
def demo_factory() -> Callable[..., Demonstration]:
    """``make_demo(duration=1.0, n_dims=2, seed=0, dt=DT)``: a smooth demonstration."""
    return make_demo


@pytest.fixture(scope="session")
def demo() -> Demonstration:
    """A 1-s, 2-D smooth demonstration at 200 Hz, moving at both ends."""
    return make_demo(1.0, 2, seed=1)


@pytest.fixture(scope="session")
def long_demo() -> Demonstration:
    """A 2-s, 2-D smooth demonstration, to be cut in two halves."""
    return make_demo(2.0, 2, seed=2)


@pytest.fixture(scope="session")
def modified(demo: Demonstration) -> Primitive:
    """Modified DMP, 15 kernels, least squares."""
    return fit(demo, ModifiedDMP(n_kernels=15))


@pytest.fixture(scope="session")
def original(demo: Demonstration) -> Primitive:
    """Original DMP (paper's per-sample rates), least squares."""
    return fit(demo, OriginalDMP(n_kernels=15))


@pytest.fixture(scope="session")
def halves(long_demo: Demonstration) -> tuple[Primitive, Primitive]:
    """The two halves of ``long_demo``, each learned with 50 kernels and their velocities."""
    first, second = long_demo.split(long_demo.n_samples // 2)
    config = ModifiedDMP(n_kernels=50)
    return fit(first, config, start_velocity="data"), fit(second, config, start_velocity="data")


@pytest.fixture(scope="session")
def joined(halves: tuple[Primitive, Primitive]) -> Primitive:
    """The two halves joined by overlapping kernels."""
    return join(list(halves))


# ---------------------------------------------------------------------------- handwriting
@pytest.fixture(scope="session")
def letter_cache(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """One letter cache for every handwriting test module: the set is learned once."""
    return tmp_path_factory.getbasetemp() / "dmpjoin-letter-cache"


@pytest.fixture(scope="session")
def letters(letter_cache: Path) -> LetterSet:
    """The built-in letter set, learned once per session in the temporary cache."""
    return builtin_letters(cache=letter_cache)
