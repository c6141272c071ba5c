"""The built-in letter set: learned once from the Hershey cursive font, cached on disk
and in memory.

:func:`learn_letter` times a glyph's paths (:func:`~dmpjoin.handwriting.timing.time_path`)
in each of its forms and learns them; :func:`build_builtin` does so for every glyph of the
font; :func:`builtin_letters` returns the set from a cache file keyed by every parameter
(the letter-set JSON of :mod:`.letterformat`, led by its digest: :mod:`.cache`), learning
and writing it when the file is missing, stale or corrupt.
"""

from __future__ import annotations

import hashlib
import json
import logging
import os
import warnings
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

import numpy as np

from .._threads import single_threaded_blas
from .._validation import FloatArray
from ..demonstration import Demonstration
from ..errors import DmpjoinError, FileFormatError
from ..primitive import Primitive
from . import font
from .cache import LETTER_SETS, read_digested, write_digested
from .letterformat import VERSION, letters_from_dict, letters_to_dict
from .letterlearn import KERNEL_RATE, KINDS, learn_primitives
from .letters import FORM_ENDS, FORMS, Letter, LetterSet
from .timing import (
    JUNCTION_DIRECTION,
    EndSpec,
    TimingModel,
    power_law_gain,
    time_path,
)

logger = logging.getLogger("dmpjoin.handwriting")

#: Revision of the built-in builder; bump to invalidate every cache.
BUILD_REVISION = 7
#: Environment variable that redirects the cache directory.
CACHE_ENV = "DMPJOIN_CACHE_DIR"
#: An entry or exit this close (x-heights) to the connecting line point is on it.
ON_LINE = 0.05


class LetterCacheWarning(RuntimeWarning):
    """The letter cache was missing, stale or corrupt and has been rebuilt."""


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
