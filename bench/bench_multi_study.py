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
   diagonal and the banded shrinkage target; kernel counts 30 and 20. Conditioning
   strength: the unshrunk sample covariance (``shrinkage=0``), and that replaced by a
   probabilistic PCA of rank ``PPCA_RANKS`` (low rank plus isotropic noise on the
   correlations). Locality:
   the training demonstrations' mean weighted by a Gaussian kernel on the distance of
   their start to the held-out start (``BANDWIDTHS`` in units of the starts' RMS spread),
   the bandwidth also chosen from ``CV_BANDWIDTHS`` by leave-one-out inside the 6 (least
   summed squared error), alone and averaged with the conditioned ``fit_distribution``.
4. **Shape and timing apart (registration).** The 6 are registered to a common phase:
   each gets a monotone piecewise-linear warp (``N_PIECES`` pieces, increments
   ``exp(a_k)``, a ridge ``WARP_PENALTY`` on ``a`` towards the identity) fitted by least
   squares against a template, the template the mean of the registered shapes, three
   rounds. Predictors: the template played at the mean warp; the template averaged over
   the 6 warps (the mean of all 36 shape x warp combinations); the 6 warps' parameters
   regressed on log duration (ridge 2 on standardised log duration); ``fit_distribution``
   of the 6 retimed to a fraction ``c`` of their own warp (``c = 1`` their own timing,
   ``c = 0`` the mean warp), ``c`` in {0, 0.5, 1} chosen for each case by leave-one-out
   inside the 6 training demonstrations (never on the held-out one); the means of that,
   of the conditioned ``fit_distribution`` and of the start-weighted mean with the
   template at the mean warp or with each other (ensembles, equal weights).
5. **Bounds.** A timing oracle (the template played at the held-out demonstration's own
   warp, registered to it: uses what the protocol hides) and the bootstrap standard error
   of the default's median (cases resampled).
6. **Protocol check.** movement_primitives' DMP on the mean of the 6 as in
   ``bench_multi.py`` (the mean on 1000 samples, played at the held-out's step) and on a
   200-sample mean played at that mean's own step (about D/199).
7. **Could any covariate predict the timing, given far more data?** The held-out warp's
   deviation from the mean warp regressed on its standardised log duration and start
   offset (``FEATURES``) across the *other* 25 shapes (leave one shape out; the protocol
   itself allows only the 6): the fraction of that deviation's variance explained and the
   RMSE of the template played at the predicted warp.

Every hyper-parameter is either fixed before the run or chosen by leave-one-out inside
the 6 training demonstrations; rows that list several fixed values (bandwidths, ranks,
fractions) show the spread, and the best of them judged on the held-out cases is an
optimistic figure, not a result.

Stopping points (start/goal errors) are ramped out linearly in normalised time for the
predictors that are not primitives.

Run: ``python bench/bench_multi_study.py [--quick]`` (about 5 min on a shared 2-core
machine); prints a Markdown table.
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
from typing import Any

import numpy as np
from scipy.optimize import least_squares

from bench_multi import GRID, mean_demo, mp_dmp_on_mean, on_grid, rmse
from dmpjoin import Demonstration, ModifiedDMP, fit_distribution
from dmpjoin.datasets import LASA_N_DEMOS, lasa_shapes

FINE = np.linspace(0.0, 1.0, 1000)
N_PIECES = 8
WARP_PENALTY = 0.1
RETIME = (0.0, 0.5, 1.0)
BANDWIDTHS = (0.5, 1.0, 2.0)
#: candidates of the inner cross-validation of the bandwidth (inf: equal weights)
CV_BANDWIDTHS = (0.75, 1.0, 1.5, 2.0, 3.0, np.inf)
PPCA_RANKS = (1, 2)
#: held-out features of section 7: standardised log duration, start offset from the
#: training starts' mean (norm, and along the template's first direction), in units of
#: the training starts' RMS spread
FEATURES = {"log duration": [0], "start offset": [1, 2], "all three": [0, 1, 2]}
DEFAULT = "frame 0 (DMP), diagonal, 50 kernels"
ENSEMBLE = "ensemble: fit_distribution and the start-weighted mean, bandwidth by inner CV"


def ramp(m: np.ndarray, start: np.ndarray, goal: np.ndarray) -> np.ndarray:
    """``m`` on GRID with its start and goal errors ramped out linearly in time."""
    return m + (1 - GRID)[:, None] * (start - m[0]) + GRID[:, None] * (goal - m[-1])


def ramp_mean(train: list[np.ndarray], start: np.ndarray, goal: np.ndarray) -> np.ndarray:
    """The mean on the grid with its start and goal errors ramped out linearly in time."""
    return ramp(np.mean(train, axis=0), start, goal)


def read(y: np.ndarray, x: np.ndarray, grid: np.ndarray = FINE) -> np.ndarray:
    """``y`` sampled on ``grid`` read at normalised times ``x``."""
    return np.stack([np.interp(x, grid, y[:, j]) for j in range(y.shape[1])], axis=1)


def warp(a: np.ndarray, phase: np.ndarray) -> np.ndarray:
    """Normalised time at each phase: monotone piecewise linear, increments ``exp(a)``."""
    knots = np.concatenate([[0.0], np.cumsum(np.exp(a))])
    return np.interp(phase, np.linspace(0.0, 1.0, a.size + 1), knots / knots[-1])


def phase_of(a: np.ndarray, u: np.ndarray) -> np.ndarray:
    """The inverse of :func:`warp`: the phase at normalised times ``u``."""
    return np.interp(u, warp(a, GRID), GRID)


def fit_warp(y: np.ndarray, template: np.ndarray, a0: np.ndarray) -> np.ndarray:
    """Warp parameters taking ``y`` (on FINE) onto ``template`` (on GRID), least squares."""
    scale = np.sqrt(np.mean(np.sum((template - template.mean(axis=0)) ** 2, axis=1)))
    norm = scale * np.sqrt(GRID.size)

    def residual(a: np.ndarray) -> np.ndarray:
        misfit = (read(y, warp(a, GRID)) - template).ravel() / norm
        return np.concatenate([misfit, WARP_PENALTY * a])

    return np.asarray(least_squares(residual, a0, method="lm").x)


def register(ys: list[np.ndarray], rounds: int = 3) -> tuple[np.ndarray, np.ndarray]:
    """Template (on GRID) and warp parameters (n, N_PIECES) of demonstrations on FINE."""
    params = np.zeros((len(ys), N_PIECES))
    template = np.mean([read(y, GRID) for y in ys], axis=0)
    for _ in range(rounds):
        params = np.array([fit_warp(y, template, a) for y, a in zip(ys, params, strict=True)])
        template = np.mean(
            [read(y, warp(a, GRID)) for y, a in zip(ys, params, strict=True)], axis=0
        )
    return template, params


def retimed(demos: list[Demonstration], fraction: float) -> list[Demonstration]:
    """Each demonstration read at ``fraction`` of its own warp away from the mean warp."""
    if fraction == 1.0:
        return demos
    ys = [on_grid(d.t, d.y, FINE) for d in demos]
    _, params = register(ys)
    phases = np.array([phase_of(a, FINE) for a in params])
    mean = phases.mean(axis=0)
    out = []
    for demo, y, a, phase in zip(demos, ys, params, phases, strict=True):
        z = read(y, warp(a, np.clip(mean + fraction * (phase - mean), 0.0, 1.0)))
        z[0], z[-1] = y[0], y[-1]
        out.append(Demonstration(FINE * demo.duration, z))
    return out


def conditioned(demos: list[Demonstration], held: Demonstration) -> np.ndarray:
    """``fit_distribution``'s band mean for ``held``'s start, goal and duration, on GRID."""
    dist = fit_distribution(demos, ModifiedDMP(n_kernels=50))
    band = dist.band(0.95, start=held.y[0], goal=held.y[-1], duration=held.duration, dt=held.dt)
    return on_grid(band.t, band.mean)


def inner_fraction(train: list[Demonstration]) -> float:
    """The RETIME fraction with the lowest mean leave-one-out RMSE inside ``train``."""
    errors = np.zeros(len(RETIME))
    for k, inner in enumerate(train):
        rest = [d for i, d in enumerate(train) if i != k]
        target = on_grid(inner.t, inner.y)
        for j, fraction in enumerate(RETIME):
            errors[j] += rmse(conditioned(retimed(rest, fraction), inner), target)
    return RETIME[int(np.argmin(errors))]


def start_weights(train: list[Demonstration], start: np.ndarray, bandwidth: float) -> np.ndarray:
    """Gaussian kernel weights of ``train`` by the distance of their starts to ``start``.

    ``bandwidth`` in units of the RMS spread of the training starts; ``inf``: equal weights.
    """
    starts = np.array([d.y[0] for d in train])
    spread = float(np.sqrt(np.mean(np.sum((starts - starts.mean(axis=0)) ** 2, axis=1))))
    if not np.isfinite(bandwidth) or spread == 0.0:
        return np.full(len(train), 1.0 / len(train))
    d2 = np.sum((starts - start) ** 2, axis=1) / (bandwidth * spread) ** 2
    w = np.exp(-0.5 * (d2 - d2.min()))
    return np.asarray(w / w.sum())


def kernel_mean(
    train: list[Demonstration], start: np.ndarray, goal: np.ndarray, bandwidth: float
) -> np.ndarray:
    """The start-weighted mean of ``train`` on GRID, start and goal errors ramped out."""
    grids = np.array([on_grid(d.t, d.y) for d in train])
    return ramp(np.einsum("i,iud->ud", start_weights(train, start, bandwidth), grids), start, goal)


def inner_bandwidth(train: list[Demonstration]) -> float:
    """The CV_BANDWIDTHS entry with the lowest leave-one-out squared error inside ``train``."""
    errors = np.zeros(len(CV_BANDWIDTHS))
    for k, inner in enumerate(train):
        rest = [d for i, d in enumerate(train) if i != k]
        target = on_grid(inner.t, inner.y)
        for j, h in enumerate(CV_BANDWIDTHS):
            errors[j] += rmse(kernel_mean(rest, inner.y[0], inner.y[-1], h), target) ** 2
    return CV_BANDWIDTHS[int(np.argmin(errors))]


def ppca_covariance(dist: Any, rank: int) -> np.ndarray:
    """``dist``'s sample covariance (its shrinkage undone) replaced by a probabilistic PCA.

    On the correlations: the ``rank`` leading eigenvectors with their eigenvalues less the
    noise, the noise the mean of the remaining eigenvalues; scaled back by the standard
    deviations.
    """
    cov = np.asarray(dist.covariance)
    sd = np.sqrt(np.diag(cov))
    sample = cov / (1.0 - dist.shrinkage)
    sample[np.diag_indices_from(sample)] = np.diag(cov)
    scale = np.where(sd > 0, sd, 1.0)
    values, vectors = np.linalg.eigh(sample / np.outer(scale, scale))
    values, vectors = values[::-1], vectors[:, ::-1]
    noise = float(np.sum(values[rank:]) / (values.size - rank))
    corr = (vectors[:, :rank] * (values[:rank] - noise)) @ vectors[:, :rank].T
    corr += noise * np.eye(values.size)
    out = corr * np.outer(sd, sd)
    return np.asarray(0.5 * (out + out.T))


def registration_case(
    train: list[Demonstration], held: Demonstration
) -> tuple[dict[str, float], dict[str, Any]]:
    """Sections 4 to 7 of the module docstring for one case, and its pooled-timing record."""
    target = on_grid(held.t, held.y)
    s, g = held.y[0], held.y[-1]
    default = conditioned(train, held)
    dist = fit_distribution(train, ModifiedDMP(n_kernels=50))
    unshrunk = fit_distribution(train, ModifiedDMP(n_kernels=50), shrinkage=0.0)
    band = unshrunk.band(0.95, start=s, goal=g, duration=held.duration, dt=held.dt)
    ppca = {
        "sample covariance, no shrinkage, conditioned": rmse(on_grid(band.t, band.mean), target)
    }
    for rank in PPCA_RANKS:
        factor = dataclasses.replace(dist, covariance=ppca_covariance(dist, rank))
        band = factor.band(0.95, start=s, goal=g, duration=held.duration, dt=held.dt)
        ppca[f"probabilistic PCA covariance, rank {rank}, conditioned"] = rmse(
            on_grid(band.t, band.mean), target
        )
    kernel = {
        f"start-weighted mean, bandwidth {h:g}": rmse(kernel_mean(train, s, g, h), target)
        for h in BANDWIDTHS
    }
    at_one = kernel_mean(train, s, g, 1.0)
    local = kernel_mean(train, s, g, inner_bandwidth(train))
    template, params = register([on_grid(d.t, d.y, FINE) for d in train])
    phases = np.array([phase_of(a, GRID) for a in params])
    at_mean = ramp(read(template, phases.mean(axis=0), GRID), s, g)
    combos = ramp(np.mean([read(template, p, GRID) for p in phases], axis=0), s, g)
    logd = np.log([d.duration for d in train])
    z = (logd - logd.mean()) / logd.std()
    slope = z @ (params - params.mean(axis=0)) / (z @ z + 2.0)
    z_held = (np.log(held.duration) - logd.mean()) / logd.std()
    by_duration = params.mean(axis=0) + z_held * slope
    regressed = ramp(read(template, phase_of(by_duration, GRID), GRID), s, g)
    fraction = inner_fraction(train)
    chosen = conditioned(retimed(train, fraction), held)
    own = fit_warp(on_grid(held.t, held.y, FINE), template, np.zeros(N_PIECES))
    oracle = ramp(read(template, phase_of(own, GRID), GRID), s, g)
    mean200 = mean_demo(train, n_samples=GRID.size)
    starts = np.array([d.y[0] for d in train])
    spread = np.sqrt(np.mean(np.sum((starts - starts.mean(axis=0)) ** 2, axis=1)))
    offset = s - starts.mean(axis=0)
    direction = template[10] - template[0]
    record = {
        "template": template,
        "mean_phase": phases.mean(axis=0),
        "own_phase": phase_of(own, GRID),
        "start": s,
        "goal": g,
        "target": target,
        "features": np.array(
            [
                z_held,
                np.linalg.norm(offset) / spread,
                offset @ direction / np.linalg.norm(direction) / spread,
            ]
        ),
    }
    return {
        **ppca,
        **kernel,
        "start-weighted mean, bandwidth by inner CV": rmse(local, target),
        ENSEMBLE: rmse(0.5 * (default + local), target),
        "ensemble: fit_distribution and the template at the mean warp": rmse(
            0.5 * (default + at_mean), target
        ),
        "ensemble: fit_distribution and the start-weighted mean (bandwidth 1)": rmse(
            0.5 * (default + at_one), target
        ),
        "registered: template at the mean warp": rmse(at_mean, target),
        "registered: template over the 6 warps (36 combinations)": rmse(combos, target),
        "registered: warps regressed on log duration": rmse(regressed, target),
        "registered: fit_distribution retimed, fraction by inner CV": rmse(chosen, target),
        "registered: inner-CV fraction chosen [value]": fraction,
        "ensemble: retimed (inner CV) and template at the mean warp": rmse(
            0.5 * (chosen + at_mean), target
        ),
        "oracle: template at the held-out's own warp": rmse(oracle, target),
        "mp DMP on the mean (bench_multi)": mp_dmp_on_mean(mean_demo(train), held),
        "mp DMP on a 200-sample mean at its own step": mp_dmp_on_mean(mean200, held, own_step=True),
    }, record


def pooled_timing(records: list[dict[str, Any]]) -> tuple[dict[str, list[float]], dict[str, float]]:
    """Section 7: the held-out warp's deviation from the mean warp regressed on FEATURES
    across the other shapes (leave one shape out), with the fraction of its variance that
    the regression explains."""
    shape = np.array([r["shape"] for r in records])
    x = np.array([r["features"] for r in records])
    deviation = np.array([r["own_phase"] - r["mean_phase"] for r in records])
    rows: dict[str, list[float]] = {}
    explained: dict[str, float] = {}
    for name, columns in FEATURES.items():
        key = f"timing regressed across shapes on {name}"
        rows[key] = []
        residual = total = 0.0
        for left_out in np.unique(shape):
            fit_rows = shape != left_out
            design = np.c_[np.ones(fit_rows.sum()), x[fit_rows][:, columns]]
            coef = np.linalg.lstsq(design, deviation[fit_rows], rcond=None)[0]
            for i in np.flatnonzero(~fit_rows):
                r = records[i]
                predicted = np.r_[1.0, x[i, columns]] @ coef
                residual += float(np.sum((deviation[i] - predicted) ** 2))
                total += float(np.sum(deviation[i] ** 2))
                phase = np.clip(r["mean_phase"] + predicted, 0.0, 1.0)
                path = ramp(read(r["template"], phase, GRID), r["start"], r["goal"])
                rows[key].append(rmse(path, r["target"]))
        explained[key] = 1.0 - residual / total
    return rows, explained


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


def study(shapes: list[list[Demonstration]]) -> tuple[dict[str, list[float]], dict[str, float]]:
    variants: list[tuple[str, float, str, int]] = [
        (DEFAULT, 0.0, "diagonal", 50),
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
    records: list[dict[str, Any]] = []
    for number, demos in enumerate(shapes):
        for k, held in enumerate(demos):
            train = [d for i, d in enumerate(demos) if i != k]
            target = on_grid(held.t, held.y)
            s, g = held.y[0], held.y[-1]
            grids = [on_grid(d.t, d.y) for d in train]
            mean = ramp_mean(grids, s, g)
            rows["ramp mean: RMSE"].append(rmse(mean, target))
            rows["ramp mean: nearest-point"].append(nearest_rmse(mean, target))
            for beta in betas:
                reread = [
                    on_grid(d.t, d.y, np.clip(GRID * (held.duration / d.duration) ** beta, 0, 1))
                    for d in train
                ]
                rows[f"time read at u (D_k/D_i)^{beta:g}"].append(
                    rmse(ramp_mean(reread, s, g), target)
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
            values, record = registration_case(train, held)
            for key, value in values.items():
                rows.setdefault(key, []).append(value)
            record["shape"] = number
            records.append(record)
        print(f"{len(rows['ramp mean: RMSE'])} cases", file=sys.stderr, flush=True)
    pooled, explained = pooled_timing(records)
    return {**rows, **pooled}, explained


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
    rows, explained = study(shapes)
    print("| predictor | median RMSE mm (coverage: median %) | mean |\n|---|---|---|")
    for name, values in rows.items():
        a = np.asarray(values)
        if name.endswith("[coverage]"):
            print(f"| {name} | {100 * np.median(a):.0f} % | |")
        elif name.endswith("[value]"):
            counts = {v: int(np.sum(a == v)) for v in RETIME}
            print(f"| {name} | {counts} | |")
        else:
            print(f"| {name} | {np.median(a):.3f} | {np.mean(a):.3f} |")
    ours = np.asarray(rows[DEFAULT])
    other = np.asarray(rows["mp DMP on the mean (bench_multi)"])
    rng = np.random.default_rng(0)
    draws = rng.integers(0, ours.size, size=(2000, ours.size))
    medians = np.median(ours[draws], axis=1)
    ratios = medians / np.median(other[draws], axis=1)
    print(
        f"\nBootstrap over cases (2000 draws): median of the default {np.median(ours):.3f} mm, "
        f"standard error {medians.std():.3f} mm; ratio to mp DMP on the mean "
        f"{np.median(ours) / np.median(other):.3f}, 95 % interval "
        f"[{np.percentile(ratios, 2.5):.3f}, {np.percentile(ratios, 97.5):.3f}]."
    )
    best = np.asarray(rows[ENSEMBLE])
    difference = best - ours
    print(
        f"{ENSEMBLE}: {np.median(best):.3f} mm, {np.median(best) / np.median(other):.3f} x mp "
        f"DMP; paired against the default {difference.mean():+.3f} +- "
        f"{difference.std(ddof=1) / np.sqrt(difference.size):.3f} mm (mean, standard error)."
    )
    for key, fraction in explained.items():
        print(f"{key}: {100 * fraction:.1f} % of the held-out warp's deviation explained.")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
