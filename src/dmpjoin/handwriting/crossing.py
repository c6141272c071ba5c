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
built-in font's joins are all kept (docs/concepts.md has the figures since).
"""

from __future__ import annotations

import numpy as np

from .._cache import BoundedCache
from .._validation import FloatArray

#: x-heights of the chord left out at each end: there a join meets its letters.
END_SPAN = 0.15
#: Degrees: ink met at a smaller angle is run along, not crossed.
CROSSING_ANGLE = 30.0

#: Whether two letters' chord crosses their ink, by the references' ids and the offset
#: between the letters (each entry holds the references, so their ids are not reused).
_CROSSES: BoundedCache[tuple[FloatArray, FloatArray, bool]] = BoundedCache(4096, "join crossings")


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


def join_crosses(
    exit_ink: FloatArray, entry_ink: FloatArray, offset: FloatArray, x_height: float
) -> bool:
    """Whether joining a letter drawn as ``exit_ink`` to the next one, drawn as
    ``entry_ink`` and placed ``offset`` from the first (letter-set units), would cross
    either letter's ink (module doc)."""
    offset = np.asarray(offset, dtype=float)
    key = (id(exit_ink), id(entry_ink), tuple(np.round(offset, 9)), float(x_height))

    def make() -> tuple[FloatArray, FloatArray, bool]:
        start, end = exit_ink[-1], entry_ink[0] + offset
        chord = end - start
        length = float(np.linalg.norm(chord))
        if length <= 2.0 * END_SPAN * x_height:
            return exit_ink, entry_ink, False
        cut = chord * (END_SPAN * x_height / length)
        inner = (start + cut, end - cut)
        hits = crossings(*inner, exit_ink) + crossings(*inner, entry_ink + offset)
        return exit_ink, entry_ink, hits > 0

    return _CROSSES.get(key, make)[2]
