"""Print the competitors' figures on LASA (medians over shapes) beside ANCHORS.md's.

Usage::

    python bench/check_others.py [--shapes N] [--repeats R] [--no-long]

``--shapes`` takes the first N shapes (sorted by name; default all 30), ``--repeats`` is
the number of timing repeats (minimum reported; default 3), ``--no-long`` skips the
1e5-step rollout costs. Absolute times drift from run to run and machine to machine;
compare ratios measured in the same run.
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Callable
from typing import Any

import numpy as np

from dmpjoin.datasets import lasa_shapes
from others import (
    mp_backends,
    mp_fit_ms,
    mp_reproduce,
    mp_rollout_cost,
    mp_simple_join,
    mp_step_cost,
    pydmps_reproduce,
    pydmps_rollout_cost,
    pydmps_simple_join,
)

Demo = tuple[str, np.ndarray, np.ndarray]


def _mp(kind: str, integrator: str) -> Callable[..., dict[str, Any]]:
    """``mp_reproduce`` with its DMP class and integrator fixed: ``call(t, y, n, repeats)``."""
    return lambda t, y, n, r: mp_reproduce(t, y, n, kind, integrator, r)


# (label, kernels, call, ANCHORS: rmse median, rmse max, end error, fit ms, rollout ms)
REPRODUCTION: list[tuple[str, int, Callable[..., dict[str, Any]], tuple[float, ...]]] = [
    ("mp DMP, euler-cython", 15, _mp("DMP", "euler-cython"), (0.182, 0.891, 0.194, 11, 142)),
    ("mp DMP, rk4-cython", 15, _mp("DMP", "rk4-cython"), (0.208, 0.867, 0.185, 11, 75)),
    (
        "mp DMPWithFinalVelocity",
        15,
        _mp("DMPWithFinalVelocity", "euler"),
        (0.148, 1.293, 0.215, 26, 417),
    ),
    ("pydmps", 15, pydmps_reproduce, (4.374, 8.474, 4.185, 44, 35)),
    ("mp DMP, euler-cython", 50, _mp("DMP", "euler-cython"), (0.040, 0.885, 0.016, 13, 147)),
    (
        "mp DMPWithFinalVelocity",
        50,
        _mp("DMPWithFinalVelocity", "euler"),
        (0.043, 0.182, 0.039, 28, 423),
    ),
    ("pydmps", 50, pydmps_reproduce, (1.337, 2.873, 1.035, 46, 35)),
]

# (label, kernels, call, ANCHORS: junction error, speed ratio, joined rmse)
JOINING: list[tuple[str, int, Callable[..., dict[str, Any]], tuple[float, ...]]] = [
    ("mp DMP", 15, lambda t, y, n: mp_simple_join(t, y, n, "DMP"), (0.27, 0.06, 0.43)),
    ("mp DMP", 50, lambda t, y, n: mp_simple_join(t, y, n, "DMP"), (0.01, 0.06, 0.38)),
    (
        "mp DMPWithFinalVelocity",
        15,
        lambda t, y, n: mp_simple_join(t, y, n, "DMPWithFinalVelocity"),
        (0.03, 0.29, 0.08),
    ),
    (
        "  same, end velocity handed over",
        15,
        lambda t, y, n: mp_simple_join(t, y, n, "DMPWithFinalVelocity", hand_over_velocity=True),
        (0.03, 1.02, 4.01),
    ),
    ("pydmps", 50, pydmps_simple_join, (0.49, 0.16, 0.60)),
]

# (label, call(n_steps, repeats), ANCHORS µs/step at 1e3, 1e4, 1e5)
COST: list[tuple[str, Callable[[int, int], float], tuple[float, ...]]] = [
    (
        "mp euler-cython",
        lambda n, r: mp_rollout_cost(50, n, "euler-cython", r),
        (39, 43, 45),
    ),
    ("mp rk4-cython", lambda n, r: mp_rollout_cost(50, n, "rk4-cython", r), (78, 79, 79)),
    ("pydmps", lambda n, r: pydmps_rollout_cost(50, n, r), (35, 35, 36)),
]


def _reproduction(shapes: list[Demo], repeats: int) -> None:
    print("## Reproduction of one demonstration (ours | ANCHORS.md)")
    print(
        "| system | kernels | RMSE mm median / max | ANCHORS | end error mm | ANCHORS "
        "| fit ms | ANCHORS | imitate ms | rollout ms | ANCHORS |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for label, n, call, ref in REPRODUCTION:
        rows = [call(t, y, n, repeats) for _, t, y in shapes]
        rmse = np.array([r["rmse_mm"] for r in rows])
        end = np.median([r["end_error_mm"] for r in rows])
        fit = np.median([r["fit_ms"] for r in rows])
        roll = np.median([r["rollout_ms"] for r in rows])
        if label.startswith("mp"):
            kind = "DMP" if "DMP," in label else "DMPWithFinalVelocity"
            imitate = f"{np.median([mp_fit_ms(t, y, n, kind, repeats) for _, t, y in shapes]):.1f}"
        else:
            imitate = "-"
        print(
            f"| {label} | {n} | {np.median(rmse):.3f} / {rmse.max():.3f} | {ref[0]:.3f} / "
            f"{ref[1]:.3f} | {end:.3f} | {ref[2]:.3f} | {fit:.1f} | {ref[3]:g} | {imitate} "
            f"| {roll:.1f} | {ref[4]:g} |"
        )


def _joining(shapes: list[Demo]) -> None:
    print("\n## Simple joining, split at the middle sample (ours | ANCHORS.md)")
    print(
        "| system | kernels | junction error mm | ANCHORS | lowest speed / demo speed "
        "| ANCHORS | joined RMSE mm | ANCHORS |"
    )
    print("|---|---|---|---|---|---|---|---|")
    for label, n, call, ref in JOINING:
        rows = [call(t, y, n) for _, t, y in shapes]
        med = [np.median([r[k] for r in rows]) for k in ("junction_error_mm", "speed_ratio")]
        rmse = np.median([r["joined_rmse_mm"] for r in rows])
        print(
            f"| {label} | {n} | {med[0]:.3f} | {ref[0]:.2f} | {med[1]:.3f} | {ref[1]:.2f} "
            f"| {rmse:.3f} | {ref[2]:.2f} |"
        )


def _cost(repeats: int, long: bool) -> None:
    steps = [1_000, 10_000] + ([100_000] if long else [])
    print("\n## Rollout cost (2-D, 50 kernels), µs per step (ours | ANCHORS.md)")
    print("| system | " + " | ".join(f"{n:.0e} steps | ANCHORS" for n in steps) + " |")
    print("|---|" + "---|---|" * len(steps))
    for label, call, ref in COST:
        cells = [
            f"{call(n, repeats if n <= 10_000 else 1):.1f} | {r:g}"
            for n, r in zip(steps, ref, strict=False)
        ]
        print(f"| {label} | " + " | ".join(cells) + " |")
    rk4 = mp_step_cost(50, 1000, "rk4-cython", repeats)
    euler = mp_step_cost(50, 1000, "euler-cython", repeats)
    print(f"\nDMP.step, 50 kernels, µs per call: rk4-cython {rk4:.1f}, euler-cython {euler:.1f}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--shapes", type=int, default=30)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--no-long", action="store_true")
    args = parser.parse_args()

    start = time.perf_counter()
    shapes = lasa_shapes()[: args.shapes]
    backends = mp_backends()
    print(
        f"LASA: {len(shapes)} shapes, first demonstration, {len(shapes[0][1])} samples; "
        f"movement_primitives compiled={backends['compiled']} default={backends['default']}\n"
    )
    _reproduction(shapes, args.repeats)
    _joining(shapes)
    _cost(args.repeats, not args.no_long)
    print(f"\nelapsed {time.perf_counter() - start:.1f} s")


if __name__ == "__main__":
    main()
