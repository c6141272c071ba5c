"""The pen's orientation as joined pose primitives (:mod:`dmpjoin.pose`).

The holding rule (:func:`dmpjoin.robot.pen_hold.pen_orientations`) gives an orientation per
control sample.  It is cut into segments (by default at the start of every pen-down
stroke, or at the letters' junction times), each segment is learned as an orientation
primitive (:func:`dmpjoin.pose.fit_orientation`) with as many kernels as it needs to follow
the rule's turns within a letter (:data:`KERNEL_COUNTS`, :data:`FIT_RMSE_RAD`), and the
primitives are joined by
overlapping kernels (:func:`dmpjoin.pose.join`), so the pen's orientation, angular
velocity and angular acceleration are continuous through every junction and every pen
lift.  The arm follows the joined primitive's rollout.
"""

from __future__ import annotations

import itertools
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike

from dmpjoin.robot.pen_hold import PenHold, pen_orientations
from dmpjoin.robot.references import mask_runs

if TYPE_CHECKING:
    from dmpjoin.pose import OrientationPrimitive

#: Shortest segment learned as its own primitive (s); shorter ones join their neighbour.
MIN_SEGMENT_S = 0.25
#: Kernel counts tried in turn for each segment's orientation primitive, the first whose
#: training RMSE is within :data:`FIT_RMSE_RAD` kept (else the last).  The pen's turns
#: about its pivot (:class:`~dmpjoin.robot.pen_hold.PenHold`) follow every loop of the
#: letters: 15 kernels leave 1.3° of them out on "dmp" at twice the built-in speed, and the
#: arm then needs its wrist to hold the pen still again.
KERNEL_COUNTS = (15, 30, 60, 120, 240)
#: Training RMSE (rad) at which a segment's primitive is fine enough (about 0.01°).
FIT_RMSE_RAD = 2e-4


def segment_bounds(
    t: np.ndarray, down: np.ndarray, segment_times: ArrayLike | None = None
) -> np.ndarray:
    """Sample indices that cut the grid ``t`` into orientation segments.

    Parameters
    ----------
    t : array of shape (n,)
    down : array of bool, shape (n,)
        Pen-down mask (its stroke starts are the default cuts).
    segment_times : array, optional
        Cut times instead.

    Returns
    -------
    array of int
        Increasing indices from 0 to ``n - 1``; consecutive cuts at least
        :data:`MIN_SEGMENT_S` apart.
    """
    if segment_times is None:
        starts, _ = mask_runs(down)
        cuts = t[starts]
    else:
        cuts = np.asarray(segment_times, dtype=float).ravel()
    index = np.searchsorted(t, np.sort(cuts))
    bounds = [0]
    for k in index:
        if t[k if k < len(t) else -1] - t[bounds[-1]] >= MIN_SEGMENT_S and k < len(t) - 1:
            bounds.append(int(k))
    if t[-1] - t[bounds[-1]] < MIN_SEGMENT_S and len(bounds) > 1:
        bounds.pop()
    bounds.append(len(t) - 1)
    return np.asarray(bounds)


def orientation_reference(
    t: np.ndarray,
    uv_mm: np.ndarray,
    down: np.ndarray,
    frame: np.ndarray,
    hold: PenHold | None = None,
    segment_times: ArrayLike | None = None,
) -> tuple[np.ndarray, str]:
    """The pen's orientation along the reference: the rule, learned and joined.

    Parameters
    ----------
    t : array of shape (n,)
        Uniform control grid (s).
    uv_mm : array of shape (n, 2)
        Tip reference on the surface.
    down : array of bool, shape (n,)
    frame : array of shape (3, 3)
        Surface rows ``u, v, n``.
    hold : PenHold, optional
    segment_times : array, optional
        Where to cut the segments (see :func:`segment_bounds`).

    Returns
    -------
    q : array of shape (n, 4)
        Unit quaternions (scalar first) of the joined primitive's rollout on ``t``.
    source : str
        A description of what produced them (recorded in ``tracking.json``).
    """
    from dmpjoin.pose import join

    rule = pen_orientations(t, uv_mm, frame, hold)
    bounds = segment_bounds(t, down, segment_times)
    parts = [
        _fit_segment(t[a : b + 1] - t[a], rule[a : b + 1]) for a, b in itertools.pairwise(bounds)
    ]
    joined = join(parts)
    rollout = joined.rollout(n_steps=len(t))
    q = np.array(rollout.q, dtype=float)
    # Same sign convention as the rule, sample by sample.
    q *= np.where(np.sum(q * rule, axis=1) < 0.0, -1.0, 1.0)[:, None]
    source = (
        f"pen hold rule learned as {len(parts)} orientation primitives "
        f"(dmpjoin.pose.fit_orientation, {max(p.config.n_kernels for p in parts)} "
        "kernels at most) joined by overlapping kernels (dmpjoin.pose.join); "
        f"rollout duration {float(rollout.t[-1] - rollout.t[0]):.3f} s"
    )
    return q, source


def _fit_segment(t: np.ndarray, q: np.ndarray) -> OrientationPrimitive:
    """The orientation primitive of one segment, with the fewest :data:`KERNEL_COUNTS` whose
    training RMSE is within :data:`FIT_RMSE_RAD`."""
    from dmpjoin import ModifiedDMP
    from dmpjoin.pose import OrientationDemonstration, fit_orientation

    demo = OrientationDemonstration(t, q)
    for count in KERNEL_COUNTS:
        primitive = fit_orientation(demo, ModifiedDMP(n_kernels=count))
        if float(primitive.info.get("rmse", 0.0)) <= FIT_RMSE_RAD:
            break
    return primitive
