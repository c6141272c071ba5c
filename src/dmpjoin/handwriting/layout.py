"""Layout: where each character of a text goes, line by line and word by word.

Greedy word wrap at the line width. Inside a word each character is placed after the
previous one at its glyph's advance (the built-in font), or, for a set with a
``spacing`` (letters recorded by a person), by its ink: each letter goes as close to the
previous one as keeps their inks that far apart at every height, and words are ``space``
of clear space apart: a word's edges are the farthest ink of any of its letters and of
its connectors (the studio's recordings enter an ``s`` at its top right, and the
connector into it swings past the s's own ink). With the edges of its first and last
letters' ink alone, the clear space between every two-letter word and an ``n`` (either
side) was at least 0.68 x-height of the 0.8 on the studio recordings ("ws") and 0.59 on
UJIpenchars2 W01 ("cl"); now 0.80 on both (mean 0.82 -> 0.82 and 0.83 -> 0.84). A
word's letters that join form *runs* (:func:`runs`), each written as one pen-down stroke.
"""

from __future__ import annotations

import itertools
import warnings
from dataclasses import dataclass

import numpy as np

from .._validation import FloatArray
from ..errors import InvalidParameterError
from .connectors import MAX_OFFSET, MAX_REACH
from .crossing import join_crosses
from .errors import UnknownCharacterError
from .letters import LetterSet, form_of


@dataclass(frozen=True)
class Placed:
    """A character at its place: origin (letter-set units) on its line."""

    char: str
    origin: FloatArray
    index: int = -1  # position of the character in the text written


def missing_characters(text: str, letters: LetterSet) -> str:
    """The characters of ``text`` that ``letters`` has no glyph for, each once, in order
    of appearance (white space is never missing): what ``write(..., skip_unknown=True)``
    leaves out."""
    return "".join(dict.fromkeys(c for c in text if not c.isspace() and c not in letters))


def check_text(text: str, letters: LetterSet, skip_unknown: bool) -> str:
    """The text to write: checked, without the characters that have no glyph when
    ``skip_unknown`` (with a warning), else :class:`~dmpjoin.handwriting.UnknownCharacterError`."""
    if not isinstance(text, str):
        raise TypeError(f"text must be a str, got {type(text).__name__}")
    if not text.strip():
        raise InvalidParameterError("nothing to write: the text is empty")
    unknown = missing_characters(text, letters)
    if unknown:
        if not skip_unknown:
            raise UnknownCharacterError(
                unknown,
                f"no glyph for character(s) {', '.join(map(repr, unknown))} in letter set "
                f"{letters.name!r}; pass skip_unknown=True (--skip-unknown) to leave them out",
            )
        warnings.warn(
            f"skipping character(s) without a glyph: {', '.join(map(repr, unknown))}",
            UserWarning,
            stacklevel=3,
        )
        text = "".join(c for c in text if c.isspace() or c in letters)
        if not text.strip():
            raise InvalidParameterError(
                "no character of the text has a glyph in the letter set: "
                f"{', '.join(map(repr, unknown))}"
            )
    return text


#: Clear space (x-heights) between the inks of neighbouring letters of a set recorded by a
#: person (``LetterSet.spacing`` of a user set). Any value from 0.1 keeps every pair of
#: UJIpenchars2 W01 (28 words, 108 pairs) and the LASA letters apart (``bench/
#: bench_legibility.py``); it sets how open the words look, and the connectors' length
#: with it (W01: largest seam ratio 6.2 at 0.1, 3.9 at 0.3; 0.3 x-height looks like a
#: person's cursive).
INK_SPACING = 0.3
#: Height (x-heights) of the horizontal bands in which a letter's ink profile is taken.
BAND = 0.1
#: Points per x-height along a letter's path when its profile is taken.
PROFILE_DENSITY = 50.0


@dataclass(frozen=True)
class _Profile:
    """A letter's ink, relative to its origin: leftmost and rightmost x in each band."""

    left: dict[int, float]
    right: dict[int, float]
    x_min: float
    x_max: float


def _profile(letters: LetterSet, char: str) -> _Profile | None:
    """The ink profile of a glyph (written alone: main stroke and extras)."""
    paths = [np.asarray(r, dtype=float) for r in letters[char].ink if len(r)]
    if not paths:
        return None
    h = letters.x_height
    dense = []
    for path in paths:
        steps = np.linalg.norm(np.diff(path, axis=0), axis=1) if len(path) > 1 else np.zeros(0)
        s = np.concatenate([[0.0], np.cumsum(steps)])
        n = max(2, int(np.ceil(s[-1] / h * PROFILE_DENSITY)) + 1)
        q = np.linspace(0.0, s[-1], n)
        dense.append(np.column_stack([np.interp(q, s, path[:, 0]), np.interp(q, s, path[:, 1])]))
    ink = np.concatenate(dense)
    bands = np.floor(ink[:, 1] / (BAND * h)).astype(int)
    left: dict[int, float] = {}
    right: dict[int, float] = {}
    for band, x in zip(bands.tolist(), ink[:, 0].tolist(), strict=True):
        left[band] = min(x, left.get(band, x))
        right[band] = max(x, right.get(band, x))
    return _Profile(left, right, float(ink[:, 0].min()), float(ink[:, 0].max()))


def _pair_offset(before: _Profile, after: _Profile, gap: float) -> float:
    """How far right of ``before``'s origin ``after``'s goes so that their inks stay
    ``gap`` apart in every band (each band also against its two neighbours)."""
    needed = [
        before.right[band] - after.left[b] + gap
        for b in after.left
        for band in (b - 1, b, b + 1)
        if band in before.right
    ]
    return max(needed) if needed else before.x_max - after.x_min + gap


def _connector_reach(word: str, xs: list[float], letters: LetterSet) -> tuple[float, float]:
    """Leftmost and rightmost x that the word's connectors can reach: each runs from a
    letter's exit to the next one's entry in its run (:func:`runs`, in the forms the
    word writes them in) and stays within ``connectors.MAX_OFFSET`` of its chord and
    ``connectors.MAX_REACH`` x-heights
    (:func:`~dmpjoin.handwriting.connectors.connector_timing`)."""
    low, high = np.inf, -np.inf
    placed = [Placed(char, np.array([x, 0.0])) for x, char in zip(xs, word, strict=True)]
    for run in runs(placed, letters):
        ends = []
        for pos, at in enumerate(run):
            letter = letters[at.char]
            kind = "modified" if "modified" in letter.kinds else letter.kinds[0]
            form = form_of(pos > 0, pos < len(run) - 1) if len(run) > 1 else "isolated"
            primitive = letter.primitive(form, kind)
            ends.append((at.origin + primitive.start, at.origin + primitive.goal))
        for (_, exit_), (entry, _) in itertools.pairwise(ends):
            chord = float(np.linalg.norm(entry - exit_))
            reach = min(MAX_OFFSET * chord, MAX_REACH * letters.x_height)
            low = min(low, float(min(exit_[0], entry[0])) - reach)
            high = max(high, float(max(exit_[0], entry[0])) + reach)
    return low, high


def _word_positions(
    word: str, letters: LetterSet, profiles: dict[str, _Profile | None]
) -> tuple[list[float], float, float]:
    """x of each letter's origin from the word's start, and the word's left and right
    edges (advances where the set has no ink spacing; else the farthest ink of any of
    its letters and of its connectors, :func:`_connector_reach`)."""
    if letters.spacing is None:
        steps = np.concatenate([[0.0], np.cumsum([letters[c].advance for c in word])])
        return steps[:-1].tolist(), 0.0, float(steps[-1])
    gap = letters.spacing * letters.x_height
    xs: list[float] = [0.0]
    for before, after in itertools.pairwise(word):
        p, q = profiles[before], profiles[after]
        step = letters[before].advance if p is None or q is None else _pair_offset(p, q, gap)
        xs.append(xs[-1] + step)
    lefts, rights = _connector_reach(word, xs, letters)
    for x, char in zip(xs, word, strict=True):
        ink = profiles[char]
        lefts = min(lefts, x if ink is None else x + ink.x_min)
        rights = max(rights, x + (letters[char].advance if ink is None else ink.x_max))
    return xs, lefts, rights


def layout(
    text: str, letters: LetterSet, width: float, spacing: float
) -> tuple[list[list[list[Placed]]], list[str], list[float]]:
    """Greedy word wrap. Returns words per line (placed characters), line texts, advances.

    With the set's ``spacing`` (user sets: letters placed by their ink), each letter of
    a word is placed so that its ink (written alone, :attr:`~.letters.Letter.ink`, in
    bands of ``BAND`` x-heights) stays ``spacing`` x-heights clear of the previous
    letter's, and the next word's ink starts ``space`` after the previous word's ends
    (any of its letters' ink, or its connectors', :func:`_connector_reach`).
    Without it each letter is placed at the previous one's advance, words a space
    apart. ``advances`` are the
    steps from each character (and space) to the next.
    """
    profiles = {c: _profile(letters, c) for c in set(text) if not c.isspace()}
    lines: list[list[list[Placed]]] = []
    texts: list[str] = []
    advances: list[float] = []
    cursor = 0
    for paragraph in text.split("\n"):
        words = paragraph.split()
        current: list[list[Placed]] = []
        line_words: list[str] = []
        x = 0.0  # where the next word's left edge goes
        end = 0.0  # where the previous word's right edge is
        for word in words:
            at = text.index(word, cursor)
            cursor = at + len(word)
            xs, left, right = _word_positions(word, letters, profiles)
            if current and x + right - left > width:
                lines.append(current)
                texts.append(" ".join(line_words))
                current, line_words, x = [], [], 0.0
            start = x - left
            if current:
                advances.append(start - end)
            y = -spacing * len(lines)
            placed = [
                Placed(char, np.array([start + xs[i], y]), at + i) for i, char in enumerate(word)
            ]
            advances.extend([*np.diff(xs).tolist(), right - xs[-1]])
            end = start + right
            current.append(placed)
            line_words.append(word)
            x = end + letters.space
        if current or not words:
            lines.append(current)
            texts.append(" ".join(line_words))
    # drop empty lines at the end (trailing newlines) but keep inner blank lines
    while lines and not lines[-1]:
        lines.pop()
        texts.pop()
    return lines, texts, advances


def runs(word: list[Placed], letters: LetterSet) -> list[list[Placed]]:
    """The joined runs of a word: letters that join their neighbours, in order, except
    where the join would cut through their ink (:mod:`~dmpjoin.handwriting.crossing`)."""
    runs: list[list[Placed]] = []
    for placed in word:
        letter = letters[placed.char]
        if runs and letters[runs[-1][-1].char].joins_right and letter.joins_left:
            before = runs[-1][-1]
            exit_ink = letters[before.char].main_reference(len(runs[-1]) > 1)
            entry_ink = letter.main_reference(True)
            if (
                exit_ink is None
                or entry_ink is None
                or not join_crosses(
                    exit_ink,
                    entry_ink,
                    placed.origin - before.origin,
                    letters.x_height,
                    letters[before.char].reference[1:],
                    letter.reference[1:],
                )
            ):
                runs[-1].append(placed)
                continue
        runs.append([placed])
    return runs
