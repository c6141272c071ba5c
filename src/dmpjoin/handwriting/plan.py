"""Planning: every pen-down stroke of a laid-out text as primitives, before timing.

Step 3 of :func:`~dmpjoin.handwriting.write`. Each joined run of a word becomes one
stroke: its letters, each in the form its place needs (initial, medial, final; isolated
for a run of one), with a connector between two letters where the exit and the next
entry do not meet (:meth:`~dmpjoin.handwriting.letters.LetterSet.connectors`, asked for
all at once); each letter's extra strokes (dots, bars) follow the word as strokes of
their own.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np

from .._cache import BoundedCache
from .._validation import FloatArray, frozen
from ..primitive import Primitive
from .layout import Placed, runs
from .letters import LetterSet, form_of

#: Seconds at each end of a letter over which its end acceleration is read
#: (:func:`end_accelerations`).
ACCELERATION_SPAN = 0.12
#: Finest step (s) of the rollout from which it is read.
ACCELERATION_DT = 0.005

#: The end accelerations of the letters drawn without variation, by the primitive's id:
#: those are the set's own primitive objects, drawn again write after write. Each entry
#: holds its primitive, so an id cannot be reused while its entry is kept.
END_ACCELERATIONS: BoundedCache[tuple[Primitive, tuple[FloatArray, FloatArray]]] = BoundedCache(
    1024, "letter end accelerations"
)


@dataclass(frozen=True)
class Planned:
    """A pen-down stroke before timing: its primitives (the first one placed; each next
    one starts where the previous one ends), references and characters."""

    prims: list[Primitive]
    refs: list[FloatArray]
    written: str
    joined: bool  # a run of letters and connectors (False: one extra stroke)
    #: for each primitive, the position in the text of the character it writes (-1: a
    #: connector)
    pieces: tuple[int, ...] = ()

    @property
    def end(self) -> FloatArray:
        """Where the stroke ends (letter-set units)."""
        return np.asarray(self.prims[0].start + sum(p.goal - p.start for p in self.prims))


def plan(
    lines: list[list[list[Placed]]],
    letters: LetterSet,
    kind: str,
    variation: float = 0.0,
    rng: np.random.Generator | None = None,
) -> list[Planned]:
    """Every pen-down stroke in writing order: each run, then the word's extra strokes.

    The letters are drawn first (in writing order), then every connector of the text is
    asked for at once (:meth:`~dmpjoin.handwriting.letters.LetterSet.connectors`: the new
    ones are timed and learned in one batch).
    """
    rng = rng or np.random.default_rng(0)
    order: list[list[tuple[Placed, Primitive]] | Planned] = []
    for line in lines:
        for word in line:
            extras: list[Planned] = []
            for run in runs(word, letters):
                order.append(draw_run(run, letters, kind, variation, rng))
                for placed in run:
                    letter = letters[placed.char]
                    for j, extra in enumerate(letter.extras):
                        ref = letter.reference[1 + j :][:1]
                        extras.append(
                            Planned(
                                [translated(extra[kind], placed.origin)],
                                [r + placed.origin for r in ref],
                                placed.char,
                                False,
                                (placed.index,),
                            )
                        )
            order.extend(extras)
    runs_drawn = [item for item in order if isinstance(item, list)]
    # each drawn letter's accelerations at its ends (a letter drawn twice is rolled once)
    ends = {id(p): kept_end_accelerations(p, variation) for item in runs_drawn for _, p in item}
    junctions = [
        (
            a.origin + p.goal,
            p.end_velocity,
            b.origin + q.start,
            q.start_velocity,
            ends[id(p)][1],
            ends[id(q)][0],
        )
        for item in runs_drawn
        for (a, p), (b, q) in itertools.pairwise(item)
    ]
    # each junction's exit point with its connector, in writing order
    links = iter(zip(junctions, letters.connectors(junctions, kind), strict=True))
    plan: list[Planned] = []
    for item in order:
        if isinstance(item, Planned):
            plan.append(item)
            continue
        prims: list[Primitive] = []
        refs: list[FloatArray] = []
        pieces: list[int] = []
        for index, (placed, p) in enumerate(item):
            if index > 0:
                (exit_point, *_), link = next(links)
                if link is not None:
                    prims.append(link)
                    pieces.append(-1)
                    refs.append(np.asarray(link.info["reference"]) + exit_point)
            prims.append(translated(p, placed.origin) if not prims else p)
            pieces.append(placed.index)
            reference = letters[placed.char].main_reference(index > 0)
            if reference is not None:
                refs.append(reference + placed.origin)
        written = "".join(placed.char for placed, _ in item)
        plan.append(Planned(prims, refs, written, True, tuple(pieces)))
    return plan


def draw_run(
    run: list[Placed],
    letters: LetterSet,
    kind: str,
    variation: float,
    rng: np.random.Generator,
) -> list[tuple[Placed, Primitive]]:
    """The letters of a run, each in the form its place needs, drawn with ``variation``."""
    last = len(run) - 1
    drawn = []
    for index, placed in enumerate(run):
        form = form_of(index > 0, index < last) if len(run) > 1 else "isolated"
        drawn.append((placed, letters[placed.char].draw(form, kind, variation, rng)))
    return drawn


def translated(p: Primitive, offset: FloatArray) -> Primitive:
    """``p`` moved by ``offset`` (start and goal)."""
    return p.moved(p.start + offset, p.goal + offset)


def kept_end_accelerations(p: Primitive, variation: float) -> tuple[FloatArray, FloatArray]:
    """:func:`end_accelerations` of ``p``, kept in ``END_ACCELERATIONS`` when ``p`` was
    drawn without variation (a set's own primitive; a drawn instance is new each time)."""
    if variation != 0:
        return end_accelerations(p)

    def make() -> tuple[Primitive, tuple[FloatArray, FloatArray]]:
        start, end = end_accelerations(p)
        return p, (frozen(start), frozen(end))

    return END_ACCELERATIONS.get(id(p), make)[1]


def end_accelerations(p: Primitive) -> tuple[FloatArray, FloatArray]:
    """The accelerations (units/s^2) of ``p`` at its first and last moment.

    Each is the second derivative of the least-squares cubic in time through the
    rollout's positions over its first (last) ``ACCELERATION_SPAN`` seconds (at most a
    third of it). Not the rollout's own acceleration there: a modified DMP's gate halves
    its forcing in its last few hundredths of a second, which the kernels only partly
    make up for, so a primitive rolled out alone ends with an acceleration swing
    several times its size (416 against 25 units/s^2 on a demonstration moving at its
    end) that its positions hardly show, and that the joined forcing does not have (the
    refit spreads it over the next part's kernels). The cubic reads the demonstration's
    acceleration back to within 4 % (200 samples/s) and 7 % (83 samples/s) of its mean
    size, in the median.
    """
    traj = p.rollout(dt=min(p.dt, ACCELERATION_DT))
    t, y = np.asarray(traj.t), np.asarray(traj.y)
    span = min(ACCELERATION_SPAN, float(t[-1]) / 3.0)
    out = []
    for at, near in ((t[0], t <= t[0] + span), (t[-1], t >= t[-1] - span)):
        coefficients = np.polynomial.polynomial.polyfit(t[near] - at, y[near], 3)
        out.append(2.0 * coefficients[2])
    return out[0], out[1]
