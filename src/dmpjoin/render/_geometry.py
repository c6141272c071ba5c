"""Shared helpers of the output adapters: polyline simplification, number formatting."""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .._validation import FloatArray
from ..errors import InvalidParameterError

__all__ = ["bounding_box", "check_decimals", "format_number", "simplify_indices"]

IntArray = NDArray[np.intp]


def _segment_distances(points: FloatArray, a: FloatArray, b: FloatArray) -> FloatArray:
    """Distance of each of ``points`` (k, 2) to the closed segment from ``a`` to ``b``."""
    ab = b - a
    length2 = float(ab @ ab)
    rel = points - a
    if length2 == 0.0:
        return np.asarray(np.linalg.norm(rel, axis=1))
    s = np.clip(rel @ ab / length2, 0.0, 1.0)
    return np.asarray(np.linalg.norm(rel - s[:, None] * ab, axis=1))


def simplify_indices(points: FloatArray, tolerance: float) -> IntArray:
    """Indices of the points a Ramer–Douglas–Peucker simplification keeps.

    Every dropped point lies within ``tolerance`` of the segment (not the infinite
    line) joining the kept points on either side of it, so loops and retraces stay
    within ``tolerance`` of the original polyline. The first and last points are always
    kept.

    Parameters
    ----------
    points : array of shape (n_points, n_dims)
    tolerance : float
        Maximum distance, in the units of ``points``; 0 drops only exactly collinear
        points.

    Returns
    -------
    array of int, shape (n_kept,)
        Increasing indices into ``points``.
    """
    n = points.shape[0]
    if n <= 2:
        return np.arange(n, dtype=np.intp)
    keep = np.zeros(n, dtype=bool)
    keep[0] = keep[-1] = True
    stack = [(0, n - 1)]
    while stack:
        first, last = stack.pop()
        if last - first < 2:
            continue
        d = _segment_distances(points[first + 1 : last], points[first], points[last])
        k = int(np.argmax(d))
        if d[k] > tolerance:
            middle = first + 1 + k
            keep[middle] = True
            stack.append((first, middle))
            stack.append((middle, last))
    return np.flatnonzero(keep).astype(np.intp)


def format_number(value: float, decimals: int) -> str:
    """``value`` with ``decimals`` decimals, trailing zeros and a negative zero removed."""
    text = f"{value:.{decimals}f}"
    if "." in text:
        text = text.rstrip("0").rstrip(".")
    if text in ("-0", ""):
        text = "0"
    return text


def check_decimals(decimals: Any) -> int:
    """Validate a number of decimals (an integer from 0 to 12)."""
    if isinstance(decimals, bool) or not isinstance(decimals, int | np.integer):
        raise InvalidParameterError(f"decimals must be an integer, got {decimals!r}")
    if not 0 <= decimals <= 12:
        raise InvalidParameterError(f"decimals must be between 0 and 12, got {decimals}")
    return int(decimals)


def bounding_box(paths: Iterable[FloatArray]) -> tuple[float, float, float, float]:
    """``(xmin, ymin, xmax, ymax)`` of 2-D polylines; all zeros when there are none."""
    arrays = [np.asarray(p, dtype=float)[:, :2] for p in paths if len(p)]
    if not arrays:
        return 0.0, 0.0, 0.0, 0.0
    xy = np.concatenate(arrays)
    lo = xy.min(axis=0)
    hi = xy.max(axis=0)
    return float(lo[0]), float(lo[1]), float(hi[0]), float(hi[1])
