"""Workspace and inverse kinematics of the writing arm.

The pen's height is set by the prismatic ``pen_lift`` joint alone, so the planar tip
position ``(x, y)`` depends only on the three revolute joints.  Inverse kinematics is
damped least squares on the site Jacobian that MuJoCo computes (``mj_jacSite``), with the
one redundant degree of freedom steered towards a comfortable posture and the joint limits
enforced by projection.  Along a path each point is warm-started from the previous
solution, so the joint trajectory is continuous.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from dmpjoin.errors import InvalidParameterError, ShapeMismatchError
from dmpjoin.robot._mujoco import import_mujoco, joint_addresses
from dmpjoin.robot.errors import UnreachableError
from dmpjoin.robot.model import ARM_JOINTS, TIP_SITE
from dmpjoin.robot.workspace import as_points


@dataclass(frozen=True)
class IKSolution:
    """Joint angles that put the pen tip on a sequence of targets.

    Parameters
    ----------
    q : array of shape (n_points, 3)
        Shoulder, elbow and wrist angles, radians.
    residual_m : array of shape (n_points,)
        Remaining planar tip error ``|fk(q) - target|``, metres; each is below ``tol_m``.
    iterations : array of int, shape (n_points,)
        Damped least-squares iterations used per point (posture steps of the first
        point included).
    tol_m : float
        The stopping criterion.
    """

    q: np.ndarray
    residual_m: np.ndarray
    iterations: np.ndarray
    tol_m: float

    def __post_init__(self) -> None:
        for name in ("q", "residual_m", "iterations"):
            value = np.array(getattr(self, name))
            value.setflags(write=False)
            object.__setattr__(self, name, value)


def _initial_guess(
    model: Any, target: np.ndarray, ranges: np.ndarray, heading: float | None
) -> np.ndarray:
    """Best configuration of a coarse grid over the joint ranges (tip error, then heading)."""
    mujoco = import_mujoco()
    grids = [
        np.linspace(lo * 0.95, hi * 0.95, k) for (lo, hi), k in zip(ranges, (19, 9, 5), strict=True)
    ]
    q = np.stack(np.meshgrid(*grids, indexing="ij"), axis=-1).reshape(-1, 3)
    data = mujoco.MjData(model)
    qadr = np.array([int(model.joint(name).qposadr[0]) for name in ARM_JOINTS])
    site = int(model.site(TIP_SITE).id)
    tips = np.empty((len(q), 2))
    for k, row in enumerate(q):
        data.qpos[qadr] = row
        mujoco.mj_kinematics(model, data)
        tips[k] = data.site_xpos[site, :2]
    cost = np.sum((tips - target) ** 2, axis=1)
    if heading is not None:
        wrapped = (q.sum(axis=1) - heading + np.pi) % (2 * np.pi) - np.pi
        cost += 1e-4 * wrapped**2  # metres² against radians²: a tie-breaker only
    return np.asarray(q[int(np.argmin(cost))])


def solve_ik(
    model: Any,
    xy_m: ArrayLike,
    *,
    q_init: ArrayLike | None = None,
    tol_m: float = 1e-6,
    damping_m: float = 1e-2,
    max_iter: int = 100,
    heading: float | None = 0.0,
    posture: ArrayLike = (0.0, 0.0, 0.0),
    posture_weights: ArrayLike = (0.0, 0.05, 0.05),
    posture_gain: float = 0.01,
    limit_band_rad: float = 0.5,
    limit_weight: float = 20.0,
) -> IKSolution:
    """Damped least-squares inverse kinematics along a path of planar tip targets.

    For each target the update is ``Δq = Jᵀ (J Jᵀ + λ² I)⁻¹ e`` with ``e`` the planar tip
    error and ``J`` the (2, 3) block of the tip site's translational Jacobian from
    ``mj_jacSite``; after each update the angles are clipped to the joint limits, and
    iteration stops as soon as ``|e| < tol_m``.  The one redundant degree of freedom is
    steered down the gradient of the posture cost

    .. math:: H(q) = ½ (q_1 + q_2 + q_3 - \text{heading})^2 + ½ Σ_i w_i (q_i - q^*_i)^2

    projected into the Jacobian's null space, which leaves the tip in place to first
    order.  The first term keeps the last link (wrist to pen) pointing along ``heading``
    (0 = +y, away from the base), so the arm reaches the pen from behind the line of
    writing instead of lying across it; the second keeps the joints off their limits.
    The first point is brought to the preferred posture (alternating null-space steps
    and re-convergence); every later point starts from the previous solution, takes one
    null-space step of ``posture_gain`` and then converges (retrying without the step if
    it pushed a joint against a limit), so the joint path is continuous.

    Parameters
    ----------
    model : mujoco.MjModel
        The arm (see :func:`dmpjoin.robot.model.load_model`).
    xy_m : array of shape (n_points, 2)
        Targets on the table, metres, world frame.
    q_init : array of shape (3,), optional
        Initial guess for the first point; default: the best configuration of a coarse
        grid over the joint ranges.  Every further point starts from the previous solution.
    tol_m : float, default=1e-6
        Stopping criterion on the planar tip error, metres.
    damping_m : float, default=1e-2
        λ, metres (the scale of ``J``'s singular values below which steps are damped).
    max_iter : int, default=100
        Damped least-squares iterations allowed per convergence (four times as many for
        the first point from the initial guess).
    heading : float or None, default=0.0
        Preferred absolute angle of the last link, radians from +y (counter-clockwise);
        None drops the heading term.
    posture : array of shape (3,), default=(0, 0, 0)
        Preferred joint angles ``q*``, radians.
    posture_weights : array of shape (3,), default=(0, 0.05, 0.05)
        Weights ``w`` of the joint terms of the posture cost.
    posture_gain : float, default=0.01
        Fraction of the (null-space) posture error corrected per point; the first point
        is brought all the way to the preferred posture.

    Returns
    -------
    IKSolution

    Raises
    ------
    UnreachableError
        If a point is not reached within ``max_iter`` iterations (with the limits
        respected); the message names the point.
    InvalidParameterError
        If a numerical option is out of range.
    """
    mujoco = import_mujoco()
    targets = as_points(xy_m)
    if not (tol_m > 0 and damping_m >= 0 and max_iter >= 1 and 0 <= posture_gain <= 1):
        raise InvalidParameterError(
            "solve_ik needs tol_m > 0, damping_m >= 0, max_iter >= 1 and "
            f"0 <= posture_gain <= 1; got {tol_m}, {damping_m}, {max_iter}, {posture_gain}"
        )
    data = mujoco.MjData(model)
    qadr, dofs = joint_addresses(model, ARM_JOINTS)
    ranges = np.array([model.joint(name).range for name in ARM_JOINTS], dtype=float)
    lower, upper = ranges[:, 0] + 1e-9, ranges[:, 1] - 1e-9
    site = int(model.site(TIP_SITE).id)
    preferred = np.asarray(posture, dtype=float)
    weights = np.asarray(posture_weights, dtype=float)
    if preferred.shape != (3,) or weights.shape != (3,):
        raise ShapeMismatchError("posture and posture_weights must have shape (3,)")
    if q_init is None:
        q = _initial_guess(model, targets[0], ranges, heading)
    else:
        q = np.array(q_init, dtype=float)
        if q.shape != (3,):
            raise ShapeMismatchError(f"q_init must have shape (3,), got {q.shape}")
    q = np.clip(q, lower, upper)

    jacp = np.zeros((3, model.nv))
    eye2 = np.eye(2)
    lam2 = damping_m**2
    use_posture = posture_gain > 0

    def tip_error(angles: np.ndarray, target: np.ndarray) -> tuple[np.ndarray, float]:
        data.qpos[qadr] = angles
        mujoco.mj_kinematics(model, data)
        error = target - data.site_xpos[site, :2]
        return error, math.hypot(error[0], error[1])

    def jacobian() -> np.ndarray:
        # mj_jacSite needs the kinematics (done in tip_error) and mj_comPos.
        mujoco.mj_comPos(model, data)
        mujoco.mj_jacSite(model, data, jacp, None, site)
        return jacp[:2, dofs]

    def converge(
        angles: np.ndarray, target: np.ndarray, limit: int
    ) -> tuple[np.ndarray, float, int, bool]:
        """Plain damped least squares until the tip error is below tol_m."""
        for it in range(limit + 1):
            error, norm = tip_error(angles, target)
            if norm < tol_m:
                return angles, norm, it, True
            if it == limit:
                break
            jac = jacobian()
            # Active set: a joint at a limit that the step would push further is frozen
            # and the step recomputed with the other joints, so that convergence does
            # not stall against the limit.
            free = np.ones(3, dtype=bool)
            for _ in range(3):
                cols = jac[:, free]
                step = np.zeros(3)
                step[free] = cols.T @ np.linalg.solve(cols @ cols.T + lam2 * eye2, error)
                blocked = free & (
                    ((angles <= lower) & (step < 0)) | ((angles >= upper) & (step > 0))
                )
                if not blocked.any():
                    break
                free &= ~blocked
            angles = np.clip(angles + step, lower, upper)
        return angles, norm, limit, False

    def posture_step(angles: np.ndarray, target: np.ndarray, gain: float) -> np.ndarray:
        """A step down the posture cost within the null space of the tip Jacobian."""
        tip_error(angles, target)
        jac = jacobian()
        pinv = jac.T @ np.linalg.solve(jac @ jac.T + 1e-12 * eye2, eye2)
        descent = weights * (preferred - angles)
        # Limit avoidance: a stiff quadratic wall over the last limit_band_rad of range.
        descent -= limit_weight * (
            np.maximum(angles - (upper - limit_band_rad), 0.0)
            - np.maximum((lower + limit_band_rad) - angles, 0.0)
        )
        if heading is not None:
            # Heading error wrapped to (-π, π], so the gradient points the short way round.
            descent -= (angles.sum() - heading + math.pi) % (2 * math.pi) - math.pi
        return np.asarray(np.clip(angles + gain * (np.eye(3) - pinv @ jac) @ descent, lower, upper))

    def fail(i: int, target: np.ndarray, limit: int, norm: float) -> UnreachableError:
        return UnreachableError(
            f"inverse kinematics did not reach point {i} at ({target[0]:.4f}, "
            f"{target[1]:.4f}) m within {limit} iterations (remaining error "
            f"{norm * 1e3:.3f} mm, joint limits respected)"
        )

    n = len(targets)
    out_q = np.empty((n, 3))
    residual = np.empty(n)
    iterations = np.zeros(n, dtype=int)
    for i in range(n):
        target = targets[i]
        if i == 0:
            # From the initial guess: reach the target, then slide along the null space
            # to the preferred posture, re-reaching the target after every step.
            q, norm, used, ok = converge(q, target, 4 * max_iter)
            if not ok:
                raise fail(i, target, 4 * max_iter, norm)
            for _ in range(4 * max_iter if use_posture else 0):
                q_try, n_try, k, ok = converge(posture_step(q, target, 0.5), target, max_iter)
                used += k + 1
                if not ok:
                    break
                moved = float(np.abs(q_try - q).max())
                q, norm = q_try, n_try
                if moved < 1e-10:
                    break
        else:
            # One posture step, then reach the target; without the step if that fails
            # (the step can push a joint against its limit).
            start = posture_step(q, target, posture_gain) if use_posture else q
            q_try, norm, used, ok = converge(start, target, max_iter)
            if not ok and use_posture:
                q_try, norm, used, ok = converge(q, target, max_iter)
            if not ok:
                raise fail(i, target, max_iter, norm)
            q = q_try
        out_q[i] = q
        residual[i] = norm
        iterations[i] = used
    return IKSolution(q=out_q, residual_m=residual, iterations=iterations, tol_m=tol_m)


def tip_positions(model: Any, q: ArrayLike) -> np.ndarray:
    """Forward kinematics of the pen tip.

    Parameters
    ----------
    model : mujoco.MjModel
        The arm.
    q : array of shape (n_points, 3) or (n_points, 4)
        Shoulder, elbow, wrist angles (radians) and optionally the pen lift (metres).

    Returns
    -------
    array of shape (n_points, 3)
        Tip positions, metres, world frame.
    """
    mujoco = import_mujoco()
    joints = np.atleast_2d(np.asarray(q, dtype=float))
    if joints.ndim != 2 or joints.shape[1] not in (3, 4):
        raise ShapeMismatchError(
            f"q must have shape (n_points, 3) or (n_points, 4), got {joints.shape}"
        )
    names = list(ARM_JOINTS) + (["pen_lift"] if joints.shape[1] == 4 else [])
    qadr = np.array([int(model.joint(name).qposadr[0]) for name in names])
    data = mujoco.MjData(model)
    site = int(model.site(TIP_SITE).id)
    out = np.empty((len(joints), 3))
    for i, row in enumerate(joints):
        data.qpos[qadr] = row
        mujoco.mj_kinematics(model, data)
        out[i] = data.site_xpos[site]
    return out
