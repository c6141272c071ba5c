"""Where the planar writing arm's pen reaches: :class:`Workspace` and the reachability check."""

from __future__ import annotations

import itertools
from dataclasses import dataclass, field
from functools import cache
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from dmpjoin.errors import InvalidParameterError, ShapeMismatchError
from dmpjoin.robot._mujoco import import_mujoco
from dmpjoin.robot.errors import UnreachableError
from dmpjoin.robot.model import ARM_JOINTS, TIP_SITE, load_model


def as_points(xy_m: ArrayLike, name: str = "xy_m") -> np.ndarray:
    """Table points as a finite float array of shape (n_points, 2) (one point (2,) allowed).

    Raises
    ------
    ShapeMismatchError
        If the array is not (n, 2) or (2,).
    InvalidParameterError
        If it holds NaN or infinite values.
    """
    points = np.asarray(xy_m, dtype=float)
    if points.ndim == 1 and points.shape == (2,):
        points = points[None, :]
    if points.ndim != 2 or points.shape[1] != 2:
        raise ShapeMismatchError(f"{name} must have shape (n_points, 2), got {points.shape}")
    if not np.all(np.isfinite(points)):
        raise InvalidParameterError(f"{name} holds NaN or infinite values")
    return points


@dataclass(frozen=True)
class Workspace:
    """Region of the table the pen tip is guaranteed to reach.

    An annulus about the base axis, cut to a sector in front of the arm (bearings measured
    from the +y axis, positive towards -x, i.e. counter-clockwise seen from above).  It is
    a conservative inner approximation of the true reachable set: the radii keep a margin
    from the fully stretched (singular) and fully folded arm.

    Parameters
    ----------
    r_min_m, r_max_m : float
        Inner and outer radius in metres.
    max_bearing_deg : float
        Half-angle of the sector, in degrees.
    base_xy_m : tuple of float
        Position of the base axis on the table.
    link_lengths_m : tuple of float
        Planar lengths of the three links (shoulder→elbow, elbow→wrist, wrist→tip).
    """

    r_min_m: float
    r_max_m: float
    max_bearing_deg: float
    base_xy_m: tuple[float, float] = (0.0, 0.0)
    link_lengths_m: tuple[float, ...] = field(default=())

    def __post_init__(self) -> None:
        if not (0.0 <= self.r_min_m < self.r_max_m):
            raise InvalidParameterError(
                f"workspace needs 0 <= r_min_m < r_max_m, got {self.r_min_m}, {self.r_max_m}"
            )
        if not (0.0 < self.max_bearing_deg <= 180.0):
            raise InvalidParameterError(
                f"max_bearing_deg must be in (0, 180], got {self.max_bearing_deg}"
            )

    def radius_and_bearing(self, xy_m: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
        """Polar coordinates of points about the base.

        Parameters
        ----------
        xy_m : array of shape (n_points, 2)
            Points on the table, metres.

        Returns
        -------
        radius : array of shape (n_points,)
            Distance from the base axis, metres.
        bearing_deg : array of shape (n_points,)
            Angle from the +y axis, degrees, positive counter-clockwise.
        """
        rel = as_points(xy_m) - np.asarray(self.base_xy_m)
        radius = np.hypot(rel[:, 0], rel[:, 1])
        bearing = np.degrees(np.arctan2(-rel[:, 0], rel[:, 1]))
        return radius, bearing

    def contains(self, xy_m: ArrayLike) -> np.ndarray:
        """Which points lie in the workspace.

        Parameters
        ----------
        xy_m : array of shape (n_points, 2)
            Points on the table, metres.

        Returns
        -------
        array of bool, shape (n_points,)
        """
        radius, bearing = self.radius_and_bearing(xy_m)
        return np.asarray(
            (radius >= self.r_min_m)
            & (radius <= self.r_max_m)
            & (np.abs(bearing) <= self.max_bearing_deg)
        )


@cache
def _default_workspace() -> Workspace:
    return arm_workspace(load_model())


def arm_workspace(
    model: Any = None,
    *,
    margin_m: float = 0.01,
    min_radius_m: float = 0.15,
    max_bearing_deg: float = 75.0,
) -> Workspace:
    """Compute the guaranteed workspace of an arm model.

    Link lengths are read from the model's joint anchors and tip site at ``q = 0`` (arm
    stretched along +y).  The outer radius is the stretched reach less ``margin_m``; the
    inner radius is the smallest reach allowed by the elbow and wrist limits (sampled on a
    fine grid) plus ``margin_m``, but at least ``min_radius_m``: nearer the base the
    folded arm works against its joint limits and continuous paths can get stuck (and the
    real links would run into the base column).

    Parameters
    ----------
    model : mujoco.MjModel, optional
        Default is the packaged arm.
    margin_m : float, default=0.01
        Clearance from the workspace boundary, metres.
    min_radius_m : float, default=0.15
        Smallest inner radius, metres.
    max_bearing_deg : float, default=75.0
        Half-angle of the usable sector in front of the arm.

    Returns
    -------
    Workspace
    """
    if model is None:
        if (margin_m, min_radius_m, max_bearing_deg) == (0.01, 0.15, 75.0):
            return _default_workspace()
        model = load_model()
    mujoco = import_mujoco()
    data = mujoco.MjData(model)
    data.qpos[:] = 0.0
    mujoco.mj_kinematics(model, data)
    anchors = [np.array(data.joint(name).xanchor[:2]) for name in ARM_JOINTS]
    anchors.append(np.array(data.site(TIP_SITE).xpos[:2]))
    lengths = [float(np.linalg.norm(b - a)) for a, b in itertools.pairwise(anchors)]
    lo2, hi2 = (float(v) for v in model.joint(ARM_JOINTS[1]).range)
    lo3, hi3 = (float(v) for v in model.joint(ARM_JOINTS[2]).range)
    q2 = np.linspace(lo2, hi2, 721)[:, None]
    q3 = np.linspace(lo3, hi3, 721)[None, :]
    reach = np.abs(lengths[0] + lengths[1] * np.exp(1j * q2) + lengths[2] * np.exp(1j * (q2 + q3)))
    return Workspace(
        r_min_m=max(float(reach.min()) + margin_m, min_radius_m),
        r_max_m=float(sum(lengths)) - margin_m,
        max_bearing_deg=max_bearing_deg,
        base_xy_m=(float(anchors[0][0]), float(anchors[0][1])),
        link_lengths_m=tuple(lengths),
    )


def check_reachable(xy_m: ArrayLike, workspace: Workspace | None = None) -> None:
    """Raise if any point lies outside the arm's workspace.

    Parameters
    ----------
    xy_m : array of shape (n_points, 2)
        Pen-tip targets on the table, metres, world frame.
    workspace : Workspace, optional
        Default is :func:`arm_workspace` of the packaged arm.

    Raises
    ------
    UnreachableError
        Naming the first point outside, its distance from the base and the workspace radii.
    ShapeMismatchError
        If ``xy_m`` is not of shape (n_points, 2).

    Examples
    --------
    >>> check_reachable([[0.0, 0.25], [0.02, 0.26]])
    >>> check_reachable([[0.0, 1.0]])
    Traceback (most recent call last):
    ...
    dmpjoin.robot.errors.UnreachableError: point 0 at (0.0000, 1.0000) m is outside the ...
    """
    points = as_points(xy_m)
    space = _default_workspace() if workspace is None else workspace
    inside = space.contains(points)
    if inside.all():
        return
    index = int(np.argmin(inside))
    radius, bearing = space.radius_and_bearing(points[index])
    x, y = points[index]
    raise UnreachableError(
        f"point {index} at ({x:.4f}, {y:.4f}) m is outside the workspace: it is "
        f"{radius[0]:.4f} m from the base at bearing {bearing[0]:.1f}°, but the workspace "
        f"radius is {space.r_min_m:.3f}–{space.r_max_m:.3f} m within ±{space.max_bearing_deg:g}° "
        f"of the +y axis ({int(np.count_nonzero(~inside))} of {len(points)} points outside)"
    )
