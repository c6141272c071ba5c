"""What the Panda's joint torques are made of along a joint reference.

The torque a reference ``(q, q̇, q̈)`` needs is MuJoCo's inverse dynamics

    τ = M(q) q̈ + c(q, q̇) + g(q) + b q̇

(inertia, Coriolis and centrifugal forces, gravity, the joints' viscous damping ``b``), plus
the reaction of the pen's contact with the surface, with the pen at its rest position in
the holder, as :func:`dmpjoin.robot.panda_sim.simulate_panda` checks it (``mj_inverse``).
:func:`torque_parts` splits it sample by sample into

* ``gravity`` ``g(q)``, ``coriolis`` ``c(q, q̇)``, ``damping`` ``b q̇``, ``contact`` (what
  ``mj_inverse`` adds to those and ``M q̈``: the contact's reaction);
* the inertial torque ``M q̈`` split by what the joint acceleration is for, with the tip
  site's Jacobian ``J`` (6 × 7, linear then angular) and its pseudo-inverse ``J⁺``:
  ``tip`` ``M J⁺ [a; 0]`` (the pen tip's linear acceleration ``a``), ``turn``
  ``M J⁺ [0; α]`` (the pen's angular acceleration ``α``), ``jdot`` ``-M J⁺ J̇ q̇`` (the
  part of ``J q̈`` the motion itself brings) and ``null`` ``M (I - J⁺ J) q̈`` (the redundant
  joint's own motion);
* and, overlapping those, ``armature`` (the motors' reflected inertia, ``diag(armature) q̈``,
  part of ``M``) and ``pen`` (the inertial and gravity torque of the pen holder and the pen,
  the bodies from ``pen`` down).

``tip + turn + jdot + null`` is ``M q̈``, and with ``gravity + coriolis + damping + contact``
the parts add up to the whole torque (:attr:`TorqueParts.total`), which is ``mj_inverse``'s.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from dmpjoin.robot._mujoco import import_mujoco, joint_addresses
from dmpjoin.robot.panda import JOINT_NAMES, TIP_SITE, TORQUE_LIMITS

#: The parts that add up to the torque, in the order :meth:`TorqueParts.at` reports them.
SUMMED = ("gravity", "coriolis", "damping", "contact", "tip", "turn", "jdot", "null")
#: Parts that overlap the summed ones (shares of the inertia and of gravity).
SHARES = ("armature", "pen")


@dataclass(frozen=True)
class TorqueParts:
    """Torque parts (N m), each an array of shape (n, 7); see the module docstring.

    Parameters
    ----------
    t : array of shape (n,)
    parts : dict of str to array of shape (n, 7)
        Keys :data:`SUMMED` and :data:`SHARES`.
    tip_acceleration : array of shape (n,)
        Norm of the tip's linear acceleration (m/s²).
    turn_acceleration : array of shape (n,)
        Norm of the pen's angular acceleration (rad/s²).
    """

    t: np.ndarray
    parts: dict[str, np.ndarray]
    tip_acceleration: np.ndarray
    turn_acceleration: np.ndarray

    @property
    def total(self) -> np.ndarray:
        """The whole torque, the sum of the :data:`SUMMED` parts, shape (n, 7)."""
        return np.asarray(sum(self.parts[name] for name in SUMMED))

    def fractions(self) -> np.ndarray:
        """``|total|`` over Franka's torque limits, shape (n, 7)."""
        return np.abs(self.total) / TORQUE_LIMITS

    def peak(self) -> tuple[int, int]:
        """(sample, joint) of the largest fraction of its limit."""
        fractions = self.fractions()
        row, col = np.unravel_index(int(np.argmax(fractions)), fractions.shape)
        return int(row), int(col)

    def at(self, sample: int, joint: int) -> dict[str, float]:
        """Each part at one sample and joint as a signed fraction of the joint's limit, with
        ``total``, the tip's and the pen's accelerations there, and the time."""
        limit = float(TORQUE_LIMITS[joint])
        row = {name: float(self.parts[name][sample, joint]) / limit for name in SUMMED + SHARES}
        row["total"] = float(self.total[sample, joint]) / limit
        row["tip_acceleration"] = float(self.tip_acceleration[sample])
        row["turn_acceleration"] = float(self.turn_acceleration[sample])
        row["t"] = float(self.t[sample])
        return row


def _pen_bodies(model: Any) -> list[int]:
    """The pen holder's body and every body below it."""
    root = int(model.body("pen").id)
    bodies = [root]
    for body in range(model.nbody):
        parent = int(model.body_parentid[body])
        if body != root and parent in bodies:
            bodies.append(body)
    return bodies


def torque_parts(
    model: Any, t: np.ndarray, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray
) -> TorqueParts:
    """Split the torque a joint reference needs into its parts (module docstring).

    Parameters
    ----------
    model : mujoco.MjModel
        The pen-holding Panda (:func:`dmpjoin.robot.panda.load_panda`).
    t : array of shape (n,)
        Uniform sample times (s).
    q, qd, qdd : array of shape (n, 7)
        Joint positions, velocities, accelerations.

    Returns
    -------
    TorqueParts
    """
    mujoco = import_mujoco()
    data = mujoco.MjData(model)
    qadr, dofs = joint_addresses(model, JOINT_NAMES)
    site = int(model.site(TIP_SITE).id)
    n = len(t)
    jacobians = np.empty((n, 6, len(dofs)))
    jac_p, jac_r = np.zeros((3, model.nv)), np.zeros((3, model.nv))
    for k in range(n):
        data.qpos[:] = model.qpos0
        data.qpos[qadr] = q[k]
        mujoco.mj_kinematics(model, data)
        mujoco.mj_comPos(model, data)
        mujoco.mj_jacSite(model, data, jac_p, jac_r, site)
        jacobians[k, :3], jacobians[k, 3:] = jac_p[:, dofs], jac_r[:, dofs]
    jdot_qd = np.einsum("kij,kj->ki", np.gradient(jacobians, t, axis=0), qd)
    task = np.einsum("kij,kj->ki", jacobians, qdd) + jdot_qd
    parts = {name: np.zeros((n, len(dofs))) for name in SUMMED + SHARES}
    pen = _pen_bodies(model)
    saved_mass = model.body_mass[pen].copy()
    saved_inertia = model.body_inertia[pen].copy()
    full = np.zeros(model.nv)
    out = np.zeros(model.nv)
    bias = np.zeros(model.nv)

    def position_stage(k: int) -> None:
        data.qpos[:] = model.qpos0
        data.qpos[qadr] = q[k]
        mujoco.mj_kinematics(model, data)
        mujoco.mj_comPos(model, data)
        mujoco.mj_crb(model, data)  # the inertia matrix M(q), armature included

    def times_m(acceleration: np.ndarray) -> np.ndarray:
        full[:] = 0.0
        full[dofs] = acceleration
        mujoco.mj_mulM(model, data, out, full)
        return out[dofs].copy()

    def bias_at(velocity: np.ndarray) -> np.ndarray:
        data.qvel[:] = 0.0
        data.qvel[dofs] = velocity
        mujoco.mj_comVel(model, data)
        mujoco.mj_rne(model, data, 0, bias)  # c(q, q̇) + g(q)
        return bias[dofs].copy()

    try:
        for k in range(n):
            pinv = np.linalg.pinv(jacobians[k])
            accelerations = {
                "tip": pinv @ np.r_[task[k, :3], 0.0, 0.0, 0.0],
                "turn": pinv @ np.r_[0.0, 0.0, 0.0, task[k, 3:]],
                "jdot": -pinv @ jdot_qd[k],
            }
            accelerations["null"] = qdd[k] - sum(accelerations.values())
            position_stage(k)
            gravity = bias_at(np.zeros(len(dofs)))
            parts["gravity"][k] = gravity
            parts["coriolis"][k] = bias_at(qd[k]) - gravity
            for name, acceleration in accelerations.items():
                parts[name][k] = times_m(acceleration)
            whole = gravity + times_m(qdd[k])
            data.qvel[dofs] = qd[k]
            data.qacc[:] = 0.0
            data.qacc[dofs] = qdd[k]
            mujoco.mj_inverse(model, data)
            parts["contact"][k] = (
                data.qfrc_inverse[dofs]
                - sum(parts[name][k] for name in SUMMED if name != "contact")
                - model.dof_damping[dofs] * qd[k]
            )
            model.body_mass[pen] = 0.0
            model.body_inertia[pen] = 0.0
            position_stage(k)
            parts["pen"][k] = whole - bias_at(np.zeros(len(dofs))) - times_m(qdd[k])
            model.body_mass[pen] = saved_mass
            model.body_inertia[pen] = saved_inertia
    finally:
        model.body_mass[pen] = saved_mass
        model.body_inertia[pen] = saved_inertia
    parts["damping"] = model.dof_damping[dofs] * qd
    parts["armature"] = model.dof_armature[dofs] * qdd
    return TorqueParts(
        t=np.asarray(t, dtype=float),
        parts=parts,
        tip_acceleration=np.linalg.norm(task[:, :3], axis=1),
        turn_acceleration=np.linalg.norm(task[:, 3:], axis=1),
    )
