"""The smooth path through a polyline: cusps, centripetal cubic splines, arc length and
curvature (step 1 of :mod:`.timing`).

The polyline is cut at its *cusps* (vertices where the direction turns by more than a
given angle, such as a retrace at the top of a stem), and each piece becomes an
interpolating cubic spline through its vertices with centripetal parameters (no
overshoot, no spurious loops). An end that joins a neighbour can be clamped to a given
direction. Many polylines of the same number of points and the same cusps are splined
together, a row each.
"""

from __future__ import annotations

import numpy as np

from .._validation import FloatArray
from .recording import arc_length

#: A path has a cusp where it turns by more than CUSP_ANGLE (degrees) between its
#: directions CUSP_REACH x-heights of path before and after a point (:func:`turns`): the
#: seams the legibility measure leaves out of the junction speed, and the only places
#: where a joined form's re-timed end slows down below ``forms.MIN_BEND_SPEED``.
CUSP_ANGLE = 90.0
CUSP_REACH = 0.15


def clean_polyline(points: FloatArray) -> FloatArray:
    keep = np.ones(len(points), dtype=bool)
    keep[1:] = np.linalg.norm(np.diff(points, axis=0), axis=1) > 1e-9
    return points[keep]


def find_cusps(points: FloatArray, angle: float) -> list[int]:
    """Indices of interior vertices where the direction turns by more than ``angle``."""
    if len(points) < 3:
        return []
    d = np.diff(points, axis=0)
    d /= np.linalg.norm(d, axis=1)[:, None]
    cos = np.einsum("ij,ij->i", d[:-1], d[1:])
    return [int(i) + 1 for i in np.flatnonzero(cos < np.cos(np.radians(angle)))]


def turns(y: FloatArray, reach: float) -> FloatArray:
    """Angle (degrees) at every point of a path between its chords to the points
    ``reach`` of arc length before and after it (cut at the path's ends; 0 where a
    chord is empty).

    Parameters
    ----------
    y : array of shape (n, 2)
    reach : float
        Arc length, in ``y``'s units.

    Returns
    -------
    array of shape (n,)
    """
    y = np.asarray(y, dtype=float)
    s = arc_length(y)
    at = np.arange(len(y))
    before = np.minimum(np.searchsorted(s, s - reach), at)
    after = np.minimum(np.searchsorted(s, s + reach), len(y) - 1)
    return angles(y - y[before], y[after] - y)


def resample(points: FloatArray, step: float, span: float = 1.0) -> FloatArray:
    """Points every ``step`` (or a little less: whole intervals) along the middle
    ``span`` of a path's arc length, both ends of it included.

    Parameters
    ----------
    points : array of shape (n, 2)
    step : float
        Arc length, in ``points``' units.
    span : float, default=1.0
        Share of the arc length kept, centred.

    Returns
    -------
    array of shape (m, 2)
        At least 2 points (a path of one point as given).
    """
    points = np.asarray(points, dtype=float)
    if len(points) < 2:
        return points
    s = arc_length(points)
    cut = 0.5 * (1.0 - span) * s[-1]
    n = max(2, int(np.ceil((s[-1] - 2 * cut) / step)) + 1)
    q = np.linspace(cut, s[-1] - cut, n)
    return np.column_stack([np.interp(q, s, points[:, 0]), np.interp(q, s, points[:, 1])])


def angles(a: FloatArray, b: FloatArray) -> FloatArray:
    """Degrees between the vectors ``a`` and ``b`` (the last axis; 0 where either is 0).

    Parameters
    ----------
    a, b : arrays of shape (..., d)

    Returns
    -------
    array of shape (...)
    """
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    na, nb = np.linalg.norm(a, axis=-1), np.linalg.norm(b, axis=-1)
    cos = np.sum(a * b, axis=-1) / np.maximum(na * nb, 1e-300)
    return np.where(na * nb > 0, np.degrees(np.arccos(np.clip(cos, -1.0, 1.0))), 0.0)


def _hermite_coefficients(
    y0: FloatArray, chord: FloatArray, m0: FloatArray, m1: FloatArray, dx: FloatArray
) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
    """The cubic Hermite interpolant of an interval in powers of the local parameter h
    (as scipy's PPoly): ``c3 + c2 h + c1 h**2 + c0 h**3`` with ``(c0, c1, c2, c3)``
    returned, from its left value ``y0``, chord slope ``chord``, end slopes ``m0``,
    ``m1`` and width ``dx`` (all broadcast)."""
    t = (m0 + m1 - 2 * chord) / dx
    return t / dx, (chord - m0) / dx - t, m0, y0


def spline_pieces(
    points: FloatArray, start_dir: FloatArray, end_dir: FloatArray, n_per: int
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Dense samples, first and second derivatives of centripetal cubic splines, a row each.

    ``points`` is ``(B, m, 2)``: B polylines of m points. An end is clamped to its row of
    ``start_dir`` / ``end_dir`` ``(B, 2)`` (the first derivative there, of the length of
    the chord over its knot step), or natural (zero second derivative) where that row is
    NaN. The slopes at the knots solve the usual tridiagonal system of a cubic spline
    (as :class:`scipy.interpolate.CubicSpline` sets it up), all rows in one batched
    solve; each interval is sampled at ``n_per`` points (its left end included), then
    the last knot. Two points and free ends: the straight segment, ``n_per + 1`` samples.
    """
    b, m, _ = points.shape
    chords = np.linalg.norm(np.diff(points, axis=1), axis=2)
    knots = np.concatenate([np.zeros((b, 1)), np.cumsum(np.sqrt(chords), axis=1)], axis=1)
    dx = np.diff(knots, axis=1)
    dxr = dx[:, :, None]
    slope = np.diff(points, axis=1) / dxr
    clamp0 = ~np.isnan(start_dir[:, 0])
    clamp1 = ~np.isnan(end_dir[:, 0])
    system = np.zeros((b, m, m))
    rhs = np.empty((b, m, 2))
    i = np.arange(1, m - 1)
    system[:, i, i] = 2 * (dx[:, :-1] + dx[:, 1:])
    system[:, i, i + 1] = dx[:, :-1]
    system[:, i, i - 1] = dx[:, 1:]
    rhs[:, 1:-1] = 3 * (dxr[:, 1:] * slope[:, :-1] + dxr[:, :-1] * slope[:, 1:])
    system[:, 0, 0] = np.where(clamp0, 1.0, 2 * dx[:, 0])
    system[:, 0, 1] = np.where(clamp0, 0.0, dx[:, 0])
    system[:, -1, -1] = np.where(clamp1, 1.0, 2 * dx[:, -1])
    system[:, -1, -2] = np.where(clamp1, 0.0, dx[:, -1])
    with np.errstate(invalid="ignore"):
        rhs[:, 0] = np.where(
            clamp0[:, None],
            start_dir * (chords[:, :1] / dx[:, :1]),
            3 * (points[:, 1] - points[:, 0]),
        )
        rhs[:, -1] = np.where(
            clamp1[:, None],
            end_dir * (chords[:, -1:] / dx[:, -1:]),
            3 * (points[:, -1] - points[:, -2]),
        )
    slopes = np.asarray(np.linalg.solve(system, rhs), dtype=float)
    c0, c1, c2, c3 = _hermite_coefficients(
        points[:, :-1], slope, slopes[:, :-1], slopes[:, 1:], dxr
    )
    steps = np.arange(n_per) / n_per
    # every interval at its n_per samples (broadcast over the block), then the last knot
    # in the last interval
    u = knots[:, :-1, None] + dx[:, :, None] * steps
    h = np.concatenate([(u - knots[:, :-1, None]).reshape(b, -1), dx[:, -1:]], axis=1)[:, :, None]
    c0, c1, c2, c3 = (
        np.concatenate([np.repeat(c, n_per, axis=1), c[:, -1:]], axis=1) for c in (c0, c1, c2, c3)
    )
    hh = h * h
    pos = c3 + c2 * h + c1 * hh + c0 * (hh * h)
    d1 = c2 + (c1 * h) * 2 + (c0 * hh) * 3
    d2 = c1 * 2 + (c0 * h) * 6
    if m == 2:
        # a straight segment between free ends: sampled along it, no curvature
        line = ~clamp0 & ~clamp1
        w = np.linspace(0.0, 1.0, n_per + 1)[:, None]
        delta = points[:, 1] - points[:, 0]
        pos[line] = points[line, :1] + w * delta[line, None]
        d1[line] = delta[line, None]
        d2[line] = 0.0
    return pos, d1, d2


def smooth_paths(
    points: FloatArray,
    start_dir: FloatArray,
    end_dir: FloatArray,
    cusps: list[int],
    n_per: int = 48,
) -> tuple[FloatArray, FloatArray, FloatArray, list[int], tuple[FloatArray, FloatArray]]:
    """The smooth paths of B polylines ``(B, m, 2)`` with the same cusps: positions
    ``(B, N, 2)``, arc length and curvature ``(B, N)``, cusp sample indices and the
    tangents ``(B, 2)`` at both ends. The splines are cut at the cusps; an end is clamped
    to its row of ``start_dir`` / ``end_dir`` (NaN: free)."""
    cut = [0, *cusps, points.shape[1] - 1]
    free = np.full_like(start_dir, np.nan)
    pieces: list[FloatArray] = []
    kappas: list[FloatArray] = []
    ends: list[FloatArray] = []
    for k in range(len(cut) - 1):
        piece = points[:, cut[k] : cut[k + 1] + 1]
        first, last = start_dir if k == 0 else free, end_dir if k == len(cut) - 2 else free
        pos, d1, d2 = spline_pieces(piece, first, last, n_per)
        speed = np.linalg.norm(d1, axis=2)
        cross = np.abs(d1[..., 0] * d2[..., 1] - d1[..., 1] * d2[..., 0])
        kappa = cross / np.maximum(speed, 1e-12) ** 3
        ends.extend([d1[:, 0], d1[:, -1]])
        if pieces:
            pos, kappa = pos[:, 1:], kappa[:, 1:]
        pieces.append(pos)
        kappas.append(kappa)
    dense = np.concatenate(pieces, axis=1)
    s = np.concatenate(
        [
            np.zeros((len(dense), 1)),
            np.cumsum(np.linalg.norm(np.diff(dense, axis=1), axis=2), axis=1),
        ],
        axis=1,
    )
    sizes = np.cumsum([p.shape[1] for p in pieces])
    cusp_samples = [int(i) - 1 for i in sizes[:-1]]
    return dense, s, np.concatenate(kappas, axis=1), cusp_samples, (ends[0], ends[-1])
