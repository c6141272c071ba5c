"""Run every experiment of the paper and write the figures, ``results.json`` and ``report.md``.

:func:`run` computes (no files); :func:`reproduce` runs, draws and writes. The numbers are
checked against the paper's claims by :mod:`dmpjoin.paper.claims`.
"""

from __future__ import annotations

import json
import math
import os
import sys
import time
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .. import __version__
from .._atomic import atomic_write_text
from ..errors import InvalidParameterError
from . import claims as claims_module
from .cases import COUPLETS, LETTERS_FIG5, WORDS, couplet_cases, lasa_cases
from .experiments import (
    END_POINT_TOLERANCE,
    Case,
    Study,
    run_ablation,
    run_study,
    summarize_study,
)
from .methods import SETTINGS, ablation_methods, methods_for
from .signals import Fig1Signals, Fig2Signals, fig1_signals, fig2_signals

#: Identifies results.json files.
FORMAT = "dmpjoin-paper-results"
VERSION = 1
#: The couplet of Figs. 2 and 3.
FIG3_COUPLET = "ab"

Progress = Callable[[Iterable[Case], str], Iterable[Case]]


@dataclass(frozen=True)
class Options:
    """What to run.

    Parameters
    ----------
    couplets : tuple of str, default=COUPLETS
        The couplets of Figs. 3–4 (at least two).
    lasa : int or None, default=None
        Number of LASA shapes (None: all 30; 0: skip LASA).
    words : tuple of str, default=WORDS
        The words of Fig. 5 (empty: skip Fig. 5).
    ablation : bool, default=True
        Run the overlap ablation (paper settings to improved, one change at a time).
    speeds : tuple of float, default=(80.0, 160.0)
        Writing speeds (mm/s) at which the couplet study is repeated, to show how the
        per-sample decay rates depend on the number of samples per letter (the main
        study writes at the letter set's 40 mm/s). Empty: skip.
    figures : bool, default=True
        Draw the PNG figures.
    progress : bool, default=False
        Show tqdm progress bars on standard error.
    cache_dir : path-like, optional
        Cache directory of the built-in letter set.
    letters : LetterSet, optional
        The letter set of Fig. 5's improved column (default: the built-in set); it
        must contain the letters of the words.
    """

    couplets: tuple[str, ...] = COUPLETS
    lasa: int | None = None
    words: tuple[str, ...] = WORDS
    ablation: bool = True
    speeds: tuple[float, ...] = (80.0, 160.0)
    figures: bool = True
    progress: bool = False
    cache_dir: str | os.PathLike[str] | None = None
    letters: Any = None

    def __post_init__(self) -> None:
        if len(self.couplets) < 2:
            raise InvalidParameterError("the couplet study needs at least two couplets")
        if self.lasa is not None and (self.lasa == 1 or self.lasa < 0):
            raise InvalidParameterError(f"lasa must be None, 0 or >= 2 shapes, got {self.lasa}")


@dataclass
class Reproduction:
    """Everything computed: the studies, signals, words, results and timings."""

    options: Options
    fig1: Fig1Signals
    couplet_cases: list[Case]
    studies: dict[str, Study] = field(default_factory=dict)
    summaries: dict[str, dict[str, Any]] = field(default_factory=dict)
    fig2: dict[str, Fig2Signals] = field(default_factory=dict)
    lasa_cases: list[Case] = field(default_factory=list)
    words: Any = None
    ablation: dict[str, list[dict[str, Any]]] = field(default_factory=dict)
    sensitivity: list[dict[str, Any]] = field(default_factory=list)
    claims: list[claims_module.Claim] = field(default_factory=list)
    timings: dict[str, float] = field(default_factory=dict)
    notes: list[str] = field(default_factory=list)


def _progress_factory(enabled: bool) -> Progress:
    def wrap(items: Iterable[Case], desc: str) -> Iterable[Case]:
        from tqdm import tqdm

        return tqdm(
            items, desc=desc, disable=not enabled, leave=False, file=sys.stderr, unit="case"
        )

    return wrap


def _labelled(progress: Progress, label: str) -> Callable[[Iterable[Case]], Iterable[Case]]:
    def wrap(items: Iterable[Case]) -> Iterable[Case]:
        return progress(items, label)

    return wrap


def _study(
    reproduction: Reproduction, name: str, cases: Sequence[Case], progress: Progress
) -> None:
    for settings in SETTINGS:
        key = f"{name}/{settings}"
        study = run_study(name, settings, cases, methods_for(settings), _labelled(progress, key))
        summary = summarize_study(study)
        summary["tests"].extend(claims_module.speed_tests(study))
        reproduction.studies[key] = study
        reproduction.summaries[key] = summary
        reproduction.claims.extend(claims_module.check_claims(study, summary))


def run(options: Options | None = None) -> Reproduction:
    """Run the experiments (no files written).

    Parameters
    ----------
    options : Options, optional

    Returns
    -------
    Reproduction
    """
    options = Options() if options is None else options
    progress = _progress_factory(options.progress)
    clock = time.perf_counter()
    reproduction = Reproduction(options, fig1_signals(), couplet_cases(options.couplets))
    reproduction.timings["fig1"] = time.perf_counter() - clock

    clock = time.perf_counter()
    _study(reproduction, "couplets", reproduction.couplet_cases, progress)
    case = FIG3_COUPLET if FIG3_COUPLET in options.couplets else options.couplets[0]
    for settings in SETTINGS:
        outcome = reproduction.studies[f"couplets/{settings}"].outcome("overlap", case)
        assert outcome.fitted.joined is not None
        reproduction.fig2[settings] = fig2_signals(
            outcome.fitted.joined, kernels_per_part=[p.n_kernels for p in outcome.fitted.parts]
        )
    reproduction.timings["couplets"] = time.perf_counter() - clock

    if options.lasa != 0:
        clock = time.perf_counter()
        reproduction.lasa_cases = lasa_cases(options.lasa)
        _study(reproduction, "lasa", reproduction.lasa_cases, progress)
        reproduction.timings["lasa"] = time.perf_counter() - clock

    if options.ablation:
        clock = time.perf_counter()
        variants = ablation_methods()
        reproduction.ablation["couplets"] = run_ablation(
            reproduction.couplet_cases, variants, _labelled(progress, "ablation/couplets")
        )
        if reproduction.lasa_cases:
            reproduction.ablation["lasa"] = run_ablation(
                reproduction.lasa_cases, variants, _labelled(progress, "ablation/lasa")
            )
        reproduction.timings["ablation"] = time.perf_counter() - clock

    if options.speeds:
        clock = time.perf_counter()
        for speed in options.speeds:
            cases = couplet_cases(options.couplets, speed=speed)
            for settings in SETTINGS:
                label = f"couplets at {speed:g} mm/s/{settings}"
                study = run_study(
                    "couplets", settings, cases, methods_for(settings), _labelled(progress, label)
                )
                reproduction.sensitivity.append(sensitivity_row(study, speed))
        reproduction.timings["speed_sensitivity"] = time.perf_counter() - clock

    if options.words:
        clock = time.perf_counter()
        from .words import write_words

        reproduction.words = write_words(
            options.words, LETTERS_FIG5, cache_dir=options.cache_dir, base=options.letters
        )
        reproduction.timings["words"] = time.perf_counter() - clock
    return reproduction


def sensitivity_row(study: Study, speed: float | None) -> dict[str, Any]:
    """Means per method and the claim verdicts of a couplet study at one writing speed."""
    summary = summarize_study(study)
    summary["tests"].extend(claims_module.speed_tests(study))
    verdicts = claims_module.check_claims(study, summary)
    samples = [case.cut for case in study.cases]
    return {
        "speed_mm_s": speed,
        "settings": study.settings,
        "median_first_letter_samples": float(np.median(samples)),
        "methods": {
            key: {
                metric: summary["methods"][key][metric]
                for metric in ("d_pos", "d_vel", "speed_ratio", "rmse")
            }
            for key in summary["methods"]
        },
        "claims": {str(c.number): c.passed for c in verdicts},
    }


def _clean(value: Any) -> Any:
    """JSON-ready: numpy scalars and arrays to Python, non-finite floats to None."""
    if isinstance(value, dict):
        return {str(k): _clean(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_clean(v) for v in value]
    if isinstance(value, np.ndarray):
        return _clean(value.tolist())
    if isinstance(value, np.generic):
        return _clean(value.item())
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def _fig3_experiment(reproduction: Reproduction, settings: str, case: str) -> dict[str, Any]:
    """The single couplet of Fig. 3 in the layout of a study summary (no tests: n = 1)."""
    from ..metrics import summarize

    study = reproduction.studies[f"couplets/{settings}"]
    methods = {}
    for method in study.methods:
        outcome = study.outcome(method.key, case)
        methods[method.key] = {
            "settings": method.describe(),
            "d_pos": summarize([outcome.d_pos]),
            "d_vel": summarize([outcome.d_vel]),
            "target_speed": outcome.target_speed,
            "result_speed": outcome.result_speed,
            "end_point": {"error_at_end": outcome.end.error_at_end, "xi": outcome.end.xi},
        }
    return {"dataset": "couplet", "settings": settings, "cases": [case], "methods": methods,
            "tests": []}  # fmt: skip


def results_dict(reproduction: Reproduction, runtime: float) -> dict[str, Any]:
    """The content of results.json (see the module doc of :mod:`dmpjoin.paper`)."""
    from ..handwriting.timing import TimingModel

    options = reproduction.options
    case = FIG3_COUPLET if FIG3_COUPLET in options.couplets else options.couplets[0]
    experiments: dict[str, Any] = {
        "fig1": {
            "params": reproduction.fig1.params,
            "checks": reproduction.fig1.checks,
        }
    }
    for settings in SETTINGS:
        experiments[f"fig3/{settings}"] = _fig3_experiment(reproduction, settings, case)
    experiments.update(reproduction.summaries)
    for name, rows in reproduction.ablation.items():
        experiments[f"ablation/{name}"] = rows
    if reproduction.sensitivity:
        default = [sensitivity_row(reproduction.studies[f"couplets/{s}"], None) for s in SETTINGS]
        experiments["sensitivity/writing_speed"] = default + reproduction.sensitivity
    if reproduction.words is not None:
        experiments["fig5"] = reproduction.words.numbers
    return _clean(
        {
            "format": FORMAT,
            "version": VERSION,
            "dmpjoin_version": __version__,
            "runtime_s": runtime,
            "timings_s": reproduction.timings,
            "parameters": {
                "significance": claims_module.ALPHA,
                "test": "wilcoxon signed-rank, two-sided (dmpjoin.metrics.paired_test)",
                "end_point_tolerance_of_extent": END_POINT_TOLERANCE,
                "far_below_speed_ratio": claims_module.FAR_BELOW,
                "xi_fraction_of_T": claims_module.XI_FRACTION,
                "couplet_target": "font path of both letters timed as one movement",
                "timing_model": TimingModel().as_dict(),
                "fig3_couplet": case,
                "couplets": list(options.couplets),
                "lasa_shapes": [c.name for c in reproduction.lasa_cases],
            },
            "settings": {s: {m.key: m.describe() for m in methods_for(s)} for s in SETTINGS},
            "experiments": experiments,
            "claims": [c.as_dict() for c in reproduction.claims],
            "notes": reproduction.notes,
        }
    )


def draw(reproduction: Reproduction, out_dir: Path) -> dict[str, Path]:
    """Draw every figure into ``out_dir``; returns figure name to path."""
    from . import figures

    files: dict[str, Path] = {}
    options = reproduction.options
    case = FIG3_COUPLET if FIG3_COUPLET in options.couplets else options.couplets[0]
    files["fig1"] = figures.figure_1(reproduction.fig1, out_dir / "fig1.png")
    files["fig2"] = figures.figure_2(reproduction.fig2, out_dir / "fig2.png")
    couplet_studies = {s: reproduction.studies[f"couplets/{s}"] for s in SETTINGS}
    files["fig3"] = figures.figure_3(couplet_studies, case, out_dir / "fig3.png")
    files["fig4"] = figures.figure_4(
        {s: reproduction.summaries[f"couplets/{s}"] for s in SETTINGS},
        reproduction.couplet_cases,
        out_dir / "fig4.png",
    )
    if reproduction.lasa_cases:
        files["fig4_lasa"] = figures.figure_4(
            {s: reproduction.summaries[f"lasa/{s}"] for s in SETTINGS},
            reproduction.lasa_cases,
            out_dir / "fig4_lasa.png",
            title="LASA shapes",
            n_cols=6,
        )
    if reproduction.words is not None:
        files["fig5"] = figures.figure_5(
            reproduction.words.letters,
            reproduction.words.writings,
            out_dir / "fig5.png",
            reproduction.words.titles,
        )
    return files


def reproduce(out_dir: str | os.PathLike[str], options: Options | None = None) -> dict[str, Any]:
    """Run every experiment and write the figures, ``results.json`` and ``report.md``.

    Parameters
    ----------
    out_dir : path-like
        Created if needed; existing files of the same names are replaced atomically.
    options : Options, optional

    Returns
    -------
    dict
        The content of ``results.json``.
    """
    from .report import write_report

    start = time.perf_counter()
    target = Path(out_dir)
    created = not target.exists()
    # The folder is made only once the experiments are done, and removed again if it is
    # still empty when drawing fails or is interrupted: no empty output folder is left.
    reproduction = run(options)
    try:
        target.mkdir(parents=True, exist_ok=True)
        files: dict[str, Path] = {}
        if reproduction.options.figures:
            clock = time.perf_counter()
            files = draw(reproduction, target)
            reproduction.timings["figures"] = time.perf_counter() - clock
        runtime = time.perf_counter() - start
        results = results_dict(reproduction, runtime)
        atomic_write_text(target / "results.json", json.dumps(results, indent=1) + "\n")
        write_report(results, {k: p.name for k, p in files.items()}, target / "report.md")
    except BaseException:
        if created and target.is_dir() and not any(target.iterdir()):
            target.rmdir()
        raise
    return results
