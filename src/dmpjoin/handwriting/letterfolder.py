"""The user letter folder's grammar: file names, glyph names, metadata, the origin rule.

One place for what the loader (:mod:`~dmpjoin.handwriting.userset`) and the studio
(:mod:`dmpjoin.studio`) both read and write: a stroke file is named
``<glyph>.<stroke>.<ext>`` or ``<glyph>.<stroke>.<sample>.<ext>``
(:func:`parse_stroke_file`, :func:`stroke_file_name`), ``<glyph>`` is the character or
its name (:func:`glyph_char`, and its inverse :func:`file_name`), ``letters.json`` holds
the metadata (:func:`read_metadata`), and a glyph's origin is its leftmost point
(:func:`glyph_left`). The format itself is specified in docs/formats.md ("User letter
folder").
"""

from __future__ import annotations

import os
import re
import sys
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np

from .._strict import MAX_MAGNITUDE, brief, parse_json, read_bytes, real
from ..demonstration import Demonstration, read_demonstration
from ..errors import DmpjoinError, FileFormatError, InvalidParameterError, UnsupportedVersionError
from . import recording

METADATA = "letters.json"
#: Version of the folder layout this module reads (``"version"`` in letters.json).
LAYOUT_VERSION = 2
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
_REVERSE_NAMES = {char: name for name, char in GLYPH_NAMES.items()}
#: Extensions of stroke files (any demonstration :func:`dmpjoin.read_demonstration` reads).
SUFFIXES = (".csv", ".npy", ".npz", ".json")
_STROKE_FILE = re.compile(
    r"^(?P<glyph>[^./\\]+)\.(?P<stroke>\d+)(?:\.(?P<sample>\d+))?\.(?P<ext>csv|npy|npz|json)$",
    re.IGNORECASE,
)
#: Fields of letters.json.
_FIELDS = {"version", "name", "x_height", "baseline", "space", "extends", "glyphs", "units", "info"}


class StrokeFile(NamedTuple):
    """What a stroke file's name says: glyph name, stroke and sample index, extension."""

    glyph: str
    stroke: int
    sample: int
    ext: str


def parse_stroke_file(name: str) -> StrokeFile | None:
    """The parts of a stroke file's name, or None for a name that is not one.

    ``a.0.csv`` is sample 0 of stroke 0 of ``a`` (so is ``a.0.0.csv``); the extension is
    returned in lower case.
    """
    match = _STROKE_FILE.match(name)
    if match is None:
        return None
    sample = int(match.group("sample") or 0)
    return StrokeFile(match["glyph"], int(match["stroke"]), sample, match["ext"].lower())


def stroke_file_name(glyph: str, stroke: int, sample: int, ext: str = "csv") -> str:
    """The name of a stroke file, the inverse of :func:`parse_stroke_file` (sample 0 is
    written ``<glyph>.<stroke>.<ext>``)."""
    return f"{glyph}.{stroke}.{ext}" if sample == 0 else f"{glyph}.{stroke}.{sample}.{ext}"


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
    if code is not None and code > sys.maxunicode:
        raise FileFormatError(
            f"glyph name {name!r} is beyond the last Unicode character U+{sys.maxunicode:X}"
        )
    raise FileFormatError(
        f"unknown glyph name {name!r}: use the character itself, one of "
        f"{', '.join(sorted(GLYPH_NAMES))} or uXXXX"
    )


def file_name(char: str) -> str:
    """The file-name form of a glyph, the inverse of :func:`glyph_char`: a-z and 0-9
    themselves, a name from :data:`GLYPH_NAMES`, else ``uXXXX`` (capitals too, for
    case-insensitive file systems).

    Raises
    ------
    InvalidParameterError
        Not one printable, non-space character.
    """
    if not isinstance(char, str) or len(char) != 1 or char.isspace() or not char.isprintable():
        raise InvalidParameterError(f"not a glyph: {char!r}")
    if char in _REVERSE_NAMES:
        return _REVERSE_NAMES[char]
    if char.isascii() and (char.islower() or char.isdigit()):
        return char
    return f"u{ord(char):04x}"


def glyph_left(xs: Iterable[np.ndarray], given: float | None = None) -> float:
    """A glyph's origin (x): ``given`` (its ``left`` in letters.json), else the leftmost
    point of the strokes ``xs`` (every stroke of the samples kept, each as read, its
    at-rest ends trimmed: an odd sample, flagged by Learn, moves no origin)."""
    if given is not None:
        return float(given)
    return float(min(float(np.min(x)) for x in xs))


def number(value: Any, where: str, *, positive: bool = False) -> float:
    """A finite number of letters.json (``positive``: > 0), else a FileFormatError."""
    return real(value, where, low=0.0 if positive else -MAX_MAGNITUDE, open_low=positive)


def point(value: Any, where: str) -> np.ndarray:
    """A point ``[x, y]`` of letters.json, else a FileFormatError."""
    if not isinstance(value, list) or len(value) != 2:
        raise FileFormatError(f"{where} must be a point [x, y], got {brief(value)}")
    return np.array([number(v, where) for v in value])


def check_glyph_meta(char: str, meta: Any) -> None:
    """A glyph's entry under ``glyphs`` in letters.json: an object of known fields."""
    where = f"glyph {char!r} in {METADATA}"
    if not isinstance(meta, dict):
        raise FileFormatError(f"{where}: expected an object")
    unknown = sorted(set(meta) - {"left", "advance", "joins", "entry", "exit"})
    if unknown:
        raise FileFormatError(f"{where}: unknown field(s) {', '.join(unknown)}")


def read_metadata(directory: str | os.PathLike[str]) -> dict[str, Any]:
    """The folder's letters.json, its fields and version checked (values are checked
    where they are used).

    Raises
    ------
    FileFormatError
        No letters.json, not a JSON object, an unknown field, a bad version.
    UnsupportedVersionError
        A layout version newer than :data:`LAYOUT_VERSION`.
    """
    path = Path(directory) / METADATA
    if not path.is_file():
        raise FileFormatError(f"{directory}: no {METADATA} (see docs/formats.md)")
    data = parse_json(read_bytes(path, "letter-set metadata"), path)
    if not isinstance(data, dict):
        raise FileFormatError(f"{path}: expected a JSON object")
    unknown = sorted(set(data) - _FIELDS)
    if unknown:
        raise FileFormatError(f"{path}: unknown field(s) {', '.join(unknown)}")
    version = data.get("version", 1)
    if isinstance(version, bool) or not isinstance(version, int) or version < 1:
        raise FileFormatError(f"{path}: 'version' must be a positive integer, got {version!r}")
    if version > LAYOUT_VERSION:
        raise UnsupportedVersionError(
            f"{path}: letter folder version {version} is newer than this dmpjoin reads "
            f"({LAYOUT_VERSION}); upgrade dmpjoin"
        )
    return data


@dataclass(frozen=True)
class Refusal:
    """A glyph that :func:`~dmpjoin.handwriting.userset.learn_available` could not learn,
    and why.

    Parameters
    ----------
    glyph : str or None
        Its name in the file names (``"a"``, ``"u0041"``); None for a file that names
        no glyph.
    file : str or None
        The file at fault, relative to the folder (``"a.0.1.csv"``, ``"letters.json"``);
        None when the problem is the glyph as a whole.
    problem : str
        The loader's message, without the file's path.
    """

    glyph: str | None
    file: str | None
    problem: str

    def as_dict(self) -> dict[str, str | None]:
        """The refusal as plain JSON values."""
        return {"glyph": self.glyph, "file": self.file, "problem": self.problem}


def _refusal(directory: Path, glyph: str | None, exc: Exception, file: Path | None) -> Refusal:
    """A Refusal from a loader error: the file its message starts with, else ``file``."""
    message = str(exc)
    head = f"{directory}{os.sep}"
    name, sep, rest = message[len(head) :].partition(": ")
    if message.startswith(head) and sep and os.sep not in name:
        return Refusal(glyph, name, rest)
    if message.startswith(f"{directory}: "):
        message = message[len(str(directory)) + 2 :]
    return Refusal(glyph, None if file is None else file.name, message)


def refuse(
    refused: list[Refusal] | None,
    directory: Path,
    glyph: str | None,
    exc: DmpjoinError,
    file: Path | None = None,
) -> None:
    """Raise ``exc`` (``refused`` None: strict loading) or list it in ``refused``."""
    if refused is None:
        raise exc
    refused.append(_refusal(directory, glyph, exc, file))


def _numbered(items: dict[int, Any], what: str, where: str) -> list[Any]:
    if sorted(items) != list(range(len(items))):
        raise FileFormatError(
            f"{where}: {what} must be numbered 0..{len(items) - 1} without gaps, "
            f"found {sorted(items)}"
        )
    return [items[i] for i in range(len(items))]


def stroke_files(
    directory: Path, refused: list[Refusal] | None = None
) -> dict[str, list[list[Path]]]:
    """The stroke files of each glyph: ``files[glyph][stroke][sample]``.

    With ``refused`` (a list), a badly named file or a glyph whose files do not fit
    the layout is left out and listed there instead of raising.

    Raises
    ------
    FileFormatError
        (``refused`` None) a badly named stroke file, a sample given twice, strokes or
        samples numbered with gaps, strokes of one glyph with different numbers of
        samples, no stroke file at all.
    """
    found: dict[str, dict[int, dict[int, Path]]] = {}
    bad: set[str] = set()
    for path in sorted(directory.iterdir()):
        if path.name == METADATA or path.name.startswith(".") or not path.is_file():
            continue
        parsed = parse_stroke_file(path.name)
        if parsed is None:
            if path.suffix.lower() in SUFFIXES:
                refuse(
                    refused,
                    directory,
                    None,
                    FileFormatError(
                        f"{path}: stroke files are named <glyph>.<index>.<ext> or "
                        f"<glyph>.<index>.<sample>.<ext>, e.g. a.0.csv, a.0.1.csv"
                    ),
                    path,
                )
            continue
        name, index, sample = parsed.glyph, parsed.stroke, parsed.sample
        samples = found.setdefault(name, {}).setdefault(index, {})
        if sample in samples:
            message = f"{path}: sample {sample} of stroke {index} of {name!r} given twice"
            refuse(refused, directory, name, FileFormatError(message), path)
            bad.add(name)
        samples[sample] = path
    out: dict[str, list[list[Path]]] = {}
    for name, strokes in found.items():
        if name in bad:
            continue
        try:
            listed = [
                _numbered(samples, f"samples of stroke {i} of glyph {name!r}", str(directory))
                for i, samples in enumerate(
                    _numbered(strokes, f"strokes of glyph {name!r}", str(directory))
                )
            ]
            counts = {len(samples) for samples in listed}
            if len(counts) > 1:
                raise FileFormatError(
                    f"{directory}: every stroke of glyph {name!r} needs the same number of "
                    f"samples, found {[len(samples) for samples in listed]}"
                )
        except FileFormatError as exc:
            refuse(refused, directory, name, exc)
            continue
        out[name] = listed
    if not out and refused is None:
        raise FileFormatError(f"{directory}: no stroke files (<glyph>.<index>.csv|npy|npz|json)")
    return out


def read_stroke(path: Path, offset: np.ndarray) -> Demonstration:
    """One stroke file as a 2-D demonstration, time from 0, positions less ``offset``.

    Raises
    ------
    FileFormatError
        Unreadable, invalid, or not two coordinates.
    """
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


def read_glyph(
    files: list[list[Path]], baseline: float
) -> tuple[list[list[Demonstration]], list[float]]:
    """Every stroke file of a glyph read (:func:`read_stroke`, from the baseline) and
    trimmed of its at-rest ends (:func:`~dmpjoin.handwriting.recording.trim_rest`; a
    stroke that barely moves, a dot tapped with the pen, is kept as recorded):
    ``[stroke][sample]``; and the jitter of each sample of the main stroke as recorded
    (:func:`~dmpjoin.handwriting.recording.noise_level`, before trimming smooths it)."""
    offset = np.array([0.0, baseline])
    raw = [[read_stroke(path, offset) for path in samples] for samples in files]
    jitter = [recording.noise_level(d) for d in raw[0]]
    return [[recording.trim_rest(d, strict=False) for d in samples] for samples in raw], jitter
