"""Joint-torque control of the Panda: computed torque with PD feedback and gravity compensation.

At every control sample ``k`` (1 kHz by default) the controller reads the joint state
``(q, q̇)``, runs MuJoCo's position-dependent stage (``mj_step1``: inertia matrix ``M(q)``,
bias forces) and commands

    τ = M(q) (q̈_mid + K_p (q_ref − q) + K_d (q̇_ref − q̇)) + c(q, q̇) + g(q) − τ_passive

(inverse dynamics of the model, i.e. computed torque with PD feedback; ``c + g`` is
MuJoCo's ``qfrc_bias``, gravity compensation included; ``τ_passive`` the joint damping
and the pen's spring; ``q̈_mid`` the reference's acceleration in the middle of the period,
the mean of its values at ``k`` and ``k + 1``, because the torque is held over the whole
period: with ``q̈_ref[k]`` the held torque lags the reference by half a period, and at
twice the built-in speed on the whiteboard the commanded torque peaked at 1.03 of joint 4's
limit against the reference's 0.87; with the mean it peaks at 0.88).  The pen presses on
the surface through its spring (:data:`dmpjoin.robot.panda.PEN_SPRING`): the arm places
the holder, the spring sets the force, so no position servo fights the stiff contact.
The torque is held over ``substeps`` physics steps (zero-order hold).  The motors
saturate at Franka's torque limits; the commanded torque is recorded before saturation,
so the reported peak fraction says whether saturation ever happened.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from dmpjoin.robot._mujoco import import_mujoco, joint_addresses
from dmpjoin.robot.panda import JOINT_NAMES, PEN_SPRING, PEN_TIP_SITE, TIP_SITE


@dataclass(frozen=True)
class TorqueRun:
    """What :func:`run_computed_torque` measured, one row per control sample.

    Parameters
    ----------
    q, qd : array of shape (n, 7)
        Joint positions and velocities at the start of each control period.
    tau : array of shape (n, 7)
        Commanded joint torques (before the motors' saturation).
    tip_m : array of shape (n, 3)
        Tip site position, world frame.
    tip_quat : array of shape (n, 4)
        Tip site orientation, scalar first.
    contact_force_n : array of shape (n,)
        Normal force between the tip and the surface after the period's physics steps.
    """

    q: np.ndarray
    qd: np.ndarray
    tau: np.ndarray
    tip_m: np.ndarray
    tip_quat: np.ndarray
    contact_force_n: np.ndarray


def run_computed_torque(
    model: Any,
    q_ref: np.ndarray,
    qd_ref: np.ndarray,
    qdd_ref: np.ndarray,
    *,
    substeps: int,
    bandwidth_hz: float,
    damping_ratio: float = 1.0,
) -> TorqueRun:
    """Simulate the arm under computed-torque control along a joint reference.

    Parameters
    ----------
    model : mujoco.MjModel
        The Panda with its surface; its time step is the physics step.
    q_ref, qd_ref, qdd_ref : array of shape (n, 7)
        Joint reference on the control grid and its derivatives.
    substeps : int
        Physics steps per control period.
    bandwidth_hz : float
        Natural frequency ``ω/2π`` of the error dynamics: ``K_p = ω²``, ``K_d = 2ζω``.
    damping_ratio : float, default=1.0
        ``ζ``.

    Returns
    -------
    TorqueRun
    """
    mujoco = import_mujoco()
    data = mujoco.MjData(model)
    qadr, dofs = joint_addresses(model, JOINT_NAMES)
    site = int(model.site(TIP_SITE).id)
    pen_tip = int(model.site(PEN_TIP_SITE).id)
    spring = model.joint(PEN_SPRING)
    tip_geom = int(model.geom("tip").id)
    omega = 2.0 * np.pi * bandwidth_hz
    kp, kd = omega**2, 2.0 * damping_ratio * omega
    n = len(q_ref)
    q = np.empty((n, 7))
    qd = np.empty((n, 7))
    tau = np.empty((n, 7))
    tip = np.empty((n, 3))
    tip_quat = np.empty((n, 4))
    force = np.zeros(n)
    data.qpos[qadr] = q_ref[0]
    data.qvel[dofs] = qd_ref[0]
    data.qpos[int(spring.qposadr[0])] = float(model.qpos_spring[int(spring.qposadr[0])])
    mujoco.mj_forward(model, data)
    accel = np.zeros(model.nv)
    inertia_accel = np.zeros(model.nv)
    wrench = np.zeros(6)
    for k in range(n):
        mujoco.mj_step1(model, data)
        q[k] = data.qpos[qadr]
        qd[k] = data.qvel[dofs]
        tip[k] = data.site_xpos[pen_tip]
        mujoco.mju_mat2Quat(tip_quat[k], data.site_xmat[site])
        middle = 0.5 * (qdd_ref[k] + qdd_ref[min(k + 1, n - 1)])
        accel[dofs] = middle + kp * (q_ref[k] - q[k]) + kd * (qd_ref[k] - qd[k])
        mujoco.mj_mulM(model, data, inertia_accel, accel)
        command = inertia_accel + data.qfrc_bias - data.qfrc_passive
        tau[k] = command[dofs]
        data.ctrl[:] = tau[k]
        mujoco.mj_step2(model, data)
        if substeps > 1:
            mujoco.mj_step(model, data, substeps - 1)
        total = 0.0
        for c in range(data.ncon):
            contact = data.contact[c]
            if contact.geom1 == tip_geom or contact.geom2 == tip_geom:
                mujoco.mj_contactForce(model, data, c, wrench)
                total += wrench[0]
        force[k] = total
    return TorqueRun(q=q, qd=qd, tau=tau, tip_m=tip, tip_quat=tip_quat, contact_force_n=force)
