"""Gaussian kernels: time-indexed (Eq. 10, joined by Eqs. 15–18) and phase-indexed (Eq. 6).

The modified DMP's kernels live in normalised time ``x = t / (tau T)``. A joined
primitive has ``m * n`` of them, so they are evaluated in *tiles*: dense blocks of rows
holding only the kernels whose band (``BAND`` widths about the centre, and at least up
to the neighbouring centres) reaches those rows. The work grows linearly with the
length of the sequence, and each tile is a few matrix products and one ``exp``.
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray
from scipy import sparse

from ._validation import FloatArray
from ._workspace import scratch
from .errors import InvalidParameterError

IntArray = NDArray[np.int64]

__all__ = [
    "BAND",
    "REFERENCE_OVERLAP",
    "KernelLayout",
    "KernelTiles",
    "UniformTiles",
    "band_edges",
    "band_rows",
    "default_sigma",
    "kernel_tiles",
    "modified_centres",
    "normalised_time_kernels",
    "phase_kernels",
    "time_kernels",
]

#: Half-width of a kernel's band, in kernel widths: exp(-BAND**2 / 2) < 2e-10.
BAND = 6.75
#: Squared distance (in widths, times 1/2: the exponent) from the nearest centre beyond
#: which rows are shifted before exponentiation, so narrow kernels cannot all underflow.
UNDERFLOW_GUARD = 1000.0
#: Largest distance (in kernel widths) for which :class:`UniformTiles` expands the
#: squared distance into one matrix product (terms up to its square: rounding ~1e-13).
EXPANSION_LIMIT = 30.0
#: Upper bound on the entries of one batch of tiles of :func:`kernel_tiles`.
TILE_ENTRIES = 1 << 19
#: Exponents are raised to this before exponentiation: exp(-700) ~ 1e-304 is still a
#: normal number, and exp is many times slower on inputs that underflow.
EXP_FLOOR = -700.0
#: sigma * (n - 1) of the paper's defaults (sigma = 0.05, n = 15): how much
#: neighbouring kernels overlap. The default width keeps it for any n.
REFERENCE_OVERLAP = 0.05 * 14


def modified_centres(n_kernels: int) -> FloatArray:
    """Evenly spaced centres in normalised time, ``c_i = (i - 1) / (n - 1)`` (Eq. 15, m = 1).

    Parameters
    ----------
    n_kernels : int
        n >= 1. A single kernel sits at 0 (it is then constant after normalisation).

    Returns
    -------
    array of shape (n_kernels,)
    """
    if n_kernels < 1:
        raise InvalidParameterError(f"n_kernels must be >= 1, got {n_kernels}")
    if n_kernels == 1:
        return np.zeros(1)
    return np.linspace(0.0, 1.0, n_kernels)


def default_sigma(n_kernels: int) -> float:
    """Default kernel width in normalised time: 0.05 for n = 15, ``0.7 / (n - 1)`` in general.

    Neighbouring kernels then overlap as in the paper whatever ``n_kernels`` is.
    """
    if n_kernels < 1:
        raise InvalidParameterError(f"n_kernels must be >= 1, got {n_kernels}")
    return 0.5 if n_kernels == 1 else REFERENCE_OVERLAP / (n_kernels - 1)


class KernelTiles(NamedTuple):
    """Equal tiles of kernels on consecutive rows of a grid: a batch of dense blocks.

    Tile ``j`` covers the rows ``r0 + j * rows .. r0 + (j + 1) * rows - 1`` and the kernels
    ``k0[j] .. k0[j] + psi.shape[2] - 1``:
    ``psi[j, r, i] = exp(-(x - c)^2 / (2 sigma^2) - m(x))`` at that row and kernel. Every
    kernel whose band reaches a row of a tile is in the tile. ``m(x)`` is a per-sample
    shift (see :func:`kernel_tiles`), so only ratios within a row mean anything: normalise
    with the row sums ``psi.sum(axis=2)``, which are positive. The last tile may run past
    the grid; rows from ``r0 + n_rows`` on are padding.

    Attributes
    ----------
    r0 : int
        First row.
    n_rows : int
        Rows of the grid covered (``<= psi.shape[0] * psi.shape[1]``).
    k0 : array of shape (n_tiles,)
        First kernel of each tile.
    psi : array of shape (n_tiles, rows, kernels_per_tile)
    """

    r0: int
    n_rows: int
    k0: IntArray
    psi: FloatArray

    @property
    def kernel_index(self) -> IntArray:
        """Kernel of every column of every tile, shape (n_tiles, kernels_per_tile)."""
        return np.asarray(self.k0[:, None] + np.arange(self.psi.shape[2]))

    def coordinates(self) -> tuple[IntArray, IntArray, np.ndarray]:
        """Grid row and kernel of every entry of ``psi`` (its shape), and which rows are real."""
        n_tiles, rows, _ = self.psi.shape
        row = self.r0 + np.arange(n_tiles * rows).reshape(n_tiles, rows, 1)
        shape = self.psi.shape
        real = np.broadcast_to(row < self.r0 + self.n_rows, shape)
        return (
            np.broadcast_to(row, shape),
            np.broadcast_to(self.kernel_index[:, None, :], shape),
            real,
        )

    def weighted_sums(self, values: FloatArray) -> FloatArray:
        """``sum_i psi_i(x_r) values[i]`` for every row, shape (n_rows, n_values)."""
        return self.rows_first(np.matmul(self.psi, values[self.kernel_index]))

    def row_sums(self) -> FloatArray:
        """``sum_i psi_i(x_r)`` for every row, shape (n_rows,)."""
        return self.rows_first(self.psi.sum(axis=2))

    def scatter_rows(self, out: FloatArray, row_scale: FloatArray) -> None:
        """Write ``psi * row_scale`` into ``out`` (n_kernels, n_rows): these rows, every kernel.

        Entries of ``out`` outside the tiles are left as they are.
        """
        psi = self.psi * self.tiled(row_scale)[:, :, None]
        row, col, real = self.coordinates()
        out[col[real], row[real] - self.r0] = psi[real]

    def rows_first(self, values: FloatArray) -> FloatArray:
        """``(n_tiles, rows, ...)`` values back on the grid's rows, shape (n_rows, ...)."""
        flat = values.reshape(values.shape[0] * values.shape[1], *values.shape[2:])
        return flat[: self.n_rows]

    def tiled(self, values: FloatArray) -> FloatArray:
        """Per-row values of these rows, shape (n_rows, ...), as (n_tiles, rows, ...)."""
        n_tiles, rows = self.psi.shape[:2]
        padded = np.zeros((n_tiles * rows, *values.shape[1:]))
        padded[: self.n_rows] = values
        return padded.reshape(n_tiles, rows, *values.shape[1:])


class UniformTiles:
    """Eq. 10's kernels on an even grid, evenly spaced centres of one width: the fast case.

    The grid ``x_r = x_0 + r h`` is cut into tiles of ``rows`` samples, about one centre
    spacing ``delta``; tile ``t`` holds the kernels ``t + offset .. t + offset + width - 1``,
    so every tile's window of kernels is the previous one moved by one and
    ``x_r - c_k = t (rows h - delta) + (x_0 + j h - c_0 - (offset + i) delta)`` for row ``j``
    and column ``i`` of tile ``t``: a per-tile drift plus one small within-tile matrix, so
    all exponents are one matrix product and nothing is gathered. Columns that fall outside
    ``0 .. n_kernels - 1`` are virtual kernels that every method leaves out. Made by
    :meth:`KernelLayout.uniform_tiles`; it has the methods of :class:`KernelTiles` that
    consumers use (``r0``, ``n_rows``, ``psi``, ``weighted_sums``, ``row_sums``,
    ``scatter_rows``).
    """

    def __init__(self, psi: FloatArray, n_rows: int, offset: int, n_kernels: int) -> None:
        self.r0 = 0
        self.n_rows = n_rows
        self.psi = psi
        self.offset = offset
        self.n_kernels = n_kernels
        n_tiles, _, width = psi.shape
        self._low = min(offset, 0)  # first (possibly virtual) kernel in a window
        self._n_padded = max(n_tiles + offset + width - 1, n_kernels) - self._low

    def _padded(self, values: FloatArray) -> FloatArray:
        padded = np.zeros((self._n_padded, *values.shape[1:]))
        padded[-self._low : -self._low + self.n_kernels] = values
        return padded

    def weighted_sums(self, values: FloatArray) -> FloatArray:
        """``sum_i psi_i(x_r) values[i]`` for every row, shape (n_rows, n_values).

        Columns outside the real kernels meet zero rows of the padded ``values``.
        """
        n_tiles, rows, width = self.psi.shape
        n_values = values.shape[1]
        padded = self._padded(values)
        # window t is rows t + offset .. of the padded values: each window one row on
        windows = np.ndarray(
            (n_tiles, width, n_values),
            buffer=padded,
            offset=(self.offset - self._low) * padded.strides[0],
            strides=(padded.strides[0], padded.strides[0], padded.strides[1]),
        )
        sums = np.matmul(self.psi, windows)
        return sums.reshape(n_tiles * rows, n_values)[: self.n_rows]

    def row_sums(self) -> FloatArray:
        """``sum_i psi_i(x_r)`` over the real kernels, shape (n_rows,)."""
        return self.weighted_sums(np.ones((self.n_kernels, 1)))[:, 0]

    def scatter_rows(self, out: FloatArray, row_scale: FloatArray) -> None:
        """Write ``psi * row_scale`` into ``out`` of shape (n_kernels, n_rows): a row per kernel."""
        n_tiles, rows, width = self.psi.shape
        n_samples = n_tiles * rows
        padded = scratch("uniform_tiles_rows", (self._n_padded, n_samples))
        padded.fill(0.0)
        step_kernel, step_sample = padded.strides
        # tile t, row r, column j is kernel t + offset + j at sample t * rows + r
        view = np.ndarray(
            (n_tiles, rows, width),
            buffer=padded,
            offset=(self.offset - self._low) * step_kernel,
            strides=(step_kernel + rows * step_sample, step_sample, step_kernel),
        )
        view[...] = self.psi
        real = padded[-self._low : -self._low + self.n_kernels, : self.n_rows]
        np.multiply(real, row_scale, out=out)


def band_rows(x: FloatArray, centres: FloatArray, sigmas: FloatArray) -> tuple[IntArray, IntArray]:
    """Row range ``[lo_i, hi_i)`` of each kernel's band on the grid ``x``.

    The band is ``BAND`` widths about the centre, and at least up to the neighbouring
    centres; the first kernel's reaches every row before it, the last one's every row after.
    """
    left, right = band_edges(centres, sigmas)
    lo = np.searchsorted(x, left, side="left")
    hi = np.searchsorted(x, right, side="right")
    return lo, hi


def band_edges(centres: FloatArray, sigmas: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Normalised times where each kernel's band begins and ends (see :func:`band_rows`)."""
    reach = BAND * sigmas
    gaps = np.diff(centres)
    half_left, half_right = reach.copy(), reach.copy()
    np.maximum(half_left[1:], gaps, out=half_left[1:])
    np.maximum(half_right[:-1], gaps, out=half_right[:-1])
    left, right = centres - half_left, centres + half_right
    left[0], right[-1] = -np.inf, np.inf
    return left, right


class KernelLayout:
    """Centres and widths of time kernels, with what every evaluation needs computed once.

    A primitive keeps one, so repeated evaluations (rollouts on new grids, the Stepper's
    neighbours) skip this set-up.

    Parameters
    ----------
    centres : array of shape (n_kernels,)
        Non-decreasing centres ``c'`` in normalised time (Eqs. 15–16).
    sigmas : array of shape (n_kernels,)
        Widths ``sigma'`` (Eqs. 17–18).
    """

    def __init__(self, centres: FloatArray, sigmas: FloatArray) -> None:
        self.centres = centres
        self.sigmas = sigmas
        self.n_kernels = int(centres.shape[0])
        #: ``-1 / (2 sigma^2)``: the exponent is ``curvature * (x - c)^2``.
        self.curvature = -0.5 / (sigmas * sigmas)
        inv_scale = np.sqrt(-self.curvature)
        self._inv_scale_ends = (float(inv_scale[0]), float(inv_scale[-1]))
        self._first_centre = float(centres[0])
        self._last_centre = float(centres[-1])
        gaps = np.diff(centres)
        # A sample lies at most half a gap from a centre; only where that is many widths
        # could every kernel of its row underflow, and only then is the row shifted.
        self._half_gap = (
            float((0.5 * gaps * np.minimum(inv_scale[:-1], inv_scale[1:])).max())
            if self.n_kernels > 1
            else 0.0
        )
        left, right = band_edges(centres, sigmas)
        # first kernel whose band ends at or after x / last that begins by x: binary searches
        self._ends_by = np.maximum.accumulate(right)
        self._begins_from = np.minimum.accumulate(left[::-1])[::-1]
        #: The spacing of evenly spaced centres of one width (a single primitive), else None.
        self.spacing: float | None = None
        if (
            self.n_kernels > 1
            and np.all(sigmas == sigmas[0])
            and float(np.ptp(gaps)) <= 1e-12 * float(gaps.mean())
            and gaps[0] > 0
        ):
            self.spacing = float(centres[-1] - centres[0]) / (self.n_kernels - 1)
        # scalars of the evenly spaced case (UniformTiles)
        self._reach = max(BAND * float(sigmas[0]), self.spacing or 0.0)
        #: No row within the centres' span can have all its kernels underflow (no shift needed).
        self.shift_free = self._half_gap**2 <= 0.5 * UNDERFLOW_GUARD

    def needs_shift(self, x: FloatArray) -> bool:
        """Whether some row of ``x`` could have all its kernels underflow (:func:`kernel_tiles`)."""
        outside = max(
            (self._first_centre - float(x[0])) * self._inv_scale_ends[0],
            (float(x[-1]) - self._last_centre) * self._inv_scale_ends[1],
            self._half_gap,
        )
        return outside * outside > 0.5 * UNDERFLOW_GUARD

    def uniform_tiles(self, x0: float, step: float, n_steps: int) -> UniformTiles | None:
        """The kernels on ``x0 + step * arange(n_steps)`` by :class:`UniformTiles`, or None.

        None unless the centres are evenly spaced with one width, there are at least as
        many samples as kernels per spacing (``step <= spacing``), the grid ends by the last
        centre's band, no row needs the underflow shift, and the tiles fit in
        ``TILE_ENTRIES``; the general :meth:`tiles` covers those cases.
        """
        delta = self.spacing
        if delta is None or n_steps < 2 or not 0 < step <= delta or not self.shift_free:
            return None
        c0 = self._first_centre
        x_end = x0 + step * (n_steps - 1)
        if x0 < c0 - 1e-12 or x_end > self._last_centre + 1e-12:
            return None
        rows = max(1, round(delta / step))
        n_tiles = -(-n_steps // rows)
        reach, scale = self._reach, self._inv_scale_ends[0]
        # Kernels whose band (Eq. 10 bands) reaches tile t's first and last rows are
        # ceil(a + t d) + t .. floor(b + t d) + t: the extremes are at the first or last tile.
        a = (x0 - reach - c0) / delta
        b = (x0 + (rows - 1) * step + reach - c0) / delta
        d = (rows * step / delta - 1.0) * (n_tiles - 1)
        offset = min(math.ceil(a), math.ceil(a + d))
        width = max(math.floor(b), math.floor(b + d)) - offset + 1
        if n_tiles * rows * width > TILE_ENTRIES:
            return None
        # in widths, row r of tile t and column j (kernel t + offset + j) are
        # (x - c) scale = a_t + e_rj: a_t = t * drift the tiles' drift, e_rj = ramp_r - Q_j
        first = (x0 - c0 - offset * delta) * scale
        tile_drift = (rows * step - delta) * scale
        within = np.subtract.outer(
            np.arange(rows) * (step * scale), np.arange(width) * (delta * scale)
        )
        within += first
        drift = np.arange(n_tiles) * tile_drift
        largest = abs(float(drift[-1])) + float(np.abs(within).max())
        if largest <= EXPANSION_LIMIT:
            # -(a + e)^2 = -a^2 - 2 a e - e^2 as one product [1, a, a^2] @ [-e^2, -2 e, -1]:
            # its terms stay below EXPANSION_LIMIT^2, so its rounding stays below ~1e-13
            powers = np.empty((n_tiles, 3))
            powers[:, 0] = 1.0
            powers[:, 1] = drift
            np.multiply(drift, drift, out=powers[:, 2])
            flat = within.reshape(-1)
            terms = np.empty((3, flat.shape[0]))
            np.multiply(flat, -flat, out=terms[0])
            np.multiply(flat, -2.0, out=terms[1])
            terms[2] = -1.0
            exponents = powers @ terms
        else:
            exponents = np.add.outer(drift, within)
            np.square(exponents, out=exponents)
            np.negative(exponents, out=exponents)
        exponents = exponents.reshape(n_tiles, rows, width)
        # |x - c| within a window is at most about reach + a tile + a spacing
        if ((reach + rows * step + 2 * delta) * scale) ** 2 > -EXP_FLOOR:
            np.maximum(exponents, EXP_FLOOR, out=exponents)
        psi = np.exp(exponents, out=exponents)
        return UniformTiles(psi, n_steps, offset, self.n_kernels)

    def tiles(self, x: FloatArray, max_entries: int = TILE_ENTRIES) -> Iterator[KernelTiles]:
        """The kernels on ``x`` as batches of tiles (:func:`kernel_tiles`)."""
        n_steps, n_kernels = x.shape[0], self.n_kernels
        if n_steps == 0:
            return
        shift = self.needs_shift(x)
        # about as many rows per tile as lie between neighbouring centres on this stretch
        local = np.searchsorted(self.centres, (x[0], x[-1]))
        rows = max(1, -(-n_steps // max(1, int(local[1] - local[0]))))
        n_tiles = -(-n_steps // rows)
        if n_tiles * rows == n_steps:
            tiles_x = x.reshape(n_tiles, rows)
        else:
            padded = np.empty(n_tiles * rows)
            padded[:n_steps] = x
            padded[n_steps:] = x[-1]
            tiles_x = padded.reshape(n_tiles, rows)
        first = np.searchsorted(self._ends_by, tiles_x[:, 0], side="left")
        spans = np.searchsorted(self._begins_from, tiles_x[:, -1], side="right")
        spans -= first
        per_batch = max(1, max_entries // (rows * int(spans.max())))
        for t0 in range(0, n_tiles, per_batch):
            t1 = min(n_tiles, t0 + per_batch)
            width = int(spans[t0:t1].max())
            k0 = np.minimum(first[t0:t1], n_kernels - width)
            index = k0[:, None] + np.arange(width)
            exponents = tiles_x[t0:t1, :, None] - self.centres[index][:, None, :]
            np.square(exponents, out=exponents)
            exponents *= self.curvature[index][:, None, :]
            if shift:
                exponents -= exponents.max(axis=2, keepdims=True)
            np.maximum(exponents, EXP_FLOOR, out=exponents)
            r0 = t0 * rows
            psi = np.exp(exponents, out=exponents)
            yield KernelTiles(r0, min(n_steps, t1 * rows) - r0, k0, psi)


def kernel_tiles(
    x: FloatArray, centres: FloatArray, sigmas: FloatArray, max_entries: int = TILE_ENTRIES
) -> Iterator[KernelTiles]:
    """Gaussian kernels on normalised time (Eq. 10), as batches of dense tiles.

    The rows are cut into tiles of about as many rows as lie between neighbouring centres;
    a tile holds every kernel whose band reaches one of its rows (about ``2 BAND sigma``
    per gap of kernels, plus one or two), so the work grows linearly with the number of
    samples. Kernels left out of a tile are below ``exp(-BAND**2 / 2)`` of their peak on
    its rows. Tiles come in batches of at most about ``max_entries`` entries, each
    evaluated by a handful of array operations.

    Parameters
    ----------
    x : array of shape (n_steps,)
        Normalised time, non-decreasing (``t / (tau T)``, held at 1 after the end).
    centres : array of shape (n_kernels,)
        Non-decreasing centres ``c'`` (Eqs. 15–16).
    sigmas : array of shape (n_kernels,)
        Widths ``sigma'`` (Eqs. 17–18).
    max_entries : int, optional

    Yields
    ------
    KernelTiles
        ``psi`` holds ``exp(-(x - c_i)^2 / (2 sigma_i^2) - m(x))``; ``m(x)`` is a
        per-sample shift, the row's largest log-activation when some sample is so far from
        every centre that all could underflow (tiny widths, or x far outside), else 0.
        Exponents below ``EXP_FLOOR`` are raised to it (no subnormal arithmetic).
    """
    return KernelLayout(centres, sigmas).tiles(x, max_entries)


def time_kernels(
    x: FloatArray, centres: FloatArray, sigmas: FloatArray
) -> tuple[sparse.csc_matrix, FloatArray]:
    """The kernels within their bands (:func:`band_rows`) as one sparse matrix, and its row sums.

    Shapes (n_steps, n_kernels) and (n_steps,): a bounded number of entries per row. The
    rows are shifted as in :func:`kernel_tiles`.
    """
    n_steps, n_kernels = x.shape[0], centres.shape[0]
    lo, hi = band_rows(x, centres, sigmas)
    parts: list[tuple[IntArray, IntArray, FloatArray]] = []
    for batch in kernel_tiles(x, centres, sigmas):
        row, col, real = batch.coordinates()
        keep = real & (row >= lo[col]) & (row < hi[col])
        parts.append((row[keep], col[keep], batch.psi[keep]))
    rows_all = np.concatenate([p[0] for p in parts]) if parts else np.zeros(0, np.int64)
    cols_all = np.concatenate([p[1] for p in parts]) if parts else np.zeros(0, np.int64)
    values = np.concatenate([p[2] for p in parts]) if parts else np.zeros(0)
    psi = sparse.csc_matrix((values, (rows_all, cols_all)), shape=(n_steps, n_kernels))
    row_sums = np.bincount(rows_all, weights=values, minlength=n_steps).astype(np.float64)
    return psi, row_sums


def normalised_time_kernels(
    x: FloatArray, centres: FloatArray, sigmas: FloatArray
) -> sparse.csc_matrix:
    """Normalised Gaussian kernels ``psi_i / sum_j psi_j`` on normalised time (Eq. 10).

    Parameters are those of :func:`time_kernels`.

    Returns
    -------
    sparse matrix of shape (n_steps, n_kernels)
        Every row sums to 1, however far past the end or however narrow the kernels.
    """
    psi, row_sums = time_kernels(x, centres, sigmas)
    return sparse.csc_matrix(sparse.diags(1.0 / row_sums) @ psi)


def phase_kernels(v: FloatArray, centres: FloatArray, h: FloatArray) -> FloatArray:
    """Normalised phase kernels ``psi_i / sum_j psi_j``, ``psi_i = exp(-h_i (v - c_i)^2)`` (Eq. 6).

    Parameters
    ----------
    v : array of shape (n_steps,)
        Phase of the exponential decay system (Eq. 4).
    centres, h : array of shape (n_kernels,)

    Returns
    -------
    array of shape (n_steps, n_kernels)
        Rows sum to 1 (a softmax, so no 0/0 however small ``v`` gets).
    """
    log_psi = -h[None, :] * (v[:, None] - centres[None, :]) ** 2
    log_psi -= log_psi.max(axis=1, keepdims=True)
    psi = np.exp(log_psi)
    return np.asarray(psi / psi.sum(axis=1, keepdims=True))
