"""Scratch arrays reused from call to call (one set per thread).

Fitting makes a few temporaries of ``n_samples x n_kernels`` floats. Allocated afresh,
arrays that size come from the operating system each time, and touching their pages for
the first time can cost more than the arithmetic on them (several times more on a
virtual machine). Temporaries that never leave the function that asked for them are
taken from here instead; each name holds one buffer, grown as needed.
"""

from __future__ import annotations

import threading

import numpy as np

from ._validation import FloatArray

__all__ = ["MAX_SCRATCH_ENTRIES", "scratch"]

#: Larger requests get a fresh array (the pool does not keep more than this per name).
MAX_SCRATCH_ENTRIES = 1 << 22

_local = threading.local()


def scratch(name: str, shape: tuple[int, ...]) -> FloatArray:
    """An uninitialised float64 array of ``shape``, reused by the next request for ``name``.

    Only for temporaries: the next call with the same name (in this thread) overwrites
    it, so nothing that outlives the caller's work may point into it.
    """
    size = 1
    for extent in shape:
        size *= extent
    if size > MAX_SCRATCH_ENTRIES:
        return np.empty(shape)
    pool: dict[str, FloatArray] = _local.__dict__.setdefault("pool", {})
    buffer = pool.get(name)
    if buffer is None or buffer.shape[0] < size:
        buffer = np.empty(size)
        pool[name] = buffer
    return buffer[:size].reshape(shape)
