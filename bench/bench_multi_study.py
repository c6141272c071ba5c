"""Why the leave-one-out RMSE of several demonstrations stops where it does (LASA).

Same protocol as ``bench_multi.py`` (26 single-pattern shapes x 7 demonstrations, learn
from 6, predict the 7th from its own start, goal and duration, RMSE on a 200-sample
normalised time grid, medians over 182 cases). Measured here:

1. **Where the error is.** For the 6 demonstrations' time-normalised mean, moved to the
   held-out start and goal by a linear ramp: its RMSE against the held-out demonstration,
   and the RMSE of the distance from each held-out sample to the *nearest* point of the
   predicted path (a timing-free spatial error). The difference is timing.
2. **Is the timing predictable from the duration?** The 6 demonstrations read at
   normalised time ``u (D_k / D_i)^beta`` (``beta = 0``: normalised time, 1: absolute
   time from the start).
3. **Is the shape predictable from the start and goal beyond the DMP's own answer?**
   ``fit_distribution`` conditioned on the held-out start, goal and duration, after each
   training demonstration is expressed in the held-out start-goal frame to a fraction
   ``alpha`` (the similarity taking its start-goal vector to the held-out one, raised to
   ``alpha``: 0 translation only, as the DMP; 1 full rotation and scale), each with the
   diagonal and the banded shrinkage target; kernel counts 30 and 20.

Run: ``python bench/bench_multi_study.py [--quick]``; prints a Markdown table.
"""

from __future__ import annotations

import argparse
import sys
from typing import Any

import numpy as np

from bench_multi import GRID, on_grid, rmse
from dmpjoin import Demonstration, ModifiedDMP, fit_distribution
from dmpjoin.datasets import LASA_N_DEMOS, lasa_shapes


def ramp_mean(train: list[np.ndarray], start: np.ndarray, goal: np.ndarray) -> np.ndarray:
    """The mean on the grid with its start and goal errors ramped out linearly in time."""
    m = np.mean(train, axis=0)
    return m + (1 - GRID)[:, None] * (start - m[0]) + GRID[:, None] * (goal - m[-1])


def nearest_rmse(path: np.ndarray, target: np.ndarray) -> float:
    """RMSE of the distance from each target sample to the nearest point of ``path``."""
    dense = np.linspace(0.0, 1.0, 2000)
    points = np.stack([np.interp(dense, GRID, path[:, j]) for j in range(path.shape[1])], 1)
    d2 = ((target[:, None, :] - points[None]) ** 2).sum(-1).min(axis=1)
    return float(np.sqrt(np.mean(d2)))


def partial_similarity(a: np.ndarray, b: np.ndarray, alpha: float) -> np.ndarray:
    """The 2-D similarity taking vector ``a`` to ``b``, raised to ``alpha`` (a 2 x 2 matrix)."""
    r = complex(b[0], b[1]) / complex(a[0], a[1])
    ra = abs(r) ** alpha * np.exp(1j * alpha * np.angle(r))
    return np.array([[ra.real, -ra.imag], [ra.imag, ra.real]])


def in_frame(
    demo: Demonstration, start: np.ndarray, goal: np.ndarray, alpha: float
) -> Demonstration:
    """``demo`` rotated and scaled about its goal towards the start-goal frame, moved to goal."""
    m = partial_similarity(demo.y[0] - demo.y[-1], start - goal, alpha)
    return Demonstration(demo.t, (demo.y - demo.y[-1]) @ m.T + goal)


def study(shapes: list[list[Demonstration]]) -> dict[str, list[float]]:
    variants: list[tuple[str, float, str, int]] = [
        ("frame 0 (DMP), diagonal, 50 kernels", 0.0, "diagonal", 50),
        ("frame 0.5, diagonal, 50 kernels", 0.5, "diagonal", 50),
        ("frame 1, diagonal, 50 kernels", 1.0, "diagonal", 50),
        ("frame 0 (DMP), banded, 50 kernels", 0.0, "banded", 50),
        ("frame 0.5, banded, 50 kernels", 0.5, "banded", 50),
        ("frame 0 (DMP), diagonal, 30 kernels", 0.0, "diagonal", 30),
        ("frame 0 (DMP), diagonal, 20 kernels", 0.0, "diagonal", 20),
    ]
    rows: dict[str, list[float]] = {"ramp mean: RMSE": [], "ramp mean: nearest-point": []}
    betas = (0.0, 0.25, 0.5, 1.0)
    for beta in betas:
        rows[f"time read at u (D_k/D_i)^{beta:g}"] = []
    for name, *_ in variants:
        rows[name] = []
        rows[name + " [coverage]"] = []
    for demos in shapes:
        for k, held in enumerate(demos):
            train = [d for i, d in enumerate(demos) if i != k]
            target = on_grid(held.t, held.y)
            s, g = held.y[0], held.y[-1]
            grids = [on_grid(d.t, d.y) for d in train]
            mean = ramp_mean(grids, s, g)
            rows["ramp mean: RMSE"].append(rmse(mean, target))
            rows["ramp mean: nearest-point"].append(nearest_rmse(mean, target))
            for beta in betas:
                read = [
                    on_grid(d.t, d.y, np.clip(GRID * (held.duration / d.duration) ** beta, 0, 1))
                    for d in train
                ]
                rows[f"time read at u (D_k/D_i)^{beta:g}"].append(
                    rmse(ramp_mean(read, s, g), target)
                )
            for name, alpha, kind, n_kernels in variants:
                moved = [in_frame(d, s, g, alpha) for d in train] if alpha else train
                dist = fit_distribution(
                    moved, ModifiedDMP(n_kernels=n_kernels), shrinkage_target=kind
                )  # type: ignore[arg-type]
                band = dist.band(0.95, start=s, goal=g, duration=held.duration, dt=held.dt)
                rows[name].append(rmse(on_grid(band.t, band.mean), target))
                x = (held.t - held.t[0]) / held.duration
                inside = (held.y >= on_grid(band.t, band.lower, x)) & (
                    held.y <= on_grid(band.t, band.upper, x)
                )
                rows[name + " [coverage]"].append(float(np.mean(np.all(inside, axis=1))))
        print(f"{len(rows['ramp mean: RMSE'])} cases", file=sys.stderr, flush=True)
    return rows


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--quick", action="store_true", help="5 shapes only")
    args = parser.parse_args()
    by_demo = [lasa_shapes(i) for i in range(LASA_N_DEMOS)]
    index = {name: i for i, (name, _, _) in enumerate(by_demo[0])}
    names = [n for n in index if not n.startswith("Multi_Models")]
    if args.quick:
        names = names[:5]
    shapes = [[Demonstration(d[index[n]][1], d[index[n]][2]) for d in by_demo] for n in names]
    rows: dict[str, Any] = study(shapes)
    print("| predictor | median RMSE mm (coverage: median %) | mean |\n|---|---|---|")
    for name, values in rows.items():
        a = np.asarray(values)
        if name.endswith("[coverage]"):
            print(f"| {name} | {100 * np.median(a):.0f} % | |")
        else:
            print(f"| {name} | {np.median(a):.3f} | {np.mean(a):.3f} |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
