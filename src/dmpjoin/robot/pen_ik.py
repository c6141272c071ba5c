"""Inverse kinematics of the pen-holding Panda with mink (differential IK as a QP, DAQP).

The pen tip's position and the pen's orientation form one 6-D ``mink.FrameTask`` on the
tip site; a ``mink.PostureTask`` with a small cost settles the arm's redundant degree of
freedom near a comfortable posture; ``mink.ConfigurationLimit`` (Franka's joint position
limits), ``mink.VelocityLimit`` (Franka's velocity limits) and
``mink.CollisionAvoidanceLimit`` (the links and the pen holder against the writing surface)
bound every step.  Each step solves one quadratic program with ``qpsolvers``' DAQP back end.

Along a path, sample ``k`` starts from the solution of sample ``k - 1`` and takes the time
step between them as mink's ``dt``, so the velocity limit is the robot's own: a path that
would need a joint to move faster than Franka allows is not followed, and the residual says
so.  Along a path a ``mink.KineticEnergyRegularizationTask`` (cost
:data:`KINETIC_ENERGY_COST`, far below the frame task's) settles the redundant joint by the
arm's inertia rather than by equal joint weights, so the heavy base moves less: without it
the table's reference at twice the built-in speed needs 1.02 of joint 1's torque limit,
with it 0.93 at most (joint 3); the pen's tracking is as it was.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from dmpjoin.errors import InvalidParameterError, MissingDependencyError
from dmpjoin.robot.errors import UnreachableError
from dmpjoin.robot.panda import (
    HOME_Q,
    JOINT_NAMES,
    JOINT_RANGES,
    TIP_SITE,
    VELOCITY_LIMITS,
    link_geoms,
)

#: Default stopping tolerances: position (m) and orientation (rad).
POSITION_TOL_M = 2e-5
ORIENTATION_TOL_RAD = 2e-4
#: Weight of the kinetic-energy regularization along a path (mink's units: J per unit cost).
KINETIC_ENERGY_COST = 1e-9


def import_mink() -> Any:
    """Import and return :mod:`mink` (with its QP back end DAQP).

    Raises
    ------
    MissingDependencyError
        If mink, qpsolvers or daqp is missing (the message gives the pip command).
    """
    try:
        import daqp  # noqa: F401
        import mink
    except ModuleNotFoundError as error:
        raise MissingDependencyError(
            f"the 7-joint arm's inverse kinematics needs mink, qpsolvers and daqp "
            f"({error.name} is missing): pip install 'dmpjoin[robot]'"
        ) from error
    return mink


@dataclass(frozen=True)
class PoseError:
    """How far the pen is from its target pose.

    Parameters
    ----------
    position_m : float
        Distance of the tip site from the target position.
    orientation_rad : float
        Angle of the rotation from the pen's orientation to the target's.
    """

    position_m: float
    orientation_rad: float


class PenIK:
    """mink inverse kinematics of the tip site of a Panda model.

    Parameters
    ----------
    model : mujoco.MjModel
        From :func:`dmpjoin.robot.panda.load_panda`; when it has a geom named ``surface``
        the links are kept ``clearance_m`` away from it.
    posture : array of shape (7,), optional
        Target of the posture task; default :data:`~dmpjoin.robot.panda.HOME_Q`.
    posture_cost : float, default=1e-4
        Weight of the posture task against the frame task (cost 1 on position in metres,
        ``orientation_cost`` on orientation in radians).
    orientation_cost : float, default=0.5
    clearance_m : float, default=0.01
        Smallest distance the collision avoidance keeps between links and surface.
    """

    def __init__(
        self,
        model: Any,
        *,
        posture: ArrayLike | None = None,
        posture_cost: float = 1e-4,
        orientation_cost: float = 0.5,
        clearance_m: float = 0.01,
    ) -> None:
        mink = import_mink()
        self._mink = mink
        self.model = model
        self.configuration = mink.Configuration(model)
        # Arm joints' places in qpos; every other coordinate (the pen's spring) stays at 0.
        self._arm = np.array([int(model.joint(name).qposadr[0]) for name in JOINT_NAMES])
        self.frame_task = mink.FrameTask(
            TIP_SITE, "site", position_cost=1.0, orientation_cost=orientation_cost
        )
        self.posture_task = mink.PostureTask(model, cost=posture_cost)
        self.posture_task.set_target(self._full(HOME_Q if posture is None else posture))
        self.limits: list[Any] = [
            mink.ConfigurationLimit(model),
            mink.VelocityLimit(model, dict(zip(JOINT_NAMES, VELOCITY_LIMITS, strict=True))),
        ]
        surface = [g for g in range(model.ngeom) if model.geom(g).name == "surface"]
        if surface:
            self.limits.append(
                mink.CollisionAvoidanceLimit(
                    model,
                    [(link_geoms(model), surface)],
                    minimum_distance_from_collisions=clearance_m,
                    collision_detection_distance=clearance_m + 0.03,
                )
            )
        self.tasks = [self.frame_task, self.posture_task]

    def _full(self, q_arm: ArrayLike) -> np.ndarray:
        """A full configuration with the arm at ``q_arm`` (7,) and the rest at 0."""
        full = np.zeros(self.model.nq)
        full[self._arm] = np.asarray(q_arm, dtype=float)
        return full

    def _target(self, position: np.ndarray, quaternion: np.ndarray) -> None:
        mink = self._mink
        self.frame_task.set_target(
            mink.SE3.from_rotation_and_translation(
                mink.SO3(np.asarray(quaternion, dtype=float)), np.asarray(position, dtype=float)
            )
        )

    def error(self) -> PoseError:
        """Pose error of the current configuration against the current target."""
        e = self.frame_task.compute_error(self.configuration)
        return PoseError(float(np.linalg.norm(e[:3])), float(np.linalg.norm(e[3:])))

    def _iterate(self, dt: float, max_iter: int, pos_tol: float, ori_tol: float) -> int:
        mink = self._mink
        for iteration in range(max_iter):
            error = self.error()
            if error.position_m <= pos_tol and error.orientation_rad <= ori_tol:
                return iteration
            velocity = mink.solve_ik(
                self.configuration, self.tasks, dt, "daqp", damping=1e-9, limits=self.limits
            )
            self.configuration.integrate_inplace(velocity, dt)
        return max_iter

    def solve(
        self,
        position_m: ArrayLike,
        quaternion: ArrayLike,
        *,
        q0: ArrayLike | None = None,
        max_iter: int = 400,
        position_tol_m: float = POSITION_TOL_M,
        orientation_tol_rad: float = ORIENTATION_TOL_RAD,
    ) -> np.ndarray:
        """Joint angles that put the tip at ``position_m`` with orientation ``quaternion``.

        Parameters
        ----------
        position_m : array of shape (3,)
            World position of the tip site.
        quaternion : array of shape (4,)
            Orientation of the tip site, scalar first (w, x, y, z), unit.
        q0 : array of shape (7,), optional
            Start configuration; default the posture target.
        max_iter : int, default=400
        position_tol_m, orientation_tol_rad : float
            Stopping tolerances.

        Returns
        -------
        array of shape (7,)

        Raises
        ------
        UnreachableError
            If the tolerances are not met within ``max_iter`` steps (out of reach, or
            beyond a joint limit), with the remaining error in the message.
        """
        position = np.asarray(position_m, dtype=float)
        quat = np.asarray(quaternion, dtype=float)
        if position.shape != (3,) or quat.shape != (4,):
            raise InvalidParameterError("solve needs a position (3,) and a quaternion (4,)")
        self._target(position, quat)
        posture = np.array(self.posture_task.target_q, dtype=float)[self._arm]
        seeds = [posture if q0 is None else np.asarray(q0, dtype=float), posture]
        for joint, offset in ((6, 1.5), (6, -1.5), (0, 0.6), (0, -0.6)):
            seed = posture.copy()
            seed[joint] += offset
            seeds.append(seed)
        for seed in seeds:  # restarts from a few postures escape a joint-limit local minimum
            self.configuration.update(self._full(np.clip(seed, JOINT_RANGES[:, 0],
                                                         JOINT_RANGES[:, 1])))  # fmt: skip
            # A large step: the velocity limit only scales the path, not the answer.
            self._iterate(0.05, max_iter, position_tol_m, orientation_tol_rad)
            error = self.error()
            if error.position_m <= position_tol_m and error.orientation_rad <= orientation_tol_rad:
                break
        if error.position_m > position_tol_m or error.orientation_rad > orientation_tol_rad:
            raise UnreachableError(
                f"the pen cannot reach the pose at ({position[0]:.4f}, {position[1]:.4f}, "
                f"{position[2]:.4f}) m: {error.position_m * 1000:.2f} mm and "
                f"{np.degrees(error.orientation_rad):.2f} degrees away after {max_iter} steps "
                "(move the surface closer to the robot or make the text smaller)"
            )
        return np.array(self.configuration.q[self._arm], dtype=float)

    def follow(
        self,
        t: ArrayLike,
        positions_m: ArrayLike,
        quaternions: ArrayLike,
        q0: ArrayLike,
        *,
        steps: int = 2,
        posture_gain: float = 0.002,
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Solve a timed pose path sample by sample, each warm-started from the last.

        Parameters
        ----------
        t : array of shape (n,)
            Sample times (s), strictly increasing.
        positions_m : array of shape (n, 3)
        quaternions : array of shape (n, 4)
        q0 : array of shape (7,)
            Configuration at ``t[0]`` (normally :meth:`solve` of the first pose).
        steps : int, default=2
            QP steps per sample (always this many, so the joint path is smooth: the frame
            task converges quadratically, so two steps leave well under a micrometre).
        posture_gain : float, default=0.002
            Fraction of the posture error (against ``q0``) the redundant joint closes per
            step: a slow drift, so the null-space motion adds no fast joint motion.

        Returns
        -------
        q : array of shape (n, 7)
        position_error_m, orientation_error_rad : array of shape (n,)
        """
        times = np.asarray(t, dtype=float)
        points = np.asarray(positions_m, dtype=float)
        quats = np.asarray(quaternions, dtype=float)
        n = len(times)
        q = np.empty((n, len(JOINT_NAMES)))
        pos_err = np.empty(n)
        ori_err = np.empty(n)
        start = self._full(q0)
        self.configuration.update(start)
        # Along the path the redundancy stays near the start posture, drifting slowly.
        home = np.array(self.posture_task.target_q)
        self.posture_task.set_target(start)
        gain = self.posture_task.gain
        self.posture_task.gain = posture_gain
        dts = np.diff(times, prepend=times[0] - (times[1] - times[0]))
        mink = self._mink
        energy = mink.KineticEnergyRegularizationTask(cost=KINETIC_ENERGY_COST)
        tasks = [*self.tasks, energy]
        try:
            for k in range(n):
                self._target(points[k], quats[k])
                energy.set_dt(float(dts[k]))
                # A fixed number of steps per sample, so the joint path is smooth.
                for _ in range(steps):
                    velocity = mink.solve_ik(
                        self.configuration,
                        tasks,
                        float(dts[k]),
                        "daqp",
                        damping=1e-9,
                        limits=self.limits,
                    )
                    self.configuration.integrate_inplace(velocity, float(dts[k]))
                q[k] = self.configuration.q[self._arm]
                error = self.error()
                pos_err[k] = error.position_m
                ori_err[k] = error.orientation_rad
        finally:
            self.posture_task.set_target(home)
            self.posture_task.gain = gain
        return q, pos_err, ori_err
