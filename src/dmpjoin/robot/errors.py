"""The errors of the robot, beside the core's (:mod:`dmpjoin.errors`, docs/errors.md)."""

from __future__ import annotations

from dmpjoin.errors import DmpjoinError


class UnreachableError(DmpjoinError, ValueError):
    """A target lies outside a robot's workspace."""


class LimitsExceededError(UnreachableError):
    """A reference the arm could only follow beyond its published velocity or torque limits.

    Parameters
    ----------
    message : str
    velocity_fraction, torque_fraction : tuple of float
        Per joint, the peak ``|q̇| / limit`` and ``|τ| / limit`` the reference needs (the
        torque by inverse dynamics along it).
    torque_parts : dict of str to float, optional
        What makes up the torque at its peak (:meth:`dmpjoin.robot.torque_budget.TorqueParts.at`:
        each part as a signed fraction of that joint's limit, ``joint`` 1-7 and ``t``).
    """

    def __init__(
        self,
        message: str,
        velocity_fraction: tuple[float, ...] = (),
        torque_fraction: tuple[float, ...] = (),
        torque_parts: dict[str, float] | None = None,
    ) -> None:
        super().__init__(message)
        self.velocity_fraction = velocity_fraction
        self.torque_fraction = torque_fraction
        self.torque_parts = dict(torque_parts or {})
