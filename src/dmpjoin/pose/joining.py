"""Joining orientation primitives: Eqs. 15–20 in one rotation-vector chart.

Each part is turned to start where the previous one ends (exactly, by
:meth:`~dmpjoin.pose.OrientationPrimitive.rotated`), carried into one common chart (least
squares of its own rollout, kernels and goal segments kept), and the charts' primitives
are joined by :func:`dmpjoin.join`. docs/concepts.md ("Orientation primitives") derives
the continuity of ω and ω̇ at the junctions.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from .. import joining as _joining
from .. import limits
from .._validation import FloatArray
from ..errors import InvalidParameterError
from ..primitive import Primitive, derived_from
from ..response import LinearResponse
from . import quaternion as quat
from .orientation import OrientationPrimitive, check_chart


def join_orientations(
    primitives: Sequence[OrientationPrimitive],
    *,
    keep_orientations: bool = False,
    weights: str = "refit",
) -> OrientationPrimitive:
    """Join orientation primitives by overlapping kernels in one chart (Eqs. 15–20).

    Parameters
    ----------
    primitives : sequence of OrientationPrimitive
        Equal gains (as :func:`dmpjoin.join` requires).
    keep_orientations : bool, default=False
        False turns each primitive (:meth:`OrientationPrimitive.rotated`) to start where
        the previous one ends, as :func:`dmpjoin.join` translates positions; True keeps
        each one's own start and goal.
    weights : {"refit", "concatenate"}, default="refit"
        As for :func:`dmpjoin.join`.

    Returns
    -------
    OrientationPrimitive
        One chart around the normalised mean of the parts' starts and goals. A part whose
        chart differs is carried into it by least squares on its own rollout, with its
        kernels, goal segments and boundary velocities kept (``info["chart_refit_rmse"]``,
        rad, per part; 0 for a part already in the chart). In the common chart the join
        is the core's, so ``ξ``, ``ξ̇`` (and ``ξ̈`` where the goal segments chain) are
        continuous at the junctions, and with them ``q``, ω and ω̇ (smooth functions of
        them). ``join([p])`` is ``p``.

    Raises
    ------
    InvalidParameterError
        Nothing to join, or as :func:`dmpjoin.join`.
    """
    items = [primitives] if isinstance(primitives, OrientationPrimitive) else list(primitives)
    if not items:
        raise InvalidParameterError("nothing to join: give at least one primitive")
    for index, item in enumerate(items):
        if not isinstance(item, OrientationPrimitive):
            raise TypeError(f"item {index} is a {type(item).__name__}, not an OrientationPrimitive")
    if len(items) == 1:
        return items[0]
    placed = [items[0]]
    for p in items[1:]:
        end = placed[-1].goal
        if float(np.dot(p.start, end)) < 0:  # the same rotations, the sign of the last
            p = p.rotated(np.array([-1.0, 0.0, 0.0, 0.0]))
        if not keep_orientations:
            p = p.rotated(quat.multiply(end, quat.conjugate(p.start)))
        placed.append(p)
    reference = _common_reference(placed)
    charts, errors = [], []
    for p in placed:
        chart, error = _in_chart(p, reference)
        charts.append(chart)
        errors.append(error)
    joined = _joining.join(charts, keep_positions=True, weights=weights)
    info = dict(joined.info, chart_refit_rmse=errors)
    return OrientationPrimitive(derived_from(joined, info=info), reference, info)


def _common_reference(parts: list[OrientationPrimitive]) -> FloatArray:
    """The chart of a join: the parts' common reference, else the mean of their ends."""
    first = parts[0].reference
    if all(float(np.dot(p.reference, first)) > 1.0 - 1e-15 for p in parts):
        return first
    ends = np.concatenate([[p.start, p.goal] for p in parts])
    ends = ends * np.where(ends @ first < 0, -1.0, 1.0)[:, None]
    mean = ends.mean(axis=0)
    return np.asarray(mean / np.linalg.norm(mean))


def _in_chart(p: OrientationPrimitive, reference: FloatArray) -> tuple[Primitive, float]:
    """``p``'s chart primitive carried to the chart around ``reference``, and its RMSE (rad).

    The kernels, goal segments (their orientations mapped) and boundary velocities stay;
    the weights are least squares of ``p``'s own rollout over its duration, through the
    linear response (:class:`dmpjoin.response.LinearResponse`).
    """
    if float(np.dot(p.reference, reference)) > 1.0 - 1e-15:
        return p.chart, 0.0
    c = p.chart
    n = max(round(c.base_duration / c.dt), 4 * c.n_kernels) + 1
    limits.check_fit(n, 3, c.n_kernels)
    own = p.rollout(n_steps=n, tau=c.config.tau)
    target = quat.to_rotation_vector(own.q, reference)
    check_chart(target, "a joined orientation")

    def carried(xi: FloatArray) -> FloatArray:
        return quat.to_rotation_vector(p.to_quaternion(xi), reference)

    template = derived_from(
        c,
        weights=np.zeros_like(c.weights),
        segment_starts=carried(c.segment_starts),
        segment_goals=carried(c.segment_goals),
        start_velocity=quat.chart_velocity(target[0], own.omega[0]),
        end_velocity=quat.chart_velocity(target[-1], own.omega[-1]),
    )
    response = LinearResponse(template, own.t)
    solution = np.asarray(
        np.linalg.lstsq(response.gain_matrix, target - response.y_free, rcond=None)[0], dtype=float
    )
    chart = derived_from(template, weights=solution)
    residual = response.positions(solution) - target
    rmse = float(np.sqrt(np.mean(np.sum(residual**2, axis=1))))
    return chart, rmse
