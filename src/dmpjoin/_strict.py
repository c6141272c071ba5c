"""Strict reading of untrusted files: bounded JSON, numbers that are numbers, one-line errors.

Every loader (primitive JSON, demonstrations, letter sets, user letter folders, the letter
cache) reads through these helpers, so each rule is stated once:

* a file larger than ``limits.max_file_bytes`` is refused before it is read;
* JSON nested deeper than ``max_json_depth`` or with a number literal longer than
  ``max_number_chars`` is refused before it is parsed (no ``RecursionError``, no
  4,300-digit ``ValueError``); ``NaN``/``Infinity`` and numbers that overflow are refused;
* a number is an ``int`` or ``float`` (a bool, a string or a complex value is not), finite
  and inside a documented range;
* any exception a library raises while reading (zip, zlib, the ``.npy`` header parser,
  the JSON decoder, ...) becomes one :class:`~dmpjoin.errors.FileFormatError` naming the
  file and the problem on one bounded line.
"""

from __future__ import annotations

import contextlib
import csv
import json
import os
import tokenize
import zipfile
import zlib
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np

from . import limits
from ._validation import FloatArray
from .errors import DmpjoinError, FileFormatError

__all__ = [
    "LIBRARY_ERRORS",
    "MAX_MAGNITUDE",
    "TIME_RANGE",
    "brief",
    "numbers",
    "parse_json",
    "read_bytes",
    "reading",
    "real",
]

#: Range of time values in seconds: a sample interval, a segment, a whole movement.
TIME_RANGE = (1e-6, 1e6)
#: Largest magnitude a stored value (position, weight, velocity, gain) may have.
MAX_MAGNITUDE = 1e12
#: What libraries raise on malformed input while a file is read and decoded.
LIBRARY_ERRORS: tuple[type[BaseException], ...] = (
    OSError,
    EOFError,
    ValueError,
    TypeError,
    KeyError,
    IndexError,
    OverflowError,
    RecursionError,
    MemoryError,
    NotImplementedError,
    SyntaxError,
    UnicodeError,
    csv.Error,
    zipfile.BadZipFile,
    zipfile.LargeZipFile,
    zlib.error,
    tokenize.TokenError,
)
_QUOTE, _BACKSLASH = ord('"'), ord("\\")
_OPEN = np.array([ord("["), ord("{")], dtype=np.uint8)
_CLOSE = np.array([ord("]"), ord("}")], dtype=np.uint8)


def brief(value: Any, limit: int = 60) -> str:
    """``repr(value)`` cut to ``limit`` characters (values echoed in error messages)."""
    text = repr(value) if not isinstance(value, np.ndarray) else f"array{value.shape}"
    return text if len(text) <= limit else text[: limit - 3] + "..."


@contextlib.contextmanager
def reading(source: str | os.PathLike[str], what: str) -> Iterator[None]:
    """Translate library exceptions raised inside the block into one ``FileFormatError``.

    dmpjoin's own errors and ``FileNotFoundError`` pass unchanged (the caller prefixes the
    file name where needed).
    """
    try:
        yield
    except (DmpjoinError, FileNotFoundError):
        raise
    except LIBRARY_ERRORS as exc:
        detail = str(exc) or "no detail"
        raise FileFormatError(
            f"{os.fspath(source)}: cannot read {what} ({type(exc).__name__}: {detail})"
        ) from None


def read_bytes(path: Path, what: str) -> bytes:
    """The content of ``path``, size-checked first (``limits.max_file_bytes``)."""
    if not path.exists():
        raise FileNotFoundError(f"no such {what}: {path}")
    with reading(path, what):
        limits.check_file_size(path)
        return path.read_bytes()


def _nesting_depth(data: bytes) -> int:
    """Deepest ``[``/``{`` nesting outside JSON strings, vectorised (no parse, no recursion)."""
    if not data:
        return 0
    b = np.frombuffer(data, dtype=np.uint8)
    index = np.arange(b.shape[0])
    # a quote is escaped when an odd run of backslashes precedes it
    last_plain = np.maximum.accumulate(np.where(b != _BACKSLASH, index, -1))
    run_before = np.empty(b.shape[0], dtype=np.int64)
    run_before[0] = 0
    run_before[1:] = index[:-1] - last_plain[:-1]
    quotes = (b == _QUOTE) & (run_before % 2 == 0)
    inside = (np.cumsum(quotes) - quotes) % 2 == 1  # after an odd number of opening quotes
    step = np.isin(b, _OPEN).astype(np.int64) - np.isin(b, _CLOSE)
    step[inside | quotes] = 0
    return int(np.cumsum(step).max(initial=0))


def parse_json(data: bytes, source: str | os.PathLike[str]) -> Any:
    """Decode untrusted JSON with bounded nesting and number length, finite numbers only.

    Raises
    ------
    FileFormatError
        Not UTF-8, malformed JSON, nesting deeper than ``limits.max_json_depth``, a number
        literal longer than ``limits.max_number_chars``, ``NaN``/``Infinity`` or a number
        that overflows a float.
    """
    active = limits.current()
    name = os.fspath(source)
    depth = _nesting_depth(data)
    if depth > active.max_json_depth:
        raise FileFormatError(
            f"{name}: JSON nested {depth} deep, above the limit max_json_depth = "
            f"{active.max_json_depth}"
        )

    def literal(text: str) -> str:
        if len(text) > active.max_number_chars:
            raise FileFormatError(
                f"{name}: a number of {len(text):,} characters, above the limit "
                f"max_number_chars = {active.max_number_chars}"
            )
        return text

    def as_float(text: str) -> float:
        value = float(literal(text))
        if not np.isfinite(value):
            raise FileFormatError(f"{name}: number {brief(text)} overflows a float")
        return value

    def constant(text: str) -> Any:
        raise FileFormatError(f"{name}: {text} is not a finite number")

    with reading(name, "JSON"):
        try:
            text = data.decode("utf-8")
        except UnicodeDecodeError as exc:
            raise FileFormatError(
                f"{name}: not UTF-8 text ({exc.reason} at byte {exc.start})"
            ) from None
        try:
            return json.loads(
                text,
                parse_int=lambda s: int(literal(s)),
                parse_float=as_float,
                parse_constant=constant,
            )
        except json.JSONDecodeError as exc:
            raise FileFormatError(f"{name}: malformed or truncated JSON ({exc})") from None


def numbers(
    value: Any,
    what: str,
    *,
    ndim: int | None = None,
    low: float = -MAX_MAGNITUDE,
    high: float = MAX_MAGNITUDE,
) -> FloatArray:
    """A float64 array from untrusted data whose every element is a real number in range.

    Parameters
    ----------
    value : nested lists or ndarray
        Lists may hold only ``int`` and ``float`` (no bool, str, None, complex); an array
        must have an integer or floating dtype (no bool, complex, string or object).
    what : str
        Name used in error messages (``"model.json: weights"``).
    ndim : int, optional
        Required number of dimensions.
    low, high : float
        Inclusive range of every element.

    Raises
    ------
    FileFormatError
        Anything else: the message says what.
    """
    if isinstance(value, np.ndarray):
        if value.dtype.kind not in "iuf":
            raise FileFormatError(f"{what} must hold real numbers, not {value.dtype} data")
        array = value.astype(np.float64)
    else:
        try:
            leaves = np.array(value, dtype=object)
        except (ValueError, TypeError, RecursionError):
            raise FileFormatError(f"{what} must be a rectangular array of numbers") from None
        kinds = set(map(type, leaves.ravel().tolist()))
        wrong = kinds - {int, float}
        if wrong & {list, tuple}:
            raise FileFormatError(f"{what} must be a rectangular array of numbers (ragged rows)")
        if wrong:
            names = ", ".join(sorted(k.__name__ for k in wrong))
            raise FileFormatError(f"{what} must be a rectangular array of numbers, found {names}")
        try:
            array = leaves.astype(np.float64)
        except OverflowError:
            raise FileFormatError(f"{what} holds a number too large for a float") from None
    if ndim is not None and array.ndim != ndim:
        raise FileFormatError(f"{what} must be {ndim}-D, got shape {array.shape}")
    if not np.all(np.isfinite(array)):
        raise FileFormatError(f"{what} holds NaN or infinite values")
    if array.size and not (float(array.min()) >= low and float(array.max()) <= high):
        raise FileFormatError(f"{what} must lie in [{low:g}, {high:g}]")
    return array


def real(
    value: Any,
    what: str,
    *,
    low: float = -MAX_MAGNITUDE,
    high: float = MAX_MAGNITUDE,
    integer: bool = False,
    open_low: bool = False,
) -> float:
    """One real number (an ``int``, or a ``float`` unless ``integer``) in ``[low, high]``.

    ``open_low`` excludes ``low`` itself (for quantities that must be positive).

    Raises
    ------
    FileFormatError
        A bool, string, None, complex or other type, a non-finite value or out of range.
    """
    kinds: tuple[type, ...] = (
        (int, np.integer) if integer else (int, float, np.integer, np.floating)
    )
    if isinstance(value, bool | np.bool_) or not isinstance(value, kinds):
        wanted = "an integer" if integer else "a number"
        raise FileFormatError(f"{what} must be {wanted}, got {brief(value)}")
    number = float(value)  # type: ignore[arg-type]
    below = number <= low if open_low else number < low
    if not np.isfinite(number) or below or number > high:
        bound = "(" if open_low else "["
        raise FileFormatError(f"{what} must lie in {bound}{low:g}, {high:g}], got {brief(value)}")
    return number
