"""The modified DMP for orientation: unit quaternions through a rotation-vector chart.

An orientation primitive is a three-dimensional modified DMP (Eqs. 1, 2, 7–10) on the
chart coordinates ``ξ = 2 log(q ⊗ q_ref⁻¹)`` (a rotation vector, radians) around a
fixed reference ``q_ref``, the midpoint of the demonstration's start and goal on their
geodesic. In that chart the goal function's linear ramp from ``ξ(s)`` to ``ξ(g)``
(Eq. 7) is exactly the slerp from ``s`` to ``g``, so ``ξ = 0``-centred error dynamics
are those of Ude et al. (2014), ``τ η̇ = α_z (β_z 2 log(r ⊗ q⁻¹) − η) + f``, written
with the chart's velocity ``ξ̇`` in place of ω (the two agree to first order in the
rotation from ``q_ref``). Because the chart is fixed, the system stays linear: the
forcing is a function of time only, learning is least squares through the linear
response (:func:`dmpjoin.fit`), and rollout is the core's vectorised recurrence
followed by ``q = exp(ξ/2) ⊗ q_ref``, ``ω = J(ξ) ξ̇``, ``ω̇ = J ξ̈ + J̇ ξ̇``
(:mod:`dmpjoin.pose.quaternion`). docs/concepts.md ("Orientation primitives") has
the derivation and the joining (Eqs. 15–20 in the chart).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from .._config import is_modified
from .._validation import FloatArray, as_float_array, fields_equal, frozen, positive_float
from ..errors import (
    InvalidDemonstrationError,
    InvalidParameterError,
    ShapeMismatchError,
)
from ..primitive import ModifiedDMP, Primitive, derived_from
from . import quaternion as quat

#: Largest rotation (rad) of an orientation from its chart's reference: the chart
#: ``2 log(q ⊗ q_ref⁻¹)`` is smooth up to 2π; 270° leaves its Jacobian well conditioned.
MAX_CHART_ANGLE = 1.5 * math.pi
#: Names of the chart's coordinates (the rotation vector's components).
CHART_NAMES = ("xi_x", "xi_y", "xi_z")


def chart_reference(start: FloatArray, goal: FloatArray) -> FloatArray:
    """The midpoint of ``start`` and ``goal`` on their geodesic in S³, shape (4,).

    The chart around it maps the slerp from ``start`` to ``goal`` onto a straight line.
    """
    middle = start + goal
    norm = float(np.linalg.norm(middle))
    return np.asarray(start if norm < 1e-6 else middle / norm)


def check_chart(xi: FloatArray, what: str) -> None:
    """Refuse chart coordinates beyond ``MAX_CHART_ANGLE`` (InvalidDemonstrationError)."""
    angle = float(np.linalg.norm(xi, axis=-1).max())
    if angle > MAX_CHART_ANGLE:
        raise InvalidDemonstrationError(
            f"{what} turns {math.degrees(angle):.1f} deg away from the chart's reference "
            f"(the midpoint of start and goal); at most {math.degrees(MAX_CHART_ANGLE):.0f} "
            "deg can be represented: split it into shorter movements"
        )


@dataclass(frozen=True, eq=False)
class OrientationTrajectory:
    """Orientations on a time grid.

    Parameters
    ----------
    t : array of shape (n_steps,)
    q : array of shape (n_steps, 4)
        Unit quaternions (w, x, y, z), signs continuous along the trajectory.
    omega : array of shape (n_steps, 3)
        Angular velocity (rad/s, space frame: ``q̇ = ½ ω ⊗ q``).
    omegad : array of shape (n_steps, 3)
        Angular acceleration (rad/s²).
    junction_times : array of shape (n_junctions,)
    """

    t: FloatArray
    q: FloatArray
    omega: FloatArray
    omegad: FloatArray
    junction_times: FloatArray = field(default_factory=lambda: np.zeros(0))

    def __post_init__(self) -> None:
        for name in ("t", "q", "omega", "omegad", "junction_times"):
            object.__setattr__(self, name, frozen(np.array(getattr(self, name), dtype=float)))

    def __eq__(self, other: object) -> bool:
        """Equal when every field is equal (arrays by value)."""
        return fields_equal(self, other)

    __hash__ = None  # type: ignore[assignment]

    @property
    def n_steps(self) -> int:
        """Number of samples."""
        return int(self.t.shape[0])


@dataclass(frozen=True, eq=False)
class OrientationPrimitive:
    """A learned orientation primitive: a modified DMP on the chart around ``reference``.

    Parameters
    ----------
    chart : Primitive
        Three-dimensional modified DMP on ``ξ = 2 log(q ⊗ reference⁻¹)`` (rad).
    reference : array of shape (4,)
        The chart's reference quaternion.
    info : dict
        What made it (fit: method and RMSE in rad; join: the chart refits).
    """

    chart: Primitive
    reference: FloatArray
    info: dict[str, Any] = field(default_factory=dict, compare=False)

    def __eq__(self, other: object) -> bool:
        """Equal when chart and reference are equal."""
        return fields_equal(self, other)

    __hash__ = None  # type: ignore[assignment]

    def __post_init__(self) -> None:
        if not isinstance(self.chart, Primitive):
            raise TypeError(f"chart must be a Primitive, got {type(self.chart).__name__}")
        if self.chart.n_dims != 3 or not is_modified(self.chart.config):
            raise InvalidParameterError(
                "an orientation primitive's chart is a three-dimensional modified DMP"
            )
        reference = quat.as_unit_quaternions(self.reference, "reference").reshape(-1)
        if reference.shape != (4,):
            raise ShapeMismatchError(f"reference must be one quaternion, got {reference.shape}")
        object.__setattr__(self, "reference", frozen(reference))

    # ------------------------------------------------------------------ properties
    @property
    def config(self) -> ModifiedDMP:
        """The chart's configuration (rates per second)."""
        config = self.chart.config
        assert is_modified(config)
        return config

    @property
    def dt(self) -> float:
        """Sample interval of the demonstration, the default rollout step (s)."""
        return self.chart.dt

    @property
    def duration(self) -> float:
        """Movement time ``tau T`` (s)."""
        return self.chart.duration

    @property
    def base_duration(self) -> float:
        """T' at tau = 1 (s)."""
        return self.chart.base_duration

    @property
    def n_kernels(self) -> int:
        """Number of kernels."""
        return self.chart.n_kernels

    @property
    def n_segments(self) -> int:
        """Number of joined primitives."""
        return self.chart.n_segments

    @property
    def junction_times(self) -> FloatArray:
        """Times of the junctions (s)."""
        return self.chart.junction_times

    @property
    def start(self) -> FloatArray:
        """Start orientation, shape (4,)."""
        return self.to_quaternion(self.chart.start)

    @property
    def goal(self) -> FloatArray:
        """Goal orientation, shape (4,)."""
        return self.to_quaternion(self.chart.goal)

    def to_quaternion(self, xi: ArrayLike) -> FloatArray:
        """Orientations of chart coordinates, shape (..., 4)."""
        return quat.from_rotation_vector(np.asarray(xi, dtype=float), self.reference)

    def to_chart(self, q: ArrayLike, near: FloatArray | None = None) -> FloatArray:
        """Chart coordinates of orientations, shape (..., 3).

        ``near``: quaternions whose sign to take (``q`` or ``−q``, whichever is nearer).

        Raises
        ------
        NonFiniteError, NonUnitQuaternionError, ShapeMismatchError
            Invalid quaternions.
        InvalidParameterError
            An orientation beyond ``MAX_CHART_ANGLE`` from the reference.
        """
        quaternions = quat.as_unit_quaternions(q, "orientation")
        if near is not None:
            sign = np.where(np.sum(quaternions * near, axis=-1, keepdims=True) < 0, -1.0, 1.0)
            quaternions = quaternions * sign
        xi = quat.to_rotation_vector(quaternions, self.reference)
        try:
            check_chart(xi, "the orientation")
        except InvalidDemonstrationError as exc:
            raise InvalidParameterError(str(exc)) from None
        return xi

    # ------------------------------------------------------------------ generalisation
    def moved(
        self, start: ArrayLike | None = None, goal: ArrayLike | None = None
    ) -> OrientationPrimitive:
        """The primitive with a new start and/or goal orientation (unit quaternions).

        The chart and weights stay; the goal function ramps between the new ends in the
        chart (Eq. 7; for one segment that is the slerp between them when the chart's
        reference lies on their geodesic, and close to it otherwise).
        """
        if start is None and goal is None:
            return self
        xi_start = None if start is None else self.to_chart(start, self.start)
        xi_goal = None if goal is None else self.to_chart(goal, self.goal)
        return dataclasses.replace(self, chart=self.chart.moved(xi_start, xi_goal))

    def rotated(self, rotation: ArrayLike) -> OrientationPrimitive:
        """The primitive turned by ``rotation`` (a unit quaternion, left-multiplied).

        Exact: ``R ⊗ exp(ξ/2) ⊗ q_ref = exp(R ξ / 2) ⊗ (R ⊗ q_ref)``, so the chart's
        vectors (weights, goal segments, velocities) turn by R and the reference becomes
        ``R ⊗ q_ref``; the rollout turns by R.
        """
        r = quat.as_unit_quaternions(rotation, "rotation").reshape(4)
        matrix = _rotation_matrix(r)
        c = self.chart
        chart = derived_from(
            c,
            weights=c.weights @ matrix.T,
            segment_starts=c.segment_starts @ matrix.T,
            segment_goals=c.segment_goals @ matrix.T,
            start_velocity=matrix @ c.start_velocity,
            end_velocity=matrix @ c.end_velocity,
        )
        return OrientationPrimitive(chart, quat.multiply(r, self.reference), dict(self.info))

    # ------------------------------------------------------------------ rollout
    def rollout(
        self,
        dt: float | None = None,
        n_steps: int | None = None,
        extra_time: float = 0.0,
        *,
        start: ArrayLike | None = None,
        goal: ArrayLike | None = None,
        duration: float | None = None,
        tau: float | None = None,
        start_omega: ArrayLike | None = None,
        integrator: str | None = None,
    ) -> OrientationTrajectory:
        """Integrate the primitive open loop, vectorised (the core's recurrence in the chart).

        Parameters
        ----------
        dt : float, optional
            Step (s); default the demonstration's sample interval.
        n_steps : int, optional
            Number of samples instead of ``dt`` (not both).
        extra_time : float, default=0.0
            Seconds past the end.
        start, goal : array of shape (4,), optional
            New start and goal orientations (:meth:`moved`).
        duration, tau : float, optional
            Temporal scaling, as for :meth:`dmpjoin.Primitive.rollout`.
        start_omega : array of shape (3,), optional
            Initial angular velocity (rad/s); default the demonstration's, scaled by the
            change of tau.
        integrator : {"exact", "euler"}, optional

        Returns
        -------
        OrientationTrajectory
            ``t``, ``q`` (n, 4), ``omega``, ``omegad`` (n, 3), ``junction_times``.
        """
        p = self.moved(start, goal)
        step = resolve_step(p.chart, dt, n_steps, duration, tau, extra_time)
        velocity = None
        if start_omega is not None:
            omega = as_float_array(start_omega, "start_omega").reshape(-1)
            if omega.shape != (3,):
                raise ShapeMismatchError(f"start_omega must have 3 elements, got {omega.shape}")
            velocity = quat.chart_velocity(p.chart.start, omega)
        chart = p.chart.rollout(
            step,
            duration=duration,
            tau=tau,
            start_velocity=velocity,
            extra_time=extra_time,
            integrator=integrator,
        )
        return p.trajectory(chart.t, chart.y, chart.yd, chart.ydd, chart.junction_times)

    def trajectory(
        self,
        t: FloatArray,
        xi: FloatArray,
        xid: FloatArray,
        xidd: FloatArray,
        junction_times: FloatArray | None = None,
    ) -> OrientationTrajectory:
        """The orientation trajectory of chart coordinates and their derivatives (n, 3)."""
        q = self.to_quaternion(xi)
        omega, omegad = quat.angular_motion(xi, xid, xidd)
        assert omegad is not None
        junctions = np.zeros(0) if junction_times is None else junction_times
        return OrientationTrajectory(t, q, omega, omegad, junctions)

    def __repr__(self) -> str:
        """Shape and duration; not the arrays."""
        return (
            f"OrientationPrimitive(n_kernels={self.n_kernels}, n_segments={self.n_segments}, "
            f"duration={self.duration:.6g} s, dt={self.dt:.6g} s)"
        )


def resolve_step(
    chart: Primitive,
    dt: float | None,
    n_steps: int | None,
    duration: float | None,
    tau: float | None,
    extra_time: float,
) -> float | None:
    """The rollout step from ``dt`` or ``n_steps`` (the grid ``linspace(0, end, n_steps)``)."""
    if n_steps is None:
        return dt
    if dt is not None:
        raise InvalidParameterError("give dt or n_steps, not both")
    if isinstance(n_steps, bool) or not isinstance(n_steps, int | np.integer) or n_steps < 2:
        raise InvalidParameterError(f"n_steps must be an integer >= 2, got {n_steps!r}")
    total = chart.resolve_tau(duration, tau) * chart.base_duration
    total += positive_float(extra_time, "extra_time", allow_zero=True)
    return total / (int(n_steps) - 1)


def _rotation_matrix(q: FloatArray) -> FloatArray:
    """The rotation matrix of a unit quaternion (w, x, y, z), shape (3, 3)."""
    w, x, y, z = q
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )
