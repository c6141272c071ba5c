"""Learning one primitive from several demonstrations of the same movement.

Model (the temporal scaling of Eqs. 1–2): demonstration ``i`` is the primitive played
with its own start ``s_i``, goal ``g_i``, start velocity and temporal scaling
``tau_i = D_i / T``, where ``D_i`` is its duration and ``T`` the primitive's duration at
``tau = 1`` (the geometric mean of the ``D_i`` divided by ``config.tau``). Every
demonstration is so in its own normalised time ``t / (tau_i T)``, and all share one set of
weights. Because the learned positions are affine in the weights (``learning`` module
docstring), demonstration ``i`` contributes its own linear response ``y_i = y_free,i +
G_i W``; the weights minimise the sum over demonstrations of their mean squared position
error (each demonstration counts alike, however many samples it has), one least-squares
problem solved by :func:`dmpjoin.response.least_squares`.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from typing import Any, Literal

import numpy as np

from . import limits
from ._config import check_config
from ._validation import FloatArray, positive_float
from .demonstration import Demonstration
from .dynamics import response_peak_time
from .errors import DimensionMismatchError, InvalidDemonstrationError, InvalidParameterError
from .primitive import Config, ModifiedDMP, Primitive, derived_from
from .response import LinearResponse, least_squares, template

__all__ = ["fit_several"]


def as_demonstrations(demos: Any, minimum: int = 1) -> list[Demonstration]:
    """Check a sequence of demonstrations of one movement and return it as a list.

    Raises
    ------
    TypeError
        Not a sequence, or an item that is not a Demonstration.
    InvalidDemonstrationError
        Fewer than ``minimum`` demonstrations, or dimensions named differently.
    DimensionMismatchError
        Demonstrations of different dimension.
    """
    if isinstance(demos, Demonstration):
        items = [demos]
    elif isinstance(demos, str | bytes) or not isinstance(demos, Sequence):
        raise TypeError(
            f"expected a Demonstration or a sequence of them, got {type(demos).__name__}"
        )
    else:
        items = list(demos)
    for index, item in enumerate(items):
        if not isinstance(item, Demonstration):
            raise TypeError(
                f"demonstration {index} is a {type(item).__name__}, not a Demonstration"
            )
    if len(items) < minimum:
        what = "a distribution" if minimum > 1 else "learning"
        raise InvalidDemonstrationError(
            f"{what} needs at least {minimum} demonstration(s), got {len(items)}"
        )
    dims = [d.n_dims for d in items]
    if len(set(dims)) > 1:
        raise DimensionMismatchError(
            f"demonstrations of different dimension (n_dims: {', '.join(map(str, dims))}); "
            "all must record the same coordinates"
        )
    for index, item in enumerate(items[1:], start=1):
        if item.names != items[0].names:
            raise InvalidDemonstrationError(
                f"demonstration {index} names its dimensions {item.names}, demonstration 0 "
                f"{items[0].names}; they must record the same coordinates"
            )
    return items


@dataclasses.dataclass(frozen=True)
class MultiResponse:
    """Each demonstration's linear response to the shared weights (copies, not scratch).

    Attributes
    ----------
    template : Primitive
        Zero weights, duration ``T`` at ``config.tau``; boundary values the means of the
        demonstrations' (velocities brought to ``config.tau``).
    taus : array of shape (n_demos,)
        ``tau_i = D_i / T``.
    y_free, gain : list of arrays
        ``y_free,i`` (n_i, n_dims) and ``G_i`` (n_i, n_kernels).
    yd_free, velocity_gain : list of arrays, or None
        The same for the velocities (units/s), when asked for.
    """

    template: Primitive
    taus: FloatArray
    y_free: list[FloatArray]
    gain: list[FloatArray]
    yd_free: list[FloatArray] | None
    velocity_gain: list[FloatArray] | None


def multi_response(
    demos: list[Demonstration],
    config: Config,
    start_velocity: str = "data",
    velocity: bool = False,
) -> MultiResponse:
    """The shared template and every demonstration's response (see the module docstring).

    ``config`` is converted to rates per second with the demonstrations' mean sample
    interval and ``T``.
    """
    durations = np.array([d.duration for d in demos])
    mean_duration = float(np.exp(np.mean(np.log(durations))))
    dt = float(np.mean([d.dt for d in demos]))
    cfg = config.per_second(dt, mean_duration / config.tau)
    base = mean_duration / cfg.tau
    taus = durations / base
    templates = [
        # demonstration i as the primitive at tau_i: its duration divided by tau_i is T
        template(demo, dataclasses.replace(cfg, tau=float(tau)), start_velocity)
        for demo, tau in zip(demos, taus, strict=True)
    ]
    n_demos, n_dims = len(demos), demos[0].n_dims
    y_free: list[Any] = [None] * n_demos
    gain: list[Any] = [None] * n_demos
    yd_free: list[Any] = [None] * n_demos
    velocity_gain: list[Any] = [None] * n_demos
    # demonstrations with as many samples have the same step in their own normalised time,
    # so the same kernel response G_i: one pass of the recurrence per sample count, with
    # every member's free response as extra rows
    for n_samples in sorted({d.n_samples for d in demos}):
        group = [i for i, d in enumerate(demos) if d.n_samples == n_samples]
        ref = templates[group[0]]
        tau_ref = float(taus[group[0]])
        stacked = derived_from(
            ref,
            weights=np.zeros((ref.n_kernels, n_dims * len(group))),
            segment_starts=np.concatenate([templates[i].segment_starts for i in group], axis=1),
            segment_goals=np.concatenate([templates[i].segment_goals for i in group], axis=1),
            # the same initial state z = tau_i v_i at the reference's tau
            start_velocity=np.concatenate(
                [templates[i].start_velocity * taus[i] / tau_ref for i in group]
            ),
            end_velocity=np.zeros(n_dims * len(group)),
            names=tuple(f"x{j}" for j in range(n_dims * len(group))),
        )
        system = LinearResponse(stacked, demos[group[0]].t - demos[group[0]].t[0], velocity)
        # the response lives in scratch buffers that the next one overwrites: copy
        shared_gain = np.array(system.gain_matrix)
        for j, i in enumerate(group):
            columns = slice(j * n_dims, (j + 1) * n_dims)
            y_free[i] = np.array(system.y_free[:, columns])
            gain[i] = shared_gain
            if velocity:
                assert system.yd_free is not None and system.velocity_matrix is not None
                ratio = tau_ref / float(taus[i])  # velocities at tau_i: z / tau_i
                yd_free[i] = system.yd_free[:, columns] * ratio
                velocity_gain[i] = system.velocity_matrix * ratio
    starts = [t.start for t in templates]
    goals = [t.goal for t in templates]
    # velocities at tau_i brought to config.tau: y_i(t) = y(t cfg.tau / tau_i)
    v0 = [t.start_velocity * tau / cfg.tau for t, tau in zip(templates, taus, strict=True)]
    v1 = [t.end_velocity * tau / cfg.tau for t, tau in zip(templates, taus, strict=True)]
    # the shared template: demonstration 0's at tau_0 (so its kernels are those of T) with
    # the configured tau and the mean boundary values
    shared = template(demos[0], dataclasses.replace(cfg, tau=float(taus[0])), start_velocity)
    shared = derived_from(
        shared,
        config=cfg,
        segment_durations=np.array([base]),
        segment_starts=np.mean(starts, axis=0)[None],
        segment_goals=np.mean(goals, axis=0)[None],
        start_velocity=np.mean(v0, axis=0),
        end_velocity=np.mean(v1, axis=0),
        dt=dt,
    )
    return MultiResponse(
        shared,
        taus,
        y_free,
        gain,
        yd_free if velocity else None,
        velocity_gain if velocity else None,
    )


class _Stacked:
    """The joint least squares as one system, a block per shared kernel response.

    Demonstration i's squared errors count with ``c_i = 1 / n_i``. Members of a group
    share ``G`` (see :func:`multi_response`), and ``sum_i c_i ||G W - r_i||^2`` equals
    ``C ||G W - sum_i c_i r_i / C||^2`` plus a constant (``C = sum_i c_i``), so each group
    enters as one block scaled by ``sqrt(C)``. Their velocity responses are ``G_v``
    scaled by ``q_i = tau_ref / tau_i``, the same with ``c_i q_i^2`` and ``r_i / q_i``.
    """

    def __init__(self, response: MultiResponse, demos: list[Demonstration]) -> None:
        groups: dict[int, list[int]] = {}
        for i, g in enumerate(response.gain):
            groups.setdefault(id(g), []).append(i)
        blocks_g, blocks_r = [], []
        blocks_gv, blocks_rv = [], []
        for members in groups.values():
            c = np.array([1.0 / demos[i].n_samples for i in members])
            total = float(c.sum())
            r = sum(
                ci * (demos[i].y - response.y_free[i]) for ci, i in zip(c, members, strict=True)
            )
            blocks_g.append(np.sqrt(total) * response.gain[members[0]])
            blocks_r.append(np.asarray(r) / np.sqrt(total))
            if response.yd_free is not None and response.velocity_gain is not None:
                ref = response.velocity_gain[members[0]]
                # member i's velocity response is the first member's times tau_0 / tau_i
                q = response.taus[members[0]] / response.taus[np.array(members)]
                cq = c * q**2
                rv = sum(
                    cqi * (demos[i].velocity - response.yd_free[i]) / qi
                    for cqi, qi, i in zip(cq, q, members, strict=True)
                )
                blocks_gv.append(np.sqrt(cq.sum()) * ref)
                blocks_rv.append(np.asarray(rv) / np.sqrt(cq.sum()))
        self.gain_matrix = np.concatenate(blocks_g)
        self.y_free = np.zeros_like(np.concatenate(blocks_r))
        self.target = np.concatenate(blocks_r)
        self.velocity_matrix: FloatArray | None = None
        self.yd_free: FloatArray | None = None
        self.target_velocity: FloatArray | None = None
        if blocks_gv:
            self.velocity_matrix = np.concatenate(blocks_gv)
            self.target_velocity = np.concatenate(blocks_rv)
            self.yd_free = np.zeros_like(self.target_velocity)


def fit_several(
    demos: Sequence[Demonstration],
    config: Config | None = None,
    method: str = "lstsq",
    *,
    ridge: float = 0.0,
    velocity_weight: float = 0.0,
    start_velocity: Literal["data", "zero"] = "data",
) -> Primitive:
    """One primitive from several demonstrations, by joint least squares.

    Called by :func:`dmpjoin.fit` for a sequence; parameters as there (only
    ``method="lstsq"``). The returned primitive's duration, start, goal and boundary
    velocities are the demonstrations' (geometric mean duration, mean of the others);
    ``info["rmse_per_demo"]`` holds each demonstration's RMSE when played with its own
    start, goal, start velocity and duration (``rollout(duration=D_i, ...)``).

    Raises
    ------
    InvalidParameterError
        A method other than ``"lstsq"``, or invalid learning parameters.
    InvalidDemonstrationError, DimensionMismatchError, TypeError
        See :func:`as_demonstrations`.
    """
    items = as_demonstrations(demos)
    config = check_config(ModifiedDMP() if config is None else config)
    limits.check_fit(sum(d.n_samples for d in items), items[0].n_dims, config.n_kernels)
    if method != "lstsq":
        raise InvalidParameterError(
            f"several demonstrations are learned jointly by least squares: method must be "
            f"'lstsq', got {method!r}"
        )
    if start_velocity not in ("data", "zero"):
        raise InvalidParameterError("start_velocity must be 'data' or 'zero'")
    ridge = positive_float(ridge, "ridge", allow_zero=True)
    weight = positive_float(velocity_weight, "velocity_weight", allow_zero=True)
    response = multi_response(items, config, start_velocity, velocity=weight > 0)
    stacked = _Stacked(response, items)
    cfg = response.template.config
    if weight > 0:
        scale = weight * response_peak_time(cfg.alpha_z, cfg.effective_beta_z, cfg.tau)
        weights = least_squares(stacked, stacked.target, ridge, stacked.target_velocity, scale)
    else:
        weights = least_squares(stacked, stacked.target, ridge)
    if not np.all(np.isfinite(weights)):
        raise InvalidParameterError("lstsq produced non-finite weights")
    errors = [
        float(np.sqrt(np.mean(np.sum((y + g @ weights - d.y) ** 2, axis=1))))
        for y, g, d in zip(response.y_free, response.gain, items, strict=True)
    ]
    info: dict[str, Any] = {
        "method": "lstsq",
        "n_demos": len(items),
        "rmse": float(np.sqrt(np.mean(np.square(errors)))),
        "rmse_per_demo": errors,
        "start_velocity": start_velocity,
    }
    if weight > 0:
        info["velocity_weight"] = weight
    return derived_from(response.template, weights=weights, info=info)
