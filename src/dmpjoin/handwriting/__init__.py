"""Handwriting: cursive text written by joined modified DMPs.

text -> glyph strokes (font) -> timed demonstrations -> letter primitives (cached)
-> joined per pen-down stroke -> trajectory -> outputs (:mod:`dmpjoin.render`).

Public functions
----------------
:func:`write`
    Text to :class:`Handwriting` (overlap or simple joining).
:func:`builtin_letters`, :func:`load_letters`, :func:`save_letters`, :func:`learn_letters`
    Letter sets: the built-in Hershey cursive set (cached), JSON files, user folders.
:func:`quality`
    Junction speed ratios and distance from the font.
:func:`letter_sheet`
    A PNG sheet of every glyph of a letter set.
"""

from __future__ import annotations

from .letters import (
    CACHE_ENV,
    Letter,
    LetterCacheWarning,
    LetterSet,
    build_builtin,
    builtin_letters,
    cache_dir,
    load_letters,
    save_letters,
)
from .model import Handwriting, Layout, PenStroke
from .quality import Quality, junction_speed_ratios, quality
from .timing import TimingModel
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
    "build_builtin",
    "builtin_letters",
    "cache_dir",
    "junction_speed_ratios",
    "load_letters",
    "quality",
    "save_letters",
    "write",
]
