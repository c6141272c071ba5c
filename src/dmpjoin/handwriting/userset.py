"""User letter sets: a folder of recorded glyph strokes, learned into a letter set.

The folder's layout, file names and ``letters.json`` are specified in docs/formats.md
("User letter-set folder") and read by :mod:`~dmpjoin.handwriting.letterfolder`; this
module learns them. Strokes are read and trimmed of their at-rest ends, placed from the
glyph's origin (its leftmost point) on the baseline, cut into forms (isolated, initial,
medial, final): each the whole letter, re-timed to be moving at a joining end
(:func:`~dmpjoin.handwriting.forms.moving_ends`), or cut at an entry or exit point
the metadata gives, and each form is learned from the samples
that are not odd (:mod:`~dmpjoin.handwriting.learncheck`: the mean of their
:func:`dmpjoin.fit_distribution`), then checked.

Tempo
-----
The strokes are learned played slower, at ``LEARN_SPEED`` x-heights per second (never
faster than recorded: the transformation system's time constants are fixed in seconds,
so fast learning carries junction transients into the next letter), and the set is
written at the recorded tempo (its timing's ``writing_speed``, x-heights/s) through
tau, which scales time exactly for DMPs.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from .._threads import single_threaded_blas
from ..demonstration import Demonstration
from ..errors import DmpjoinError, FileFormatError
from .builtin import builtin_letters
from .layout import INK_SPACING
from .learncheck import LearnReport, SampleFlag, odd_samples
from .letterfolder import (
    GLYPH_NAMES as GLYPH_NAMES,
)
from .letterfolder import (
    LAYOUT_VERSION as LAYOUT_VERSION,
)
from .letterfolder import (
    METADATA as METADATA,
)
from .letterfolder import (
    Refusal as Refusal,
)
from .letterfolder import (
    check_glyph_meta,
    read_glyph,
    read_metadata,
    refuse,
    stroke_files,
)
from .letterfolder import (
    glyph_char as glyph_char,
)
from .letterfolder import number as _number
from .letterlearn import KERNEL_RATE
from .letters import Letter, LetterSet
from .timing import TimingModel
from .userglyph import learn_glyph

#: Mean pen speed (x-heights per second) at which recorded strokes are learned.
LEARN_SPEED = 2.0


def _recorded_speed(mains: list[Demonstration]) -> float:
    """Mean pen speed (units/s) of the main strokes as recorded (rest trimmed)."""
    length = sum(float(np.linalg.norm(np.diff(d.y, axis=0), axis=1).sum()) for d in mains)
    return length / sum(d.duration for d in mains)


def learn_letters(
    directory: str | os.PathLike[str],
    *,
    extend: bool | None = None,
    kernel_rate: float = KERNEL_RATE,
    cache_dir: str | os.PathLike[str] | None = None,
) -> LetterSet:
    """Learn a letter set from a folder of demonstrations (layout: docs/formats.md).

    Parameters
    ----------
    directory : path-like
    extend : bool, optional
        True adds the glyphs to the built-in set (replacing built-in glyphs of the same
        characters; the user's strokes are scaled to its x-height); False makes a set
        of the user's glyphs only. Default: ``"extends": "builtin"`` in letters.json.
    kernel_rate : float, default=30.0
        Kernels per second of demonstration.
    cache_dir : path-like, optional
        Cache of the built-in set (when extending).

    Returns
    -------
    LetterSet

    Raises
    ------
    FileFormatError
        A missing or malformed letters.json, badly named or unreadable stroke files,
        metadata for glyphs without strokes; values of the wrong type or out of range.
    ResourceLimitError
        A file above ``limits.max_file_bytes``, or a stroke so long that learning it
        needs more than ``limits.max_kernels`` kernels (30 per second) or
        ``limits.max_fit_cells``.
    FileNotFoundError, NotADirectoryError
        No such folder.
    """
    return _learn_folder(Path(directory), extend, kernel_rate, cache_dir, None)


def learn_available(
    directory: str | os.PathLike[str],
    *,
    extend: bool | None = None,
    kernel_rate: float = KERNEL_RATE,
    cache_dir: str | os.PathLike[str] | None = None,
) -> tuple[LetterSet, tuple[Refusal, ...]]:
    """Learn every glyph of a folder that can be learned; list the others with the reason.

    As :func:`learn_letters` (same parameters, same set when nothing is refused), but a
    glyph whose files the loader refuses (unreadable, badly named or numbered, too long,
    an entry after its exit, bad metadata for it) is left out and listed instead of
    failing the whole set. The studio's Learn uses it.

    Returns
    -------
    LetterSet, tuple of Refusal
        The set of the learned glyphs, and the refused ones in file-name order.

    Raises
    ------
    FileFormatError
        What concerns the folder as a whole (a missing or malformed letters.json, two
        file names for one character), or no glyph could be learned (the message lists
        the reasons).
    FileNotFoundError, NotADirectoryError
        No such folder.
    """
    letters, report = learn_report(
        directory, extend=extend, kernel_rate=kernel_rate, cache_dir=cache_dir
    )
    return letters, tuple(report.refused)


def learn_report(
    directory: str | os.PathLike[str],
    *,
    extend: bool | None = None,
    kernel_rate: float = KERNEL_RATE,
    cache_dir: str | os.PathLike[str] | None = None,
    strict: bool = False,
) -> tuple[LetterSet, LearnReport]:
    """Learn a folder as :func:`learn_available` (``strict``: :func:`learn_letters`) and
    say what Learn checked.

    Returns
    -------
    LetterSet, LearnReport
        The set, and the report (:class:`~dmpjoin.handwriting.learncheck.LearnReport`):
        the samples left out as odd and why, every form's fit error, overshoot, end
        error and weight ratio, and (not strict) the refused glyphs. A form that fails
        its check refuses its glyph (strict: raises) with a message naming the glyph,
        the form and the sample.

    Raises
    ------
    FileFormatError, FileNotFoundError, NotADirectoryError
        As :func:`learn_available` (strict: as :func:`learn_letters`).
    """
    report = LearnReport()
    refused: list[Refusal] | None = None if strict else report.refused
    letters = _learn_folder(Path(directory), extend, kernel_rate, cache_dir, refused, report)
    return letters, report


def _nothing_learned(folder: Path, refused: list[Refusal]) -> FileFormatError:
    listed = "; ".join(f"{r.file or r.glyph}: {r.problem}" for r in refused[:5])
    more = f"; and {len(refused) - 5} more" if len(refused) > 5 else ""
    return FileFormatError(f"{folder}: no glyph could be learned ({listed}{more})")


def _learn_folder(
    folder: Path,
    extend: bool | None,
    kernel_rate: float,
    cache_dir: str | os.PathLike[str] | None,
    refused: list[Refusal] | None,
    report: LearnReport | None = None,
) -> LetterSet:
    """:func:`learn_letters` (``refused`` None: the first problem raises) or
    :func:`learn_available` (glyph-level problems are appended to ``refused``)."""
    if not folder.exists():
        raise FileNotFoundError(f"no such letter folder: {folder}")
    if not folder.is_dir():
        raise NotADirectoryError(f"not a folder: {folder}")
    meta = read_metadata(folder)
    meta_path = folder / METADATA
    if "x_height" not in meta:
        raise FileFormatError(f"{meta_path}: missing 'x_height' (data units)")
    x_height = _number(meta["x_height"], f"{meta_path}: x_height", positive=True)
    baseline = _number(meta.get("baseline", 0.0), f"{meta_path}: baseline")
    extends = meta.get("extends")
    if extends not in (None, "builtin"):
        raise FileFormatError(f"{folder / METADATA}: 'extends' must be \"builtin\" or null")
    extend = (extends == "builtin") if extend is None else bool(extend)
    glyph_meta = meta.get("glyphs", {})
    if not isinstance(glyph_meta, dict):
        raise FileFormatError(f"{folder / METADATA}: 'glyphs' must be an object")

    files = stroke_files(folder, refused)
    chars: dict[str, str] = {}
    for name in list(files):
        try:
            chars[name] = glyph_char(name)
        except FileFormatError as exc:
            refuse(refused, folder, name, FileFormatError(f"{files[name][0][0]}: {exc}"))
            del files[name]
    if len(set(chars.values())) != len(chars):
        raise FileFormatError(f"{folder}: two file names stand for the same character")
    # (learning leniently, the metadata of a refused glyph is left unused)
    orphans = sorted(set(glyph_meta) - set(files))
    if orphans and refused is None:
        raise FileFormatError(
            f"{folder / METADATA}: metadata for glyph(s) without stroke files: {', '.join(orphans)}"
        )
    # every glyph's strokes, read once: read[glyph][stroke][sample]
    read: dict[str, list[list[Demonstration]]] = {}
    jitter: dict[str, list[float]] = {}
    for name, paths in files.items():
        try:
            check_glyph_meta(chars[name], glyph_meta.get(name, {}))
            read[name], jitter[name] = read_glyph(paths, baseline)
        except DmpjoinError as exc:
            refuse(refused, folder, name, exc)
    # the samples that differ from their siblings, left out of the tempo and the forms
    flags: dict[str, list[SampleFlag]] = {}
    for name in list(read):
        try:
            flags[name] = odd_samples(read[name][0], x_height, chars[name], jitter[name])
        except DmpjoinError as exc:
            refuse(refused, folder, name, exc)
            del read[name]
    if not read:
        raise _nothing_learned(folder, refused or [])
    base = builtin_letters(cache=cache_dir) if extend else None
    scale = 1.0 if base is None else base.x_height / x_height
    letters: dict[str, Letter] = {}
    # learned slowly, written at the recorded tempo through tau (module doc, "Tempo")
    # from each glyph's first sample kept (its main stroke)
    recorded = _recorded_speed(
        [
            strokes[0][min(set(range(len(strokes[0]))) - {f.sample for f in flags[name]})]
            for name, strokes in read.items()
        ]
    )
    stretch = max(1.0, recorded / (LEARN_SPEED * x_height))
    with single_threaded_blas():
        for name, strokes in read.items():
            try:
                letters[chars[name]] = learn_glyph(
                    chars[name],
                    strokes,
                    files[name],
                    glyph_meta.get(name, {}),
                    x_height,
                    (0.0, baseline),
                    scale,
                    kernel_rate,
                    stretch,
                    report,
                    flags[name],
                )
            except DmpjoinError as exc:
                refuse(refused, folder, name, exc)
    if not letters:
        raise _nothing_learned(folder, refused or [])
    if refused is not None:
        refused.sort(key=lambda r: (r.file or r.glyph or "", r.problem))
    mains = [letter.forms["isolated"]["modified"] for letter in letters.values()]
    lengths = []
    durations = []
    for p in mains:
        traj = p.rollout()
        lengths.append(float(np.linalg.norm(np.diff(traj.y, axis=0), axis=1).sum()))
        durations.append(p.duration)
    speed = sum(lengths) / sum(durations)
    space_default = 0.8 * x_height
    space = _number(meta.get("space", space_default), f"{meta_path}: space", positive=True)
    space *= scale
    name = meta.get("name", folder.name)
    if not isinstance(name, str) or len(name) > 200:
        raise FileFormatError(
            f"{folder / METADATA}: name must be a string of at most 200 characters"
        )
    info = {"source": str(folder), "extends": "builtin" if base else None}
    if base is not None:
        merged = {**base.letters, **letters}
        return LetterSet(
            name=f"{base.name}+{name}",
            letters=merged,
            x_height=base.x_height,
            speed=base.speed,
            space=base.space,
            timing=base.timing,
            gain=base.gain,
            kernel_rate=kernel_rate,
            info=info,
        )
    # a recorded hand is written at its own tempo unless told otherwise
    timing = TimingModel(
        x_height=x_height * scale,
        speed=speed,
        writing_speed=speed * stretch if stretch > 1.0 else None,
    )
    return LetterSet(
        name=name,
        letters=letters,
        x_height=x_height * scale,
        speed=speed,
        space=space,
        timing=timing,
        gain=speed,
        kernel_rate=kernel_rate,
        info=info,
        spacing=INK_SPACING,
    )
