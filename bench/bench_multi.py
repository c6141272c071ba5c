"""Several demonstrations on LASA: leave-one-out prediction, band calibration, fit cost.

Protocol (issue 11, ANCHORS.md): the 26 single-pattern LASA shapes (the four
``Multi_Models_*`` left out) x 7 human demonstrations. For each shape and each
demonstration k: learn from the other 6, predict k from its own start, goal and
duration; RMSE in mm against it on a common 200-sample normalised time grid (linear
interpolation). Medians over the 182 cases. In the same run:

- dmpjoin ``fit(demos)`` (joint least squares, 50 kernels), rolled out with
  ``rollout(start, goal, duration)``;
- dmpjoin ``fit_distribution(demos)``: the mean of ``band(0.95, start, goal, duration)``,
  the fraction of the held-out samples inside the band (both dimensions) and its mean
  width (mean over time and dimensions of ``upper - lower``); the same with
  ``shrinkage_target="banded"``;
- the same fit after aligning the 6 demonstrations in time by dynamic time warping
  (``dtaidistance``, if installed) to the one closest to their mean duration, each
  warped demonstration resampled to its own duration;
- movement_primitives 0.9.1 ProMP, 20 weights per dimension, learned on the 6 on a
  normalised time grid and conditioned on the held-out start (t=0) and goal (t=1); its
  95 % band as mean +- 1.96 sd per dimension;
- movement_primitives DMP, 50 weights, on the mean of the 6 time-normalised
  demonstrations (1000 samples over their mean duration), played with the held-out start,
  goal and duration (``configure``, ``execution_time_``) at the held-out's sample interval
  (``dt_``), the step every dmpjoin rollout here gets (the issue's 2.94 mm comes back
  with a 200-sample mean played at its own, 5x coarser step: ``bench_multi_study.py``);
- dmpjoin single-demonstration fit (50 kernels) on that mean, rolled out the same way.

Fit cost: ``fit`` of 7 demonstrations x 1000 samples, 50 kernels, against one
single-demonstration fit, interleaved rounds, the minimum of each.

Run: ``make bench-multi`` (or ``python bench/bench_multi.py [--quick]``); writes
``bench/results_multi.json`` and prints a Markdown table.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

from dmpjoin import Demonstration, ModifiedDMP, fit, fit_distribution
from dmpjoin.datasets import LASA_N_DEMOS, lasa_shapes

GRID = np.linspace(0.0, 1.0, 200)
N_KERNELS = 50


def on_grid(t: np.ndarray, y: np.ndarray, grid: np.ndarray = GRID) -> np.ndarray:
    """``y`` sampled at normalised times ``grid`` (``t`` mapped onto [0, 1])."""
    x = (t - t[0]) / (t[-1] - t[0])
    return np.stack([np.interp(grid, x, y[:, j]) for j in range(y.shape[1])], axis=1)


def rmse(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.sqrt(np.mean(np.sum((a - b) ** 2, axis=1))))


def mean_demo(train: list[Demonstration], n_samples: int = 1000) -> Demonstration:
    """The mean of the time-normalised demonstrations, ``n_samples`` over the mean duration."""
    grid = np.linspace(0.0, 1.0, n_samples)
    y = np.mean([on_grid(d.t, d.y, grid) for d in train], axis=0)
    duration = float(np.mean([d.duration for d in train]))
    return Demonstration(grid * duration, y)


def dtw_aligned(train: list[Demonstration]) -> list[Demonstration] | None:
    """Each demonstration warped onto the time of a reference by DTW, else None."""
    try:
        from dtaidistance import dtw_ndim
    except ImportError:
        return None
    durations = np.array([d.duration for d in train])
    ref = train[int(np.argmin(np.abs(durations - durations.mean())))]
    aligned = []
    for demo in train:
        path = np.array(dtw_ndim.warping_path(np.array(ref.y), np.array(demo.y), use_c=True))
        # for every reference sample, the mean of the demonstration's samples matched to it
        sums = np.zeros_like(ref.y)
        counts = np.zeros(ref.n_samples)
        np.add.at(sums, path[:, 0], demo.y[path[:, 1]])
        np.add.at(counts, path[:, 0], 1.0)
        y = sums / counts[:, None]
        y[0], y[-1] = demo.y[0], demo.y[-1]
        t = np.linspace(0.0, demo.duration, ref.n_samples)
        aligned.append(Demonstration(t, y))
    return aligned


def band_case(dist: Any, held: Demonstration) -> tuple[float, float, float]:
    """RMSE of the conditioned band's mean, the held-out samples inside it, its width."""
    band = dist.band(0.95, start=held.y[0], goal=held.y[-1], duration=held.duration, dt=held.dt)
    error = rmse(on_grid(band.t, band.mean), on_grid(held.t, held.y))
    lower = on_grid(band.t, band.lower, (held.t - held.t[0]) / held.duration)
    upper = on_grid(band.t, band.upper, (held.t - held.t[0]) / held.duration)
    inside = np.all((held.y >= lower) & (held.y <= upper), axis=1)
    return error, float(np.mean(inside)), float(np.mean(band.upper - band.lower))


def promp_case(train: list[Demonstration], held: Demonstration) -> tuple[float, float]:
    """movement_primitives ProMP: RMSE and band coverage of the held-out demonstration."""
    from movement_primitives.promp import ProMP

    grid = np.linspace(0.0, 1.0, 200)
    ys = np.array([on_grid(d.t, d.y, grid) for d in train])
    ts = np.tile(grid, (len(train), 1))
    promp = ProMP(n_dims=2, n_weights_per_dim=20)
    promp.imitate(ts, ys)
    promp = promp.condition_position(held.y[0], t=0.0, t_max=1.0)
    promp = promp.condition_position(held.y[-1], t=1.0, t_max=1.0)
    mean = promp.mean_trajectory(grid)
    sd = np.sqrt(np.maximum(promp.var_trajectory(grid), 0.0))
    target = on_grid(held.t, held.y)
    inside = np.all(np.abs(target - mean) <= 1.959963984540054 * sd, axis=1)
    return rmse(mean, target), float(np.mean(inside))


def mp_dmp_on_mean(mean: Demonstration, held: Demonstration, own_step: bool = False) -> float:
    """movement_primitives DMP on ``mean``, played with the held-out start, goal, duration.

    Played at the held-out demonstration's sample interval (as every dmpjoin rollout
    here), or with ``own_step`` at ``mean``'s (``bench_multi_study.py``'s protocol check).
    """
    from movement_primitives.dmp import DMP

    t0 = mean.t - mean.t[0]
    dmp = DMP(2, execution_time=float(t0[-1]), dt=float(t0[1]), n_weights_per_dim=N_KERNELS)
    dmp.imitate(t0, mean.y)
    dmp.configure(start_y=held.y[0], goal_y=held.y[-1])
    dmp.execution_time_ = held.duration
    if not own_step:
        dmp.dt_ = held.dt
    t, y = dmp.open_loop()
    return rmse(on_grid(np.asarray(t), np.asarray(y)), on_grid(held.t, held.y))


def dmpjoin_rollout_rmse(p: Any, held: Demonstration) -> float:
    tr = p.rollout(start=held.y[0], goal=held.y[-1], duration=held.duration, dt=held.dt)
    return rmse(on_grid(tr.t, tr.y), on_grid(held.t, held.y))


def loo(shapes: list[list[Demonstration]], names: list[str]) -> dict[str, Any]:
    cfg = ModifiedDMP(n_kernels=N_KERNELS)
    rows: dict[str, list[float]] = {
        k: []
        for k in (
            "joint",
            "dist_mean",
            "coverage",
            "width",
            "banded_mean",
            "banded_coverage",
            "banded_width",
            "dtw",
            "promp",
            "promp_coverage",
            "mp_mean",
            "single_mean",
        )
    }
    for name, demos in zip(names, shapes, strict=True):
        for k, held in enumerate(demos):
            train = [d for i, d in enumerate(demos) if i != k]
            rows["joint"].append(dmpjoin_rollout_rmse(fit(train, cfg), held))
            for prefix, target_kind in (("", "diagonal"), ("banded_", "banded")):
                dist = fit_distribution(train, cfg, shrinkage_target=target_kind)  # type: ignore[arg-type]
                error, coverage, width = band_case(dist, held)
                rows["dist_mean" if not prefix else "banded_mean"].append(error)
                rows[prefix + "coverage"].append(coverage)
                rows[prefix + "width"].append(width)
            aligned = dtw_aligned(train)
            if aligned is not None:
                rows["dtw"].append(dmpjoin_rollout_rmse(fit(aligned, cfg), held))
            try:
                e, c = promp_case(train, held)
                rows["promp"].append(e)
                rows["promp_coverage"].append(c)
                mean = mean_demo(train)
                rows["mp_mean"].append(mp_dmp_on_mean(mean, held))
            except ImportError:
                mean = mean_demo(train)
            rows["single_mean"].append(dmpjoin_rollout_rmse(fit(mean, cfg), held))
        print(
            f"{name:18s} joint {np.median(rows['joint'][-7:]):5.2f} "
            f"dist {np.median(rows['dist_mean'][-7:]):5.2f} "
            f"cover {np.median(rows['coverage'][-7:]):4.2f}",
            file=sys.stderr,
            flush=True,
        )
    return {k: v for k, v in rows.items() if v}


def fit_cost(demos: list[Demonstration], rounds: int) -> dict[str, float]:
    cfg = ModifiedDMP(n_kernels=N_KERNELS)
    fit(demos, cfg), fit(demos[0], cfg)  # warm up
    several, single = np.inf, np.inf
    for _ in range(rounds):
        t0 = time.perf_counter()
        fit(demos, cfg)
        several = min(several, time.perf_counter() - t0)
        t0 = time.perf_counter()
        fit(demos[0], cfg)
        single = min(single, time.perf_counter() - t0)
    return {"several_ms": 1e3 * several, "single_ms": 1e3 * single, "ratio": several / single}


def stats(values: list[float]) -> dict[str, float]:
    a = np.asarray(values)
    return {
        "median": float(np.median(a)),
        "mean": float(np.mean(a)),
        "p90": float(np.percentile(a, 90)),
        "n": int(a.size),
    }


def table(results: dict[str, Any]) -> str:
    labels = {
        "joint": "dmpjoin fit(6 demos), 50 kernels",
        "dist_mean": "dmpjoin fit_distribution, conditioned band mean",
        "banded_mean": "dmpjoin fit_distribution(shrinkage_target='banded'), same",
        "dtw": "dmpjoin fit(6 demos) after DTW alignment",
        "promp": "movement_primitives ProMP, 20 weights/dim, conditioned",
        "mp_mean": "movement_primitives DMP, 50 weights, on the mean",
        "single_mean": "dmpjoin single fit (50 kernels) on the mean",
    }
    lines = ["| system | median RMSE mm | mean | p90 |", "|---|---|---|---|"]
    for key, label in labels.items():
        if key in results["loo"]:
            s = results["loo"][key]
            lines.append(f"| {label} | {s['median']:.2f} | {s['mean']:.2f} | {s['p90']:.2f} |")
    loo_stats = results["loo"]
    lines.append("")
    lines.append(
        f"Band(0.95) conditioned on start, goal and duration holds the held-out demonstration "
        f"at a median {100 * loo_stats['coverage']['median']:.0f} % of its samples "
        f"(mean width {loo_stats['width']['mean']:.2f} mm)"
        + (
            f"; ProMP's: {100 * loo_stats['promp_coverage']['median']:.0f} %."
            if "promp_coverage" in loo_stats
            else "."
        )
    )
    if "banded_coverage" in loo_stats:
        lines.append(
            f"With shrinkage_target='banded': median "
            f"{100 * loo_stats['banded_coverage']['median']:.0f} % "
            f"(mean width {loo_stats['banded_width']['mean']:.2f} mm)."
        )
    cost = results["fit_cost"]
    lines.append(
        f"fit of 7 demonstrations x 1000 samples, 50 kernels: {cost['several_ms']:.1f} ms, "
        f"{cost['ratio']:.2f} x one single fit ({cost['single_ms']:.1f} ms)."
    )
    return "\n".join(lines)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--quick", action="store_true", help="5 shapes only")
    parser.add_argument(
        "-o", "--output", default=str(Path(__file__).with_name("results_multi.json"))
    )
    args = parser.parse_args()
    by_demo = [lasa_shapes(i) for i in range(LASA_N_DEMOS)]
    names = [name for name, _, _ in by_demo[0] if not name.startswith("Multi_Models")]
    index = {name: i for i, (name, _, _) in enumerate(by_demo[0])}
    if args.quick:
        names = names[:5]
    shapes = [[Demonstration(d[index[n]][1], d[index[n]][2]) for d in by_demo] for n in names]
    rows = loo(shapes, names)
    results = {
        "protocol": "LASA 26 single-pattern shapes x 7, leave-one-out, 200-sample normalised grid",
        "shapes": names,
        "loo": {k: stats(v) for k, v in rows.items()},
        "fit_cost": fit_cost(shapes[0], rounds=30),
    }
    Path(args.output).write_text(json.dumps(results, indent=1) + "\n")
    print(table(results))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
