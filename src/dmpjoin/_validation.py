"""Validation helpers shared by the public constructors (checked once at the boundary)."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .errors import InvalidParameterError, NonFiniteError, ShapeMismatchError

FloatArray = NDArray[np.float64]


def as_float_array(value: ArrayLike, name: str) -> FloatArray:
    """Convert ``value`` to a float64 array and reject NaN, inf and non-numeric data."""
    try:
        # a copy: the caller keeps its own (writable) array, the owner freezes this one
        array = np.array(value, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise TypeError(f"{name} must be numeric array data: {exc}") from None
    # the method, not np.all: the same test without numpy's dispatch (half the time on
    # the small arrays this package checks a thousand times per written text)
    if not np.isfinite(array).all():
        bad = int(np.count_nonzero(~np.isfinite(array)))
        raise NonFiniteError(f"{name} contains {bad} NaN or infinite value(s)")
    return array


def as_vector(value: ArrayLike, n_dims: int, name: str) -> FloatArray:
    """A length-``n_dims`` vector from a scalar or a matching array."""
    array = as_float_array(value, name)
    if array.ndim == 0:
        return np.full(n_dims, float(array))
    array = array.reshape(-1)
    if array.shape != (n_dims,):
        raise ShapeMismatchError(f"{name} must have {n_dims} element(s), got shape {array.shape}")
    return array


def positive_float(value: Any, name: str, *, allow_zero: bool = False) -> float:
    """A finite positive float (or non-negative with ``allow_zero``)."""
    try:
        number = float(value)
    except (TypeError, ValueError):
        raise TypeError(f"{name} must be a number, got {value!r}") from None
    if not math.isfinite(number) or number < 0 or (number == 0 and not allow_zero):
        bound = ">= 0" if allow_zero else "> 0"
        raise InvalidParameterError(f"{name} must be finite and {bound}, got {value!r}")
    return number


def random_generator(seed: Any, name: str = "seed") -> np.random.Generator:
    """:func:`numpy.random.default_rng` of ``seed``, refusing what it would refuse unclearly.

    Raises
    ------
    InvalidParameterError
        A negative integer seed (numpy's own message does not say which argument).
    TypeError
        A seed that is not None, an integer, a Generator or a SeedSequence.
    """
    if isinstance(seed, bool):
        raise TypeError(f"{name} must be a non-negative integer or a numpy Generator, got {seed!r}")
    if isinstance(seed, int | np.integer) and seed < 0:
        raise InvalidParameterError(f"{name} must be a non-negative integer, got {seed!r}")
    try:
        return np.random.default_rng(seed)
    except (TypeError, ValueError):
        raise TypeError(
            f"{name} must be a non-negative integer or a numpy Generator, got {seed!r}"
        ) from None


def copied(value: Any) -> Any:
    """A copy of ``info``-like data: dicts, lists, tuples and arrays rebuilt, the rest kept."""
    if isinstance(value, dict):
        return {key: copied(item) for key, item in value.items()}
    if isinstance(value, list | tuple):
        return type(value)(copied(item) for item in value)
    if isinstance(value, np.ndarray):
        return value.copy()
    return value


def frozen(array: FloatArray) -> FloatArray:
    """A read-only copy-free view (the array is owned by a frozen dataclass)."""
    array = np.ascontiguousarray(array)
    array.flags.writeable = False
    return array


def fields_equal(first: Any, second: Any) -> bool:
    """Value equality of two dataclass instances whose fields may hold numpy arrays.

    Fields declared with ``compare=False`` are skipped; arrays are compared with
    :func:`numpy.array_equal` (same shape and values).
    """
    import dataclasses

    if type(first) is not type(second):
        return False
    for item in dataclasses.fields(first):
        if not item.compare:
            continue
        a, b = getattr(first, item.name), getattr(second, item.name)
        if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
            if not np.array_equal(a, b):
                return False
        elif a != b:
            return False
    return True
