"""Checks at Learn: odd samples flagged and left out, every learned form rolled out and checked.

A person records each glyph a few times. One sample written with a mouse at 60 Hz, 3x
slower, or jittery, averaged in with the others, can give a form whose weights explode
(an ``o`` whose final form ended in a straight line 50 mm away). So, before a glyph's
forms are learned, each sample of its main stroke is compared with its siblings
(:func:`odd_samples`): its duration, its sample rate, its shape (after translation) and
its jitter. A sample that differs is flagged with the reason and **left out** of the
mean (never silently averaged in); at most a minority of the samples is left out (with
fewer than three samples no majority can say which one is odd, so none is).

After learning, every form of the glyph (isolated, initial, medial, final), of both
kinds of DMP, is rolled out and checked (:func:`check_form`): it stays within its
samples' extent plus ``MARGIN`` x-heights, it ends where its samples end (within
``END_TOLERANCE`` x-heights of their ends' box), and its largest weight is at most
``MAX_WEIGHT_RATIO`` times the demonstration's extent. A form whose weights are larger
is refitted with a growing ridge (``RIDGES``, :func:`dmpjoin.fit_distribution`'s
``ridge``) until they are not. A form that still fails is refused with a message naming
the glyph, the form and the sample farthest from it. What was checked is collected in a
:class:`LearnReport` (``to_dict()`` for the studio and the CLI).

Why ``MAX_WEIGHT_RATIO = 1e4``: the weights of a DMP's forcing term are in position
units times the stiffness (about alpha_z beta_z = 156 for these gains), so a healthy
form's largest weight is a few hundred times its extent. Over the built-in set's 153
forms the largest ratio is 910 (modified DMPs; median 166) and 3,342 (original DMPs,
whose forcing is scaled by the goal distance; median 1,051); recorded letters give
80-4,000. 10^4 leaves 3x headroom over the most forceful built-in letter, while the
exploded ``o`` of issue 18 had 2e7 over about 50 mm, 4e5.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..demonstration import Demonstration
from ..distribution import PrimitiveDistribution
from ..learning import fit
from ..learning_distribution import fit_distribution
from ..primitive import Primitive
from . import recording
from .letterlearn import KINDS, mean_duration, primitive_configs
from .quality import polyline_distance

#: How far (x-heights) a learned form may leave the box of its samples.
MARGIN = 0.5
#: How far (x-heights) a learned form's end may lie from the box of its samples' ends.
END_TOLERANCE = 0.1
#: Largest weight over the demonstration's extent a form may have (module doc: why).
MAX_WEIGHT_RATIO = 1e4
#: The kind of primitive whose spread (:func:`dmpjoin.fit_distribution`) a glyph keeps
#: (``Letter.distributions``: what ``write(..., variation=...)`` draws from).
SPREAD_KIND = "modified"
#: Ridges tried, in turn, on a form whose weights exceed MAX_WEIGHT_RATIO
#: (``ridge * mean(diag(G^T G))`` is added to the normal equations).
RIDGES = (1e-8, 1e-6, 1e-4, 1e-2)
#: A sample whose duration is this many times longer (or shorter) than its siblings'
#: (a person's tempo varies by some tens of percent from one writing to the next).
DURATION_RATIO = 2.0
#: A sample whose rate is this many times lower (or higher) than its siblings'.
RATE_RATIO = 2.0
#: A sample farther than this (x-heights, mean over its path) from its siblings' shape.
SHAPE_DISTANCE = 0.25
#: A sample whose jitter is this many times its siblings' and above JITTER_FLOOR.
JITTER_RATIO = 4.0
#: Jitter (x-heights, standard deviation) below which no sample is called jittery.
JITTER_FLOOR = 0.004
_SHAPE_POINTS = 64


@dataclass(frozen=True)
class SampleFlag:
    """A sample that differs from its siblings, and why it was left out.

    Parameters
    ----------
    glyph : str
        The glyph's character.
    sample : int
        The sample's index (its files ``<glyph>.<stroke>.<sample>.<ext>``).
    reasons : tuple of str
        What differs, in words with the figures (``"lasts 3.0x as long as its
        siblings (2.61 s against 0.87 s)"``).
    """

    glyph: str
    sample: int
    reasons: tuple[str, ...]

    def to_dict(self) -> dict[str, Any]:
        """Plain JSON values."""
        return {"glyph": self.glyph, "sample": self.sample, "reasons": list(self.reasons)}


@dataclass(frozen=True)
class FormCheck:
    """One learned form of a glyph, rolled out and checked against its samples.

    Parameters
    ----------
    glyph, form, kind : str
    samples : tuple of int
        The samples it was learned from.
    fit_error : float
        Mean distance of those samples from the rolled-out form, along the path
        (% of the x-height).
    overshoot : float
        How far the rollout leaves the box of its samples (x-heights; 0 inside).
    end_error : float
        How far its end lies from the box of its samples' ends (x-heights).
    weight_ratio : float
        Largest weight over the demonstration's extent (:func:`weight_ratio`).
    ridge : float
        The ridge of its fit (0 unless its weights had to be conditioned).
    worst_sample : int
        The sample farthest from it.
    problem : str or None
        Why it is refused, None when it passes.
    """

    glyph: str
    form: str
    kind: str
    samples: tuple[int, ...]
    fit_error: float
    overshoot: float
    end_error: float
    weight_ratio: float
    ridge: float = 0.0
    worst_sample: int = 0
    problem: str | None = None

    @property
    def ok(self) -> bool:
        return self.problem is None

    def to_dict(self) -> dict[str, Any]:
        """Plain JSON values."""
        return {
            "glyph": self.glyph,
            "form": self.form,
            "kind": self.kind,
            "samples": list(self.samples),
            "fit_error": round(self.fit_error, 4),
            "overshoot": round(self.overshoot, 4),
            "end_error": round(self.end_error, 4),
            "weight_ratio": round(self.weight_ratio, 1),
            "ridge": self.ridge,
            "worst_sample": self.worst_sample,
            "ok": self.ok,
            "problem": self.problem,
        }


@dataclass
class LearnReport:
    """What Learn checked: the samples left out, every form's figures, the refusals.

    Parameters
    ----------
    flags : list of SampleFlag
    forms : list of FormCheck
    refused : list of Refusal
        Glyphs that could not be learned (:class:`~dmpjoin.handwriting.letterfolder.Refusal`).
    """

    flags: list[SampleFlag] = field(default_factory=list)
    forms: list[FormCheck] = field(default_factory=list)
    refused: list[Any] = field(default_factory=list)

    def to_dict(self) -> dict[str, Any]:
        """Plain JSON values: ``{"flags": [...], "forms": [...], "refused": [...]}``."""
        return {
            "flags": [f.to_dict() for f in self.flags],
            "forms": [f.to_dict() for f in self.forms],
            "refused": [r.as_dict() for r in self.refused],
        }

    def lines(self) -> list[str]:
        """The report as text lines: flagged samples, then the worst form of each glyph."""
        out = [
            f"glyph {f.glyph!r} sample {f.sample} left out: {'; '.join(f.reasons)}"
            for f in self.flags
        ]
        worst: dict[str, FormCheck] = {}
        for check in self.forms:
            if check.kind != "modified":
                continue
            if check.glyph not in worst or check.fit_error > worst[check.glyph].fit_error:
                worst[check.glyph] = check
        for glyph, check in sorted(worst.items()):
            ridge = f", ridge {check.ridge:g}" if check.ridge else ""
            out.append(
                f"glyph {glyph!r}: worst form {check.form}, fit error {check.fit_error:.2f} % "
                f"of the x-height, overshoot {check.overshoot:.2f} x-height{ridge}"
            )
        return out


def _shape(demo: Demonstration) -> np.ndarray:
    """The path at ``_SHAPE_POINTS`` points evenly spaced by arc length, centred."""
    steps = np.linalg.norm(np.diff(demo.y, axis=0), axis=1)
    s = np.concatenate([[0.0], np.cumsum(steps)])
    grid = np.linspace(0.0, s[-1], _SHAPE_POINTS) if s[-1] > 0 else np.zeros(_SHAPE_POINTS)
    points = np.column_stack([np.interp(grid, s, demo.y[:, k]) for k in range(2)])
    return points - points.mean(axis=0)


def _outlier(values: np.ndarray, k: int, ratio: float) -> float | None:
    """``values[k]`` over the median of the others when outside [1/ratio, ratio]."""
    others = float(np.median(np.delete(values, k)))
    if others <= 0:
        return None
    r = float(values[k]) / others
    return r if (r > ratio or r < 1.0 / ratio) else None


def odd_samples(
    mains: Sequence[Demonstration],
    x_height: float,
    glyph: str = "?",
    jitter: Sequence[float] | None = None,
) -> list[SampleFlag]:
    """The samples of a glyph's main stroke that differ from their siblings.

    Parameters
    ----------
    mains : sequence of Demonstration
        Sample ``k`` of the main stroke, at-rest ends trimmed, as recorded (not slowed).
    x_height : float
        In the samples' units.
    glyph : str
        For the flags.
    jitter : sequence of float, optional
        Each sample's jitter as recorded (units; trimming smooths it), default that of
        ``mains``.

    Returns
    -------
    list of SampleFlag
        At most ``(n - 1) // 2`` of the ``n`` samples (the most deviant ones): a
        majority always stays, and with fewer than three samples none is flagged.
    """
    n = len(mains)
    if n < 3:
        return []
    durations = np.array([d.duration for d in mains])
    rates = np.array([(d.n_samples - 1) / d.duration if d.duration > 0 else 0.0 for d in mains])
    shapes = np.stack([_shape(d) for d in mains])
    levels = [recording.noise_level(d) for d in mains] if jitter is None else jitter
    noise = np.asarray(levels, dtype=float) / x_height
    found: list[tuple[float, SampleFlag]] = []
    for k in range(n):
        reasons: list[str] = []
        score = 0.0
        others = np.delete(np.arange(n), k)
        r = _outlier(durations, k, DURATION_RATIO)
        if r is not None:
            reasons.append(
                f"lasts {r:.1f}x as long as its siblings "
                f"({durations[k]:.2f} s against {np.median(durations[others]):.2f} s)"
            )
            score += abs(np.log(r))
        r = _outlier(rates, k, RATE_RATIO)
        if r is not None:
            reasons.append(
                f"recorded at {rates[k]:.0f} Hz, its siblings at {np.median(rates[others]):.0f} Hz"
            )
            score += abs(np.log(r))
        distance = float(
            np.linalg.norm(shapes[k] - np.median(shapes[others], axis=0), axis=1).mean()
        )
        if distance / x_height > SHAPE_DISTANCE:
            reasons.append(f"its shape lies {distance / x_height:.2f} x-heights from its siblings'")
            score += distance / x_height / SHAPE_DISTANCE
        usual = float(np.median(noise[others]))
        if noise[k] > JITTER_FLOOR and noise[k] > JITTER_RATIO * usual:
            reasons.append(f"jitters by {noise[k]:.3f} x-heights, its siblings by {usual:.3f}")
            score += float(np.log(noise[k] / max(usual, 1e-12)))
        if reasons:
            found.append((score, SampleFlag(glyph, k, tuple(reasons))))
    found.sort(key=lambda item: -item[0])
    return sorted((flag for _, flag in found[: (n - 1) // 2]), key=lambda f: f.sample)


def weight_ratio(primitive: Primitive, demos: Sequence[Demonstration]) -> float:
    """Largest absolute weight over the demonstrations' extent (largest side of their
    box): see the module doc for the bound :data:`MAX_WEIGHT_RATIO`."""
    points = np.concatenate([d.y for d in demos])
    extent = float(np.ptp(points, axis=0).max())
    return float(np.abs(primitive.weights).max()) / max(extent, 1e-12)


def check_form(
    glyph: str,
    form: str,
    kind: str,
    primitive: Primitive,
    demos: Sequence[Demonstration],
    samples: Sequence[int],
    x_height: float,
    ridge: float = 0.0,
) -> FormCheck:
    """Roll ``primitive`` out and check it against the pieces it was learned from.

    Parameters
    ----------
    demos : sequence of Demonstration
        The form's piece of each sample it was learned from (same units as the form).
    samples : sequence of int
        Their sample indices (for the message).
    x_height : float
        In the form's units.

    Returns
    -------
    FormCheck
        Its ``problem`` names the glyph, form, kind and the sample farthest from the
        rollout when the form leaves its samples' box by more than :data:`MARGIN`, ends
        more than :data:`END_TOLERANCE` from their ends, or has weights above
        :data:`MAX_WEIGHT_RATIO` times their extent.
    """
    y = primitive.rollout().y
    points = np.concatenate([d.y for d in demos])
    low, high = points.min(axis=0), points.max(axis=0)
    outside = np.maximum(low - y, 0.0) + np.maximum(y - high, 0.0)
    overshoot = float(np.linalg.norm(outside, axis=1).max()) / x_height
    ends = np.array([d.y[-1] for d in demos])
    end_out = np.maximum(ends.min(axis=0) - y[-1], 0.0) + np.maximum(y[-1] - ends.max(axis=0), 0.0)
    end_error = float(np.linalg.norm(end_out)) / x_height
    per_sample = [float(polyline_distance(d.y, y).mean()) / x_height for d in demos]
    ratio = weight_ratio(primitive, demos)
    worst = samples[int(np.argmax(per_sample))]
    problems = []
    if overshoot > MARGIN:
        problems.append(
            f"leaves its samples' extent by {overshoot:.2f} x-heights (at most {MARGIN:g})"
        )
    if end_error > END_TOLERANCE:
        problems.append(
            f"ends {end_error:.2f} x-heights from where its samples end (at most {END_TOLERANCE:g})"
        )
    if ratio > MAX_WEIGHT_RATIO:
        problems.append(f"has weights {ratio:.3g} times its extent (at most {MAX_WEIGHT_RATIO:g})")
    problem = (
        f"glyph {glyph!r}, form {form} ({kind} DMP) {' and '.join(problems)}; "
        f"farthest sample: {worst} (re-record it)"
        if problems
        else None
    )
    return FormCheck(
        glyph,
        form,
        kind,
        tuple(samples),
        100.0 * float(np.mean(per_sample)),
        overshoot,
        end_error,
        ratio,
        ridge,
        worst,
        problem,
    )


def learn_samples(
    demos: list[Demonstration], kernel_rate: float, ridge: float = 0.0
) -> tuple[dict[str, Primitive], PrimitiveDistribution | None]:
    """Every kind of primitive of one stroke, and its modified DMP's distribution.

    One sample: :func:`~dmpjoin.handwriting.letterlearn.learn_primitives`. Several: each
    kind's :func:`dmpjoin.fit_distribution` over the samples, with the configuration
    for their mean duration (:func:`~dmpjoin.handwriting.letterlearn.primitive_configs`),
    and its mean (each sample fitted alone, then averaged in parameter space: every
    sample is reproduced to the fit's accuracy, and so is their mean shape). ``ridge``
    conditions the fits (:data:`~dmpjoin.handwriting.learncheck.RIDGES`). Only the
    modified DMP's spread is kept: the other kinds' covariance is not shrunk (their
    Schäfer-Strimmer estimate is not needed), which leaves their mean as it is.
    """
    configs = primitive_configs(mean_duration(demos), KINDS, kernel_rate)
    if len(demos) == 1:
        return {kind: fit(demos[0], c, ridge=ridge) for kind, c in configs.items()}, None
    spread = {
        kind: fit_distribution(
            demos, c, ridge=ridge, shrinkage="auto" if kind == SPREAD_KIND else 0.0
        )
        for kind, c in configs.items()
    }
    return {kind: d.mean() for kind, d in spread.items()}, spread.get(SPREAD_KIND)


def learn_form(
    char: str,
    form: str,
    demos: list[Demonstration],
    samples: list[int],
    x_height: float,
    kernel_rate: float,
) -> tuple[dict[str, Primitive], PrimitiveDistribution | None, list[FormCheck]]:
    """:func:`learn_samples` of one form, rolled out and checked
    (:func:`~dmpjoin.handwriting.learncheck.check_form`); weights above
    ``MAX_WEIGHT_RATIO`` are conditioned by the next of ``RIDGES`` until they are not."""
    for ridge in (0.0, *RIDGES):
        prims, spread = learn_samples(demos, kernel_rate, ridge)
        if all(weight_ratio(p, demos) <= MAX_WEIGHT_RATIO for p in prims.values()):
            break
    checks = [
        check_form(char, form, kind, p, demos, samples, x_height, ridge)
        for kind, p in prims.items()
    ]
    return prims, spread, checks
