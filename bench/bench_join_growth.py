"""How join + rollout grow with the number of primitives, and what a rollout block costs.

``bench/run.py``'s ``join_costs`` workload (LASA shapes at every 3rd sample, fitted with
``ModifiedDMP()``, joined 1000 and ``--big`` at a time, then rolled out), split into the
join (with its refit) and the rollout, best of ``--repeats`` calls each; then
``Primitive.simulate`` of both joined sequences for each ``--blocks`` size (and the whole
grid as one block), interleaved, best of ``--repeats``. The target (README): join +
rollout of 1000 < 2 s with <= 12x the time for 10x the primitives. On a shared machine,
compare two versions in alternating processes. Run with
``python bench/bench_join_growth.py [--big 10000] [--repeats 3] [--cpu] [--blocks 12,15,17]``.
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Callable
from typing import Any

import numpy as np
import scipy.linalg  # noqa: F401  (loaded before the BLAS limit, as bench/run.py does)
from threadpoolctl import threadpool_limits

from dmpjoin import Demonstration, ModifiedDMP, fit, join
from dmpjoin.datasets import lasa_shapes


def best_of(fn: Callable[[], Any], repeats: int, clock: Callable[[], float]) -> float:
    """Shortest time (s) of ``repeats`` calls."""
    best = np.inf
    for _ in range(repeats):
        start = clock()
        fn()
        best = min(best, clock() - start)
    return float(best)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--big", type=int, default=10000)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--cpu", action="store_true", help="process time instead of wall")
    parser.add_argument("--blocks", default="", help="log2 block sizes, e.g. 12,15,17")
    args = parser.parse_args()
    threadpool_limits(limits=1, user_api="blas")
    clock = time.process_time if args.cpu else time.perf_counter
    library = [fit(Demonstration(t[::3], y[::3]), ModifiedDMP()) for _, t, y in lasa_shapes()]
    joined = {}
    costs: dict[str, float] = {}
    for count in (1000, args.big):
        sequence = [library[i % len(library)] for i in range(count)]
        costs[f"join_rollout_{count}"] = best_of(
            lambda s=sequence: join(s).rollout(), args.repeats, clock
        )
        joined[count] = join(sequence)
        costs[f"join_{count}"] = best_of(lambda s=sequence: join(s), args.repeats, clock)
        costs[f"rollout_{count}"] = best_of(joined[count].rollout, args.repeats, clock)
    for name in ("join_rollout", "join", "rollout"):
        costs[f"{name}_growth"] = costs[f"{name}_{args.big}"] / costs[f"{name}_1000"]
    print(" ".join(f"{key}={value:.4g}" for key, value in costs.items()))
    if args.blocks:
        for count, p in joined.items():
            t = p.rollout().t
            z0 = p.config.tau * p.start_velocity
            sizes = [1 << int(b) for b in args.blocks.split(",")] + [t.shape[0]]
            best = dict.fromkeys(sizes, np.inf)
            for _ in range(args.repeats):  # interleaved: a burst of load hits every size
                for size in sizes:
                    start = clock()
                    p.simulate(t, 1.0, z0, block=size)
                    best[size] = min(best[size], clock() - start)
            row = " ".join(
                f"{'whole' if size == t.shape[0] else f'2^{size.bit_length() - 1}'}={cost:.4g}"
                for size, cost in best.items()
            )
            print(f"simulate {count} primitives ({t.shape[0]} samples): {row}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
