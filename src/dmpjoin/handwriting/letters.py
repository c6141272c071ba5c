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

Each form is learned as a modified DMP (for joining by overlapping kernels) and as an
original DMP (for the paper's baseline of simple joining):

* **Modified DMP**: ``n = max(MIN_KERNELS, ceil(kernel_rate * T))`` kernels for a
  demonstration of T seconds (default 30 per second, 25–65 for a letter at the
  default speed, where the paper used 15 for its shorter letters; fewer, 20 per
  second, already follow the font to 1 % of the x-height but let the pen ring at a
  stop by up to half its median speed), evenly spaced in
  normalised time with the default width ``sigma = 0.7 / (n - 1)`` (neighbours overlap
  as with the paper's n = 15, sigma = 0.05), alpha_z = 25/s, beta_z = alpha_z / 4,
  sigmoid steepness 100/s, exact integrator, least squares with the demonstration's
  start velocity as the initial state.
* **Original DMP**: the same n, exponential phase ``alpha_v^e = 3 / T`` per second (the
  phase falls to e^-3 at the end, so the last kernels still act), kernel widths from
  their spacing in phase (``h=None``) and delayed goal ``alpha_g = 20``/s (the paper's
  0.1 per sample at 200 Hz), least squares; it follows a letter to 0.05 % of the
  x-height. With the paper's own values (h = 150, 0.1 per sample, 15 kernels) it
  misses a 1–2 s letter by several millimetres, which would make the comparison
  meaningless.
"""

from __future__ import annotations

import dataclasses
import functools
import hashlib
import json
import logging
import os
import warnings
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, ClassVar

import numpy as np
from numpy.typing import ArrayLike

from .._atomic import atomic_write_text
from .._strict import brief, format_version, numbers, parse_json, read_bytes, real
from .._threads import single_threaded_blas
from .._validation import FloatArray, frozen
from ..demonstration import Demonstration
from ..distribution import PrimitiveDistribution
from ..errors import DmpjoinError, FileFormatError, InvalidParameterError
from ..formats import (
    distribution_from_dict,
    distribution_to_dict,
    primitive_from_dict,
    primitive_to_dict,
)
from ..learning import fit
from ..primitive import ModifiedDMP, OriginalDMP, Primitive
from . import font
from .cache import LETTER_SETS, ConnectorCache, read_digested, write_digested
from .connectors import MIN_CONNECTOR, connector_paths
from .timing import (
    JUNCTION_DIRECTION,
    EndSpec,
    TimingModel,
    power_law_gain,
    time_path,
)

logger = logging.getLogger("dmpjoin.handwriting")

FORMAT = "dmpjoin-letterset"
#: Version 2 stores every speed in x-heights per second (version 1: set units/s).
VERSION = 2
#: Fields holding a speed: of the set (over its ``x_height``) and of its timing (over
#: the timing's ``x_height``).
_SPEEDS = ("speed", "gain")
_TIMING_SPEEDS = ("speed", "writing_speed")
#: Revision of the built-in builder; bump to invalidate every cache.
BUILD_REVISION = 6
#: Environment variable that redirects the cache directory.
CACHE_ENV = "DMPJOIN_CACHE_DIR"
FORMS = ("isolated", "initial", "medial", "final")
#: (entry moving, exit moving) of each form.
FORM_ENDS: dict[str, tuple[bool, bool]] = {
    "isolated": (False, False),
    "initial": (False, True),
    "medial": (True, True),
    "final": (True, False),
}
KINDS = ("modified", "original")
#: Default kernels per second of demonstration.
KERNEL_RATE = 30.0
MIN_KERNELS = 6
#: Phase of the original DMP at the end of the demonstration is exp(-ORIGINAL_PHASE_END).
ORIGINAL_PHASE_END = 3.0
ORIGINAL_ALPHA_G = 20.0
#: Sample interval (s) of :attr:`Letter.ink`.
INK_DT = 0.01
#: An entry or exit this close (x-heights) to the connecting line point is on it.
ON_LINE = 0.05


class LetterCacheWarning(RuntimeWarning):
    """The letter cache was missing, stale or corrupt and has been rebuilt."""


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
        keys = [_connector_key(*g, step=step) for g in geometry]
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


# --------------------------------------------------------------------------- learning
def _kernels(duration: float, rate: float) -> int:
    return max(MIN_KERNELS, int(np.ceil(rate * duration)))


def primitive_configs(
    duration: float, kinds: tuple[str, ...] = KINDS, kernel_rate: float = KERNEL_RATE
) -> dict[str, ModifiedDMP | OriginalDMP]:
    """The configuration of each kind of DMP for a stroke of ``duration`` seconds.

    ``max(MIN_KERNELS, ceil(kernel_rate * duration))`` kernels; the original DMP's phase
    falls to ``exp(-ORIGINAL_PHASE_END)`` at ``duration`` (module doc).

    Returns
    -------
    dict of str to ModifiedDMP or OriginalDMP
    """
    n = _kernels(duration, kernel_rate)
    out: dict[str, ModifiedDMP | OriginalDMP] = {}
    if "modified" in kinds:
        out["modified"] = ModifiedDMP(n_kernels=n)
    if "original" in kinds:
        out["original"] = OriginalDMP(
            n_kernels=n,
            h=None,
            alpha_v=ORIGINAL_PHASE_END / duration,
            alpha_g=ORIGINAL_ALPHA_G,
            rate_unit="second",
        )
    return out


def mean_duration(demos: Demonstration | Sequence[Demonstration]) -> float:
    """The duration of one demonstration, or the mean duration of several (seconds)."""
    if isinstance(demos, Demonstration):
        return demos.duration
    return float(np.mean([d.duration for d in demos]))


def learn_primitives(
    demo: Demonstration | Sequence[Demonstration],
    kinds: tuple[str, ...] = KINDS,
    kernel_rate: float = KERNEL_RATE,
) -> dict[str, Primitive]:
    """Learn one demonstration as each kind of DMP (see the module doc for the choices).

    Parameters
    ----------
    demo : Demonstration or sequence of Demonstration
        Several demonstrations of the same stroke give their mean primitive
        (:func:`dmpjoin.fit` of a sequence), with kernels for their mean duration.
    kinds : tuple of {"modified", "original"}
    kernel_rate : float, default=30.0
        Kernels per second of demonstration.

    Returns
    -------
    dict of str to Primitive
    """
    configs = primitive_configs(mean_duration(demo), kinds, kernel_rate)
    return {kind: fit(demo, config) for kind, config in configs.items()}


def _end_spec(point: FloatArray, anchor: FloatArray, moving: bool, x_height: float) -> EndSpec:
    if not moving:
        return EndSpec(False)
    on_line = float(np.linalg.norm(point - anchor)) <= ON_LINE * x_height
    return EndSpec(True, JUNCTION_DIRECTION if on_line else None)


def learn_letter(
    shape: font.GlyphShape,
    model: TimingModel,
    gain: float,
    learn: Callable[[Demonstration], dict[str, Primitive]],
    *,
    joined_path: bool = True,
) -> Letter:
    """Learn one glyph as a letter: its forms and extras, timed as the built-in set times them.

    Parameters
    ----------
    shape : font.GlyphShape
        In x-height units; the letter is in mm at ``model.x_height``.
    model : TimingModel
    gain : float
        Power-law gain of the timing (:func:`~dmpjoin.handwriting.timing.power_law_gain`).
    learn : callable
        ``learn(demo)`` returns ``{kind: primitive}`` (:func:`learn_primitives`, say),
        called for every form (in ``FORMS`` order), then for every extra stroke.
    joined_path : bool, default=True
        Write the forms joined on the left along ``shape.joined_path`` (where the glyph
        has one, kept as the letter's ``joined_reference``) and learn a glyph that does
        not join in the isolated form only. False: ``shape.paths[0]`` in every form, all
        four forms for every glyph, and no joined reference.

    Returns
    -------
    Letter
    """
    h = model.x_height
    entry_anchor = np.array([0.0, font.CONNECT_HEIGHT]) * h
    exit_anchor = np.array([shape.advance, font.CONNECT_HEIGHT]) * h
    forms: dict[str, dict[str, Primitive]] = {}
    joins = shape.joins_left or shape.joins_right
    for form in FORMS if joins or not joined_path else ("isolated",):
        moving_in, moving_out = FORM_ENDS[form]
        joined_left = moving_in and shape.joins_left
        main = (shape.main_path(joined_left) if joined_path else shape.paths[0]) * h
        start = _end_spec(main[0], entry_anchor, joined_left, h)
        end = _end_spec(main[-1], exit_anchor, moving_out and shape.joins_right, h)
        forms[form] = learn(time_path(main, model, gain, start, end).demo)
    extras = tuple(learn(time_path(p * h, model, gain).demo) for p in shape.paths[1:])
    joined_reference = shape.joined_path if joined_path else None
    return Letter(
        shape.char,
        shape.advance * h,
        shape.joins_left,
        shape.joins_right,
        forms,
        extras,
        tuple(p * h for p in shape.paths),
        None if joined_reference is None else joined_reference * h,
    )


def build_builtin(
    timing: TimingModel | None = None,
    kernel_rate: float = KERNEL_RATE,
    characters: str = font.BUILTIN_CHARACTERS,
    kinds: tuple[str, ...] = KINDS,
) -> LetterSet:
    """Learn the built-in letter set from the Hershey cursive font.

    Parameters
    ----------
    timing : TimingModel, optional
        Default ``TimingModel()`` (x-height 10 mm, 40 mm/s, 200 Hz).
    kernel_rate : float, default=30.0
    characters : str, default=font.BUILTIN_CHARACTERS
    kinds : tuple of str, default=("modified", "original")

    Returns
    -------
    LetterSet
        In mm at ``timing.x_height``. Prefer :func:`builtin_letters`, which caches it.
    """
    model = TimingModel() if timing is None else timing
    shapes = font.font_glyphs(characters)
    h = model.x_height
    lower = [shapes[c].paths[0] * h for c in characters if shapes[c].joins_left]
    gain = power_law_gain(lower or [shapes[c].paths[0] * h for c in characters], model)

    def learn(demo: Demonstration) -> dict[str, Primitive]:
        return learn_primitives(demo, kinds, kernel_rate)

    letters = {char: learn_letter(shapes[char], model, gain, learn) for char in characters}
    space = font.font_glyphs("")[" "].advance * h
    return LetterSet(
        name="hershey-cursive",
        letters=letters,
        x_height=h,
        speed=model.speed,
        space=space,
        timing=model,
        gain=gain,
        kernel_rate=kernel_rate,
        info={"source": f"Hershey '{font.FONT_NAME}' font (hershey-fonts 2.1.0)"},
    )


# --------------------------------------------------------------------------- JSON
def _prim_dict(p: Primitive) -> dict[str, Any]:
    data = primitive_to_dict(p)
    data.pop("info", None)
    if "reference" in p.info:
        data["info"] = {"reference": p.info["reference"]}
    return data


def _spread_to_dict(dist: PrimitiveDistribution) -> dict[str, Any]:
    """A distribution as in its own JSON (:func:`dmpjoin.formats.distribution_to_dict`),
    the covariance stored compactly: ``Sigma = (1 - lambda) F^T F`` with its diagonal
    replaced by ``covariance_diagonal`` (how :func:`dmpjoin.fit_distribution` shrinks the
    sample covariance ``F^T F`` of rank ``n_demos - 1``); ``F`` is ``covariance_factor``
    (r, p). A glyph's 4 forms so take kilobytes, not megabytes."""
    data = distribution_to_dict(dist)
    cov = np.asarray(dist.covariance)
    lam = float(dist.shrinkage)
    diagonal = np.diag(cov).copy()
    factor = np.zeros((0, cov.shape[0]))
    if lam < 1.0:
        sample = (cov - lam * np.diag(diagonal)) / (1.0 - lam)
        values, vectors = np.linalg.eigh(sample)
        keep = values > 1e-12 * max(float(values.max()), 0.0)
        factor = (vectors[:, keep] * np.sqrt(values[keep])).T
    del data["covariance"]
    data["covariance_factor"] = factor.tolist()
    data["covariance_diagonal"] = diagonal.tolist()
    return data


def _spread_from_dict(data: Any, source: str) -> PrimitiveDistribution:
    """Rebuild a distribution written by :func:`_spread_to_dict` (or in full)."""
    if isinstance(data, dict) and "covariance_factor" in data:
        try:
            factor = np.asarray(data["covariance_factor"], dtype=float)
            diagonal = np.asarray(data["covariance_diagonal"], dtype=float)
            lam = float(data.get("shrinkage", 0.0))
            factor = factor.reshape(-1, diagonal.size)
        except (KeyError, TypeError, ValueError) as exc:
            raise FileFormatError(f"{source}: invalid covariance factor ({exc})") from None
        cov = (1.0 - lam) * factor.T @ factor
        cov[np.diag_indices_from(cov)] = diagonal
        data = {k: v for k, v in data.items() if not k.startswith("covariance_")}
        data["covariance"] = cov.tolist()
    return distribution_from_dict(data, source)


def letters_to_dict(letters: LetterSet, key: Mapping[str, Any] | None = None) -> dict[str, Any]:
    """The JSON-ready dictionary of a letter set (format version 2: speeds unit-free, in
    x-heights per second)."""
    from .. import __version__

    timing = letters.timing.as_dict()
    for name in _TIMING_SPEEDS:
        value = getattr(letters.timing, name)
        timing[name] = None if value is None else value / letters.timing.x_height
    return {
        "format": FORMAT,
        "version": VERSION,
        "dmpjoin_version": __version__,
        "key": dict(key or {}),
        "name": letters.name,
        "x_height": letters.x_height,
        "speed": letters.speed / letters.x_height,
        "space": letters.space,
        "gain": letters.gain / letters.x_height,
        "kernel_rate": letters.kernel_rate,
        "timing": timing,
        "info": letters.info,
        **({} if letters.spacing is None else {"spacing": letters.spacing}),
        "letters": {
            char: {
                "advance": letter.advance,
                "joins": [letter.joins_left, letter.joins_right],
                "forms": {
                    form: {kind: _prim_dict(p) for kind, p in kinds.items()}
                    for form, kinds in letter.forms.items()
                },
                "extras": [
                    {kind: _prim_dict(p) for kind, p in extra.items()} for extra in letter.extras
                ],
                "reference": [np.round(r, 6).tolist() for r in letter.reference],
                "joined_reference": None
                if letter.joined_reference is None
                else np.round(letter.joined_reference, 6).tolist(),
                **(
                    {
                        "distributions": {
                            form: _spread_to_dict(d) for form, d in letter.distributions.items()
                        }
                    }
                    if letter.distributions
                    else {}
                ),
            }
            for char, letter in letters.letters.items()
        },
    }


def _require(data: Mapping[str, Any], name: str, source: str, kind: type | tuple[type, ...]) -> Any:
    if name not in data:
        raise FileFormatError(f"{source}: missing field {name!r}")
    value = data[name]
    if not isinstance(value, kind) or (isinstance(value, bool) and kind is not bool):
        raise FileFormatError(f"{source}: field {name!r} has the wrong type")
    return value


def _prims(data: Any, source: str) -> dict[str, Primitive]:
    if not isinstance(data, dict) or not data:
        raise FileFormatError(f"{source}: expected an object of primitives by kind")
    out = {}
    for kind, item in data.items():
        if kind not in KINDS:
            raise FileFormatError(f"{source}: unknown kind {kind!r}")
        prim = primitive_from_dict(item, f"{source}.{kind}")
        if prim.kind != kind or prim.n_dims != 2:
            raise FileFormatError(f"{source}.{kind}: not a 2-D {kind} primitive")
        out[kind] = prim
    return out


def letters_from_dict(data: Any, source: str = "<data>") -> LetterSet:
    """Rebuild a letter set from :func:`letters_to_dict` output, validating everything.

    Raises
    ------
    FileFormatError
        Not a letter set, or any malformed field.
    UnsupportedVersionError
        A newer format version.
    """
    version = format_version(data, source, format=FORMAT, current=VERSION, what="letter set")
    try:
        values = {
            name: real(_require(data, name, source, (int, float)), f"{source}: {name}", **spec)
            for name, spec in _SCALAR_RANGES.items()
        }
        timing = _timing(_require(data, "timing", source, dict), source, version)
        if version >= 2:  # speeds in x-heights/s (version 1: set units/s, as in memory)
            for name in _SPEEDS:
                values[name] *= values["x_height"]
        entries = _require(data, "letters", source, dict)
        if len(entries) > MAX_GLYPHS:
            raise FileFormatError(f"{source}: {len(entries):,} letters, above {MAX_GLYPHS:,}")
        max_advance = MAX_ADVANCE * values["x_height"]
        if values["space"] > max_advance:
            raise FileFormatError(f"{source}: space {values['space']:g} above {max_advance:g}")
        letters: dict[str, Letter] = {}
        for char, item in entries.items():
            if len(char) != 1 or not char.isprintable() or char.isspace():
                raise FileFormatError(f"{source}: invalid character key {brief(char)}")
            where = f"{source}: letter {char!r}"
            if not isinstance(item, dict):
                raise FileFormatError(f"{where}: expected an object")
            joins = _require(item, "joins", where, list)
            if len(joins) != 2 or not all(isinstance(j, bool) for j in joins):
                raise FileFormatError(f"{where}: 'joins' must be two booleans")
            forms_data = _require(item, "forms", where, dict)
            unknown = sorted(set(forms_data) - set(FORMS))
            if unknown or "isolated" not in forms_data:
                raise FileFormatError(
                    f"{where}: forms must include 'isolated' and be among {FORMS}, "
                    f"got {brief(sorted(forms_data))}"
                )
            forms = {form: _prims(p, f"{where}.{form}") for form, p in forms_data.items()}
            extras_data = _require(item, "extras", where, list)
            extras = tuple(_prims(p, f"{where}.extra{i}") for i, p in enumerate(extras_data))
            reference = tuple(
                _points(r, f"{where}: reference {i}")
                for i, r in enumerate(_require(item, "reference", where, list))
            )
            joined_ref = item.get("joined_reference")
            joined_reference = (
                None if joined_ref is None else _points(joined_ref, f"{where}: joined_reference")
            )
            advance = real(
                _require(item, "advance", where, (int, float)),
                f"{where}: advance",
                low=0.0,
                high=max_advance,
            )
            spreads = item.get("distributions") or {}
            if not isinstance(spreads, dict) or not set(spreads) <= set(forms):
                raise FileFormatError(f"{where}: 'distributions' must be an object by form")
            distributions = {
                form: _spread_from_dict(d, f"{where}.distributions.{form}")
                for form, d in spreads.items()
            }
            letters[char] = Letter(
                char,
                advance,
                joins[0],
                joins[1],
                forms,
                extras,
                reference,
                joined_reference,
                distributions,
            )
        name = data.get("name", "letters")
        if not isinstance(name, str) or len(name) > 200:
            raise FileFormatError(f"{source}: name must be a string of at most 200 characters")
        info = data.get("info")
        if info is not None and not isinstance(info, dict):
            raise FileFormatError(f"{source}: info must be an object")
        return LetterSet(
            name=name,
            letters=letters,
            x_height=values["x_height"],
            speed=values["speed"],
            space=values["space"],
            timing=timing,
            gain=values["gain"],
            kernel_rate=values["kernel_rate"],
            info=dict(info or {}),
            spacing=_spacing(data.get("spacing"), source),
        )
    except FileFormatError:
        raise
    except (DmpjoinError, TypeError, ValueError, KeyError) as exc:
        raise FileFormatError(f"{source}: invalid letter set ({exc})") from None


#: Ranges of a letter set's scalars (mm, mm/s, gains, kernels per second).
_SCALAR_RANGES: dict[str, dict[str, Any]] = {
    "x_height": {"low": 0.0, "high": 1e6, "open_low": True},
    "speed": {"low": 0.0, "high": 1e6, "open_low": True},
    "space": {"low": 0.0, "high": 1e7},
    "gain": {"low": 0.0, "high": 1e6, "open_low": True},
    "kernel_rate": {"low": 0.0, "high": 1e4, "open_low": True},
}
#: Largest advance (and space) of a glyph, in x-heights.
MAX_ADVANCE = 50.0
#: Most glyphs a letter set may hold.
MAX_GLYPHS = 10_000


def _spacing(value: Any, source: str) -> float | None:
    """The optional clear space between letters (x-heights); files without it: None."""
    if value is None:
        return None
    return real(value, f"{source}: spacing", low=0.0, high=MAX_ADVANCE)


def _timing(data: dict[str, Any], source: str, version: int = VERSION) -> TimingModel:
    """A timing model from untrusted JSON: every field a real number (two for the range).

    ``writing_speed`` may be null; files from before it existed were written at their own
    speed, so a missing one is null too. From version 2 on, ``speed`` and
    ``writing_speed`` are in x-heights per second (of the timing's ``x_height``).
    """
    values: dict[str, Any] = {"writing_speed": None}
    for name, value in data.items():
        where = f"{source}: timing.{name}"
        if name == "speed_range":
            if not isinstance(value, list) or len(value) != 2:
                raise FileFormatError(f"{where} must be two numbers")
            values[name] = tuple(real(v, where) for v in value)
        elif name == "writing_speed" and value is None:
            values[name] = None
        else:
            values[name] = real(value, where)
    if version >= 2:
        height = values.get("x_height", TimingModel.x_height)
        for name in _TIMING_SPEEDS:
            if values.get(name) is not None:
                values[name] *= height
    return TimingModel(**values)


def _points(value: Any, where: str) -> FloatArray:
    """An (n, 2) array of finite points from untrusted JSON."""
    points = numbers(value, where)
    if points.size == 0:
        return points.reshape(0, 2)
    if points.ndim != 2 or points.shape[1] != 2:
        raise FileFormatError(f"{where} must be a list of [x, y] points")
    return points


def save_letters(
    letters: LetterSet, path: str | os.PathLike[str], key: Mapping[str, Any] | None = None
) -> Path:
    """Write a letter set as JSON, atomically.

    Returns
    -------
    Path
    """
    target = Path(path)
    text = json.dumps(letters_to_dict(letters, key), separators=(",", ":"), allow_nan=False)
    atomic_write_text(target, text + "\n")
    return target


def _read_json(path: Path) -> Any:
    return parse_json(read_bytes(path, "letter set"), path)


def load_letters(path: str | os.PathLike[str]) -> LetterSet:
    """Read a letter set written by :func:`save_letters` (``dmpjoin letters learn``).

    Raises
    ------
    FileNotFoundError
        No such file.
    FileFormatError
        Malformed or truncated content.
    UnsupportedVersionError
        A newer format version.
    """
    source = Path(path)
    if not source.is_file():
        raise FileNotFoundError(f"no such letter set: {source}")
    return letters_from_dict(_read_json(source), str(source))


# --------------------------------------------------------------------------- cache
def cache_dir(directory: str | os.PathLike[str] | None = None) -> Path:
    """The letter cache directory: ``directory``, else ``$DMPJOIN_CACHE_DIR``, else
    ``platformdirs.user_cache_dir("dmpjoin")``."""
    if directory is not None:
        return Path(directory)
    env = os.environ.get(CACHE_ENV)
    if env:
        return Path(env)
    import platformdirs

    return Path(platformdirs.user_cache_dir("dmpjoin"))


def _builtin_key(timing: TimingModel, kernel_rate: float, characters: str) -> dict[str, Any]:
    from .. import __version__
    from .timing import TIMING_REVISION

    return {
        "dmpjoin_version": __version__,
        "format_version": VERSION,
        "build_revision": BUILD_REVISION,
        "font": f"hershey-fonts 2.1.0 {font.FONT_NAME}",
        "characters": characters,
        "timing": timing.as_dict(),
        "timing_revision": TIMING_REVISION,
        "kernel_rate": kernel_rate,
        "kinds": list(KINDS),
    }


def builtin_letters(
    timing: TimingModel | None = None,
    kernel_rate: float = KERNEL_RATE,
    *,
    cache: str | os.PathLike[str] | None = None,
    use_cache: bool = True,
) -> LetterSet:
    """The built-in letter set, learned once and cached on disk and in memory.

    The cache file ``letters-<hash>.json`` in :func:`cache_dir` is keyed by a hash of
    every parameter and the package version, and stores that key and the SHA-256 digest
    of its content. A missing, stale (other key), modified (digest mismatch) or invalid
    file is rebuilt (with a :class:`LetterCacheWarning` and a log message for all but a
    missing one); a file is only used after its digest and full validation pass.

    Parameters
    ----------
    timing : TimingModel, optional
    kernel_rate : float, default=30.0
    cache : path-like, optional
        Cache directory (default :func:`cache_dir`).
    use_cache : bool, default=True
        False learns the set afresh and touches no file.

    Returns
    -------
    LetterSet
    """
    model = TimingModel() if timing is None else timing
    if not use_cache:
        with single_threaded_blas():
            return build_builtin(model, kernel_rate)
    key = _builtin_key(model, kernel_rate, font.BUILTIN_CHARACTERS)
    digest = hashlib.sha256(json.dumps(key, sort_keys=True).encode()).hexdigest()[:16]
    path = cache_dir(cache) / f"letters-{digest}.json"
    memo = (str(path.resolve()), digest)

    def make() -> LetterSet:
        letters = _load_cached(path, key)
        if letters is None:
            with single_threaded_blas():
                letters = build_builtin(model, kernel_rate)
            try:
                _save_cache(letters, path, key)
            except OSError as exc:
                logger.warning("cannot write the letter cache %s: %s", path, exc)
        return letters

    # bounded and locked (handwriting.cache): one build per key even from many threads
    return LETTER_SETS.get_or_make(memo, make, path.is_file)


def _save_cache(letters: LetterSet, path: Path, key: Mapping[str, Any]) -> None:
    """Write the cache file: the letter set with its key, led by the digest of both."""
    body = json.dumps(letters_to_dict(letters, key), separators=(",", ":"), allow_nan=False)
    write_digested(path, body + "\n")


def _load_cached(path: Path, key: Mapping[str, Any]) -> LetterSet | None:
    """The cached set if the file's key, digest and content all check out, else None.

    The digest (:data:`~dmpjoin.handwriting.cache.CACHE_DIGEST`: SHA-256 of the file's
    bytes after the digest itself, the key included) catches any edit or corruption that
    still parses; the content then passes the same validation as any letter-set file.
    Anything else is rebuilt with a :class:`LetterCacheWarning`, never used.
    """
    if not path.exists():
        logger.info("no letter cache at %s: learning the built-in letters", path)
        return None
    problem: str
    try:
        data, stale = read_digested(path, json.loads(json.dumps(key)))
        if stale is not None:
            problem = stale
        else:
            letters = letters_from_dict(data, str(path))
            missing = set(font.BUILTIN_CHARACTERS) - set(letters.letters)
            if missing:
                raise FileFormatError(f"missing glyphs {''.join(sorted(missing))!r}")
            return letters
    except (OSError, DmpjoinError) as exc:
        problem = f"corrupt ({exc})"
    message = f"letter cache {path} is {problem}; rebuilding it"
    logger.warning(message)
    warnings.warn(message, LetterCacheWarning, stacklevel=3)
    return None


def clear_memory_cache() -> None:
    """Forget letter sets held in memory (the next call reads or rebuilds the file)."""
    LETTER_SETS.clear()


LetterSource = LetterSet | str | os.PathLike[str] | None
Loader = Callable[[], LetterSet]
