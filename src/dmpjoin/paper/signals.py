"""The signals behind the paper's Figs. 1 and 2: goal functions and gates, and the
signals of one overlap-joined primitive.

Nothing here plots. Every function returns frozen records of plain arrays.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from .. import systems
from .._validation import FloatArray
from ..errors import InvalidParameterError
from ..primitive import Primitive


# ---------------------------------------------------------------------------- Fig. 1
@dataclass(frozen=True)
class Fig1Signals:
    """Goal functions and gates of the original and the modified DMP (Fig. 1).

    Attributes
    ----------
    t : array of shape (n,)
        Time in samples (unit sample interval).
    goal_original, goal_modified : array of shape (n,)
        Delayed goal (Eq. 3) and piecewise-linear goal (Eq. 7).
    gate_original, gate_modified : array of shape (n,)
        Exponential decay (Eq. 4) and sigmoidal decay (Eq. 8).
    params : dict
        The paper's parameters: ``g``, ``alpha_g``, ``T``, ``alpha_v_e``, ``alpha_v_s``.
    checks : dict
        Values at notable times, for the report.
    """

    t: FloatArray
    goal_original: FloatArray
    goal_modified: FloatArray
    gate_original: FloatArray
    gate_modified: FloatArray
    params: dict[str, float]
    checks: dict[str, float]


def fig1_signals(
    goal: float = 10.0,
    alpha_g: float = 0.1,
    duration: float = 75.0,
    alpha_v_e: float = 0.1,
    alpha_v_s: float = 1.0,
    n_samples: int = 151,
) -> Fig1Signals:
    """The signals of Fig. 1 with the paper's parameters (per sample, unit sample interval).

    Parameters
    ----------
    goal : float, default=10.0
        g; the start s is 0.
    alpha_g : float, default=0.1
        Rate of the delayed goal (Eq. 3), per sample.
    duration : float, default=75.0
        T in samples. The linear goal reaches g at ``T - Delta_t`` (Eq. 7, Delta_t one
        sample, docs/paper-notes.md); the sigmoid is centred at ``T`` (Eq. 8).
    alpha_v_e : float, default=0.1
        Exponential decay rate (Eq. 4), per sample.
    alpha_v_s : float, default=1.0
        Sigmoid steepness (Eq. 8), per sample.
    n_samples : int, default=151
        Samples shown, ``t = 0, 1, ..., n_samples - 1``.

    Returns
    -------
    Fig1Signals
    """
    t = np.arange(n_samples, dtype=np.float64)
    start, target = np.zeros(1), np.full(1, goal)
    original = systems.delayed_goal(t, start, target, alpha_g)[:, 0]
    modified = systems.piecewise_linear_goal(
        t, np.array([duration - 1.0]), start[None, :], target[None, :]
    )[:, 0]
    gate_e = systems.exponential_decay(t, alpha_v_e)
    gate_s = systems.sigmoid_gate(t, duration, alpha_v_s)
    k = int(duration)
    checks = {
        "goal_modified_at_T_minus_dt": float(modified[k - 1]),
        "goal_original_at_T": float(original[k]),
        "gate_original_at_T": float(gate_e[k]),
        "gate_modified_at_T_minus_5": float(gate_s[k - 5]),
        "gate_modified_at_T": float(gate_s[k]),
        "gate_modified_at_T_plus_5": float(gate_s[k + 5]),
    }
    params = {
        "g": goal,
        "alpha_g": alpha_g,
        "T": duration,
        "alpha_v_e": alpha_v_e,
        "alpha_v_s": alpha_v_s,
    }
    return Fig1Signals(t, original, modified, gate_e, gate_s, params, checks)


# ---------------------------------------------------------------------------- Fig. 2
@dataclass(frozen=True)
class Fig2Signals:
    """Signals of one joined primitive, for one dimension (Fig. 2).

    Attributes
    ----------
    t : array of shape (n,)
        Seconds.
    gate : array of shape (n,)
        Sigmoid v of the joined primitive (Eq. 8 with T').
    goal : array of shape (n,)
        Goal function r' (Eq. 20) of the dimension.
    weighted_kernels : array of shape (n, m * n_kernels)
        ``psi_j^i w_j^i v`` (normalised kernels, Eqs. 9, 15–19) of the dimension.
    position, velocity : array of shape (n,)
        The joined rollout, the dimension only.
    path : array of shape (n, n_dims)
        The whole joined path (the inset).
    junction_times : array of shape (m - 1,)
    segment_of_kernel : array of shape (m * n_kernels,)
        Which primitive each kernel came from.
    """

    t: FloatArray
    gate: FloatArray
    goal: FloatArray
    weighted_kernels: FloatArray
    position: FloatArray
    velocity: FloatArray
    path: FloatArray
    junction_times: FloatArray
    segment_of_kernel: FloatArray


def fig2_signals(
    joined: Primitive,
    dim: int = 0,
    extra_time: float = 0.3,
    kernels_per_part: Sequence[int] | None = None,
) -> Fig2Signals:
    """The signals of Fig. 2 for dimension ``dim`` of a joined primitive.

    Parameters
    ----------
    joined : Primitive
        A modified primitive made by :func:`dmpjoin.join`.
    dim : int, default=0
        The dimension shown (0: x).
    extra_time : float, default=0.3
        Seconds shown past T' (the gate closes, the goal is reached).
    kernels_per_part : sequence of int, optional
        Kernels contributed by each joined primitive; default equal shares.

    Returns
    -------
    Fig2Signals
    """
    if not 0 <= dim < joined.n_dims:
        raise InvalidParameterError(f"dim must be in [0, {joined.n_dims}), got {dim}")
    trajectory = joined.rollout(extra_time=extra_time)
    t = trajectory.t
    basis = joined.basis(t)
    weighted = basis * joined.weights[:, dim][None, :]
    if kernels_per_part is None:
        kernels_per_part = [joined.n_kernels // joined.n_segments] * joined.n_segments
    if sum(kernels_per_part) != joined.n_kernels:
        raise InvalidParameterError(
            f"kernels_per_part sums to {sum(kernels_per_part)}, the primitive has "
            f"{joined.n_kernels} kernels"
        )
    segment = np.repeat(np.arange(len(kernels_per_part)), kernels_per_part).astype(np.float64)
    return Fig2Signals(
        t=t,
        gate=joined.gate(t),
        goal=joined.goal_function(t)[:, dim],
        weighted_kernels=np.asarray(weighted),
        position=trajectory.y[:, dim],
        velocity=trajectory.yd[:, dim],
        path=trajectory.y,
        junction_times=joined.junction_times,
        segment_of_kernel=segment,
    )
