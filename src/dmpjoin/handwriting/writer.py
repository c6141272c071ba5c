"""Writing text: layout, joining the letters of each word, extra strokes and pen-up travel.

:func:`write` is a pipeline of named steps: ``_check`` (every parameter and the text's
characters) -> layout (:func:`~dmpjoin.handwriting.layout.layout`: lines, words, each
letter's place) -> plan (:func:`~dmpjoin.handwriting.plan.plan`: each pen-down stroke's
primitives) -> ``_time`` (the tau of the asked speed or tempo) -> join
(:func:`~dmpjoin.handwriting.strokejoin.joined`: each stroke joined and rolled out) ->
``_pen_path`` (mm, pen-up travel, the :class:`~dmpjoin.penpath.Handwriting`). Each word
is written as follows:

* The letters of a word that join (lower-case letters) form *runs*; capitals, digits
  and punctuation stand alone and start a new stroke. Each letter of a run is taken in
  the form its place needs (initial, medial, final; isolated for a run of one), so the
  pen starts at rest, moves through every junction and stops at the end.
* Where a letter's entry is not where the previous one left off (the oval letters a, c,
  d, g, o, q and e, w start away from the connecting line), a connector primitive is
  inserted (:mod:`~dmpjoin.handwriting.connectors`).
* ``method="overlap"``: the run's primitives (letters and connectors) are joined by
  overlapping kernels (:func:`dmpjoin.join`) into one primitive and rolled out: one
  pen-down stroke. ``method="simple"``: the same primitives are joined by
  :func:`dmpjoin.join_simple` (each runs to its end, the next starts there at rest),
  the paper's baseline, with ``kind="original"`` for original DMPs.
* After the word, its extra strokes (i and j dots, t and x crossings, second strokes of
  capitals) are written, each its own pen-down stroke.
* Between strokes the pen travels up along a minimum-jerk move.

Letters are learned at the letter set's own size and speed (built-in: 10 mm x-height,
40 mm/s) and written by default at its timing's ``writing_speed`` in x-heights per
second (:func:`writing_rate`; built-in: 15 x-heights/s, 150 mm/s at 10 mm, about 1.8
letters/s), at any x-height. Writing at another x-height scales positions, and at
another speed (or ``tempo``, letters per second) scales time through tau; both are
exact for DMPs (linear system; tau is exact time scaling).
"""

from __future__ import annotations

import inspect
import itertools
import os
import warnings
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np

from .. import limits
from .._validation import FloatArray, positive_float, random_generator
from ..errors import InvalidParameterError, NoVariationWarning
from ..penpath import Handwriting, Layout, PenStroke
from ..trajectory import Trajectory
from .builtin import builtin_letters
from .connectors import TRAVEL_BASE, TRAVEL_SPEED_FACTOR, travel
from .layout import check_text
from .layout import layout as layout_text
from .layout import missing_characters as missing_characters
from .letterformat import load_letters
from .letterlearn import KINDS
from .letters import LetterSet
from .plan import Planned
from .plan import plan as plan_strokes
from .quality import count_letters
from .strokejoin import joined

METHODS = ("overlap", "simple")
#: Baseline-to-baseline distance in x-heights (the font spans 3.7 x-heights).
DEFAULT_LINE_SPACING = 4.0
#: Fastest playback of a letter set: time may run at most this many times faster than the
#: letters were learned (tau >= 1 / MAX_SPEED_UP). Beyond it a letter's stroke lasts a few
#: samples and the written text is meaningless (``tempo=1e9`` gave 0.0 s).
MAX_SPEED_UP = 50.0


def resolve_letters(
    letters: LetterSet | str | os.PathLike[str] | None,
    cache_dir: str | os.PathLike[str] | None = None,
) -> LetterSet:
    """A letter set from None (the cached built-in set), a LetterSet or a JSON path."""
    if letters is None:
        return builtin_letters(cache=cache_dir)
    if isinstance(letters, LetterSet):
        return letters
    if isinstance(letters, str | os.PathLike):
        return load_letters(letters)
    raise TypeError(f"letters must be a LetterSet, a path or None, got {type(letters).__name__}")


def writing_rate(letters: LetterSet) -> float:
    """Mean pen-down speed, in x-heights per second, at which ``letters`` are written by
    default: the timing model's ``writing_speed`` (a user set: the person's recorded
    pen speed; built-in: 15 x-heights/s, about 1.8 letters/s on lower-case text), else
    the speed the set was learned at, over the set's x-height. Unit-free, so the same
    at any x-height and for a set in any unit (mm, a tablet's units, the studio's px)."""
    writing = letters.timing.writing_speed
    return float(letters.speed if writing is None else writing) / letters.x_height


def default_speed(letters: LetterSet, x_height: float | None = None) -> float:
    """Mean pen-down speed at which ``letters`` are written by default at ``x_height``
    (mm; default the set's own x-height, in set units): :func:`writing_rate` times the
    x-height, in mm/s (set units/s)."""
    height = letters.x_height if x_height is None else x_height
    return writing_rate(letters) * height


def load_dependencies() -> None:
    """Import now what :func:`write` imports on its first connector: scipy's interpolate
    (the connectors' timing) and linalg (learning and joining them), which
    ``import dmpjoin.handwriting`` leaves out to stay light. About 0.25 s of CPU that the
    first write of a process pays otherwise; a process that writes often (the studio's
    writers, :mod:`dmpjoin.studio.workers`) calls this once at its start."""
    import scipy.interpolate
    import scipy.linalg  # noqa: F401


def _travel_time(distance: float, letters: LetterSet) -> float:
    """Seconds of a pen-up move over ``distance`` (set units) at the set's own speed."""
    return TRAVEL_BASE + distance / (TRAVEL_SPEED_FACTOR * letters.speed)


def _tempo_tau(plan: list[Planned], letters: LetterSet, n_letters: int, tempo: float) -> float:
    """The tau that writes ``plan`` (``n_letters`` letters) at ``tempo`` letters/s.

    Every duration (primitives, pen-up travel) is proportional to tau, so the time at
    tau = 1 fixes it: ``tau = n_letters / (tempo * T_1)``.
    """
    pen_down = sum(p.duration for item in plan for p in item.prims)
    pen_up = sum(
        _travel_time(float(np.linalg.norm(b.prims[0].start - a.end)), letters)
        for a, b in itertools.pairwise(plan)
    )
    return n_letters / (tempo * (pen_down + pen_up))


def _scaled(traj: Trajectory, k: float, t0: float) -> Trajectory:
    return Trajectory(traj.t + t0, traj.y * k, traj.yd * k, traj.ydd * k, traj.junction_times + t0)


def _pen_down_seconds(text: str, letters: LetterSet, kind: str) -> float:
    """Pen-down time of ``text`` at the letter set's own speed: a lower bound for sizing."""
    times = {
        c: letters[c].primitive("isolated", kind).duration for c in set(text) if not c.isspace()
    }
    return float(sum(times[c] for c in text if not c.isspace()))


def _warn_without_spread(text: str, letters: LetterSet, kind: str, variation: float) -> None:
    """Warn when ``variation`` cannot change anything written (see :func:`write`)."""
    if kind != "modified":
        reason = "original DMPs are written as learned"
    elif any(letters[c].distributions for c in set(text) if c in letters.letters):
        return
    else:
        reason = (
            f"no letter of the text has a learned spread in letter set {letters.name!r} "
            "(only glyphs learned from several samples vary; the built-in set has none)"
        )
    warnings.warn(
        f"variation {variation:g} changes nothing: {reason}; the mean letters are written",
        NoVariationWarning,
        stacklevel=3,
    )


def write(
    text: str,
    letters: LetterSet | str | os.PathLike[str] | None = None,
    method: Literal["overlap", "simple"] = "overlap",
    *,
    kind: Literal["modified", "original"] = "modified",
    x_height: float = 10.0,
    speed: float | None = None,
    tempo: float | None = None,
    width: float = 180.0,
    line_spacing: float | None = None,
    skip_unknown: bool = False,
    rate: float = 200.0,
    cache_dir: str | os.PathLike[str] | None = None,
    variation: float = 0.0,
    seed: int | np.random.Generator | None = None,
) -> Handwriting:
    """Write ``text`` as timed pen movements.

    Parameters
    ----------
    text : str
        Words separated by spaces; ``\\n`` starts a new line.
    letters : LetterSet or path-like, optional
        Default the built-in Hershey cursive set (learned once, cached). A path is a
        letter-set JSON (``dmpjoin letters learn``).
    method : {"overlap", "simple"}, default="overlap"
        Joining by overlapping kernels, or the simple baseline.
    kind : {"modified", "original"}, default="modified"
        Kind of DMP; ``"original"`` needs ``method="simple"``.
    x_height : float, default=10.0
        Height of a lower-case x in mm.
    speed : float, optional
        Mean pen-down writing speed in mm/s; default the set's own tempo,
        :func:`writing_rate` x-heights per second times ``x_height`` (a user set: the
        person's recorded pen speed; built-in set: 15 x-heights/s, 150 mm/s at 10 mm,
        about 1.8 letters/s on lower-case text), so the default tempo is the same at
        any x-height and for a set recorded in any unit.
    tempo : float, optional
        Writing tempo in letters per second instead of ``speed``: the non-space
        characters of ``text`` over the whole writing time, pen-up travel and extra
        strokes included (to within a sample per stroke).
    width : float, default=180.0
        Line width in mm; words wrap beyond it (a longer word gets a line of its own).
    line_spacing : float, optional
        Baseline-to-baseline distance in mm; default 4 x-heights.
    skip_unknown : bool, default=False
        Leave out characters without a glyph (with a warning) instead of raising.
    rate : float, default=200.0
        Samples per second of the trajectories.
    cache_dir : path-like, optional
        Cache directory of the built-in letter set.
    variation : float, default=0.0
        With a letter set whose glyphs were learned from several samples, each letter
        instance's main stroke is drawn from its glyph's distribution
        (:meth:`~dmpjoin.PrimitiveDistribution.sample`), ``variation`` scaling the spread
        (in standard deviations: 0 is the mean, 1 the spread of the samples). Glyphs of
        one sample, extra strokes and original DMPs are written as learned.
    seed : int or numpy Generator, optional
        Seed of the draws (:func:`numpy.random.default_rng`); the same seed writes the
        same text identically.

    Returns
    -------
    Handwriting
        Strokes in writing order, pen-up travel between them, layout; coordinates in
        mm (origin at the left of the first baseline, y up), time in s. Each stroke's
        ``junction_times`` are the absolute times where its letters and connectors meet.

    Raises
    ------
    InvalidParameterError
        Empty text, an unknown method or kind, ``kind="original"`` with overlap
        joining, a non-positive size, speed, tempo, width or rate, both ``speed``
        and ``tempo``, a negative variation or seed, or a speed or tempo that would play
        the letters more than :data:`MAX_SPEED_UP` times faster than they were learned.
    ResourceLimitError
        More than ``limits.max_characters`` characters, or a pen-down time (at the
        chosen size, speed and rate) of more than ``limits.max_samples`` samples. Long
        documents are written in parts (e.g. paragraph by paragraph): memory then stays
        bounded by one part.
    UnknownCharacterError
        Characters without a glyph (listed), unless ``skip_unknown``.
    FileFormatError, FileNotFoundError
        A letter-set file that cannot be read.
    TypeError
        ``text`` that is not a str, a ``seed`` that is not an integer or a Generator.

    Warns
    -----
    NoVariationWarning
        ``variation > 0`` with original DMPs or with letters none of which has a
        learned spread.
    """
    options = _check(
        text,
        letters,
        method,
        kind,
        x_height,
        speed,
        tempo,
        width,
        line_spacing,
        skip_unknown,
        rate,
        cache_dir,
        variation,
    )
    return _write(options, random_generator(seed))[0]


@dataclass(frozen=True)
class Trace:
    """What each part of a written text writes (:func:`write_traced`).

    Parameters
    ----------
    pieces : tuple of tuple of int
        One tuple per pen-down stroke, in writing order, one entry per joined piece (the
        pieces meet at the stroke's ``junction_times``): the position in the
        handwriting's ``text`` of the character that piece writes, or -1 for a
        connector between letters. A character's first piece is its main stroke; an
        extra stroke (a dot) is a stroke of its own later.
    origins : dict of int to array of shape (2,)
        Where each character was placed (mm): its origin, the left end of its advance
        on the baseline.
    """

    pieces: tuple[tuple[int, ...], ...]
    origins: Mapping[int, FloatArray]


def write_traced(
    text: str, letters: LetterSet | str | os.PathLike[str] | None = None, **options: Any
) -> tuple[Handwriting, Trace]:
    """:func:`write`, and what each piece of every pen-down stroke writes.

    Takes the parameters of :func:`write` (the same text is written identically).

    Returns
    -------
    Handwriting
        As :func:`write`.
    Trace
        The character of every piece, and every character's origin.
    """
    seed = options.pop("seed", None)
    names = (
        "method",
        "kind",
        "x_height",
        "speed",
        "tempo",
        "width",
        "line_spacing",
        "skip_unknown",
        "rate",
        "cache_dir",
        "variation",
    )
    unknown = sorted(set(options) - set(names))
    if unknown:
        raise TypeError(f"write_traced() got unexpected keyword argument(s) {', '.join(unknown)}")
    defaults = {
        name: param.default
        for name, param in inspect.signature(write).parameters.items()
        if name in names
    }
    checked = _check(text, letters, *(options.get(name, defaults[name]) for name in names))
    hw, plan = _write(checked, random_generator(seed))
    k = checked.x_height / checked.letters.x_height
    lines, _, _ = layout_text(checked.text, checked.letters, checked.width / k, checked.spacing / k)
    origins = {p.index: p.origin * k for line in lines for word in line for p in word}
    return hw, Trace(tuple(item.pieces for item in plan), origins)


@dataclass(frozen=True)
class _Options:
    """The checked parameters of :func:`write` (step 1 of the pipeline)."""

    text: str
    letters: LetterSet
    method: str
    kind: str
    x_height: float
    speed: float
    tempo: float | None
    width: float
    spacing: float
    rate: float
    variation: float


def _check(
    text: str,
    letters: LetterSet | str | os.PathLike[str] | None,
    method: str,
    kind: str,
    x_height: float,
    speed: float | None,
    tempo: float | None,
    width: float,
    line_spacing: float | None,
    skip_unknown: bool,
    rate: float,
    cache_dir: str | os.PathLike[str] | None,
    variation: float,
) -> _Options:
    """Step 1: every parameter of :func:`write` checked (its Raises), the text's
    characters too."""
    if method not in METHODS:
        raise InvalidParameterError(f"unknown method {method!r}; use one of {METHODS}")
    if kind not in KINDS:
        raise InvalidParameterError(f"unknown kind {kind!r}; use one of {KINDS}")
    if method == "overlap" and kind != "modified":
        raise InvalidParameterError(
            "overlap joining needs modified DMPs; use method='simple' with kind='original'"
        )
    x_height = positive_float(x_height, "x_height")
    width = positive_float(width, "width")
    rate = positive_float(rate, "rate")
    variation = positive_float(variation, "variation", allow_zero=True)
    spacing_mm = DEFAULT_LINE_SPACING * x_height if line_spacing is None else line_spacing
    spacing_mm = positive_float(spacing_mm, "line_spacing")
    if not isinstance(text, str):
        raise TypeError(f"text must be a str, got {type(text).__name__}")
    if not text.strip():
        raise InvalidParameterError("nothing to write: the text is empty")
    limits.check_characters(len(text))
    chosen = resolve_letters(letters, cache_dir)
    if kind not in chosen.kinds():
        raise InvalidParameterError(f"letter set {chosen.name!r} has no {kind!r} primitives")
    if speed is not None and tempo is not None:
        raise InvalidParameterError("give the writing speed or the tempo, not both")
    speed_mm = default_speed(chosen, x_height) if speed is None else positive_float(speed, "speed")
    if tempo is not None:
        tempo = positive_float(tempo, "tempo")
    text = check_text(text, chosen, skip_unknown)
    if variation > 0:
        _warn_without_spread(text, chosen, kind, variation)
    return _Options(
        text, chosen, method, kind, x_height, speed_mm, tempo, width, spacing_mm, rate, variation
    )


def _write(options: _Options, rng: np.random.Generator) -> tuple[Handwriting, list[Planned]]:
    """Steps 2-6 of :func:`write`: layout, plan, time, join, pen path."""
    letters = options.letters
    k = options.x_height / letters.x_height
    lines, line_texts, advances = layout_text(
        options.text, letters, options.width / k, options.spacing / k
    )
    plan = plan_strokes(lines, letters, options.kind, options.variation, rng)
    tau = _time(plan, options)
    strokes = [joined(item, tau, options.method, options.rate) for item in plan]
    layout = Layout(
        x_height=options.x_height,
        line_width=options.width,
        line_spacing=options.spacing,
        lines=tuple(line_texts),
        advances=tuple(a * k for a in advances),
    )
    hw = _pen_path(strokes, plan, tau, options, layout)
    return hw, plan


def _time(plan: list[Planned], options: _Options) -> float:
    """Step 4: the tau that writes the plan at the asked speed or tempo (checked
    against :data:`MAX_SPEED_UP` and the sample limit)."""
    letters = options.letters
    # seconds per second of the letter set: (x_height / speed) / (set x-height / set speed)
    tau = (options.x_height / options.speed) / (letters.x_height / letters.speed)
    if options.tempo is not None:
        tau = _tempo_tau(plan, letters, count_letters(options.text), options.tempo)
    if tau < 1.0 / MAX_SPEED_UP:
        asked = (
            f"tempo {options.tempo:g} letters/s"
            if options.tempo is not None
            else f"speed {options.speed:g} mm/s"
        )
        raise InvalidParameterError(
            f"{asked} is too fast for letter set {letters.name!r}: it would play the letters "
            f"{1.0 / tau:.3g} times faster than they were learned (at most {MAX_SPEED_UP:g})"
        )
    seconds = _pen_down_seconds(options.text, letters, options.kind)
    limits.check_samples(seconds * tau * options.rate, "writing the text")
    return tau


def _pen_path(
    trajectories: list[Trajectory],
    plan: list[Planned],
    tau: float,
    options: _Options,
    layout: Layout,
) -> Handwriting:
    """Step 6: the strokes scaled to mm and placed in time, pen-up travel between them."""
    letters = options.letters
    k = options.x_height / letters.x_height
    strokes: list[PenStroke] = []
    travels: list[Trajectory] = []
    clock = 0.0
    for traj, item in zip(trajectories, plan, strict=True):
        if strokes:
            start = strokes[-1].trajectory.y[-1]
            distance = float(np.linalg.norm(traj.y[0] * k - start)) / k
            seconds = tau * _travel_time(distance, letters)
            move = travel(start, traj.y[0] * k, clock, seconds, options.rate)
            travels.append(move)
            clock = float(move.t[-1])
        placed = _scaled(traj, k, clock)
        reference = np.concatenate(item.refs) * k if item.refs else np.zeros((0, 2))
        strokes.append(PenStroke(placed, item.written, reference))
        clock = float(placed.t[-1])
    return Handwriting(
        options.text, options.method, tuple(strokes), tuple(travels), layout, options.kind
    )
