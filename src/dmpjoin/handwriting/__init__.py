"""Handwriting: cursive text written by joined modified DMPs.

text -> glyph strokes (font) -> timed demonstrations -> letter primitives (cached)
-> joined per pen-down stroke -> trajectory -> outputs (:mod:`dmpjoin.render`).

Public functions
----------------
:func:`write`
    Text to :class:`Handwriting` (joining by overlapping kernels, or the simple
    baseline with modified or original DMPs).
:func:`builtin_letters`, :func:`load_letters`, :func:`save_letters`, :func:`learn_letters`
    Letter sets: the built-in Hershey cursive set (learned once, cached as JSON in
    :func:`cache_dir`), letter-set files, user folders of recorded strokes.
:func:`quality`, :func:`junction_speed_ratios`, :func:`font_distance`
    Speed at the junctions over the stroke's median speed; distance from the font.
:func:`letter_sheet`
    A PNG sheet of every glyph of a letter set.

How the built-in letters are made
---------------------------------
* **Cut** (:mod:`.font`): each glyph's font strokes become one main path (strokes that
  continue or retrace one another are merged) and extras (dots, crossings, second
  strokes of capitals) written after the word. Lower-case letters enter and leave on
  the font's connecting line; the oval letters and w, joined on the left, begin there
  and retrace their own top back to their first point; e enters its eye from the top.
* **Timed** (:mod:`.timing`): centripetal spline through the points, two-thirds power
  law speed (smoothed, clipped), stops at cusps and at ends that do not join, the
  junction velocity (up and right, the same for every letter) at ends that join,
  sampled at 200 Hz. Each letter is learned in four forms (isolated, initial, medial,
  final) by its ends (:mod:`.letters`), as modified and as original DMPs (:mod:`.letterlearn`).
* **Joined** (:mod:`.writer`): the letters of a word in their forms, with connector
  primitives where an entry is away from the previous exit (:mod:`.connectors`), joined
  by overlapping kernels into one pen-down stroke; pen-up travel is minimum jerk.
"""

from __future__ import annotations

from ..penpath import Handwriting, Layout, PenStroke
from .builtin import (
    CACHE_ENV,
    LetterCacheWarning,
    build_builtin,
    builtin_letters,
    cache_dir,
)
from .errors import UnknownCharacterError
from .letterformat import load_letters, save_letters
from .letters import Letter, LetterSet
from .quality import Quality, font_distance, junction_speed_ratios, quality
from .sheet import letter_sheet
from .timing import TimingModel
from .userset import learn_letters
from .writer import write

__all__ = [
    "CACHE_ENV",
    "Handwriting",
    "Layout",
    "Letter",
    "LetterCacheWarning",
    "LetterSet",
    "PenStroke",
    "Quality",
    "TimingModel",
    "UnknownCharacterError",
    "build_builtin",
    "builtin_letters",
    "cache_dir",
    "font_distance",
    "junction_speed_ratios",
    "learn_letters",
    "letter_sheet",
    "load_letters",
    "quality",
    "save_letters",
    "write",
]
