"""Scratch arrays reused from call to call (one set per thread).

Fitting makes a few temporaries of ``n_samples x n_kernels`` floats. Allocated afresh,
arrays that size come from the operating system each time, and touching their pages for
the first time can cost more than the arithmetic on them (several times more on a
virtual machine). Temporaries that never leave the function that asked for them are
taken from here instead; each name holds one buffer, grown as needed.
"""

from __future__ import annotations

import mmap
import threading

import numpy as np

from ._validation import FloatArray

__all__ = ["LARGE_OUTPUT_BYTES", "MAX_SCRATCH_ENTRIES", "output_array", "scratch"]

#: Outputs at least this large are plain anonymous memory maps (see :func:`output_array`).
LARGE_OUTPUT_BYTES = 1 << 25

#: Larger requests get a fresh array: the pool keeps at most this many floats (4 MB) per
#: name, a few tens of MB per thread in all.
MAX_SCRATCH_ENTRIES = 1 << 19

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


def output_array(shape: tuple[int, ...]) -> FloatArray:
    """An uninitialised float64 array for a result; large ones as plain anonymous maps.

    numpy asks the kernel for transparent huge pages on large arrays; where the kernel
    compacts memory to find them on first touch (measured here: ~20 ns per float, against
    ~3 ns with ordinary pages), a long rollout's outputs cost more to touch than to
    compute. Arrays of at least ``LARGE_OUTPUT_BYTES`` are therefore mapped without that
    hint. They are ordinary writeable numpy arrays, unmapped when no longer referenced.
    """
    size = 1
    for extent in shape:
        size *= extent
    flags = getattr(mmap, "MAP_PRIVATE", None), getattr(mmap, "MAP_ANONYMOUS", None)
    if size * 8 < LARGE_OUTPUT_BYTES or None in flags:
        return np.empty(shape)
    buffer = mmap.mmap(-1, size * 8, flags=flags[0] | flags[1])  # type: ignore[operator]
    return np.frombuffer(buffer, dtype=np.float64).reshape(shape)
