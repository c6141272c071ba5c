"""Fig. 5: handwriting generation, the words "dmp" and "demo" written by joined letters.

Two letter sets write the words with overlap joining (:func:`dmpjoin.handwriting.write`):

``paper``
    The letters used (d, e, m, o, p), each form learned with the paper's settings (delta
    rule, mu = 0.1, L = 100, n = 15, sigma = 0.05, from rest) from the same timed font
    demonstrations as the built-in set. Connectors, which the paper does not have (its
    letters were written with lead-in loops), are learned the same way.
``improved``
    The built-in letter set (least squares, its kernels per second, boundary velocities).
"""

from __future__ import annotations

import dataclasses
import functools
import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from .._validation import FloatArray
from ..demonstration import Demonstration
from ..primitive import Primitive
from .methods import JoinMethod, paper_methods

if TYPE_CHECKING:
    from ..handwriting.letters import LetterSet
    from ..penpath import Handwriting


@dataclass(frozen=True)
class WordResults:
    """The words written with each letter set, and the letters used.

    Attributes
    ----------
    letters : dict of str to array of shape (n, 2)
        The font path of each letter used (mm), for panel A.
    writings : dict of str to dict of str to Handwriting
        ``writings[settings][word]``.
    numbers : dict
        JSON-ready per settings and word: duration, junctions, junction speed ratios,
        distance from the font (:func:`dmpjoin.handwriting.quality`), end-point error.
    titles : dict of str to str
        A description of each letter set, for the figure.
    """

    letters: dict[str, FloatArray]
    writings: dict[str, dict[str, Handwriting]]
    numbers: dict[str, Any]
    titles: dict[str, str]


def _fit_paper(demo: Demonstration, method: JoinMethod) -> Primitive:
    primitive, _ = method.fit(demo)
    return primitive


def paper_letter_set(characters: str, base: LetterSet) -> LetterSet:
    """``characters`` of ``base`` relearned with the paper's settings (modified DMPs only).

    The demonstrations are made as the built-in set makes them
    (:func:`~dmpjoin.handwriting.builtin.learn_letter`: the same font paths, timing model
    and ends, but the main path ``paths[0]`` in every form, without the retraced or
    trimmed entries), then every form and every connector is learned with the paper's
    overlap method (:func:`~dmpjoin.paper.methods.paper_methods`).

    Parameters
    ----------
    characters : str
        Lower-case letters.
    base : LetterSet
        The built-in set (its timing model and power-law gain are reused).
    """
    from ..handwriting import font
    from ..handwriting.builtin import learn_letter

    method = paper_methods()[2]
    model, gain = base.timing, base.gain
    shapes = font.font_glyphs(characters)

    def learn(demo: Demonstration) -> dict[str, Primitive]:
        return {"modified": _fit_paper(demo, method)}

    letters = {
        char: learn_letter(shapes[char], model, gain, learn, joined_path=False)
        for char in dict.fromkeys(characters)
    }
    kwargs: dict[str, Any] = {
        "name": "paper-settings",
        "letters": letters,
        "x_height": base.x_height,
        "speed": base.speed,
        "space": base.space,
        "timing": model,
        "gain": gain,
        "kernel_rate": base.kernel_rate,
        "info": {"source": "built-in demonstrations learned with the paper's settings"},
    }
    letter_set: LetterSet = _paper_letter_set_class()(**kwargs)
    return letter_set


@functools.lru_cache(maxsize=1)
def _paper_letter_set_class() -> type:
    from ..handwriting.letters import LetterSet

    @dataclasses.dataclass(frozen=True)
    class PaperLetterSet(LetterSet):
        """A letter set whose connectors are learned with the paper's settings too.

        They are learned anew at every call (the built-in set remembers them).
        """

        remembers_connectors = False

        def _learn(self, demo: Demonstration, kinds: tuple[str, ...]) -> dict[str, Primitive]:
            return {"modified": _fit_paper(demo, paper_methods()[2])}

    return PaperLetterSet


def write_words(
    words: Sequence[str],
    letters_used: str,
    *,
    cache_dir: str | os.PathLike[str] | None = None,
    base: LetterSet | None = None,
) -> WordResults:
    """Write ``words`` with the paper-settings and the built-in letter sets (overlap joining).

    Parameters
    ----------
    words : sequence of str
    letters_used : str
        The letters of panel A (and of the paper-settings set).
    cache_dir : path-like, optional
        Cache directory of the built-in letter set.
    base : LetterSet, optional
        The improved letter set; default the built-in set (:func:`builtin_letters`).
    """
    from ..handwriting import builtin_letters, quality, write

    if base is None:
        base = builtin_letters(cache=cache_dir)
    sets: Mapping[str, LetterSet] = {
        "paper": paper_letter_set(letters_used + "".join(words), base),
        "improved": base,
    }
    writings: dict[str, dict[str, Handwriting]] = {}
    numbers: dict[str, Any] = {}
    for settings, letter_set in sets.items():
        writings[settings] = {}
        numbers[settings] = {}
        for word in words:
            writing = write(word, letter_set, method="overlap")
            writings[settings][word] = writing
            measured = quality(writing)
            end_errors = [
                _end_error(stroke.trajectory.y, stroke.reference) for stroke in writing.strokes
            ]
            numbers[settings][word] = {
                **measured.as_dict(),
                "duration": writing.duration,
                "end_error_mm": end_errors,
            }
    letters = {char: np.asarray(base[char].reference[0]) for char in letters_used}
    titles = {
        "paper": "paper settings (delta rule, n = 15)",
        "improved": f"{base.name} (lstsq, {base.kernel_rate:g} kernels/s, boundary velocities)",
    }
    return WordResults(letters, writings, numbers, titles)


def _end_error(y: FloatArray, reference: FloatArray) -> float:
    """Distance from the stroke's last sample to the end of its reference path (mm)."""
    if reference.size == 0:
        return float("nan")
    return float(np.linalg.norm(y[-1] - reference[-1]))
