"""Online execution: a Stepper advances a primitive one step at a time.

For perturbations (set ``y`` or ``yd`` between steps) and goal changes mid-movement. In
the manner of :class:`scipy.integrate.OdeSolver`: attributes ``t``, ``y``, ``yd``,
``status`` and a ``step()`` method. Without interference it agrees with
:meth:`Primitive.rollout` to numerical precision (same discretisation).
"""

from __future__ import annotations

import bisect
import math

import numpy as np
from numpy.typing import ArrayLike

from ._validation import FloatArray, as_vector, positive_float
from .dynamics import discretise
from .kernels import BAND
from .primitive import OriginalDMP, Primitive

__all__ = ["Stepper"]


class Stepper:
    """Step a primitive online.

    Parameters
    ----------
    primitive : Primitive
    dt : float, optional
        Step (s); default the primitive's sample interval.
    start, goal : array of shape (n_dims,), optional
    duration, tau : float, optional
        As for :meth:`Primitive.rollout`.
    start_velocity : array of shape (n_dims,), optional
    integrator : {"exact", "euler"}, optional

    Attributes
    ----------
    t : float
        Current time (s).
    status : {"running", "finished"}
        ``"finished"`` once ``t`` reaches the movement's end; stepping may go on (the
        system then converges to the goal).
    """

    def __init__(
        self,
        primitive: Primitive,
        dt: float | None = None,
        *,
        start: ArrayLike | None = None,
        goal: ArrayLike | None = None,
        duration: float | None = None,
        tau: float | None = None,
        start_velocity: ArrayLike | None = None,
        integrator: str | None = None,
    ) -> None:
        if not isinstance(primitive, Primitive):
            raise TypeError(f"Stepper expects a Primitive, got {type(primitive).__name__}")
        self.tau = primitive.resolve_tau(duration, tau)
        self.primitive = primitive.moved(start, goal)
        self.dt = primitive.dt if dt is None else positive_float(dt, "dt")
        cfg = primitive.config
        self._alpha_z, self._beta_z = cfg.alpha_z, cfg.effective_beta_z
        self._disc = discretise(
            cfg.alpha_z, cfg.effective_beta_z, self.tau, self.dt, integrator or cfg.integrator
        )
        self.end_time = self.tau * self.primitive.base_duration
        self.t = 0.0
        if start_velocity is None:
            z0 = cfg.tau * self.primitive.start_velocity
        else:
            z0 = self.tau * as_vector(start_velocity, primitive.n_dims, "start_velocity")
        self._x = np.stack([self.primitive.start, z0]).astype(float)
        self._goal_changes: list[tuple[float, FloatArray]] = []
        p = self.primitive
        self._reach = BAND * float(p.widths.max())
        self._ends = np.cumsum(p.segment_durations).tolist()
        self._lengths = p.segment_durations.tolist()
        self._centres_list = p.centres.tolist()
        self._gain = self._alpha_z * self._beta_z
        self._duration = p.base_duration
        self._phi = self._disc.phi
        self._seg_starts = list(np.array(p.segment_starts))
        self._seg_spans = list(np.array(p.segment_goals - p.segment_starts))
        self._centres = np.array(p.centres)
        self._curvature = -0.5 / np.array(p.widths) ** 2
        self._weights = p._weights_and_ones  # one product: sum psi w and sum psi
        # rows far from every centre need the softmax shift (see kernels.kernel_tiles)
        self._shift = isinstance(p.config, OriginalDMP) or not p._kernel_layout.shift_free
        self._g0 = self._disc.g0[:, None]
        self._g1 = self._disc.g1[:, None]
        self._u = self._input(0.0)
        self.status = "running"

    # ------------------------------------------------------------------ state
    @property
    def y(self) -> FloatArray:
        """Position, shape (n_dims,)."""
        return self._x[0].copy()

    @y.setter
    def y(self, value: ArrayLike) -> None:
        self._x[0] = as_vector(value, self.primitive.n_dims, "y")

    @property
    def yd(self) -> FloatArray:
        """Velocity (units/s), shape (n_dims,)."""
        return self._x[1] / self.tau

    @yd.setter
    def yd(self, value: ArrayLike) -> None:
        self._x[1] = self.tau * as_vector(value, self.primitive.n_dims, "yd")

    @property
    def ydd(self) -> FloatArray:
        """Acceleration (units/s^2) from Eqs. 1–2 at the current state."""
        r = self._goal(self.t)
        f = self._u - self._gain * r
        y, z = self._x
        return np.asarray((self._alpha_z * (self._beta_z * (r - y) - z) + f) / self.tau**2)

    @property
    def goal(self) -> FloatArray:
        """The goal the primitive currently converges to."""
        goal = self.primitive.goal.copy()
        for _, delta in self._goal_changes:
            goal = goal + delta
        return goal

    def set_goal(self, goal: ArrayLike) -> None:
        """Change the goal from now on.

        The goal function gains a ramp from 0 now to ``goal - current goal`` at the
        movement's end (modified DMP), or the delayed goal heads for the new goal from
        its current value (original DMP), so the movement bends without a jump.
        """
        new_goal = as_vector(goal, self.primitive.n_dims, "goal")
        self._goal_changes.append((self.t, new_goal - self.goal))
        self._u = self._input(self.t)

    # ------------------------------------------------------------------ signals
    def _goal(self, t: float) -> FloatArray:
        p = self.primitive
        if isinstance(p.config, OriginalDMP):
            r = p.goal_function(np.array([t]), self.tau)[0]
            for t_change, delta in self._goal_changes:
                if t >= t_change:
                    decay = math.exp(-p.config.alpha_g * (t - t_change) / self.tau)
                    r = r + delta * (1.0 - decay)
            return r
        s = t / self.tau
        j = min(bisect.bisect_left(self._ends, s), len(self._ends) - 1)
        length = self._lengths[j]
        fraction = min(max((s - (self._ends[j] - length)) / length, 0.0), 1.0)
        r = self._seg_starts[j] + fraction * self._seg_spans[j]
        for t_change, delta in self._goal_changes:
            remaining = max(self.end_time - t_change, self.dt)
            r = r + delta * min(max((t - t_change) / remaining, 0.0), 1.0)
        return r

    def _forcing(self, t: float) -> FloatArray:
        p = self.primitive
        cfg = p.config
        if isinstance(cfg, OriginalDMP):
            v = math.exp(-cfg.alpha_v * t / self.tau)
            log_psi = -p.widths * (v - p.centres) ** 2
            weights, scale = self._weights, v
        else:
            x = min(t / (self.tau * self._duration), 1.0)
            lo = max(bisect.bisect_left(self._centres_list, x - self._reach) - 1, 0)
            hi = bisect.bisect_left(self._centres_list, x + self._reach) + 1
            diff = x - self._centres[lo:hi]
            log_psi = diff * diff * self._curvature[lo:hi]
            weights = self._weights[lo:hi]
            z = cfg.gate_steepness * (t / self.tau - self._duration)
            gate = 1.0 / (1.0 + math.exp(z)) if z < 700 else 0.0
            scale = cfg.alpha_w * gate
        psi = np.exp(log_psi - log_psi.max()) if self._shift else np.exp(log_psi)
        sums = psi @ weights
        return sums[:-1] * (scale / sums[-1])

    def _input(self, t: float) -> FloatArray:
        u = self._gain * self._goal(t)
        u += self._forcing(t)
        return u

    # ------------------------------------------------------------------ stepping
    def step(self) -> None:
        """Advance by ``dt`` with the configured discretisation."""
        u_next = self._input(self.t + self.dt)
        x = self._phi @ self._x
        x += self._g0 * self._u
        x += self._g1 * u_next
        self._x, self._u = x, u_next
        self.t += self.dt
        if self.t >= self.end_time - 1e-9 * max(self.dt, 1.0):
            self.status = "finished"
