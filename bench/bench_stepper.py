"""Stepper.step cost (us per step) on joins of many LASA primitives, and on one of 50 kernels.

Each join of ``m`` primitives has ``15 m`` kernels and ``m`` goal segments. A Stepper's
cost per step should not grow with ``m``: every ``stepper.CHUNK`` steps it evaluates the
input signal for the next chunk, and that chunk reaches only a few kernels and segments.

Run: ``.venv/bin/python bench/bench_stepper.py [--repeats 7] [--steps 5120]``. Prints one
line per primitive: best of ``repeats`` runs of ``steps`` steps from a fresh Stepper
(so every run crosses the same chunk boundaries), in microseconds per step.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from dmpjoin import Demonstration, ModifiedDMP, Primitive, Stepper, fit, join
from dmpjoin.datasets import lasa_shapes


def per_step_us(primitive: Primitive, steps: int, repeats: int) -> float:
    """Best of ``repeats`` runs of ``steps`` steps of a fresh Stepper, in us per step."""
    best = np.inf
    for _ in range(repeats):
        stepper = Stepper(primitive)
        begin = time.perf_counter()
        for _ in range(steps):
            stepper.step()
        best = min(best, time.perf_counter() - begin)
    return float(best / steps * 1e6)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=7)
    parser.add_argument("--steps", type=int, default=5120)
    parser.add_argument("--counts", type=int, nargs="+", default=[10, 100, 1000])
    args = parser.parse_args()
    shapes = lasa_shapes()
    library = [fit(Demonstration(t[::3], y[::3]), ModifiedDMP()) for _, t, y in shapes]
    _, t, y = shapes[0]
    single = fit(Demonstration(t, y), ModifiedDMP(n_kernels=50))
    rows = [("one primitive, 50 kernels", single)]
    for count in args.counts:
        joined = join([library[i % len(library)] for i in range(count)])
        rows.append((f"join of {count} ({joined.n_kernels} kernels)", joined))
    for label, primitive in rows:
        print(f"{label:36s} {per_step_us(primitive, args.steps, args.repeats):7.2f} us/step")


if __name__ == "__main__":
    main()
