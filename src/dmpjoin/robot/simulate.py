"""Simulate the writing arm drawing a timed pen path.

Pipeline (each a plain step of :func:`simulate_writing`):

1. **Placement.**  The pen path (millimetres, any frame) is scaled and translated onto the
   table: ``world_mm = scale * xy_mm + offset_mm``, the centre of its bounding box going to
   ``origin``.  Its reachability is checked before anything runs.
2. **Reference.**  The path is resampled at the control rate with a shape-preserving cubic
   (PCHIP, so nothing overshoots at the corners between strokes and travel), held still for
   a lead-in and a lead-out.  The pen height reference is "pressed" (slightly below the
   table) on every pen-down sample and "lifted" otherwise, with quintic ramps placed inside
   the pen-up gaps, so the pen is fully down for the whole of every stroke.
3. **Inverse kinematics** (:func:`dmpjoin.robot.kinematics.solve_ik`) gives the joint
   reference ``q_ref``; its time derivative ``qd_ref`` (central differences) is the
   velocity feed-forward.
4. **Control and physics.**  Every joint has a position servo and a velocity servo, so the
   applied force is ``kp (q_ref - q) + kv (qd_ref - qd)``; the references are held over each
   control period (zero-order hold) and MuJoCo steps ``physics_substeps`` times per period.
5. **Ink.**  The pen leaves ink wherever its tip is within ``ink_threshold_mm`` of the
   table top (the tip is a contact geom, so when pressed it rests on the surface).
"""

from __future__ import annotations

import math
import time
import warnings
from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike

from dmpjoin.errors import InvalidParameterError, ShapeMismatchError
from dmpjoin.robot._mujoco import import_mujoco, joint_addresses
from dmpjoin.robot.errors import UnreachableError
from dmpjoin.robot.kinematics import solve_ik, tip_positions
from dmpjoin.robot.model import JOINT_NAMES, arm_xml, load_model
from dmpjoin.robot.model import set_servo_gains as _set_servo_gains
from dmpjoin.robot.references import check_positive, check_run_options, control_grid, validate_path
from dmpjoin.robot.references import pen_reference as _pen_reference
from dmpjoin.robot.run import TARGET_MAX_ERROR_MM as TARGET_MAX_ERROR_MM  # re-exported
from dmpjoin.robot.run import TARGET_MEAN_ERROR_MM as TARGET_MEAN_ERROR_MM
from dmpjoin.robot.run import (
    Placement,
    RobotRun,
    SimulationSettings,
    use_progress,
)
from dmpjoin.robot.workspace import arm_workspace, check_reachable

#: Where the centre of the handwriting goes on the table by default (world frame, mm).
DEFAULT_ORIGIN_MM: tuple[float, float] = (0.0, 270.0)


def place_path(
    xy_mm: ArrayLike,
    *,
    size_mm: float | None = None,
    origin: Sequence[float] | None = None,
    fit: bool = True,
) -> Placement:
    """Choose how a pen path is put on the table.

    The centre of the path's bounding box goes to ``origin``.  With ``size_mm`` the longer
    side of the bounding box is scaled to ``size_mm``; without it the path keeps its size,
    unless it does not fit the workspace and ``fit`` is true, in which case it is shrunk
    (about ``origin``) to the largest scale that fits, with a warning.

    Parameters
    ----------
    xy_mm : array of shape (n, 2)
        The path, millimetres (pen-up travel included: the arm must reach it too).
    size_mm : float, optional
        Length of the longer side of the placed bounding box.
    origin : sequence of 2 float, optional
        World-frame position (mm) of the bounding-box centre; default
        :data:`DEFAULT_ORIGIN_MM`.
    fit : bool, default=True
        Shrink a path that keeps its size but does not fit.

    Returns
    -------
    Placement

    Raises
    ------
    UnreachableError
        If the placed path leaves the workspace (and cannot or may not be shrunk).
    InvalidParameterError
        If ``size_mm`` is not positive, or the path has no extent to scale.
    """
    points = np.asarray(xy_mm, dtype=float)
    if points.ndim != 2 or points.shape[1] != 2 or len(points) == 0:
        raise ShapeMismatchError(f"xy_mm must have shape (n, 2), got {points.shape}")
    lo, hi = points.min(axis=0), points.max(axis=0)
    centre = (lo + hi) / 2.0
    extent = float(np.max(hi - lo))
    target = np.asarray(DEFAULT_ORIGIN_MM if origin is None else origin, dtype=float)
    if target.shape != (2,) or not np.all(np.isfinite(target)):
        raise InvalidParameterError(f"origin must be two finite numbers (mm), got {origin!r}")
    if size_mm is not None:
        if not (math.isfinite(size_mm) and size_mm > 0):
            raise InvalidParameterError(f"size_mm must be positive, got {size_mm!r}")
        if extent <= 0:
            raise InvalidParameterError("the path does not move, so it cannot be scaled")
        scale = size_mm / extent
    else:
        scale = 1.0

    def placed(s: float) -> np.ndarray:
        return (s * (points - centre) + target) / 1000.0

    workspace = arm_workspace()
    hint = (
        f" (path {extent * scale:.1f} mm across centred at ({target[0]:.1f}, {target[1]:.1f})"
        " mm on the table; choose a smaller size_mm or another origin)"
    )
    if workspace.contains(placed(scale)).all():
        offset = target - scale * centre
        return Placement(scale, (float(offset[0]), float(offset[1])), fitted=False)
    if size_mm is not None or not fit:
        try:
            check_reachable(placed(scale), workspace)
        except UnreachableError as error:
            raise UnreachableError(f"{error}{hint}") from None
    if not workspace.contains(target[None, :] / 1000.0).all():
        try:
            check_reachable(target[None, :] / 1000.0, workspace)
        except UnreachableError as error:
            raise UnreachableError(
                f"the origin cannot be reached, so nothing fits: {error}"
            ) from None
    low, high = 0.0, scale
    for _ in range(60):
        mid = 0.5 * (low + high)
        if workspace.contains(placed(mid)).all():
            low = mid
        else:
            high = mid
    warnings.warn(
        f"the path ({extent:.1f} mm across) does not fit the robot's workspace at origin "
        f"({target[0]:.1f}, {target[1]:.1f}) mm; scaled by {low:.4f} to fit",
        UserWarning,
        stacklevel=3,
    )
    offset = target - low * centre
    return Placement(low, (float(offset[0]), float(offset[1])), fitted=True)


def simulate_writing(
    t: ArrayLike,
    xy_mm: ArrayLike,
    pen: ArrayLike,
    *,
    size_mm: float | None = None,
    origin: Sequence[float] | None = None,
    fit: bool = True,
    control_rate_hz: float = 1000.0,
    physics_substeps: int = 2,
    bandwidth_hz: float = 20.0,
    pen_bandwidth_hz: float = 40.0,
    damping_ratio: float = 1.0,
    acceleration_feedforward: bool = False,
    lift_mm: float = 8.0,
    press_mm: float = 0.2,
    lift_time_s: float = 0.06,
    ink_threshold_mm: float = 0.2,
    lead_in_s: float = 0.3,
    lead_out_s: float = 0.3,
    ik_tol_mm: float = 1e-3,
    progress: bool | None = None,
) -> RobotRun:
    """Simulate the arm writing a timed pen path.

    Parameters
    ----------
    t : array of shape (n,)
        Time stamps, seconds, strictly increasing (normally uniform).
    xy_mm : array of shape (n, 2)
        Pen position, millimetres.
    pen : array of shape (n,)
        1 where the pen is down (drawing), 0 where it is up (travel).
    size_mm : float, optional
        Scale the path so the longer side of its bounding box is this long on the table.
        Default: keep the input's size (shrunk to fit if ``fit``).
    origin : sequence of 2 float, optional
        Table position (world frame, mm) of the path's bounding-box centre; default
        :data:`DEFAULT_ORIGIN_MM`, in front of the arm.
    fit : bool, default=True
        When ``size_mm`` is not given and the path does not fit, shrink it to fit (with a
        warning) instead of raising.
    control_rate_hz : float, default=1000.0
        Servo update rate; at least 500 Hz.
    physics_substeps : int, default=2
        Physics steps per control period.
    bandwidth_hz : float, default=20.0
        Closed-loop bandwidth the servo gains of the three arm joints are designed for.
    pen_bandwidth_hz : float, default=40.0
        Bandwidth of the (light) pen-lift servo.
    damping_ratio : float, default=1.0
        Servo damping ratio.
    acceleration_feedforward : bool, default=False
        Also feed the reference acceleration forward, as ``I_i q̈_ref`` with ``I_i`` the
        diagonal joint inertia (sent as the position-servo offset ``q̈_ref / ω_i²``).
        Off by default: the controller is PD with velocity feed-forward.
    lift_mm : float, default=8.0
        Pen height during pen-up travel (below 30 mm, the joint's range).
    press_mm : float, default=0.2
        Depth of the pen-down reference below the table top (below 4 mm).
    lift_time_s : float, default=0.06
        Duration of a lift or lowering ramp.  A pen-up gap shorter than two ramps gets
        shorter ramps and a lower hop (at least 1 mm above the ink threshold).
    ink_threshold_mm : float, default=0.2
        Tip height at or below which the pen leaves ink.
    lead_in_s, lead_out_s : float, default=0.3
        Still time before the path starts (pen lowers) and after it ends (pen lifts).
    ik_tol_mm : float, default=1e-3
        Stopping criterion of the inverse kinematics.
    progress : bool, optional
        Show a tqdm progress bar; default: only when stderr is a terminal.

    Returns
    -------
    RobotRun

    Raises
    ------
    UnreachableError
        If the placed path leaves the workspace.
    InvalidParameterError
        If an option is out of range (for example ``control_rate_hz < 500``).
    ShapeMismatchError, NonFiniteError, NonIncreasingTimeError
        If the path arrays are malformed.
    MissingDependencyError
        If MuJoCo is not installed.

    Examples
    --------
    >>> import numpy as np
    >>> t = np.linspace(0.0, 1.0, 101)
    >>> xy = np.c_[10 * np.cos(2 * np.pi * t), 10 * np.sin(2 * np.pi * t)]
    >>> run = simulate_writing(t, xy, np.ones(101))
    >>> run.mean_error_mm < 0.5
    True
    """
    times, points, pen_down = validate_path(t, xy_mm, pen)
    options = check_run_options(
        control_rate_hz=control_rate_hz, min_rate_hz=500.0, physics_substeps=physics_substeps,
        ink_threshold_mm=ink_threshold_mm, lift_mm=lift_mm, press_mm=press_mm,
        lift_time_s=lift_time_s, lead_in_s=lead_in_s, lead_out_s=lead_out_s, max_press_mm=4.0,
    )  # fmt: skip
    threshold, lift, press = options.ink_threshold_mm, options.lift_mm, options.press_mm
    rate = options.control_rate_hz
    ik_tol = check_positive("ik_tol_mm", ik_tol_mm)

    placement = place_path(points, size_mm=size_mm, origin=origin, fit=fit)
    world_m = placement.to_world_mm(points) / 1000.0

    # Reference on the control grid (shape-preserving: an input path may have corners).
    tc, xy_ref, down = control_grid(
        times, world_m, pen_down, rate_hz=rate, lead_in_s=options.lead_in_s,
        lead_out_s=options.lead_out_s, interpolation="pchip",
    )  # fmt: skip
    n = len(tc)
    dt = float(tc[1] - tc[0])
    z_ref, zd_ref = _pen_reference(
        tc, down, -press / 1000.0, lift / 1000.0, options.lift_time_s,
        (press + threshold + 1.0) / 1000.0,
    )  # fmt: skip

    mujoco = import_mujoco()
    xml = arm_xml()
    model = load_model(xml, timestep=dt / physics_substeps)

    clock = time.perf_counter()
    ik = solve_ik(model, xy_ref, tol_m=ik_tol / 1000.0)
    ik_time = time.perf_counter() - clock
    q_ref = np.column_stack([ik.q, z_ref])
    qd_ref = np.column_stack([np.gradient(ik.q, dt, axis=0), zd_ref])

    bandwidth = check_positive("bandwidth_hz", bandwidth_hz)
    pen_bandwidth = check_positive("pen_bandwidth_hz", pen_bandwidth_hz)
    kp, kv = _set_servo_gains(
        model,
        bandwidth_hz=(bandwidth, bandwidth, bandwidth, pen_bandwidth),
        damping_ratio=check_positive("damping_ratio", damping_ratio),
        qpos=q_ref[0],
    )
    position_cmd = q_ref
    if acceleration_feedforward:
        omega = 2.0 * math.pi * np.array([bandwidth, bandwidth, bandwidth, pen_bandwidth])
        position_cmd = q_ref + np.gradient(qd_ref, dt, axis=0) / omega**2
    qadr, dofs = joint_addresses(model, JOINT_NAMES)
    ctrl = np.zeros((n, model.nu))
    ctrl[:, [int(model.actuator(name + "_p").id) for name in JOINT_NAMES]] = position_cmd
    ctrl[:, [int(model.actuator(name + "_v").id) for name in JOINT_NAMES]] = qd_ref

    data = mujoco.MjData(model)
    data.qpos[qadr] = q_ref[0]
    data.qvel[dofs] = qd_ref[0]
    mujoco.mj_forward(model, data)
    q = np.empty((n, len(JOINT_NAMES)))
    qd = np.empty((n, len(JOINT_NAMES)))

    from tqdm.auto import tqdm

    chunk = 250
    clock = time.perf_counter()
    with tqdm(
        total=n, desc="simulating", unit="step", disable=not use_progress(progress), leave=False
    ) as bar:
        for begin in range(0, n, chunk):
            stop = min(begin + chunk, n)
            for k in range(begin, stop):
                q[k] = data.qpos[qadr]
                qd[k] = data.qvel[dofs]
                data.ctrl[:] = ctrl[k]
                mujoco.mj_step(model, data, physics_substeps)
            bar.update(stop - begin)
    wall = time.perf_counter() - clock

    tip_m = tip_positions(model, q)
    ink = tip_m[:, 2] * 1000.0 <= threshold
    settings = SimulationSettings(
        control_rate_hz=1.0 / dt,
        physics_substeps=int(physics_substeps),
        bandwidth_hz=bandwidth,
        pen_bandwidth_hz=pen_bandwidth,
        damping_ratio=float(damping_ratio),
        acceleration_feedforward=bool(acceleration_feedforward),
        kp=tuple(float(v) for v in kp),
        kv=tuple(float(v) for v in kv),
        lift_mm=lift,
        press_mm=press,
        lift_time_s=options.lift_time_s,
        ink_threshold_mm=threshold,
        lead_in_s=options.lead_in_s,
        lead_out_s=options.lead_out_s,
        ik_tol_mm=ik_tol,
    )
    return RobotRun(
        t=tc,
        q=q,
        qd=qd,
        q_ref=q_ref,
        qd_ref=qd_ref,
        tip_ref_mm=xy_ref * 1000.0,
        tip_mm=tip_m * 1000.0,
        pen_ref=down,
        ink=ink,
        joint_names=JOINT_NAMES,
        placement=placement,
        settings=settings,
        wall_time_s=wall,
        ik_time_s=ik_time,
        model_xml=xml,
    )
