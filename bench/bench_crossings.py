"""Connectors that cut through their letters' ink, on the benchmark's letter sets.

For every word of the legibility benchmark (``bench_legibility.py``'s sets and words,
plus the figure's words), counts the neighbour pairs, the connectors written between
them (the rest are lifts, :mod:`dmpjoin.handwriting.crossing`, or letters that meet),
and the connectors whose ink, less 0.15 x-height at each end, crosses the ink of either
letter it joins at more than 30 degrees (its main stroke, or another stroke of it that
turns like a bowl, ``crossing.BOWL_TURN``). Run: ``python bench/bench_crossings.py``.
"""

from __future__ import annotations

import itertools
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

from bench_legibility import FIGURE_WORDS, sets
from dmpjoin.handwriting.crossing import BOWL_TURN, END_SPAN, TURN_STEP, crossings, turning
from dmpjoin.handwriting.legibility import words_for
from dmpjoin.handwriting.writer import write_traced

X_HEIGHT = 10.0


def _resampled(points: np.ndarray, step: float) -> np.ndarray:
    s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(points, axis=0), axis=1))])
    if s[-1] == 0:
        return points[:1]
    at = np.linspace(0.0, s[-1], max(2, int(s[-1] / step) + 1))
    return np.column_stack([np.interp(at, s, points[:, d]) for d in range(points.shape[1])])


def count(letters) -> tuple[int, int, int]:
    """(neighbour pairs, connectors, connectors crossing their letters' ink)."""
    extra = [w for word in FIGURE_WORDS for w in word.split() if all(c in letters for c in w)]
    pairs = connectors = crossing = 0
    for word in dict.fromkeys(words_for(letters) + extra):
        hw, trace = write_traced(word, letters, x_height=X_HEIGHT, rate=200.0)
        pairs += len(word) - 1
        # every stroke of each letter a connector must not cross: its main stroke, and its
        # other strokes that turn like a bowl (a p's drawn after its stem; not a t's bar,
        # which is drawn across the join: crossing.BOWL_TURN)
        inks: dict[int, list[np.ndarray]] = {}
        pieces_of = []
        for stroke, pieces in zip(hw.strokes, trace.pieces, strict=True):
            t, y = stroke.trajectory.t, np.asarray(stroke.trajectory.y)
            bounds = np.concatenate([[t[0]], stroke.junction_times, [t[-1]]])
            parts = [
                y[(t >= bounds[j] - 1e-9) & (t <= bounds[j + 1] + 1e-9)] for j in range(len(pieces))
            ]
            for index, part in zip(pieces, parts, strict=True):
                main = index not in inks
                if index >= 0 and (main or turning(part, TURN_STEP * X_HEIGHT) >= BOWL_TURN):
                    inks.setdefault(index, []).append(part)
            pieces_of.append((pieces, parts))
        for pieces, parts in pieces_of:
            for j in range(1, len(pieces) - 1):
                if pieces[j] >= 0 or len(parts[j]) < 3:
                    continue
                connectors += 1
                path = _resampled(parts[j], 0.02 * X_HEIGHT)
                ends = np.minimum(
                    np.linalg.norm(path - path[0], axis=1), np.linalg.norm(path - path[-1], axis=1)
                )
                inner = path[ends > END_SPAN * X_HEIGHT]
                hits = sum(
                    crossings(a, b, ink)
                    for a, b in itertools.pairwise(inner)
                    for k in (j - 1, j + 1)
                    for ink in inks[pieces[k]]
                )
                crossing += hits > 0
    return pairs, connectors, crossing


def main() -> None:
    print("set | neighbour pairs | connectors | connectors crossing their letters' ink")
    print("--- | --- | --- | ---")
    for name, letters, _ in sets():
        pairs, connectors, crossing = count(letters)
        print(f"{name} | {pairs} | {connectors} | {crossing} ({crossing / max(connectors, 1):.0%})")


if __name__ == "__main__":
    main()
