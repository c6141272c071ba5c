"""Legibility of joined handwriting: is each letter of a word still that letter?

:func:`check` writes words from a letter set's own letters and measures, on the pen
path and its junction times (docs/concepts.md, "Legibility of joined letters"):
**shape kept** (:func:`shape_kept`: each letter against the same letter written alone,
its middle ``SHAPE_SPAN`` of arc length covered within ``NEAR`` x-heights after the best
translation, ICP translation only; kept at ``KEPT``), **letters apart**
(:func:`near_share`: neighbours touch when more than ``TOUCHING`` of the later one's
middle ``APART_SPAN`` lies within ``NEAR`` of the earlier), **smooth seams** (the peak
acceleration within ``SEAM_WINDOW`` of a seam over the 99th percentile inside the
letters), **junction speed** (the lowest speed within ``quality.JUNCTION_WINDOW`` of a
seam over the stroke's median, seams at a cusp, a turn of more than ``CUSP_ANGLE``
over ``CUSP_REACH`` x-heights, left out), **tempo** (x-heights/s, written against
recorded), **word gaps** (the clear space between the inks of neighbouring words) and
**connectors in place** (:func:`stray`: how far a connector's ink leaves the box of its
two letters' ink; a connector that swings out in a loop across the word draws ink no
letter measure sees).
The :class:`~dmpjoin.handwriting.legibilityreport.Report` (its own module) names the worst
letters and pairs: the ones to record again.
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence

import numpy as np
from scipy.spatial import cKDTree

from .._validation import FloatArray
from ..errors import InvalidParameterError
from ..penpath import Handwriting
from .geometry import CUSP_ANGLE, CUSP_REACH, resample, turns
from .legibilityreport import KEPT as KEPT
from .legibilityreport import STRAY as STRAY
from .legibilityreport import TOUCHING as TOUCHING
from .legibilityreport import (
    JunctionScore,
    LetterScore,
    PairScore,
    Report,
    SeamScore,
    StrayScore,
)
from .letters import LetterSet, form_of
from .quality import JUNCTION_WINDOW
from .recording import arc_length
from .writer import Trace, write_traced, writing_rate

#: Distance (x-heights) within which ink counts as the same ink.
NEAR = 0.1
#: Middle share of the lone letter's arc length that must be covered.
SHAPE_SPAN = 0.8
#: Middle share of the later letter's arc length that is compared.
APART_SPAN = 0.9
#: Half-width (s) of the window around a seam in which the peak acceleration is taken.
SEAM_WINDOW = 0.015
#: Percentile of the acceleration inside the letters that a seam's peak is compared with.
INSIDE_PERCENTILE = 99.0
#: Spacing (x-heights) of the points at which ink is compared.
STEP = 0.01
#: Iterations of the translation-only ICP.
ICP_ITERATIONS = 30

#: Common words (those the set can write): letters that start with their body (a c d g o
#: q), at their top (b h k l t) and end in a descender (g j p q y).
DEFAULT_WORDS = (
    "hello world garden minimum quick jumps over lazy dog bring add cloud apple "
    "young happy judge query equal black think table little people wax fizz "
    "vivid crown ghost "
).split()


def shape_kept(
    alone: FloatArray,
    ink: FloatArray,
    x_height: float,
    shift: FloatArray | None = None,
) -> float:
    """Share of a lone letter that a letter's ink in a word covers (module doc).

    Parameters
    ----------
    alone : array of shape (n, 2)
        The letter written alone (mm).
    ink : array of shape (m, 2)
        The letter's ink in the word (mm).
    x_height : float
        mm.
    shift : array of shape (2,), optional
        A first guess of the translation from ``alone`` to ``ink`` (default none: the
        same frame); ICP starts from it and from the one that matches the centroids.

    Returns
    -------
    float
        In [0, 1]: the share of the middle ``SHAPE_SPAN`` of ``alone``'s arc length
        within ``NEAR * x_height`` of ``ink`` after the best translation.
    """
    lone = resample(alone, STEP * x_height, SHAPE_SPAN)
    dense = resample(ink, STEP * x_height)
    tree = cKDTree(dense)
    near = NEAR * x_height
    guess = np.zeros(2) if shift is None else np.asarray(shift, dtype=float)
    starts = [guess, dense.mean(axis=0) - lone.mean(axis=0)]
    best = 0.0
    for start in starts:
        offset = start.copy()
        for _ in range(ICP_ITERATIONS):
            distance, index = tree.query(lone + offset)
            best = max(best, float(np.mean(distance <= near)))
            # the pairs already close pull (a lost part cannot drag the rest); none
            # close yet: the closest 80 %
            keep = distance <= 3 * near
            if keep.sum() < 0.1 * len(lone):
                keep = distance <= np.quantile(distance, 0.8)
            move = (dense[index[keep]] - (lone[keep] + offset)).mean(axis=0)
            offset = offset + move
            if float(np.linalg.norm(move)) < 1e-4 * x_height:
                break
        distance, _ = tree.query(lone + offset)
        best = max(best, float(np.mean(distance <= near)))
    return best


def stray(connector: FloatArray, left: FloatArray, right: FloatArray, x_height: float) -> float:
    """How far (x-heights) a connector's ink lies outside the bounding box of the inks of
    the two letters it joins (0: inside)."""
    both = np.concatenate([left, right])
    low, high = both.min(axis=0), both.max(axis=0)
    outside = np.maximum(np.maximum(low - connector, connector - high), 0.0)
    return float(np.linalg.norm(outside, axis=1).max()) / x_height


def near_share(later: FloatArray, earlier: FloatArray, x_height: float) -> float:
    """Share of ``later``'s middle ``APART_SPAN`` (of arc length) within ``NEAR``
    x-heights of ``earlier`` (both mm, as written)."""
    points = resample(later, STEP * x_height, APART_SPAN)
    distance, _ = cKDTree(resample(earlier, STEP * x_height)).query(points)
    return float(np.mean(distance <= NEAR * x_height))


def words_for(letters: LetterSet, words: Sequence[str] | None = None) -> list[str]:
    """The words to check: ``words`` (each must be writable), else those of
    ``DEFAULT_WORDS`` that the set can write, completed by made-up words so that every
    lower-case letter of the set is written inside a word."""
    if words is not None:
        chosen = [w for w in (w.strip() for w in words) if w]
        if not chosen:
            raise InvalidParameterError("no words to check")
        for word in chosen:
            missing = sorted({c for c in word if c not in letters.letters})
            if missing or any(c.isspace() for c in word):
                raise InvalidParameterError(
                    f"cannot check the word {word!r}: "
                    + (f"no glyph for {', '.join(map(repr, missing))}" if missing else "a space")
                )
        return chosen
    chosen = [w for w in DEFAULT_WORDS if all(c in letters.letters for c in w)]
    joining = sorted(c for c, g in letters.letters.items() if g.joins_left and g.joins_right)
    seen = set("".join(chosen))
    rest = [c for c in joining if c not in seen]
    # made-up words: the remaining letters four at a time, each between two others
    while rest:
        group, rest = rest[:3], rest[3:]
        pad = [c for c in joining if c not in group][:1] or group[:1]
        chosen.append("".join(pad + group + pad))
    if not chosen:
        raise InvalidParameterError(f"letter set {letters.name!r} has no letters to check")
    return chosen


def _segments(hw: Handwriting, trace: Trace) -> dict[int, FloatArray]:
    """Each character's main-stroke ink, ``{text position: points (mm)}``."""
    mains: dict[int, FloatArray] = {}
    for stroke, pieces in zip(hw.strokes, trace.pieces, strict=True):
        traj = stroke.trajectory
        bounds = np.concatenate([[traj.t[0]], stroke.junction_times, [traj.t[-1]]])
        for j, index in enumerate(pieces):
            if index >= 0 and index not in mains:
                inside = (traj.t >= bounds[j] - 1e-9) & (traj.t <= bounds[j + 1] + 1e-9)
                mains[index] = np.asarray(traj.y[inside])
    return mains


def _name(text: str, index: int) -> str:
    return "connector" if index < 0 else text[index]


def check(
    letters: LetterSet,
    words: Sequence[str] | None = None,
    *,
    x_height: float = 10.0,
    rate: float = 200.0,
    recorded_tempo: float | None = None,
) -> Report:
    """Write words from a letter set and measure their legibility (module doc).

    Parameters
    ----------
    letters : LetterSet
    words : sequence of str, optional
        Default :func:`words_for` the set.
    x_height : float, default=10.0
        mm (the measures are in x-heights: the size changes nothing but rounding).
    rate : float, default=200.0
        Samples per second.
    recorded_tempo : float, optional
        The recordings' mean pen-down speed in x-heights/s; default the set's default
        writing speed over its x-height (a user set's recorded speed).

    Returns
    -------
    Report

    Raises
    ------
    InvalidParameterError
        A word the set cannot write, or no words.
    """
    chosen = words_for(letters, words)
    options = {"x_height": x_height, "rate": rate}
    alone: dict[str, FloatArray] = {}
    for char in sorted(set("".join(chosen))):
        hw, _ = write_traced(char, letters, **options)
        alone[char] = np.asarray(hw.strokes[0].trajectory.y)
    letter_scores: list[LetterScore] = []
    pair_scores: list[PairScore] = []
    seam_rows = []
    inside: list[FloatArray] = []
    junctions: list[JunctionScore] = []
    strays: list[StrayScore] = []
    length = duration = 0.0
    for word in chosen:
        hw, trace = write_traced(word, letters, **options)
        mains = _segments(hw, trace)
        seen: set[int] = set()
        for pieces in trace.pieces:
            run = [i for i in pieces if i >= 0]
            if not run or run[0] in seen:  # an extra stroke (a dot) of a letter seen
                continue
            seen.update(run)
            for pos, index in enumerate(run):
                form = form_of(pos > 0, pos < len(run) - 1) if len(run) > 1 else "isolated"
                ink = mains[index]
                kept = shape_kept(alone[word[index]], ink, x_height, trace.origins[index])
                letter_scores.append(LetterScore(word, index, word[index], form, kept))
        for a, b in itertools.pairwise(range(len(word))):
            if a in mains and b in mains and len(mains[a]) > 1 and len(mains[b]) > 1:
                near = near_share(mains[b], mains[a], x_height)
                pair_scores.append(PairScore(word, b, word[a] + word[b], near))
        for stroke, pieces in zip(hw.strokes, trace.pieces, strict=True):
            traj = stroke.trajectory
            y = np.asarray(traj.y)
            length += float(arc_length(y)[-1])
            duration += float(traj.t[-1] - traj.t[0])
            acc = np.linalg.norm(np.asarray(traj.ydd), axis=1)
            speed = np.linalg.norm(np.asarray(traj.yd), axis=1)
            median = float(np.median(speed))
            times = np.asarray(stroke.junction_times)
            bounds = np.concatenate([[traj.t[0]], times, [traj.t[-1]]])
            far = np.ones(len(traj.t), dtype=bool)
            for time in times:
                far &= np.abs(traj.t - time) > SEAM_WINDOW
            letter_samples = np.zeros(len(traj.t), dtype=bool)
            for j, index in enumerate(pieces):
                if index >= 0:
                    letter_samples |= (traj.t >= bounds[j]) & (traj.t <= bounds[j + 1])
            inside.append(acc[far & letter_samples])
            for j, index in enumerate(pieces):
                neighbours = pieces[j - 1 : j + 2 : 2] if 0 < j < len(pieces) - 1 else ()
                if index < 0 and len(neighbours) == 2 and all(n in mains for n in neighbours):
                    ink = (traj.t >= bounds[j] - 1e-9) & (traj.t <= bounds[j + 1] + 1e-9)
                    left, right = mains[neighbours[0]], mains[neighbours[1]]
                    between = f"{word[neighbours[0]]}-{word[neighbours[1]]}"
                    score = stray(y[ink], left, right, x_height)
                    strays.append(StrayScore(word, between, score))
            turned = turns(y, CUSP_REACH * x_height)
            for j, time in enumerate(times):
                between = f"{_name(word, pieces[j])}-{_name(word, pieces[j + 1])}"
                window = np.abs(traj.t - time) <= SEAM_WINDOW
                seam_rows.append((word, between, float(acc[window].max())))
                low = np.abs(traj.t - time) <= JUNCTION_WINDOW + 1e-12
                at = int(np.argmin(np.abs(traj.t - time)))
                cusp = bool(turned[at] > CUSP_ANGLE)
                ratio = float(speed[low].min()) / median if median > 0 else 0.0
                junctions.append(JunctionScore(word, between, ratio, cusp))
    everything = np.concatenate(inside) if inside else np.zeros(0)
    p99 = float(np.percentile(everything, INSIDE_PERCENTILE)) if everything.size else np.nan
    seam_scores = tuple(SeamScore(w, b, peak / p99) for w, b, peak in seam_rows)
    tempo = length / duration / x_height if duration > 0 else float("nan")
    if recorded_tempo is None:
        recorded_tempo = writing_rate(letters)
    return Report(
        letters.name,
        tuple(chosen),
        tuple(letter_scores),
        tuple(pair_scores),
        seam_scores,
        tuple(junctions),
        tempo,
        float(recorded_tempo),
        _word_gap(letters, chosen, x_height, rate),
        tuple(strays),
    )


def _word_gap(letters: LetterSet, words: list[str], x_height: float, rate: float) -> float:
    """The smallest clear space (x-heights) between neighbouring words on one line."""
    line = words[:8]
    if len(line) < 2:
        return float("nan")
    text = " ".join(line)
    hw, trace = write_traced(text, letters, x_height=x_height, rate=rate, width=1e6)
    starts = np.cumsum([0] + [len(w) + 1 for w in line])
    ink: dict[int, list[FloatArray]] = {}
    for stroke, pieces in zip(hw.strokes, trace.pieces, strict=True):
        word = int(np.searchsorted(starts, max(pieces), side="right")) - 1
        ink.setdefault(word, []).append(np.asarray(stroke.trajectory.y))
    gaps = []
    for a, b in itertools.pairwise(sorted(ink)):
        left = np.concatenate(ink[a])
        right = np.concatenate(ink[b])
        distance, _ = cKDTree(left).query(right)
        gaps.append(float(distance.min()) / x_height)
    return min(gaps) if gaps else float("nan")
