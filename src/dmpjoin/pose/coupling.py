"""Coupling terms: state-dependent inputs to Eq. 1, as movement_primitives offers them.

A coupling term ``C(t, y, ẏ)`` is added to the right-hand side of the transformation
system, ``τ ż = α_z (β_z (r − y) − z) + f + C`` (Eq. 1; ``C`` in the units of the forcing
term). Because it depends on the state, a coupled movement cannot be the open-loop
linear filter of :meth:`dmpjoin.Primitive.rollout`: it steps, through
:class:`dmpjoin.Stepper` (its ``coupling`` argument), which holds ``C`` over each step.
:func:`coupled_rollout` runs that Stepper over a rollout's grid; a joined primitive is an
ordinary primitive, so joining and coupling combine.

Obstacle avoidance is the steering-angle form of Hoffmann et al. (2009), the one
movement_primitives' ``CouplingTermObstacleAvoidance2D/3D`` implement: for a point
obstacle ``o``, ``C = γ R ẏ φ exp(−β φ)`` with ``φ`` the angle between ``ẏ`` and
``o − y`` and ``R`` the rotation by 90° about ``(o − y) × ẏ``, which turns the velocity
away from the obstacle, the more the more directly the movement heads for it.

References
----------
Hoffmann, H., Pastor, P., Park, D.-H., Schaal, S. (2009). Biologically-inspired dynamical
systems for movement generation: automatic real-time goal adaptation and obstacle
avoidance. ICRA 2009, 2587–2592.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from .._validation import FloatArray, as_float_array, frozen, positive_float
from ..errors import InvalidParameterError, ShapeMismatchError
from ..primitive import Primitive
from ..stepper import Stepper
from ..trajectory import Trajectory
from .poses import PosePrimitive, PoseTrajectory

#: ``coupling(t, y, yd) -> array of shape (n_dims,)``: what :class:`dmpjoin.Stepper` calls.
Coupling = Callable[[float, FloatArray, FloatArray], ArrayLike]


@dataclass(frozen=True)
class ObstacleAvoidance:
    """Steering-angle obstacle avoidance (Hoffmann et al. 2009) around point obstacles.

    Parameters
    ----------
    obstacles : array of shape (n_obstacles, n_dims) or (n_dims,)
        Obstacle positions, ``n_dims`` 2 or 3; the terms of several obstacles add.
    gamma : float, default=1000.0
        Strength γ (units of the forcing term per radian).
    beta : float, default=20/π
        Decay β of the steering with the angle φ (per radian): the term peaks at
        ``φ = 1/β`` (9°) and fades for obstacles off to the side.

    Notes
    -----
    ``C = Σ_o γ (r̂ × ẏ) φ exp(−β φ)``, ``r̂ = (o − y) × ẏ / |(o − y) × ẏ|``: ``r̂ × ẏ`` is
    ``ẏ`` turned by 90° about ``r̂``, away from ``o``. In 2-D the vectors lie in the plane
    (``r̂ = ±ẑ``). Zero when at rest or heading straight away or at the obstacle
    (``r = 0``).
    """

    obstacles: FloatArray
    gamma: float = 1000.0
    beta: float = 20.0 / math.pi

    def __post_init__(self) -> None:
        obstacles = as_float_array(self.obstacles, "obstacles")
        obstacles = obstacles[None, :] if obstacles.ndim == 1 else obstacles
        if obstacles.ndim != 2 or obstacles.shape[1] not in (2, 3):
            raise ShapeMismatchError(
                f"obstacles must have shape (n_obstacles, 2) or (n_obstacles, 3), got "
                f"{obstacles.shape}"
            )
        object.__setattr__(self, "obstacles", frozen(obstacles))
        object.__setattr__(self, "gamma", positive_float(self.gamma, "gamma", allow_zero=True))
        object.__setattr__(self, "beta", positive_float(self.beta, "beta", allow_zero=True))

    def __call__(self, t: float, y: FloatArray, yd: FloatArray) -> FloatArray:
        """The term at position ``y`` and velocity ``yd`` (each of shape (n_dims,))."""
        n_dims = self.obstacles.shape[1]
        if y.shape != (n_dims,) or yd.shape != (n_dims,):
            raise ShapeMismatchError(f"obstacles are {n_dims}-D but the state has shape {y.shape}")
        return self.acceleration(y[None, :], yd[None, :])[0]

    def acceleration(self, y: FloatArray, yd: FloatArray) -> FloatArray:
        """The term at many states at once: ``y``, ``yd`` of shape (n, n_dims)."""
        d = self.obstacles[None, :, :] - y[:, None, :]  # (n, n_obstacles, n_dims)
        v = np.broadcast_to(yd[:, None, :], d.shape)
        if d.shape[2] == 2:
            d = np.concatenate([d, np.zeros((*d.shape[:2], 1))], axis=2)
            v = np.concatenate([v, np.zeros((*v.shape[:2], 1))], axis=2)
        axis = np.cross(d, v)
        norm = np.linalg.norm(axis, axis=2, keepdims=True)
        unit = np.divide(axis, norm, out=np.zeros_like(axis), where=norm > 0)
        turned = np.cross(unit, v)  # v turned by 90 deg about the axis
        lengths = np.linalg.norm(d, axis=2) * np.linalg.norm(v, axis=2)
        cosine = np.divide(
            np.sum(d * v, axis=2), lengths, out=np.ones_like(lengths), where=lengths > 0
        )
        phi = np.arccos(np.clip(cosine, -1.0, 1.0))[..., None]
        term = self.gamma * turned * phi * np.exp(-self.beta * phi)
        return np.asarray(term.sum(axis=1)[:, : y.shape[1]])


def coupled_rollout(
    primitive: Primitive,
    coupling: Coupling,
    dt: float | None = None,
    *,
    start: ArrayLike | None = None,
    goal: ArrayLike | None = None,
    duration: float | None = None,
    tau: float | None = None,
    start_velocity: ArrayLike | None = None,
    extra_time: float = 0.0,
    integrator: str | None = None,
) -> Trajectory:
    """A rollout with a coupling term, stepped by :class:`dmpjoin.Stepper`.

    Parameters are those of :meth:`dmpjoin.Primitive.rollout`; the grid is the same
    (``linspace(0, tau T + extra_time, n)``, steps at most ``dt``). With ``coupling``
    returning zeros it equals the open-loop rollout to rounding.

    Parameters
    ----------
    primitive : Primitive
        Any primitive, joined ones included.
    coupling : callable
        ``coupling(t, y, yd) -> array of shape (n_dims,)`` (e.g. :class:`ObstacleAvoidance`).

    Returns
    -------
    Trajectory
        ``ydd`` includes the coupling term.

    Raises
    ------
    ResourceLimitError
        More samples than ``limits.max_samples``.
    InvalidParameterError
        The state stopped being finite (a coupling term too strong for the step).
    """
    if not isinstance(primitive, Primitive):
        raise TypeError(f"coupled_rollout expects a Primitive, got {type(primitive).__name__}")
    tau_run, t = primitive.rollout_grid(dt, duration, tau, extra_time)
    n_steps = len(t)
    stepper = Stepper(
        primitive,
        float(t[-1]) / (n_steps - 1),
        start=start,
        goal=goal,
        tau=tau_run,
        start_velocity=start_velocity,
        integrator=integrator,
        coupling=coupling,
    )
    y, yd, ydd = (np.empty((n_steps, primitive.n_dims)) for _ in range(3))
    for k in range(n_steps):  # the Stepper's loop: the coupling depends on the state
        y[k], yd[k], ydd[k] = stepper.y, stepper.yd, stepper.ydd
        if k + 1 < n_steps and stepper.step() is not None:
            raise InvalidParameterError(f"{stepper.message}: the coupling term diverged")
    junctions = primitive.junction_times * (tau_run / primitive.config.tau)
    return Trajectory(t, y, yd, ydd, junctions)


def coupled_pose_rollout(
    primitive: PosePrimitive,
    coupling: Coupling,
    dt: float | None = None,
    *,
    start: Any = None,
    goal: Any = None,
    duration: float | None = None,
    tau: float | None = None,
    start_velocity: ArrayLike | None = None,
    start_omega: ArrayLike | None = None,
    extra_time: float = 0.0,
    integrator: str | None = None,
) -> PoseTrajectory:
    """A pose rollout whose positions take a coupling term (:func:`coupled_rollout`).

    The orientation part runs open loop (:meth:`OrientationPrimitive.rollout`) on the same
    grid; arguments as for :meth:`PosePrimitive.rollout` (poses as ``(position,
    quaternion)`` or ``n_dims + 4`` numbers).
    """
    if not isinstance(primitive, PosePrimitive):
        kind = type(primitive).__name__
        raise TypeError(f"coupled_pose_rollout expects a PosePrimitive, got {kind}")
    p = primitive.moved(start, goal)
    step = p.dt if dt is None else positive_float(dt, "dt")
    timing: dict[str, Any] = {"duration": duration, "tau": tau, "extra_time": extra_time}
    y = coupled_rollout(
        p.position, coupling, step, start_velocity=start_velocity, integrator=integrator, **timing
    )
    o = p.orientation.rollout(step, start_omega=start_omega, integrator=integrator, **timing)
    return PoseTrajectory(y.t, y.y, y.yd, y.ydd, o.q, o.omega, o.omegad, y.junction_times)
