"""Types of the compiled twins (src/dmpjoin/_compiled.c); see dmpjoin._native."""

from ._validation import FloatArray

def recurrence(
    phi: FloatArray,
    g0: FloatArray,
    g1: FloatArray,
    y0: FloatArray,
    z0: FloatArray,
    u: FloatArray,
    y: FloatArray,
    z: FloatArray | None,
) -> None: ...
def kernel_sums(
    x: FloatArray,
    centres: FloatArray,
    sigmas: FloatArray,
    band: float,
    weights: FloatArray,
    scale: FloatArray | None,
    out: FloatArray,
) -> None: ...
