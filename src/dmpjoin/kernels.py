"""Gaussian kernels: time-indexed (Eq. 10, joined by Eqs. 15–18) and phase-indexed (Eq. 6).

The modified DMP's kernels live in normalised time ``x = t / (tau T)``. A joined
primitive has ``m * n`` of them, so they are evaluated *banded*: each kernel only on
the samples within ``BAND`` widths of its centre (and at least up to its neighbouring
centres), giving a sparse ``(n_steps, n_kernels)`` matrix whose size grows linearly
with the length of the sequence.
"""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np
from numpy.typing import NDArray
from scipy import sparse

from ._validation import FloatArray
from .errors import InvalidParameterError

IntArray = NDArray[np.int64]

__all__ = [
    "BAND",
    "REFERENCE_OVERLAP",
    "default_sigma",
    "modified_centres",
    "normalised_time_kernels",
    "phase_kernels",
    "time_kernel_blocks",
    "time_kernels",
]

#: Half-width of a kernel's band, in kernel widths: exp(-BAND**2 / 2) < 2e-10.
BAND = 6.75
#: Squared distance (in widths, times 1/2: the exponent) from the nearest centre beyond
#: which rows are shifted before exponentiation, so narrow kernels cannot all underflow.
UNDERFLOW_GUARD = 1000.0
#: Matrix entries per block of rows in :func:`time_kernel_blocks`.
BLOCK_ENTRIES = 1 << 20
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


def _support(x: FloatArray, centres: FloatArray, sigmas: FloatArray) -> tuple[IntArray, IntArray]:
    """Row range ``[lo_i, hi_i)`` of each kernel's band on the grid ``x``."""
    reach = BAND * sigmas
    gaps = np.diff(centres)
    half_left, half_right = reach.copy(), reach.copy()
    np.maximum(half_left[1:], gaps, out=half_left[1:])
    np.maximum(half_right[:-1], gaps, out=half_right[:-1])
    lo = np.searchsorted(x, centres - half_left, side="left")
    hi = np.searchsorted(x, centres + half_right, side="right")
    lo[0], hi[-1] = 0, x.shape[0]
    return lo, hi


def time_kernel_blocks(
    x: FloatArray, centres: FloatArray, sigmas: FloatArray, max_entries: int = BLOCK_ENTRIES
) -> Iterator[tuple[int, int, int, sparse.csc_matrix, FloatArray]]:
    """Banded Gaussian kernels on normalised time (Eq. 10), block by block of rows.

    Long sequences are processed in blocks of about ``max_entries`` matrix entries, so the
    working set stays small and the cost grows linearly with the number of samples.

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
    r0, r1 : int
        Rows ``[r0, r1)`` of the block.
    k0 : int
        First kernel of the block; its kernels are ``k0 .. k0 + psi.shape[1] - 1``.
    psi : sparse matrix of shape (r1 - r0, n_block_kernels)
        ``exp(-(x - c_i)^2 / (2 sigma_i^2) - m(x))`` within ``BAND`` widths of each
        centre (and at least up to the neighbouring centres); ``m(x)`` is a per-sample
        shift, the row's largest log-activation when some sample is so far from every
        centre that all could underflow (tiny widths, or x far outside), else 0.
        Left-out entries are below ``exp(-BAND**2 / 2)`` of the kernel's peak.
    row_sums : array of shape (r1 - r0,)
        Positive: normalising (``psi / row_sums[:, None]``) never divides 0 by 0.
    """
    n_steps, n_kernels = x.shape[0], centres.shape[0]
    lo, hi = _support(x, centres, sigmas)
    per_row = max(1.0, float((hi - lo).sum()) / max(n_steps, 1))
    rows_per_block = max(1, int(max_entries / per_row))
    inv_scale = 1.0 / (np.sqrt(2.0) * sigmas)
    # A sample lies at most half a gap from a centre; only where that is many widths could
    # every kernel of its row underflow, and only then is the row shifted (rare).
    half_gaps = 0.5 * np.diff(centres) * np.minimum(inv_scale[:-1], inv_scale[1:])
    outside = max(
        (centres[0] - x[0]) * inv_scale[0] if n_steps else 0.0,
        (x[-1] - centres[-1]) * inv_scale[-1] if n_steps else 0.0,
        float(half_gaps.max()) if n_kernels > 1 else 0.0,
    )
    guard = outside**2 > 0.5 * UNDERFLOW_GUARD
    if rows_per_block < n_steps:
        hi_running_max = np.maximum.accumulate(hi)
        # min(lo[k:]): non-decreasing, so the last kernel starting before r1 is a binary search
        lo_suffix_min = np.minimum.accumulate(lo[::-1])[::-1]
    for r0 in range(0, n_steps, rows_per_block):
        r1 = int(min(n_steps, r0 + rows_per_block))
        if r0 == 0 and r1 == n_steps:
            k0, k1 = 0, n_kernels
            start, counts = lo, hi - lo
        else:
            # first kernel whose band ends after r0, last whose band starts before r1
            k0 = int(np.searchsorted(hi_running_max, r0, side="right"))
            k1 = int(np.searchsorted(lo_suffix_min, r1, side="left"))
            start = np.clip(lo[k0:k1] - r0, 0, r1 - r0)
            counts = np.clip(hi[k0:k1] - r0, 0, r1 - r0) - start
        colptr = np.zeros(k1 - k0 + 1, dtype=np.int64)
        np.cumsum(counts, out=colptr[1:])
        rows = np.arange(int(colptr[-1]), dtype=np.int64)
        rows += np.repeat(start - colptr[:-1], counts)
        arg = x[r0:r1][rows]
        arg -= np.repeat(centres[k0:k1], counts)
        arg *= np.repeat(inv_scale[k0:k1], counts)
        np.square(arg, out=arg)
        if guard:
            # subtract each row's largest log-activation (every row holds at least its
            # neighbouring centres), an exact softmax shift
            row_min = np.full(r1 - r0, np.inf)
            np.minimum.at(row_min, rows, arg)
            arg -= row_min[rows]
        data = np.exp(np.negative(arg, out=arg), out=arg)
        row_sums = np.bincount(rows, weights=data, minlength=r1 - r0).astype(np.float64)
        psi = sparse.csc_matrix((data, rows, colptr), shape=(r1 - r0, k1 - k0))
        yield r0, r1, k0, psi, row_sums


def time_kernels(
    x: FloatArray, centres: FloatArray, sigmas: FloatArray
) -> tuple[sparse.csc_matrix, FloatArray]:
    """All of :func:`time_kernel_blocks` in one matrix: ``(psi, row_sums)``.

    Shapes (n_steps, n_kernels) and (n_steps,).
    """
    blocks = list(time_kernel_blocks(x, centres, sigmas, max_entries=np.iinfo(np.int64).max))
    (_, _, k0, psi, row_sums) = blocks[0]
    if k0 != 0 or psi.shape[1] != centres.shape[0]:
        psi = sparse.hstack([sparse.csc_matrix((x.shape[0], k0)), psi], format="csc")
        psi.resize((x.shape[0], centres.shape[0]))
    return sparse.csc_matrix(psi), np.asarray(row_sums, dtype=float)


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
