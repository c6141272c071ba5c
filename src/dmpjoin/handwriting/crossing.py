"""Where the way from one letter to the next would cut through ink, the pen lifts.

A person who joins letters written one at a time does not draw the join through a
letter: a print ``p`` whose stroke ends inside its bowl, a ``g`` that ends at the foot of
its descender, a ``d`` whose stem ends at the baseline, are left with the pen lifted, and
the next letter starts afresh. The joining does the same: two neighbours of a word join
only when the straight way from the exit of the first to the entry of the second (its
chord, less ``END_SPAN`` x-heights at each end, where a join meets its letters) crosses
neither letter's ink at more than ``CROSSING_ANGLE`` degrees. A join that runs along a
stroke (up a stem it then draws down) is not a crossing.

Measured on the legibility benchmark's words (``python bench/bench_crossings.py``):
the connectors that cross their letters' ink went from 47 of 108 neighbour pairs to 8
of the 65 joins left for the studio-recorded set, from 67 of 108 to 37 of 76 for
UJIpenchars2 W01 (whose crossings are mostly the small turns into a letter's start
that the chord does not foresee) and from 7 of 12 to 0 of 5 for the LASA letters; the
built-in font's joins are all kept (docs/concepts.md has the figures since). A letter's
other strokes count where they turn like a bowl (``BOWL_TURN``: a print ``p``'s bowl
drawn after its stem), tested against the chord and the connector's :func:`likely_path`,
not where they are straight (a ``t``'s bar is drawn across the join): the studio set's
connectors crossing their letters' main strokes or bowls went from 24 of 65 to 18 of 59.
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence

import numpy as np

from .._cache import BoundedCache
from .._validation import FloatArray
from .connectors import hermite
from .geometry import angles, arc_length, resample

#: x-heights of the chord left out at each end: there a join meets its letters.
END_SPAN = 0.15
#: Degrees: ink met at a smaller angle is run along, not crossed.
CROSSING_ANGLE = 30.0

#: Degrees: a letter's other stroke that turns by at least this much in all (a ``p``'s or
#: ``b``'s bowl drawn apart from its stem: 250° in the studio recordings) is ink a join
#: must not cross; a straighter one (a ``t``'s or ``f``'s bar, 9-12°, an ``x``'s second
#: stroke, a dot) is drawn across the join, as a person crosses a ``t`` after joining it.
BOWL_TURN = 120.0
#: ... the turn summed between chords of this many x-heights (jitter does not add up).
TURN_STEP = 0.1
#: Points of a connector's :func:`likely_path`.
CURVE_POINTS = 48

#: Whether two letters' chord crosses their ink, by the references' ids and the offset
#: between the letters (each entry holds the references, so their ids are not reused).
_CROSSES: BoundedCache[tuple[tuple[FloatArray, ...], bool]] = BoundedCache(4096, "join crossings")
#: The turn of a letter's other stroke, by its id and the step (each entry holds the stroke).
_TURNING: BoundedCache[tuple[FloatArray, float]] = BoundedCache(4096, "stroke turns")


def crossings(start: FloatArray, end: FloatArray, ink: FloatArray) -> int:
    """How many segments of the polyline ``ink`` the segment ``start``-``end`` crosses at
    more than ``CROSSING_ANGLE`` degrees (end points of ``ink``'s segments: half open)."""
    ink = np.asarray(ink, dtype=float)
    if len(ink) < 2:
        return 0
    r = np.asarray(end, dtype=float) - np.asarray(start, dtype=float)
    a, s = ink[:-1], np.diff(ink, axis=0)
    cross = r[0] * s[:, 1] - r[1] * s[:, 0]
    q = a - start
    moving = cross != 0
    safe = np.where(moving, cross, 1.0)
    t = (q[:, 0] * s[:, 1] - q[:, 1] * s[:, 0]) / safe  # along the chord
    u = (q[:, 0] * r[1] - q[:, 1] * r[0]) / safe  # along the ink segment
    lengths = np.linalg.norm(s, axis=1) * float(np.linalg.norm(r))
    sine = np.abs(cross) / np.where(lengths > 0, lengths, 1.0)
    hit = moving & (t >= 0) & (t <= 1) & (u >= 0) & (u < 1)
    return int(np.count_nonzero(hit & (sine > np.sin(np.radians(CROSSING_ANGLE)))))


def turning(ink: FloatArray, step: float) -> float:
    """The total turn (degrees) of a polyline resampled every ``step`` of arc length
    (:func:`~dmpjoin.handwriting.geometry.resample`; 0 for a dot, one ``step`` long or
    less)."""
    d = np.diff(resample(ink, step), axis=0)
    return float(angles(d[:-1], d[1:]).sum()) if len(d) > 1 else 0.0


def _bowls(extras: Sequence[FloatArray], step: float) -> tuple[FloatArray, ...]:
    """The strokes of ``extras`` that turn by ``BOWL_TURN`` or more (each one's turn
    computed once, :data:`_TURNING`)."""

    def turn_of(ink: FloatArray) -> float:
        def make() -> tuple[FloatArray, float]:
            return ink, turning(ink, step)

        return _TURNING.get((id(ink), step), make)[1]

    return tuple(ink for ink in extras if turn_of(ink) >= BOWL_TURN)


def likely_path(
    start: FloatArray, end: FloatArray, entry_ink: FloatArray, x_height: float
) -> FloatArray:
    """Where a connector from ``start`` to the entry ``end`` of ``entry_ink`` (placed)
    runs, about: it arrives in the letter's own starting direction (over its first
    ``TURN_STEP`` x-heights), so it bulges off the chord; a cubic Hermite curve leaving
    along the chord (:func:`~dmpjoin.handwriting.connectors.hermite`)."""
    s = arc_length(entry_ink)
    k = min(len(entry_ink) - 1, int(np.searchsorted(s, TURN_STEP * x_height)))
    chord = end - start
    direction = entry_ink[k] - entry_ink[0]
    if not np.linalg.norm(direction) > 0:
        direction = chord
    return hermite(start, chord, end, direction, n=CURVE_POINTS)


def join_crosses(
    exit_ink: FloatArray,
    entry_ink: FloatArray,
    offset: FloatArray,
    x_height: float,
    exit_extras: Sequence[FloatArray] = (),
    entry_extras: Sequence[FloatArray] = (),
) -> bool:
    """Whether joining a letter drawn as ``exit_ink`` to the next one, drawn as
    ``entry_ink`` and placed ``offset`` from the first (letter-set units), would cross
    either letter's ink (module doc): their main strokes (along the chord), or their other
    strokes (``exit_extras``, ``entry_extras``) that turn like a bowl, ``BOWL_TURN`` (along
    the chord or the connector's :func:`likely_path`)."""
    offset = np.asarray(offset, dtype=float)
    key = (
        id(exit_ink),
        id(entry_ink),
        tuple(id(ink) for ink in exit_extras),
        tuple(id(ink) for ink in entry_extras),
        tuple(np.round(offset, 9)),
        float(x_height),
    )

    def make() -> tuple[tuple[FloatArray, ...], bool]:
        held = (exit_ink, entry_ink, *exit_extras, *entry_extras)
        start, end = exit_ink[-1], entry_ink[0] + offset
        chord = end - start
        length = float(np.linalg.norm(chord))
        if length <= 2.0 * END_SPAN * x_height:
            return held, False
        cut = chord * (END_SPAN * x_height / length)
        inner = (start + cut, end - cut)
        hits = crossings(*inner, exit_ink) + crossings(*inner, entry_ink + offset)
        step = TURN_STEP * x_height
        bowls = (*_bowls(exit_extras, step), *(ink + offset for ink in _bowls(entry_extras, step)))
        hits += sum(crossings(*inner, ink) for ink in bowls)
        if bowls and not hits:
            path = likely_path(start, end, entry_ink + offset, x_height)
            s = arc_length(path)
            run = path[(s > END_SPAN * x_height) & (s < s[-1] - END_SPAN * x_height)]
            hits = sum(crossings(a, b, ink) for a, b in itertools.pairwise(run) for ink in bowls)
        return held, hits > 0

    return _CROSSES.get(key, make)[1]
