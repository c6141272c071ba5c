"""The continuous movements that are cut and joined back: handwritten couplets and LASA shapes.

Couplets (Figs. 3, 4)
---------------------
The paper's couplets were written by a person as one continuous movement and split
apart at the junction. Here the *target* couplet is the font path of the two letters of
the built-in letter set (Hershey cursive, :mod:`dmpjoin.handwriting`), placed side by side
as the writer places them, and timed as **one** movement by the handwriting timing model
(two-thirds power law, pen at rest at both ends, 200 Hz). The junction is the first
letter's exit point, where the writer hands over to the second letter; the second letter
begins with the connecting stroke to its own entry point.

Why not the writer's own, overlap-joined output? That output is made by the method under
test: its kernels, gate and weights shape the movement around the junction, so comparing
the overlap method with it would partly compare the method with itself and favour it.
The timed font path is made without any DMP, like a human demonstration, so all three
methods are judged against the same independent target.

LASA (the Fig. 4 protocol on data no one here wrote)
----------------------------------------------------
The first demonstration of each of the 30 LASA shapes, cut at its middle sample
(``Demonstration.split(n // 2)``).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np

from .._validation import FloatArray
from ..demonstration import Demonstration
from ..errors import InvalidParameterError
from ..handwriting.errors import UnknownCharacterError
from .experiments import Case

if TYPE_CHECKING:
    from ..handwriting.timing import TimingModel

#: The 20 couplets of the statistical evaluation (pairs a cursive writer joins).
COUPLETS = (
    "ab", "am", "an", "ar", "ce", "de", "ea", "el", "ha", "he",
    "in", "io", "la", "le", "ma", "me", "na", "ne", "ol", "on",
)  # fmt: skip
#: The words of Fig. 5 and the letters they use.
WORDS = ("dmp", "demo")
LETTERS_FIG5 = "dmpeo"
#: Search window for the junction sample, as a fraction of the path's length.
ARC_WINDOW = 0.1


def _timing(speed: float | None = None) -> tuple[TimingModel, float]:
    """The built-in letter set's timing model and power-law gain (over the lower case)."""
    from ..handwriting.font import font_glyphs
    from ..handwriting.timing import TimingModel, power_law_gain

    model = TimingModel() if speed is None else TimingModel(speed=speed)
    glyphs = font_glyphs("abcdefghijklmnopqrstuvwxyz")
    paths = [g.paths[0] * model.x_height for c, g in glyphs.items() if c.isalpha()]
    return model, power_law_gain(paths, model)


def couplet_cases(couplets: Sequence[str] = COUPLETS, speed: float | None = None) -> list[Case]:
    """Each couplet as one continuous timed movement, to be cut at its junction.

    Parameters
    ----------
    couplets : sequence of str
        Two lower-case letters each.
    speed : float, optional
        Mean writing speed (mm/s) of the timing model; default the letter set's (40).

    Returns
    -------
    list of Case
        ``demo`` in mm and s (200 Hz), ``cut`` the sample at the first letter's exit.

    Raises
    ------
    InvalidParameterError
        A couplet that is not two letters.
    UnknownCharacterError
        A character outside the lower-case letters of the built-in set.
    """
    from ..handwriting.font import CONNECT_HEIGHT, font_glyphs
    from ..handwriting.timing import time_path

    for pair in couplets:
        if len(pair) != 2:
            raise InvalidParameterError(f"a couplet has two letters, got {pair!r}")
    letters = "".join(couplets)
    unknown = sorted({c for c in letters if not c.isascii() or not c.islower()})
    if unknown:
        raise UnknownCharacterError("".join(unknown))
    model, gain = _timing(speed)
    glyphs = font_glyphs("".join(sorted(set(letters))))
    h = model.x_height
    cases = []
    for pair in couplets:
        first, second = glyphs[pair[0]], glyphs[pair[1]]
        path_a = first.paths[0]
        path_b = second.paths[0] + np.array([first.advance, 0.0])
        anchor = np.array([first.advance, CONNECT_HEIGHT])
        points = np.vstack([path_a, _connector(path_a, path_b, anchor), path_b]) * h
        demo = time_path(points, model, gain).demo
        fraction = _length(path_a) / _length(points / h)
        cut = _junction_sample(demo, path_a[-1] * h, fraction)
        cases.append(Case(pair, demo, cut))
    return cases


def _connector(path_a: FloatArray, path_b: FloatArray, anchor: FloatArray) -> FloatArray:
    """Interior points of the connector from the exit of ``path_a`` to the entry of ``path_b``.

    As the writer builds it (:mod:`dmpjoin.handwriting.connectors`): a cubic Hermite curve
    whose end tangents are the directions of motion there, the font's junction direction
    where a letter meets the connecting line at ``anchor`` and the path's own direction
    elsewhere. Empty when the letters meet. Everything in x-height units.
    """
    from ..handwriting.connectors import MIN_CONNECTOR, hermite

    exit_point, entry_point = path_a[-1], path_b[0]
    if np.linalg.norm(entry_point - exit_point) <= MIN_CONNECTOR:
        return np.zeros((0, 2))
    exit_dir = _direction(exit_point, anchor, path_a[-1] - path_a[-2])
    entry_dir = _direction(entry_point, anchor, path_b[1] - path_b[0])
    curve = hermite(exit_point, exit_dir, entry_point, entry_dir)
    return np.asarray(curve[1:-1])


def _direction(point: FloatArray, anchor: FloatArray, own: FloatArray) -> FloatArray:
    """The junction direction at the connecting line, the path's own direction elsewhere."""
    from ..handwriting.builtin import ON_LINE
    from ..handwriting.timing import JUNCTION_DIRECTION

    if float(np.linalg.norm(point - anchor)) <= ON_LINE:
        return np.asarray(JUNCTION_DIRECTION)
    return own


def _length(points: FloatArray) -> float:
    return float(np.linalg.norm(np.diff(points, axis=0), axis=1).sum())


def _junction_sample(demo: Demonstration, point: FloatArray, fraction: float) -> int:
    """The sample nearest to the junction vertex ``point``, which the timed path passes.

    Only samples whose arc-length fraction is within ``ARC_WINDOW`` of the junction's
    ``fraction`` along the polyline are considered, so a path that passes near the same
    point twice (a loop) is cut at the right pass.
    """
    steps = np.linalg.norm(np.diff(demo.y, axis=0), axis=1)
    arc = np.concatenate([[0.0], np.cumsum(steps)]) / max(float(steps.sum()), 1e-12)
    window = np.flatnonzero(np.abs(arc - fraction) <= ARC_WINDOW)
    distance = np.linalg.norm(demo.y[window] - point, axis=1)
    return int(window[np.argmin(distance)])


def lasa_cases(n_shapes: int | None = None) -> list[Case]:
    """The LASA shapes (first demonstration each), cut at their middle sample.

    Parameters
    ----------
    n_shapes : int, optional
        Only the first ``n_shapes`` shapes (sorted by name); default all 30.
    """
    from ..datasets import lasa_shapes

    shapes = lasa_shapes()
    if n_shapes is not None:
        shapes = shapes[:n_shapes]
    cases = []
    for name, t, y in shapes:
        demo = Demonstration(t, y)
        cases.append(Case(name, demo, demo.n_samples // 2))
    return cases
