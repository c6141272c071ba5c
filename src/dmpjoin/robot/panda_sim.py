"""The 7-joint arm writes a timed pen path on a table or a whiteboard.

Pipeline of :func:`simulate_panda` (each a plain step):

1. **Placement and reachability, before anything else.**  The path (mm) is scaled and
   centred at ``origin_mm`` on the surface (:class:`~dmpjoin.robot.surfaces.Surface`); the
   corners, edge midpoints and centre of its bounding box, with the pen held as
   :class:`~dmpjoin.robot.pen_hold.PenHold` says, must lie on the surface and be solved by
   the inverse kinematics (:class:`~dmpjoin.robot.pen_ik.PenIK`), or the run stops with
   :class:`~dmpjoin.robot.errors.UnreachableError` naming the fix.
2. **Reference.**  A C² cubic spline on the control grid (the path's own acceleration;
   :func:`~dmpjoin.robot.references.control_grid`), still lead-in and lead-out, the pen
   height along the surface normal lifted by quintic ramps inside the pen-up gaps
   (:mod:`dmpjoin.robot.references`).
3. **Pen orientation.**  :func:`dmpjoin.robot.pen_pose.orientation_reference`: the holding
   rule, learned as one orientation primitive per stroke segment and joined.
4. **Inverse kinematics** with mink along the 6-D pose path, warm-started sample by sample.
5. **Control**: computed torque at the control rate (:mod:`dmpjoin.robot.torque_control`).
6. **Ink**: wherever the tip's contact sphere is within ``ink_threshold_mm`` of the surface.
"""

from __future__ import annotations

import time
import warnings
from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from dmpjoin.errors import InvalidParameterError
from dmpjoin.robot.errors import LimitsExceededError, UnreachableError
from dmpjoin.robot.panda import (
    HOME_Q,
    HOME_Q_WHITEBOARD,
    JOINT_NAMES,
    TIP_RADIUS_M,
    TORQUE_LIMITS,
    VELOCITY_LIMITS,
    load_panda,
    panda_xml,
)
from dmpjoin.robot.pen_hold import PenHold, default_hold, nominal_orientation, quaternion_angle
from dmpjoin.robot.pen_ik import PenIK
from dmpjoin.robot.references import (
    check_positive,
    check_run_options,
    control_grid,
    pen_reference,
    validate_path,
)
from dmpjoin.robot.run import PandaSettings, Placement, RobotRun
from dmpjoin.robot.surfaces import Surface, make_surface
from dmpjoin.robot.torque_control import run_computed_torque


def _probe_points(lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """Corners, edge midpoints and centre of a box (9, 2)."""
    us = (lo[0], 0.5 * (lo[0] + hi[0]), hi[0])
    vs = (lo[1], 0.5 * (lo[1] + hi[1]), hi[1])
    return np.array([(u, v) for u in us for v in vs])


def _reachable(ik: PenIK, surface: Surface, uv_mm: np.ndarray, hold: PenHold) -> int | None:
    """Index of the first of ``uv_mm`` the pen cannot reach (pen down), or None."""
    quat = nominal_orientation(surface.frame, hold)
    positions = surface.to_world_m(uv_mm, TIP_RADIUS_M * 1000.0)
    q = None
    for k, position in enumerate(positions):
        try:
            q = ik.solve(position, quat, q0=q, position_tol_m=2e-4, orientation_tol_rad=0.005)
        except UnreachableError:
            return k
    return None


def check_surface_reach(surface: Surface, ik: PenIK, hold: PenHold | None = None) -> None:
    """Raise if the arm cannot write at the centre of ``surface``.

    Raises
    ------
    UnreachableError
        The surface is outside the workspace; the message names the surface's placement
        options.
    """
    hold = hold or default_hold(surface.kind)
    if _reachable(ik, surface, np.zeros((1, 2)), hold) is not None:
        c = surface.centre_mm
        raise UnreachableError(
            f"the {surface.kind} at ({c[0]:.0f}, {c[1]:.0f}, {c[2]:.0f}) mm is outside the "
            "arm's workspace: the pen cannot reach its centre; place it within reach "
            "(CLI: --surface-at X,Y,Z mm; default for a table 450,0,0, for a whiteboard "
            "550,0,550)"
        )


def place_on_surface(
    xy_mm: ArrayLike,
    surface: Surface,
    ik: PenIK,
    *,
    size_mm: float | None = None,
    origin_mm: Sequence[float] = (0.0, 0.0),
    fit: bool = True,
    hold: PenHold | None = None,
) -> Placement:
    """Scale and centre a path on a surface so that all of it is reachable.

    ``uv_mm = scale * xy_mm + offset_mm`` with the path's bounding-box centre at
    ``origin_mm`` (surface coordinates).  The bounding box must lie on the surface and the
    pen must reach its corners, edge midpoints and centre.

    Raises
    ------
    UnreachableError
        The surface is out of reach, or the text does not fit (and may not be shrunk:
        ``size_mm`` given or ``fit`` false); the message says what to change.
    """
    hold = hold or default_hold(surface.kind)
    points = np.asarray(xy_mm, dtype=float)
    lo, hi = points.min(axis=0), points.max(axis=0)
    centre = (lo + hi) / 2.0
    extent = float(np.max(hi - lo))
    target = np.asarray(origin_mm, dtype=float)
    if target.shape != (2,) or not np.all(np.isfinite(target)):
        raise InvalidParameterError(f"origin must be two finite numbers (mm), got {origin_mm!r}")
    if size_mm is not None:
        size = check_positive("size_mm", size_mm)
        if extent <= 0:
            raise InvalidParameterError("the path does not move, so it cannot be scaled")
        scale = size / extent
    else:
        scale = 1.0
    check_surface_reach(surface, ik, hold)

    def fits(s: float) -> tuple[bool, str]:
        box_lo = s * (lo - centre) + target
        box_hi = s * (hi - centre) + target
        probe = _probe_points(box_lo, box_hi)
        if not surface.contains(probe).all():
            return False, (
                f"it leaves the {surface.kind} ({surface.size_mm[0]:.0f} x "
                f"{surface.size_mm[1]:.0f} mm)"
            )
        bad = _reachable(ik, surface, probe, hold)
        if bad is not None:
            return False, (
                f"the pen cannot reach its point ({probe[bad][0]:.1f}, {probe[bad][1]:.1f}) mm "
                f"on the {surface.kind}"
            )
        return True, ""

    ok, why = fits(scale)
    if ok:
        offset = target - scale * centre
        return Placement(scale, (float(offset[0]), float(offset[1])), fitted=False)
    if size_mm is not None or not fit:
        raise UnreachableError(
            f"the text ({extent * scale:.1f} mm across, centred at ({target[0]:.1f}, "
            f"{target[1]:.1f}) mm on the {surface.kind}) does not fit within reach: {why}; "
            "choose a smaller size (--size) or another origin, or move the surface (--surface-at)"
        )
    low, high = 0.0, scale
    for _ in range(12):
        mid = 0.5 * (low + high)
        if fits(mid)[0]:
            low = mid
        else:
            high = mid
    if low <= 0.0:
        raise UnreachableError(f"nothing fits at origin {tuple(target)} mm: {why}")
    warnings.warn(
        f"the path ({extent:.1f} mm across) does not fit the arm's reach on the "
        f"{surface.kind} ({why}); scaled by {low:.4f} to fit",
        UserWarning,
        stacklevel=3,
    )
    offset = target - low * centre
    return Placement(low, (float(offset[0]), float(offset[1])), fitted=True)


#: Largest IK residual along the path (position m, orientation rad) before the run is refused.
FOLLOW_TOL = (5e-5, np.radians(0.5))


def _check_followed(t: np.ndarray, pos_err: np.ndarray, ori_err: np.ndarray, q: np.ndarray) -> None:
    """Refuse a path the IK could not follow (joint or velocity limits) before simulating."""
    bad = np.flatnonzero((pos_err > FOLLOW_TOL[0]) | (ori_err > FOLLOW_TOL[1]))
    if bad.size:
        k = int(bad[0])
        speed = np.abs(np.gradient(q, t, axis=0)) / VELOCITY_LIMITS
        raise UnreachableError(
            f"the arm cannot follow the path from t = {t[k]:.3f} s: the pen is "
            f"{pos_err[k] * 1000:.2f} mm and {np.degrees(ori_err[k]):.2f} deg off "
            f"(peak joint speed {speed.max():.2f} of Franka's limits, joint limits "
            f"{'reached' if speed.max() < 0.99 else 'or velocity limits reached'}); make the "
            "text smaller (--size), write slower (--speed) or move it nearer the surface's "
            "centre (--origin)"
        )


def _check_limits(
    model: Any, t: np.ndarray, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray
) -> dict[str, float]:
    """Refuse a reference beyond Franka's velocity limits, or whose inverse dynamics (the
    torque the reference needs, ``mj_inverse``, at every sample) exceeds the torque limits,
    before simulating (:class:`~dmpjoin.robot.errors.LimitsExceededError`, with the peak
    fraction of each joint and what makes up the peak torque,
    :func:`~dmpjoin.robot.torque_budget.torque_parts`); else return that peak's parts."""
    from dmpjoin.robot.torque_budget import torque_parts

    speed = np.abs(qd) / VELOCITY_LIMITS
    parts = torque_parts(model, t, q, qd, qdd)
    torque = parts.fractions()
    needs = (
        tuple(float(v) for v in speed.max(axis=0)),
        tuple(float(v) for v in torque.max(axis=0)),
    )
    row, col = parts.peak()
    peak = {"joint": float(col + 1), **parts.at(row, col)}
    if speed.max() > 1.0:
        row, col = (int(v) for v in np.unravel_index(int(np.argmax(speed)), speed.shape))
        raise LimitsExceededError(
            f"the writing is too fast for the arm: joint {col + 1} would turn at "
            f"{abs(qd[row, col]):.2f} rad/s at t = {t[row]:.3f} s, {speed.max():.2f} times "
            f"Franka's limit {VELOCITY_LIMITS[col]} rad/s; write slower (--speed) or smaller "
            "(--size)",
            *needs,
            peak,
        )
    if torque.max() > 1.0:
        biggest = max(_PART_WORDS, key=lambda name: abs(peak[name]))
        raise LimitsExceededError(
            f"the writing needs more torque than the arm has: joint {col + 1} at t = "
            f"{t[row]:.3f} s would need {torque.max():.2f} times Franka's limit "
            f"{TORQUE_LIMITS[col]:.0f} N m (mostly {_PART_WORDS[biggest]}); write slower "
            "(--speed) or smaller (--size)",
            *needs,
            peak,
        )
    return peak


#: How a refusal names the largest part of the peak torque (the parts of
#: :data:`dmpjoin.robot.torque_budget.SUMMED`).
_PART_WORDS = {
    "gravity": "holding the arm up",
    "coriolis": "the arm's Coriolis and centrifugal forces",
    "damping": "the joints' damping",
    "contact": "the pen pressing on the surface",
    "tip": "accelerating the pen tip along the path",
    "turn": "turning the pen",
    "jdot": "the arm's own motion bending the tip's path",
    "null": "the redundant joint's own motion",
}


def simulate_panda(
    t: ArrayLike,
    xy_mm: ArrayLike,
    pen: ArrayLike,
    *,
    surface: Surface | str = "table",
    size_mm: float | None = None,
    origin_mm: Sequence[float] = (0.0, 0.0),
    fit: bool = True,
    hold: PenHold | None = None,
    segment_times: ArrayLike | None = None,
    control_rate_hz: float = 1000.0,
    physics_substeps: int = 2,
    bandwidth_hz: float = 25.0,
    damping_ratio: float = 1.0,
    press_mm: float = 0.3,
    lift_mm: float = 5.0,
    lift_time_s: float = 0.12,
    ink_threshold_mm: float = 0.02,
    lead_in_s: float = 0.4,
    lead_out_s: float = 0.4,
    ik_every: int = 4,
) -> RobotRun:
    """Simulate the pen-holding Panda writing a timed pen path on a surface.

    Parameters
    ----------
    t, xy_mm, pen : arrays of shape (n,), (n, 2), (n,)
        The pen path (seconds, millimetres, 1 = down), as for
        :func:`dmpjoin.robot.simulate_writing`.
    surface : Surface or {"table", "whiteboard"}, default="table"
    size_mm : float, optional
        Longer side of the placed text; default its own size (shrunk to fit if ``fit``).
    origin_mm : sequence of 2 float, default=(0, 0)
        Surface coordinates of the text's centre.
    fit : bool, default=True
    hold : PenHold, optional
        How the pen is held (default :func:`~dmpjoin.robot.pen_hold.default_hold` of the
        surface).
    segment_times : array, optional
        Times at which the pen's orientation primitive is split (the letters' junctions);
        default: the starts of the pen-down strokes.
    control_rate_hz : float, default=1000.0
        Torque update rate, at least 1 kHz.
    physics_substeps : int, default=2
    bandwidth_hz, damping_ratio : float
        Error dynamics of the computed-torque controller.
    press_mm : float, default=0.3
        While writing, the holder's rest tip point (site ``tip``) lies this far below the
        surface, so the pen's spring is compressed beyond its 1.5 N preload; the contact
        force is reported in ``contact_force_n``.  At 0.2 mm the pen hopped for a
        millisecond twice on "dmp" (the contact force fell to 0): while the tip slides,
        MuJoCo's soft friction cone raises the normal force, pushing the pen up into its
        holder until the contact's penetration runs out and it lets go; 0.3 mm leaves room.
    lift_mm, lift_time_s : float
        Pen lift height above the surface and ramp duration.
    ink_threshold_mm : float, default=0.02
        Height of the tip sphere above the surface at or below which it leaves ink.
    lead_in_s, lead_out_s : float, default=0.4
    ik_every : int, default=4
        Solve the inverse kinematics on every ``ik_every``-th control sample; a clamped
        cubic spline through the solutions is the joint reference (its first and second
        derivatives the feed-forward), so the reference is C² and starts and ends at rest.

    Returns
    -------
    RobotRun
        With ``arm="panda"``, ``surface``, torques, contact force and orientation error.

    Raises
    ------
    UnreachableError
        The surface or the text is out of reach (checked before any simulation).
    InvalidParameterError, ShapeMismatchError, NonFiniteError, NonIncreasingTimeError
        Bad options or path arrays.
    MissingDependencyError
        MuJoCo or mink missing.
    """
    times, points, pen_down = validate_path(t, xy_mm, pen)
    options = check_run_options(
        control_rate_hz=control_rate_hz, min_rate_hz=1000.0, physics_substeps=physics_substeps,
        ink_threshold_mm=ink_threshold_mm, lift_mm=lift_mm, press_mm=press_mm,
        lift_time_s=lift_time_s, lead_in_s=lead_in_s, lead_out_s=lead_out_s, max_press_mm=1.5,
    )  # fmt: skip
    threshold, press = options.ink_threshold_mm, options.press_mm
    rate = options.control_rate_hz
    bandwidth = check_positive("bandwidth_hz", bandwidth_hz)
    zeta = check_positive("damping_ratio", damping_ratio)
    if not isinstance(ik_every, int | np.integer) or not 1 <= ik_every <= 10:
        raise InvalidParameterError(f"ik_every must be an integer in [1, 10], got {ik_every!r}")
    place = make_surface(surface) if isinstance(surface, str) else surface
    if not isinstance(place, Surface):
        raise TypeError(f"surface must be a Surface or a kind name, got {surface!r}")
    hold = hold or default_hold(place.kind)

    xml = panda_xml(place)
    dt = 1.0 / rate
    model = load_panda(xml, timestep=dt / physics_substeps)
    ik = PenIK(model, posture=HOME_Q_WHITEBOARD if place.kind == "whiteboard" else HOME_Q)
    placement = place_on_surface(points, place, ik, size_mm=size_mm, origin_mm=origin_mm,
                                 fit=fit, hold=hold)  # fmt: skip
    uv_input = placement.to_world_mm(points)

    # C² reference (the path's own acceleration, see control_grid), still lead-in and -out.
    tc, uv_ref, down = control_grid(
        times, uv_input, pen_down, rate_hz=rate, lead_in_s=options.lead_in_s,
        lead_out_s=options.lead_out_s, interpolation="c2",
    )  # fmt: skip
    n = len(tc)
    dt = float(tc[1] - tc[0])
    model.opt.timestep = dt / physics_substeps
    # The sprung pen extends 0.5 mm beyond the rest tip when free, so it touches down before
    # each stroke starts and lifts off after it ends.
    z_ref, _ = pen_reference(
        tc, down, -press, options.lift_mm, options.lift_time_s, threshold + 1.0
    )

    from dmpjoin.robot.pen_pose import orientation_reference

    clock = time.perf_counter()
    quats, source = orientation_reference(tc, uv_ref, down, place.frame, hold, segment_times)
    positions = place.to_world_m(uv_ref, z_ref + TIP_RADIUS_M * 1000.0)
    q0 = ik.solve(positions[0], quats[0])
    # IK on every ik_every-th sample; a C² cubic spline through its answers gives the joint
    # reference, velocity and acceleration on the control grid.
    coarse = np.unique(np.append(np.arange(0, n, ik_every), n - 1))
    q_coarse, pos_err, ori_err = ik.follow(tc[coarse], positions[coarse], quats[coarse], q0)
    _check_followed(tc[coarse], pos_err, ori_err, q_coarse)
    from scipy.interpolate import CubicSpline

    spline = CubicSpline(tc[coarse], q_coarse, axis=0, bc_type="clamped")
    q_ref, qd_ref, qdd_ref = spline(tc), spline(tc, 1), spline(tc, 2)
    peak = _check_limits(model, tc, q_ref, qd_ref, qdd_ref)
    ik_time = time.perf_counter() - clock

    clock = time.perf_counter()
    result = run_computed_torque(
        model, q_ref, qd_ref, qdd_ref,
        substeps=int(physics_substeps), bandwidth_hz=bandwidth, damping_ratio=zeta,
    )  # fmt: skip
    wall = time.perf_counter() - clock
    local = place.to_surface_mm(result.tip_m)
    local[:, 2] -= TIP_RADIUS_M * 1000.0
    ink = local[:, 2] <= threshold
    settings = PandaSettings(
        control_rate_hz=1.0 / dt,
        physics_substeps=int(physics_substeps),
        bandwidth_hz=bandwidth,
        damping_ratio=zeta,
        press_mm=press,
        lift_mm=options.lift_mm,
        lift_time_s=options.lift_time_s,
        ink_threshold_mm=threshold,
        lead_in_s=options.lead_in_s,
        lead_out_s=options.lead_out_s,
        pen_hold=hold.as_dict(),
        orientation_source=source,
    )
    return RobotRun(
        t=tc,
        q=result.q,
        qd=result.qd,
        q_ref=q_ref,
        qd_ref=qd_ref,
        tip_ref_mm=uv_ref,
        tip_mm=local,
        pen_ref=down,
        ink=ink,
        joint_names=JOINT_NAMES,
        placement=placement,
        settings=settings,
        wall_time_s=wall,
        ik_time_s=ik_time,
        model_xml=xml,
        arm="panda",
        surface=place,
        tau=result.tau,
        contact_force_n=result.contact_force_n,
        orientation_error_deg=np.degrees(quaternion_angle(result.tip_quat, quats)),
        velocity_limits=tuple(float(v) for v in VELOCITY_LIMITS),
        torque_limits=tuple(float(v) for v in TORQUE_LIMITS),
        reference_torque_peak=peak,
    )
