"""The numbers behind the paper's Figs. 3 and 4: the joining study (the signals of Figs. 1
and 2 are :mod:`~dmpjoin.paper.signals`).

Nothing here plots. Every function returns plain arrays or frozen records; the study's
summary (:func:`summarize_study`) is JSON-ready.

The joining protocol (Section III-A, B): a continuous movement is cut at its junction,
each piece is learned separately, the pieces are joined back with each method, and the
joined movement is compared with the continuous one at the junction by Eqs. 12–14.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .._validation import FloatArray
from ..demonstration import Demonstration
from ..errors import InvalidParameterError
from ..metrics import junction_deviation, paired_test, rmse, settling_time, summarize
from ..trajectory import Trajectory
from .methods import METHOD_KEYS, FittedJoin, JoinMethod

#: Method pairs compared by paired tests, for both metrics.
PAIRS = (
    ("overlap", "simple_steep"),
    ("overlap", "simple_shallow"),
    ("simple_steep", "simple_shallow"),
)
#: The end-point accuracy epsilon of Section II-A, as a fraction of the movement's extent
#: (diagonal of its bounding box). The paper leaves epsilon open; 1 % is fixed here.
END_POINT_TOLERANCE = 0.01
#: Rollout past the end used to measure when the end point is reached, as a fraction of
#: the movement's duration (at least 0.5 s).
EXTRA_TIME_FRACTION = 0.5


# ---------------------------------------------------------------------------- joining study
@dataclass(frozen=True)
class Case:
    """A continuous movement and the sample where it is cut into two pieces.

    Parameters
    ----------
    name : str
        E.g. the couplet ``"ab"`` or the LASA shape's name.
    demo : Demonstration
        The continuous (target) movement.
    cut : int
        Index of the junction sample; it ends the first piece and starts the second
        (:meth:`Demonstration.split`).
    """

    name: str
    demo: Demonstration
    cut: int

    def __post_init__(self) -> None:
        self.demo.split(self.cut)  # validates that both pieces are long enough

    @property
    def junction_time(self) -> float:
        """Time of the junction from the movement's start (s)."""
        return float(self.demo.t[self.cut] - self.demo.t[0])

    @property
    def extent(self) -> float:
        """Diagonal of the movement's bounding box (its units)."""
        return float(np.linalg.norm(np.ptp(self.demo.y, axis=0)))

    def pieces(self) -> tuple[Demonstration, Demonstration]:
        """The two pieces (they share the junction sample and its velocity)."""
        return self.demo.split(self.cut)


@dataclass(frozen=True)
class EndPoint:
    """How the end point is reached (Section II-A: ``|g - y(t)| <= eps`` for ``t >= T + xi``).

    Attributes
    ----------
    duration : float
        T (s).
    tolerance : float
        epsilon (units).
    error_at_end : float
        ``|g - y(T)|``.
    xi : float
        Time after T from which ``|g - y| <= eps`` holds for the rest of the rollout
        (0 if it holds at T; inf if never within the rollout).
    final_error : float
        ``|g - y|`` at the end of the rollout.
    """

    duration: float
    tolerance: float
    error_at_end: float
    xi: float
    final_error: float


def end_point(
    trajectory: Trajectory, goal: FloatArray, duration: float, tolerance: float
) -> EndPoint:
    """Measure when a rollout (with time past ``duration``) reaches ``goal`` within ``tolerance``.

    Parameters
    ----------
    trajectory : Trajectory
        Rollout from 0 to beyond ``duration``.
    goal : array of shape (n_dims,)
    duration : float
        T in seconds.
    tolerance : float
        epsilon.
    """
    distance = np.linalg.norm(trajectory.y - goal, axis=1)
    at_end = float(np.interp(duration, trajectory.t, distance))
    settled = settling_time(trajectory, goal, tolerance)
    xi = max(0.0, settled - duration) if np.isfinite(settled) else float("inf")
    return EndPoint(duration, tolerance, at_end, xi, float(distance[-1]))


@dataclass(frozen=True)
class CaseOutcome:
    """One case joined by one method.

    Attributes
    ----------
    case : str
    method : str
    d_pos, d_vel : float
        Eqs. 12–14 at the junction.
    target_speed, result_speed : float
        Speeds at the junction (units/s).
    gate_at_junction : float
        The first part's gate (phase) at its end: ``exp(-alpha_v^e N)`` for the original
        DMP, 0.5 for the modified one.
    end : EndPoint
        The joined movement's end point (its goal).
    diverged : int
        Delta-rule fits that stopped on divergence.
    fit_rmse : float
        Largest training RMSE of the parts (how well each piece was learned alone).
    rmse : float
        RMSE of the whole joined movement from the target (the shape, not only the
        junction).
    fitted : FittedJoin
        The primitives and the joined trajectory (not serialised).
    """

    case: str
    method: str
    d_pos: float
    d_vel: float
    target_speed: float
    result_speed: float
    gate_at_junction: float
    end: EndPoint
    diverged: int
    fit_rmse: float
    rmse: float
    fitted: FittedJoin = field(repr=False, compare=False)


def run_case(case: Case, method: JoinMethod) -> CaseOutcome:
    """Cut ``case``, learn both pieces with ``method``, join them back and compare.

    The deviations are taken at the time of the junction of the joined movement (the
    first part's duration, equal to the target's junction time).
    """
    first, second = case.pieces()
    duration = case.demo.duration
    extra = max(EXTRA_TIME_FRACTION * duration, 0.5)
    fitted = method.join((first, second), extra_time=extra)
    trajectory = fitted.trajectory
    times = trajectory.junction_times[:1]
    deviation = junction_deviation(case.demo, trajectory, times)
    speed = float(np.interp(times[0], trajectory.t, trajectory.speed))
    part = fitted.parts[0]
    gate_end = float(part.gate(np.array([part.duration]))[0])
    goal = fitted.joined.goal if fitted.joined is not None else _simple_goal(fitted)
    end = end_point(trajectory, goal, duration, END_POINT_TOLERANCE * case.extent)
    return CaseOutcome(
        case=case.name,
        method=method.key,
        d_pos=float(deviation.d_pos[0]),
        d_vel=float(deviation.d_vel[0]),
        target_speed=float(deviation.target_speed[0]),
        result_speed=speed,
        gate_at_junction=gate_end,
        end=end,
        diverged=fitted.diverged,
        fit_rmse=max(float(p.info["rmse"]) for p in fitted.parts),
        rmse=rmse(case.demo, trajectory),
        fitted=fitted,
    )


def _simple_goal(fitted: FittedJoin) -> FloatArray:
    """Goal of the last part of a simple join, placed where the previous part ended."""
    trajectory = fitted.trajectory
    last = fitted.parts[-1]
    t_join = trajectory.junction_times[-1]
    start = np.array(
        [np.interp(t_join, trajectory.t, trajectory.y[:, d]) for d in range(trajectory.n_dims)]
    )
    return np.asarray(start + (last.goal - last.start))


@dataclass(frozen=True)
class Study:
    """Every case joined by every method of one setting.

    Attributes
    ----------
    name : str
        E.g. ``"couplets"`` or ``"lasa"``.
    settings : str
        ``"paper"`` or ``"improved"``.
    cases : tuple of Case
    methods : tuple of JoinMethod
    outcomes : dict
        ``outcomes[method_key]`` is a tuple of CaseOutcome in the order of ``cases``.
    """

    name: str
    settings: str
    cases: tuple[Case, ...]
    methods: tuple[JoinMethod, ...]
    outcomes: dict[str, tuple[CaseOutcome, ...]]

    def values(self, method: str, metric: str) -> FloatArray:
        """One metric (a CaseOutcome attribute) of one method over the cases."""
        return np.array([getattr(o, metric) for o in self.outcomes[method]], dtype=np.float64)

    def outcome(self, method: str, case: str) -> CaseOutcome:
        """The outcome of ``method`` on the case named ``case``."""
        for item in self.outcomes[method]:
            if item.case == case:
                return item
        raise KeyError(case)


def run_study(
    name: str,
    settings: str,
    cases: Sequence[Case],
    methods: Sequence[JoinMethod],
    progress: Callable[[Iterable[Case]], Iterable[Case]] | None = None,
) -> Study:
    """Run :func:`run_case` for every case and method.

    Parameters
    ----------
    name, settings : str
    cases : sequence of Case
    methods : sequence of JoinMethod
    progress : callable, optional
        Wraps the iteration over the cases (a tqdm progress bar).
    """
    if len(cases) < 2:
        raise InvalidParameterError(f"a study needs at least two cases, got {len(cases)}")
    results: dict[str, list[CaseOutcome]] = {m.key: [] for m in methods}
    iterator: Iterable[Case] = cases if progress is None else progress(cases)
    for case in iterator:
        for method in methods:
            results[method.key].append(run_case(case, method))
    return Study(
        name,
        settings,
        tuple(cases),
        tuple(methods),
        {key: tuple(items) for key, items in results.items()},
    )


def run_ablation(
    cases: Sequence[Case],
    variants: Sequence[JoinMethod],
    progress: Callable[[Iterable[Case]], Iterable[Case]] | None = None,
) -> list[dict[str, Any]]:
    """Overlap joining with one change at a time from the paper's settings to the best.

    Parameters
    ----------
    cases : sequence of Case
    variants : sequence of JoinMethod
        Overlap methods (see :func:`~dmpjoin.paper.methods.ablation_methods`).
    progress : callable, optional

    Returns
    -------
    list of dict
        Per variant ``{"label", "settings", "d_pos", "d_vel", "fit_rmse", "xi_over_T_max"}``
        (summaries as in :func:`summarize_study`).
    """
    rows: list[list[CaseOutcome]] = [[] for _ in variants]
    iterator: Iterable[Case] = cases if progress is None else progress(cases)
    for case in iterator:
        for index, variant in enumerate(variants):
            rows[index].append(run_case(case, variant))
    out = []
    for variant, outcomes in zip(variants, rows, strict=True):
        xi = [o.end.xi / o.end.duration for o in outcomes]
        out.append(
            {
                "label": variant.label,
                "settings": variant.describe(),
                "d_pos": summarize([o.d_pos for o in outcomes]),
                "d_vel": summarize([o.d_vel for o in outcomes]),
                "fit_rmse": summarize([o.fit_rmse for o in outcomes]),
                "rmse": summarize([o.rmse for o in outcomes]),
                "xi_over_T_max": float(np.max(xi)) if np.all(np.isfinite(xi)) else None,
            }
        )
    return out


def _finite(values: FloatArray) -> list[float | None]:
    return [float(v) if np.isfinite(v) else None for v in values]


def summarize_study(study: Study) -> dict[str, Any]:
    """JSON-ready summary: per method ``d_pos``, ``d_vel`` (mean, CI, values), and the tests.

    Returns
    -------
    dict
        ``{"dataset", "settings", "cases", "extent", "target_speed", "methods": {key:
        {"settings", "d_pos", "d_vel", "d_vel_relative", "result_speed",
        "speed_ratio", "gate_at_junction", "end_point", "diverged"}}, "tests": [{"a",
        "b", "metric", "statistic", "p_value", "test", "n"}, ...]}``. The tests are
        Wilcoxon signed-rank tests (two-sided) between the methods of :data:`PAIRS`.
    """
    keys = [m.key for m in study.methods]
    target_speed = study.values(keys[0], "target_speed")
    methods: dict[str, Any] = {}
    for method in study.methods:
        key = method.key
        outcomes = study.outcomes[key]
        d_vel = study.values(key, "d_vel")
        speed = study.values(key, "result_speed")
        xi = np.array([o.end.xi for o in outcomes])
        durations = np.array([o.end.duration for o in outcomes])
        methods[key] = {
            "settings": method.describe(),
            "d_pos": summarize(study.values(key, "d_pos")),
            "d_vel": summarize(d_vel),
            "d_vel_relative": summarize(d_vel / target_speed),
            "result_speed": summarize(speed),
            "speed_ratio": summarize(speed / target_speed),
            "gate_at_junction": study.values(key, "gate_at_junction").tolist(),
            "end_point": {
                "tolerance": [o.end.tolerance for o in outcomes],
                "error_at_end": [o.end.error_at_end for o in outcomes],
                "xi": _finite(xi),
                "xi_over_T": _finite(xi / durations),
                "final_error": [o.end.final_error for o in outcomes],
                "duration": durations.tolist(),
            },
            "diverged": int(sum(o.diverged for o in outcomes)),
            "fit_rmse": summarize(study.values(key, "fit_rmse")),
            "rmse": summarize(study.values(key, "rmse")),
        }
    tests = []
    for a, b in PAIRS:
        if a not in keys or b not in keys:
            continue
        for metric in ("d_pos", "d_vel"):
            result = paired_test(study.values(a, metric), study.values(b, metric))
            tests.append({"a": a, "b": b, "metric": metric, **result})
    return {
        "dataset": study.name,
        "settings": study.settings,
        "cases": [c.name for c in study.cases],
        "junction_time": [c.junction_time for c in study.cases],
        "extent": [c.extent for c in study.cases],
        "target_speed": target_speed.tolist(),
        "methods": {k: methods[k] for k in METHOD_KEYS if k in methods},
        "tests": tests,
    }
