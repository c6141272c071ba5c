"""User letter sets: a folder of recorded glyph strokes, learned into a letter set.

Layout of the folder
--------------------
::

    DIR/
      letters.json      metadata (required)
      a.0.csv           stroke 0 of the glyph "a": its main stroke, joined to neighbours
      a.1.csv           stroke 1, 2, ...: extra strokes written after the word (a dot)
      T.0.npy, period.0.json, u00e9.0.csv, ...

Every stroke file is a demonstration that :func:`dmpjoin.read_demonstration` reads, with
time and two coordinates: CSV with a header ``t,x,y``; ``.npy`` with columns t, x, y;
``.npz`` or JSON with ``t`` and ``y`` (n, 2). Coordinates are in any unit (the tablet's
mm, say), x to the right and y **up**, in one frame for all files; time in seconds.

A file is named ``<glyph>.<index>.<ext>``. ``<glyph>`` is the character itself (letters,
digits and any character allowed in a file name except ``.``), a name from
:data:`GLYPH_NAMES` (``period``, ``comma``, ``slash``, ...) or ``uXXXX`` (hexadecimal code
point; use it for capitals on case-insensitive file systems). Indices start at 0 and
have no gaps.

``letters.json``::

    {
      "name": "my hand",             # optional
      "x_height": 9.0,               # required: height of a lower-case x, data units
      "baseline": 0.0,               # optional: y of the baseline (default 0)
      "space": 7.0,                  # optional: advance of a space (default 0.8 x_height)
      "extends": "builtin",          # optional: add to / override the built-in set
      "glyphs": {                    # optional, per glyph (same names as the files)
        "a": {
          "left": 0.0,               # x of the glyph's origin (default: leftmost point)
          "advance": 11.0,           # advance width (default: x extent + 0.1 x_height)
          "joins": [true, true],     # joins left / right (default: lower-case letters)
          "entry": [1.2, 5.0],       # where it is cut to join on the left (optional)
          "exit": [10.8, 5.0]        # where it is cut to join on the right (optional)
        }
      }
    }

Entry and exit points
---------------------
A letter recorded alone starts and stops at rest. Joined inside a word it must be
moving at its ends, like a letter cut out of a couplet. ``entry`` and ``exit`` say where
the main stroke is cut (at the sample nearest to the point, velocity kept): the medial
form is the piece between them, the initial form runs from the start to the exit, the
final form from the entry to the end, the isolated form is the whole stroke. Without
them every form is the whole stroke.
"""

from __future__ import annotations

import os
import re
import sys
from pathlib import Path
from typing import Any

import numpy as np

from .._strict import MAX_MAGNITUDE, brief, parse_json, read_bytes, real
from .._threads import single_threaded_blas
from ..demonstration import Demonstration, read_demonstration
from ..errors import DmpjoinError, FileFormatError
from ..primitive import Primitive
from .letters import (
    FORM_ENDS,
    FORMS,
    KERNEL_RATE,
    KINDS,
    Letter,
    LetterSet,
    builtin_letters,
    learn_primitives,
)
from .timing import TimingModel

__all__ = ["GLYPH_NAMES", "METADATA", "glyph_char", "learn_letters"]

METADATA = "letters.json"
#: Names for characters that are awkward in file names.
GLYPH_NAMES = {
    "period": ".",
    "comma": ",",
    "colon": ":",
    "semicolon": ";",
    "exclam": "!",
    "question": "?",
    "quotesingle": "'",
    "quotedbl": '"',
    "hyphen": "-",
    "parenleft": "(",
    "parenright": ")",
    "ampersand": "&",
    "slash": "/",
    "backslash": "\\",
    "asterisk": "*",
}
_FILE = re.compile(r"^(?P<glyph>.+)\.(?P<index>\d+)\.(?P<ext>csv|npy|npz|json)$", re.IGNORECASE)
_SUFFIXES = (".csv", ".npy", ".npz", ".json")


def glyph_char(name: str) -> str:
    """The character a glyph name stands for.

    Raises
    ------
    FileFormatError
        Not a single character, a known name or ``uXXXX``.
    """
    if name in GLYPH_NAMES:
        return GLYPH_NAMES[name]
    match = re.fullmatch(r"[uU]\+?([0-9a-fA-F]{4,6})", name)
    code = int(match.group(1), 16) if match else None
    if code is not None and code <= sys.maxunicode and chr(code).isprintable():
        if not chr(code).isspace():
            return chr(code)
    if code is None and len(name) == 1 and name.isprintable() and not name.isspace():
        return name
    raise FileFormatError(
        f"unknown glyph name {name!r}: use the character itself, one of "
        f"{', '.join(sorted(GLYPH_NAMES))} or uXXXX"
    )


def _metadata(directory: Path) -> dict[str, Any]:
    path = directory / METADATA
    if not path.is_file():
        raise FileFormatError(f"{directory}: no {METADATA} (see dmpjoin.handwriting.userset)")
    data = parse_json(read_bytes(path, "letter-set metadata"), path)
    if not isinstance(data, dict):
        raise FileFormatError(f"{path}: expected a JSON object")
    known = {"name", "x_height", "baseline", "space", "extends", "glyphs", "units", "info"}
    unknown = sorted(set(data) - known)
    if unknown:
        raise FileFormatError(f"{path}: unknown field(s) {', '.join(unknown)}")
    return data


def _number(value: Any, where: str, *, positive: bool = False) -> float:
    return real(value, where, low=0.0 if positive else -MAX_MAGNITUDE, open_low=positive)


def _point(value: Any, where: str) -> np.ndarray:
    if not isinstance(value, list) or len(value) != 2:
        raise FileFormatError(f"{where} must be a point [x, y], got {brief(value)}")
    return np.array([_number(v, where) for v in value])


def _stroke_files(directory: Path) -> dict[str, list[Path]]:
    found: dict[str, dict[int, Path]] = {}
    for path in sorted(directory.iterdir()):
        if path.name == METADATA or path.name.startswith(".") or not path.is_file():
            continue
        match = _FILE.match(path.name)
        if not match:
            if path.suffix.lower() in _SUFFIXES:
                raise FileFormatError(
                    f"{path}: stroke files are named <glyph>.<index>.<ext>, e.g. a.0.csv"
                )
            continue
        name, index = match.group("glyph"), int(match.group("index"))
        strokes = found.setdefault(name, {})
        if index in strokes:
            raise FileFormatError(f"{path}: stroke {index} of {name!r} given twice")
        strokes[index] = path
    out: dict[str, list[Path]] = {}
    for name, strokes in found.items():
        if sorted(strokes) != list(range(len(strokes))):
            raise FileFormatError(
                f"{directory}: strokes of glyph {name!r} must be numbered 0..{len(strokes) - 1} "
                f"without gaps, found {sorted(strokes)}"
            )
        out[name] = [strokes[i] for i in range(len(strokes))]
    if not out:
        raise FileFormatError(f"{directory}: no stroke files (<glyph>.<index>.csv|npy|npz|json)")
    return out


def _read_stroke(path: Path, offset: np.ndarray) -> Demonstration:
    try:
        demo = read_demonstration(path)
    except FileFormatError:
        raise
    except DmpjoinError as exc:
        raise FileFormatError(f"{path}: invalid stroke ({exc})") from None
    if demo.n_dims != 2:
        raise FileFormatError(f"{path}: a stroke needs two coordinates (x, y), got {demo.n_dims}")
    return Demonstration(
        demo.t - demo.t[0],
        demo.y - offset,
        demo.start_velocity,
        demo.end_velocity,
        ("x", "y"),
    )


def _cut(demo: Demonstration, start: int, stop: int, path: Path) -> Demonstration:
    """The piece ``[start, stop]`` (inclusive) with the velocities at the cuts."""
    if stop - start + 1 < 4:
        raise FileFormatError(f"{path}: the piece between entry and exit has too few samples")
    velocity = demo.velocity
    return Demonstration(
        demo.t[start : stop + 1] - demo.t[start],
        demo.y[start : stop + 1],
        velocity[start],
        velocity[stop],
        demo.names,
    )


def _learn_glyph(
    char: str,
    files: list[Path],
    meta: dict[str, Any],
    x_height: float,
    origin: tuple[float, float],
    scale: float,
    kernel_rate: float,
) -> Letter:
    where = f"glyph {char!r} in {METADATA}"
    if not isinstance(meta, dict):
        raise FileFormatError(f"{where}: expected an object")
    unknown = sorted(set(meta) - {"left", "advance", "joins", "entry", "exit"})
    if unknown:
        raise FileFormatError(f"{where}: unknown field(s) {', '.join(unknown)}")
    baseline_offset = np.array([0.0, origin[1]])
    raw = [_read_stroke(path, baseline_offset) for path in files]
    all_x = np.concatenate([d.y[:, 0] for d in raw])
    left = _number(meta["left"], f"{where}: left") if "left" in meta else float(all_x.min())
    shift = np.array([left, 0.0])
    strokes = [
        Demonstration(d.t, (d.y - shift) * scale, d.velocity[0] * scale, d.velocity[-1] * scale)
        for d in raw
    ]
    default_joins = char.isascii() and char.islower()
    joins = meta.get("joins", [default_joins, default_joins])
    if (
        not isinstance(joins, list)
        or len(joins) != 2
        or not all(isinstance(j, bool) for j in joins)
    ):
        raise FileFormatError(f"{where}: 'joins' must be two booleans, got {brief(joins)}")
    if "advance" in meta:
        advance = _number(meta["advance"], f"{where}: advance", positive=True) * scale
    else:
        advance = float((all_x.max() - left) + 0.1 * x_height) * scale
    main = strokes[0]
    n = main.n_samples
    entry = exit_ = None
    if "entry" in meta:
        target = (_point(meta["entry"], f"{where}: entry") - [left, origin[1]]) * scale
        entry = int(np.argmin(np.linalg.norm(main.y - target, axis=1)))
    if "exit" in meta:
        target = (_point(meta["exit"], f"{where}: exit") - [left, origin[1]]) * scale
        exit_ = int(np.argmin(np.linalg.norm(main.y - target, axis=1)))
    if entry is not None and exit_ is not None and entry >= exit_:
        raise FileFormatError(f"{where}: the entry point comes after the exit point")
    pieces: dict[str, Demonstration] = {}
    for form in FORMS if (joins[0] or joins[1]) else ("isolated",):
        moving_in, moving_out = FORM_ENDS[form]
        a = entry if (moving_in and joins[0] and entry is not None) else 0
        b = exit_ if (moving_out and joins[1] and exit_ is not None) else n - 1
        pieces[form] = main if (a, b) == (0, n - 1) else _cut(main, a, b, files[0])
    learned: dict[int, dict[str, Primitive]] = {}
    forms = {}
    for form, piece in pieces.items():
        key = id(piece)
        if key not in learned:
            learned[key] = learn_primitives(piece, KINDS, kernel_rate)
        forms[form] = learned[key]
    extras = tuple(learn_primitives(d, KINDS, kernel_rate) for d in strokes[1:])
    joined_ref = pieces["medial"].y if "medial" in pieces and entry is not None else None
    return Letter(
        char,
        advance,
        joins[0],
        joins[1],
        forms,
        extras,
        tuple(d.y for d in strokes),
        joined_ref,
    )


def learn_letters(
    directory: str | os.PathLike[str],
    *,
    extend: bool | None = None,
    kernel_rate: float = KERNEL_RATE,
    cache_dir: str | os.PathLike[str] | None = None,
) -> LetterSet:
    """Learn a letter set from a folder of demonstrations (layout in the module doc).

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
    folder = Path(directory)
    if not folder.exists():
        raise FileNotFoundError(f"no such letter folder: {folder}")
    if not folder.is_dir():
        raise NotADirectoryError(f"not a folder: {folder}")
    meta = _metadata(folder)
    if "x_height" not in meta:
        raise FileFormatError(f"{folder / METADATA}: missing 'x_height' (data units)")
    x_height = _number(meta["x_height"], "x_height", positive=True)
    baseline = _number(meta.get("baseline", 0.0), "baseline")
    extends = meta.get("extends")
    if extends not in (None, "builtin"):
        raise FileFormatError(f"{folder / METADATA}: 'extends' must be \"builtin\" or null")
    extend = (extends == "builtin") if extend is None else bool(extend)
    base = builtin_letters(cache=cache_dir) if extend else None
    scale = 1.0 if base is None else base.x_height / x_height
    glyph_meta = meta.get("glyphs", {})
    if not isinstance(glyph_meta, dict):
        raise FileFormatError(f"{folder / METADATA}: 'glyphs' must be an object")
    files = _stroke_files(folder)
    chars = {name: glyph_char(name) for name in files}
    if len(set(chars.values())) != len(chars):
        raise FileFormatError(f"{folder}: two file names stand for the same character")
    orphans = sorted(set(glyph_meta) - set(files))
    if orphans:
        raise FileFormatError(
            f"{folder / METADATA}: metadata for glyph(s) without stroke files: {', '.join(orphans)}"
        )
    letters: dict[str, Letter] = {}
    with single_threaded_blas():
        for name, paths in files.items():
            letters[chars[name]] = _learn_glyph(
                chars[name],
                paths,
                glyph_meta.get(name, {}),
                x_height,
                (0.0, baseline),
                scale,
                kernel_rate,
            )
    mains = [letter.forms["isolated"]["modified"] for letter in letters.values()]
    lengths = []
    durations = []
    for p in mains:
        traj = p.rollout()
        lengths.append(float(np.linalg.norm(np.diff(traj.y, axis=0), axis=1).sum()))
        durations.append(p.duration)
    speed = sum(lengths) / sum(durations)
    space_default = 0.8 * x_height
    space = _number(meta.get("space", space_default), "space", positive=True) * scale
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
    # a recorded hand is written at its own speed unless told otherwise
    timing = TimingModel(x_height=x_height * scale, speed=speed, writing_speed=None)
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
    )
