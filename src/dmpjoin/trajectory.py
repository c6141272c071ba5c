"""Trajectory: the time-indexed output of a rollout."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ._validation import FloatArray, fields_equal, frozen
from .errors import ShapeMismatchError

__all__ = ["Trajectory"]


def _owned(value: object) -> FloatArray:
    """A float64 array the trajectory may freeze: a copy unless it is already read-only."""
    if isinstance(value, np.ndarray) and value.dtype == np.float64 and not value.flags.writeable:
        return value
    return np.array(value, dtype=np.float64)


@dataclass(frozen=True, eq=False)
class Trajectory:
    """Positions, velocities and accelerations on a time grid (time first).

    Parameters
    ----------
    t : array of shape (n_steps,)
        Time in seconds.
    y : array of shape (n_steps, n_dims)
        Position, in the demonstration's units.
    yd : array of shape (n_steps, n_dims)
        Velocity, units per second.
    ydd : array of shape (n_steps, n_dims)
        Acceleration, units per second squared.
    junction_times : array of shape (n_junctions,), optional
        Times (s) where joined primitives meet, empty for a single movement.
    """

    t: FloatArray
    y: FloatArray
    yd: FloatArray
    ydd: FloatArray
    junction_times: FloatArray = field(default_factory=lambda: np.zeros(0))

    def __eq__(self, other: object) -> bool:
        """Equal when every compared field is equal (arrays by value)."""
        return fields_equal(self, other)

    __hash__ = None  # type: ignore[assignment]

    def __repr__(self) -> str:
        """Shape, time span and junctions; not the arrays."""
        span = f"{float(self.t[0]):.6g}..{float(self.t[-1]):.6g} s" if self.t.shape[0] else "empty"
        return (
            f"Trajectory(n_steps={self.t.shape[0]}, n_dims={self.y.shape[1]}, t={span}, "
            f"n_junctions={self.junction_times.shape[0]})"
        )

    def __post_init__(self) -> None:
        t = _owned(self.t).reshape(-1)
        arrays = {}
        for name in ("y", "yd", "ydd"):
            value = _owned(getattr(self, name))
            if value.ndim == 1:
                value = value[:, None]
            if value.ndim != 2 or value.shape[0] != t.shape[0]:
                raise ShapeMismatchError(
                    f"Trajectory.{name} must have shape ({t.shape[0]}, n_dims), got {value.shape}"
                )
            arrays[name] = value
        if not arrays["y"].shape == arrays["yd"].shape == arrays["ydd"].shape:
            raise ShapeMismatchError("Trajectory.y, yd and ydd must have the same shape")
        object.__setattr__(self, "t", frozen(t))
        junctions = np.asarray(self.junction_times, dtype=float).reshape(-1)
        object.__setattr__(self, "junction_times", frozen(junctions))
        for name, value in arrays.items():
            object.__setattr__(self, name, frozen(value))

    @property
    def n_steps(self) -> int:
        """Number of samples."""
        return int(self.t.shape[0])

    @property
    def n_dims(self) -> int:
        """Number of dimensions."""
        return int(self.y.shape[1])

    @property
    def speed(self) -> FloatArray:
        """Euclidean norm of the velocity, shape (n_steps,) (Eq. 13)."""
        return np.asarray(np.linalg.norm(self.yd, axis=1))

    def shifted(self, dt: float) -> Trajectory:
        """The same trajectory with its time axis shifted by ``dt`` seconds."""
        return Trajectory(self.t + dt, self.y, self.yd, self.ydd, self.junction_times + dt)

    def concatenate(self, other: Trajectory) -> Trajectory:
        """Append ``other``; a first sample of ``other`` at exactly our last time is dropped."""
        if other.n_dims != self.n_dims:
            raise ShapeMismatchError(
                f"cannot concatenate trajectories of {self.n_dims} and {other.n_dims} dimensions"
            )
        start = 1 if other.n_steps and other.t[0] == self.t[-1] else 0
        return Trajectory(
            np.concatenate([self.t, other.t[start:]]),
            np.concatenate([self.y, other.y[start:]]),
            np.concatenate([self.yd, other.yd[start:]]),
            np.concatenate([self.ydd, other.ydd[start:]]),
            np.concatenate([self.junction_times, other.junction_times]),
        )


def trusted_trajectory(
    t: FloatArray, y: FloatArray, yd: FloatArray, ydd: FloatArray, junction_times: FloatArray
) -> Trajectory:
    """A trajectory from arrays this package made and checked (no copies, made read-only)."""
    new = object.__new__(Trajectory)
    for name, value in zip(
        ("t", "y", "yd", "ydd", "junction_times"), (t, y, yd, ydd, junction_times), strict=True
    ):
        value.flags.writeable = False
        new.__dict__[name] = value
    return new
