"""Learning a stroke as primitives: the DMPs each form of a letter is learned as.

Each form is learned as a modified DMP (for joining by overlapping kernels) and as an
original DMP (for the paper's baseline of simple joining):

* **Modified DMP**: ``n = max(MIN_KERNELS, ceil(kernel_rate * T))`` kernels for a
  demonstration of T seconds (default 30 per second, 25–65 for a letter at the
  default speed, where the paper used 15 for its shorter letters; fewer, 20 per
  second, already follow the font to 1 % of the x-height but let the pen ring at a
  stop by up to half its median speed), evenly spaced in
  normalised time with the default width ``sigma = 0.7 / (n - 1)`` (neighbours overlap
  as with the paper's n = 15, sigma = 0.05), alpha_z = 25/s, beta_z = alpha_z / 4,
  sigmoid steepness 100/s, exact integrator, least squares with the demonstration's
  start velocity as the initial state.
* **Original DMP**: the same n, exponential phase ``alpha_v^e = 3 / T`` per second (the
  phase falls to e^-3 at the end, so the last kernels still act), kernel widths from
  their spacing in phase (``h=None``) and delayed goal ``alpha_g = 20``/s (the paper's
  0.1 per sample at 200 Hz), least squares; it follows a letter to 0.05 % of the
  x-height. With the paper's own values (h = 150, 0.1 per sample, 15 kernels) it
  misses a 1–2 s letter by several millimetres, which would make the comparison
  meaningless.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from ..demonstration import Demonstration
from ..learning import fit
from ..primitive import ModifiedDMP, OriginalDMP, Primitive

KINDS = ("modified", "original")
#: Default kernels per second of demonstration.
KERNEL_RATE = 30.0
MIN_KERNELS = 6
#: Phase of the original DMP at the end of the demonstration is exp(-ORIGINAL_PHASE_END).
ORIGINAL_PHASE_END = 3.0
ORIGINAL_ALPHA_G = 20.0


def _kernels(duration: float, rate: float) -> int:
    return max(MIN_KERNELS, int(np.ceil(rate * duration)))


def primitive_configs(
    duration: float, kinds: tuple[str, ...] = KINDS, kernel_rate: float = KERNEL_RATE
) -> dict[str, ModifiedDMP | OriginalDMP]:
    """The configuration of each kind of DMP for a stroke of ``duration`` seconds.

    ``max(MIN_KERNELS, ceil(kernel_rate * duration))`` kernels; the original DMP's phase
    falls to ``exp(-ORIGINAL_PHASE_END)`` at ``duration`` (module doc).

    Returns
    -------
    dict of str to ModifiedDMP or OriginalDMP
    """
    n = _kernels(duration, kernel_rate)
    out: dict[str, ModifiedDMP | OriginalDMP] = {}
    if "modified" in kinds:
        out["modified"] = ModifiedDMP(n_kernels=n)
    if "original" in kinds:
        out["original"] = OriginalDMP(
            n_kernels=n,
            h=None,
            alpha_v=ORIGINAL_PHASE_END / duration,
            alpha_g=ORIGINAL_ALPHA_G,
            rate_unit="second",
        )
    return out


def mean_duration(demos: Demonstration | Sequence[Demonstration]) -> float:
    """The duration of one demonstration, or the mean duration of several (seconds)."""
    if isinstance(demos, Demonstration):
        return demos.duration
    return float(np.mean([d.duration for d in demos]))


def learn_primitives(
    demo: Demonstration | Sequence[Demonstration],
    kinds: tuple[str, ...] = KINDS,
    kernel_rate: float = KERNEL_RATE,
) -> dict[str, Primitive]:
    """Learn one demonstration as each kind of DMP (see the module doc for the choices).

    Parameters
    ----------
    demo : Demonstration or sequence of Demonstration
        Several demonstrations of the same stroke give their mean primitive
        (:func:`dmpjoin.fit` of a sequence), with kernels for their mean duration.
    kinds : tuple of {"modified", "original"}
    kernel_rate : float, default=30.0
        Kernels per second of demonstration.

    Returns
    -------
    dict of str to Primitive
    """
    configs = primitive_configs(mean_duration(demo), kinds, kernel_rate)
    return {kind: fit(demo, config) for kind, config in configs.items()}
