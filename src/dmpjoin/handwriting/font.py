"""Glyph geometry from the Hershey ``cursive`` font (single-line script, public domain).

The font comes from the ``hershey-fonts`` package (2.1.0). Its glyphs are polylines on an
integer grid, y pointing down: the baseline is at y = 9, the top of a lower-case x at
y = 0 (so the x-height is 9 font units), capitals and ascenders reach y = -12 and
descenders y = 21. Lower-case letters that join enter at their left side and leave at
their right side on the *connecting line* y = 4, heading up and to the right; the
letters built around an oval (a, c, d, g, o, q) and e and w start elsewhere.

Here every glyph becomes a :class:`GlyphShape` in *x-height units*: the origin is the
left end of the glyph's advance on the baseline, x to the right, y up, and a lower-case
x is 1 high. The font draws a letter as several pen-down strokes wherever the pen would
retrace a line already drawn (the stem of a d, the humps of m and n), so consecutive
strokes are merged into one *main* path when the gap between them is tiny or lies on ink
already drawn (a retrace); what remains (i and j dots, t and x crossings, the second
stroke of a capital) are *extras*, written after the word.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from typing import Any

import numpy as np

from .._validation import FloatArray, frozen

FONT_NAME = "cursive"
#: Font units per x-height (baseline y = 9, x-height line y = 0).
FONT_X_HEIGHT = 9.0
FONT_BASELINE = 9.0
#: Height of the connecting line (font y = 4) in x-height units.
CONNECT_HEIGHT = (FONT_BASELINE - 4.0) / FONT_X_HEIGHT
#: Characters of the built-in letter set.
BUILTIN_CHARACTERS = "abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789.,;:!?'\"-()&/"
#: Vertical corrections (font units, positive = down). The font draws the period,
#: comma, colon and semicolon 3 units above the baseline and the hyphen at x-height;
#: they are moved down to sit on the baseline and at half the x-height.
VERTICAL_SHIFT = {".": 3.0, ",": 3.0, ":": 3.0, ";": 3.0, "-": 4.0}
#: Letters whose entry lies off the connecting line but whose path passes through the
#: connecting point on their left side (the oval letters, and w): when joined on the left
#: they begin there and retrace their own path back to their first point (a cusp), as
#: a writer retraces the top of an a. No connector is needed and no ink is added.
#: Every other letter joined on the left writes its whole path: the e starts inside its
#: eye, below the connecting line, and the connector turns down into its bar. (Started
#: at the top of its eye instead, as before, every joined e lost its bar: 85 % of the
#: medial and final e kept its shape, 92.6 % of the built-in set's letters in words;
#: with the whole path, 100 %: bench/bench_legibility.py.)
RETRACE_ENTRY = "acdgoqw"
#: A stroke whose extent is at most this (font units) is a dot.
DOT_EXTENT = 2.0
#: Consecutive strokes closer than this (font units) are one pen-down path.
MERGE_GAP = 0.6
#: A longer gap is still pen-down if its straight segment lies this close to ink
#: already in the glyph (a retrace), in font units.
RETRACE_TOLERANCE = 1.7


@dataclass(frozen=True)
class GlyphShape:
    """The geometry of one glyph in x-height units (origin: left side on the baseline).

    Parameters
    ----------
    char : str
    paths : tuple of array of shape (n_points, 2)
        Pen-down polylines: ``paths[0]`` is the main path (the one joined to the
        neighbours), the others are extras written after the word. Empty for a space.
    advance : float
        Advance width.
    joins_left, joins_right : bool
        Whether the glyph joins the previous and the next letter of a word.
    joined_path : array of shape (n_points, 2), optional
        The main path when the glyph is joined on its left, if it differs (see
        ``RETRACE_ENTRY``).
    """

    char: str
    paths: tuple[FloatArray, ...]
    advance: float
    joins_left: bool
    joins_right: bool
    joined_path: FloatArray | None = None

    def __post_init__(self) -> None:
        object.__setattr__(
            self, "paths", tuple(frozen(np.asarray(p, dtype=float)) for p in self.paths)
        )
        if self.joined_path is not None:
            object.__setattr__(self, "joined_path", frozen(np.asarray(self.joined_path, float)))

    def main_path(self, joined_left: bool) -> FloatArray:
        """The main path, as written when joined on the left or not."""
        if joined_left and self.joined_path is not None:
            return self.joined_path
        return self.paths[0]

    @property
    def entry(self) -> FloatArray:
        """First point of the main path."""
        return self.paths[0][0]

    @property
    def exit(self) -> FloatArray:
        """Last point of the main path."""
        return self.paths[0][-1]


def _segment_distance(points: FloatArray, a: FloatArray, b: FloatArray) -> FloatArray:
    """Distance of each point (n, 2) to the segments a -> b (m, 2): shape (n, m)."""
    ab = b - a
    length2 = np.maximum(np.einsum("ij,ij->i", ab, ab), 1e-12)
    ap = points[:, None, :] - a[None, :, :]
    u = np.clip(np.einsum("nmj,mj->nm", ap, ab) / length2, 0.0, 1.0)
    nearest = a[None, :, :] + u[..., None] * ab[None, :, :]
    return np.asarray(np.linalg.norm(points[:, None, :] - nearest, axis=2))


def _on_ink(start: FloatArray, end: FloatArray, strokes: list[FloatArray]) -> bool:
    segments = [s for s in strokes if len(s) > 1]
    if not segments:
        return False
    a = np.concatenate([s[:-1] for s in segments])
    b = np.concatenate([s[1:] for s in segments])
    samples = start + np.linspace(0.0, 1.0, 9)[:, None] * (end - start)
    return bool(_segment_distance(samples, a, b).min(axis=1).max() <= RETRACE_TOLERANCE)


def _is_dot(stroke: FloatArray) -> bool:
    return bool(np.ptp(stroke, axis=0).max() <= DOT_EXTENT)


def split_strokes(strokes: list[FloatArray]) -> list[FloatArray]:
    """Group a glyph's font strokes into a main path and extras (font units).

    The main path starts with the first stroke that is not a dot (a lone dot or a
    glyph of dots keeps its first stroke); each later stroke that starts where the
    main path ends, or whose connecting segment retraces ink, is appended to it.
    """
    strokes = [np.asarray(s, dtype=float) for s in strokes if len(s)]
    if not strokes:
        return []
    non_dots = [i for i, s in enumerate(strokes) if not _is_dot(s)]
    first = non_dots[0] if non_dots else 0
    main = [strokes[first]]
    extras: list[FloatArray] = []
    for index, stroke in enumerate(strokes):
        if index == first:
            continue
        end = main[-1][-1]
        gap = float(np.linalg.norm(stroke[0] - end))
        mergeable = index > first and not _is_dot(stroke)
        if mergeable and (gap <= MERGE_GAP or _on_ink(end, stroke[0], strokes)):
            main.append(stroke[1:] if gap <= MERGE_GAP else stroke)
        else:
            extras.append(stroke)
    return [np.concatenate(main), *extras]


def _dedupe(path: FloatArray) -> FloatArray:
    """Drop consecutive repeated points."""
    keep = np.ones(len(path), dtype=bool)
    keep[1:] = np.any(np.diff(path, axis=0) != 0, axis=1)
    return path[keep]


def retrace_entry(path: FloatArray, point: FloatArray) -> FloatArray:
    """``path`` preceded by a lead-in from ``point`` back along the path to its start.

    ``point`` is projected on the nearest segment of ``path``; the lead-in runs from
    there through the earlier vertices in reverse to the first one, where the pen turns
    (a cusp) and writes the whole path.
    """
    dist = _segment_distance(point[None, :], path[:-1], path[1:])[0]
    j = int(np.argmin(dist))
    lead = np.concatenate([point[None, :], path[j::-1]])
    return _dedupe(np.concatenate([lead, path[1:]]))


@lru_cache(maxsize=1)
def _load_font() -> dict[str, Any]:
    from HersheyFonts import HersheyFonts  # type: ignore[import-untyped]

    font = HersheyFonts()
    font.load_default_font(FONT_NAME)
    return dict(font.all_glyphs)


def font_glyphs(characters: str = BUILTIN_CHARACTERS) -> dict[str, GlyphShape]:
    """The built-in glyph shapes, plus the space.

    Parameters
    ----------
    characters : str, default=BUILTIN_CHARACTERS

    Returns
    -------
    dict of str to GlyphShape
        Lower-case letters join on both sides; everything else stands alone.
    """
    glyphs = _load_font()
    shapes: dict[str, GlyphShape] = {}
    for char in characters + " ":
        glyph = glyphs[char]
        left = float(glyph.left_offset)
        shift = VERTICAL_SHIFT.get(char, 0.0)
        paths = []
        for stroke in split_strokes([np.array(s, dtype=float) for s in glyph.strokes]):
            x = (stroke[:, 0] - left) / FONT_X_HEIGHT
            y = (FONT_BASELINE - stroke[:, 1] - shift) / FONT_X_HEIGHT
            paths.append(_dedupe(np.column_stack([x, y])))
        joins = char.isascii() and char.islower()
        joined: FloatArray | None = None
        if char in RETRACE_ENTRY:
            joined = retrace_entry(paths[0], np.array([0.0, CONNECT_HEIGHT]))
        shapes[char] = GlyphShape(
            char, tuple(paths), float(glyph.char_width) / FONT_X_HEIGHT, joins, joins, joined
        )
    return shapes
