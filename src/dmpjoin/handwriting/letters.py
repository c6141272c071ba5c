"""Letter sets: every glyph learned once as primitives, saved as versioned JSON.

A :class:`LetterSet` maps characters to :class:`Letter` objects. A letter that joins its
neighbours is learned in four *forms*, one per combination of its ends:

==========  ==================  =====================================================
form        (entry, exit)       used for
==========  ==================  =====================================================
isolated    (rest, rest)        a letter written alone
initial     (rest, moving)      the first letter of a joined run
medial      (moving, moving)    a letter inside a run
final       (moving, rest)      the last letter of a run
==========  ==================  =====================================================

A moving end is what a letter *cut out of a word* looks like: it is already moving at
its first sample and still moving at its last, and those boundary velocities are data
for learning (docs/paper-notes.md, "Initial state"); a rest end is where a stroke starts or stops.
Glyphs that do not join (capitals, digits, punctuation) and the extra strokes (i and j
dots, t and x crossings, second strokes of capitals) have the isolated form only.

Each form is learned as a modified and as an original DMP (:mod:`.letterlearn` gives the
kernels and time constants); letter sets are saved as versioned JSON (:mod:`.letterformat`,
docs/formats.md); the built-in set is learned from the Hershey font and cached
(:mod:`.builtin`).
"""

from __future__ import annotations

import dataclasses
import functools
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any, ClassVar

import numpy as np
from numpy.typing import ArrayLike

from .._validation import FloatArray, frozen
from ..demonstration import Demonstration
from ..distribution import PrimitiveDistribution
from ..errors import InvalidParameterError
from ..primitive import Primitive
from .cache import ConnectorCache
from .connectors import MIN_CONNECTOR, connector_paths
from .letterlearn import KERNEL_RATE, KINDS, learn_primitives
from .timing import TimingModel

FORMS = ("isolated", "initial", "medial", "final")
#: (entry moving, exit moving) of each form.
FORM_ENDS: dict[str, tuple[bool, bool]] = {
    "isolated": (False, False),
    "initial": (False, True),
    "medial": (True, True),
    "final": (True, False),
}
#: Sample interval (s) of :attr:`Letter.ink`.
INK_DT = 0.01


def form_of(joined_left: bool, joined_right: bool) -> str:
    """The form of a letter joined on the left and/or right."""
    return {
        (False, False): "isolated",
        (False, True): "initial",
        (True, True): "medial",
        (True, False): "final",
    }[(joined_left, joined_right)]


@dataclass(frozen=True)
class Letter:
    """One glyph of a letter set, learned.

    Parameters
    ----------
    char : str
    advance : float
        Advance width (letter-set units).
    joins_left, joins_right : bool
    forms : dict of str to dict of str to Primitive
        ``forms[form][kind]``: the main stroke, in each form it has (see module doc),
        as a ``"modified"`` and/or ``"original"`` DMP. Positions are relative to the
        glyph's origin (left end of its advance on the baseline).
    extras : tuple of dict of str to Primitive
        Strokes written after the word, each ``{kind: primitive}``.
    reference : tuple of array of shape (n_points, 2)
        The source path of the main stroke and of each extra (the font's polyline, or
        the recorded demonstration), relative to the origin.
    joined_reference : array of shape (n_points, 2), optional
        The source path of the main stroke as written when joined on the left, where it
        differs (a retraced lead-in, a trimmed entry).
    distributions : dict of str to PrimitiveDistribution, optional
        ``distributions[form]``: the variability of the main stroke's modified DMP in
        that form, where the glyph was learned from several samples
        (:func:`dmpjoin.fit_distribution`); ``write(..., variation=...)`` draws from it.
    """

    char: str
    advance: float
    joins_left: bool
    joins_right: bool
    forms: Mapping[str, Mapping[str, Primitive]]
    extras: tuple[Mapping[str, Primitive], ...] = ()
    reference: tuple[FloatArray, ...] = ()
    joined_reference: FloatArray | None = None
    distributions: Mapping[str, PrimitiveDistribution] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if "isolated" not in self.forms:
            raise InvalidParameterError(f"letter {self.char!r} has no isolated form")
        unknown = set(self.forms) - set(FORMS)
        if unknown:
            raise InvalidParameterError(f"letter {self.char!r}: unknown form(s) {sorted(unknown)}")
        object.__setattr__(
            self, "reference", tuple(frozen(np.asarray(r, dtype=float)) for r in self.reference)
        )
        if self.joined_reference is not None:
            object.__setattr__(
                self, "joined_reference", frozen(np.asarray(self.joined_reference, float))
            )

    def main_reference(self, joined_left: bool) -> FloatArray | None:
        """The source path of the main stroke as written (joined on the left or not)."""
        if joined_left and self.joined_reference is not None:
            return self.joined_reference
        return self.reference[0] if self.reference else None

    def primitive(self, form: str, kind: str) -> Primitive:
        """The main stroke in ``form`` (falling back to isolated) as a ``kind`` DMP."""
        forms = self.forms.get(form) or self.forms["isolated"]
        if kind not in forms:
            raise InvalidParameterError(f"letter {self.char!r} has no {kind!r} primitive")
        return forms[kind]

    def draw(self, form: str, kind: str, variation: float, rng: np.random.Generator) -> Primitive:
        """One instance of the main stroke: drawn from its distribution (modified DMPs of
        a glyph learned from several samples, ``variation`` standard deviations), else
        :meth:`primitive`. ``variation=0`` is always :meth:`primitive`."""
        name = form if form in self.forms else "isolated"
        if variation == 0 or kind != "modified" or name not in self.distributions:
            return self.primitive(form, kind)
        return self.distributions[name].sample(rng, scale=variation)

    @property
    def kinds(self) -> tuple[str, ...]:
        """Kinds of primitive available for every form."""
        return tuple(k for k in KINDS if all(k in f for f in self.forms.values()))

    @functools.cached_property
    def ink(self) -> tuple[FloatArray, ...]:
        """The letter as written alone: its isolated main stroke and its extra strokes,
        rolled out at 100 Hz (modified DMPs where it has them), relative to its origin.
        Computed once per letter (a derived value of a frozen object); the layout
        places letters by it (:func:`~dmpjoin.handwriting.layout.layout`)."""
        kind = "modified" if "modified" in self.kinds else self.kinds[0]
        strokes = [self.primitive("isolated", kind), *(extra[kind] for extra in self.extras)]
        return tuple(frozen(np.asarray(p.rollout(dt=INK_DT).y)) for p in strokes)


@dataclass(frozen=True)
class LetterSet:
    """A learned letter set.

    Parameters
    ----------
    name : str
    letters : dict of str to Letter
    x_height : float
        Height of a lower-case x in the set's units (mm for the built-in set).
    speed : float
        Mean pen-down speed of the letters (units/s).
    space : float
        Advance of a space (units).
    timing : TimingModel
        Timing of connectors.
    gain : float
        Power-law gain (units/s) of connectors.
    kernel_rate : float
        Kernels per second for connectors (and the letters).
    info : dict
        Free-form description (source, parameters).
    spacing : float, optional
        Clear space, in x-heights, between the inks of neighbouring letters
        (:func:`~dmpjoin.handwriting.layout.layout` places the letters by their ink, and
        ``space`` is then the clear space between words); None (the built-in set)
        places each letter at the previous one's ``advance``.
    connector_cache : ConnectorCache, optional
        The connectors learned so far (:meth:`connectors`); a new set starts empty.
        Not part of the set's value (not compared, not saved).
    """

    #: Whether :meth:`connectors` keeps what it learns in :attr:`connector_cache`.
    remembers_connectors: ClassVar[bool] = True

    name: str
    letters: Mapping[str, Letter]
    x_height: float
    speed: float
    space: float
    timing: TimingModel
    gain: float
    kernel_rate: float = KERNEL_RATE
    info: dict[str, Any] = field(default_factory=dict, compare=False)
    spacing: float | None = None
    connector_cache: ConnectorCache = field(
        default_factory=lambda: ConnectorCache(), compare=False, repr=False
    )

    @property
    def characters(self) -> str:
        """Characters with a glyph (the space is always available)."""
        return "".join(sorted(self.letters))

    def __contains__(self, char: object) -> bool:
        return char == " " or char in self.letters

    def __getitem__(self, char: str) -> Letter:
        return self.letters[char]

    def kinds(self) -> tuple[str, ...]:
        """Kinds of primitive every letter has."""
        return tuple(k for k in KINDS if all(k in letter.kinds for letter in self.letters.values()))

    def connectors(
        self,
        ends: Sequence[tuple[ArrayLike, ...]],
        kind: str,
    ) -> list[Primitive | None]:
        """The ``kind`` connector of each junction, None where exit and entry meet.

        The connectors not yet in :attr:`connector_cache` are timed in one vectorised
        pass (:func:`~dmpjoin.handwriting.connectors.connector_paths`) and learned, then
        kept there (keyed by the geometry, positions rounded to 1e-6 and velocities to
        0.1 units/s; with the built-in set every exit is the same, so there are few).
        :func:`~dmpjoin.handwriting.write` asks for all the connectors of a text at once.

        Parameters
        ----------
        ends : sequence of (exit_point, exit_velocity, entry_point, entry_velocity[,
            exit_acceleration, entry_acceleration])
            Each an array of shape (2,), in the set's units; with the accelerations the
            connector meets them too (:func:`~dmpjoin.handwriting.connectors.quintic`).
        kind : {"modified", "original"}

        Returns
        -------
        list of Primitive or None
            One per junction; each primitive's ``info["reference"]`` is the connector's
            smooth path, relative to the exit point.
        """
        geometry = [connector_ends(*item) for item in ends]
        # accelerations to ACCELERATION_KEY of speed^2 / x-height, 7-14 % of the 99th
        # percentile inside the letters of the benchmark's sets (the same exit of two
        # forms of a letter, rolled out from different starts, differs by about 10 %)
        step = ACCELERATION_KEY * self.speed**2 / self.x_height
        # where exit and entry meet there is no connector, whatever the velocities: one key
        meet = MIN_CONNECTOR * self.x_height
        keys = [
            () if float(np.linalg.norm(g[0])) <= meet else _connector_key(*g, step=step)
            for g in geometry
        ]
        cache = self.connector_cache if self.remembers_connectors else ConnectorCache()
        # a snapshot of what is known: other threads may change the cache meanwhile
        known = cache.entries(keys)
        # the first junction of each geometry not known yet stands for it (as learned alone)
        missing: dict[tuple[float, ...], tuple[FloatArray, ...]] = {}
        for key, g in zip(keys, geometry, strict=True):
            if key not in missing and not (key in known and known[key].known(kind)):
                missing[key] = g
        new = [key for key in missing if key not in known]
        far = [
            k for k in new if float(np.linalg.norm(missing[k][0])) > MIN_CONNECTOR * self.x_height
        ]
        ends_far = [(np.zeros(2), missing[k][1], missing[k][0], *missing[k][2:]) for k in far]
        paths = connector_paths(ends_far, self.timing, self.gain, self.x_height) if far else []
        timed = dict(zip(far, paths, strict=True))
        for key in missing:
            path = known[key].path if key in known else timed.get(key)
            learned_kind: dict[str, Primitive] = {}
            if path is not None:
                learned = self._learn(path.demo, (kind,))[kind]
                info = {**learned.info, "reference": frozen(np.asarray(path.smooth))}
                learned_kind[kind] = dataclasses.replace(learned, info=info)
            known[key] = cache.put(key, path, learned_kind)
        return [known[key].primitive(kind) for key in keys]

    def _learn(self, demo: Demonstration, kinds: tuple[str, ...]) -> dict[str, Primitive]:
        """Learn a connector's demonstration as each of ``kinds``."""
        return learn_primitives(demo, kinds, self.kernel_rate)


#: Connectors' end accelerations are told apart in steps of this many speed^2 / x-height
#: (:meth:`LetterSet.connectors`).
ACCELERATION_KEY = 1.0


def _connector_key(
    delta: FloatArray,
    exit_velocity: FloatArray,
    entry_velocity: FloatArray,
    *accelerations: FloatArray,
    step: float = 1.0,
) -> tuple[float, ...]:
    """A connector's geometry as a cache key: positions to 1 micro-unit, velocities to
    0.1 unit/s (the exits of different letters differ by less than a sample's rounding of
    their durations), accelerations to whole multiples of ``step`` (units/s^2):
    ``(dx, dy, v0x, v0y, v1x, v1y[, a0x, a0y, a1x, a1y])``."""
    return tuple(
        np.round(delta, 6).tolist()
        + np.round(np.concatenate([exit_velocity, entry_velocity]), 1).tolist()
        + (np.round(np.concatenate([np.zeros(0), *accelerations]) / step) * step).tolist()
    )


def connector_ends(
    exit_point: ArrayLike,
    exit_velocity: ArrayLike,
    entry_point: ArrayLike,
    entry_velocity: ArrayLike,
    *accelerations: ArrayLike,
) -> tuple[FloatArray, ...]:
    """The geometry a connector depends on: entry minus exit, the two velocities and,
    when given, the two accelerations (exit, entry).

    Returns
    -------
    delta, exit_velocity, entry_velocity[, exit_acc, entry_acc] : array of shape (2,)
    """
    p0, v0 = np.asarray(exit_point, float), np.asarray(exit_velocity, float)
    p1, v1 = np.asarray(entry_point, float), np.asarray(entry_velocity, float)
    return (p1 - p0, v0, v1, *(np.asarray(a, float) for a in accelerations))
