"""The result of a simulated writing run: :class:`RobotRun`, its placement and settings."""

from __future__ import annotations

import math
import sys
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from dmpjoin.errors import ShapeMismatchError
from dmpjoin.robot.references import mask_runs

#: Tracking targets of the planar arm while the pen is down (drawn vs commanded, mm).
TARGET_MEAN_ERROR_MM = 0.5
TARGET_MAX_ERROR_MM = 2.0
#: Tracking targets of the 7-joint arm (issue 19), mm.
PANDA_TARGET_MEAN_ERROR_MM = 0.2
PANDA_TARGET_MAX_ERROR_MM = 1.0
#: Target on the pen's orientation against its primitive, degrees.
PANDA_TARGET_ORIENTATION_DEG = 1.0
#: Band the pen's contact force must stay in while it writes (N): it never lifts off
#: (> 1 N) and presses like a person's pen (< 5 N).
PANDA_CONTACT_FORCE_BAND_N = (1.0, 5.0)


def _readonly(array: np.ndarray) -> np.ndarray:
    array = np.array(array)
    array.setflags(write=False)
    return array


def use_progress(progress: bool | None) -> bool:
    if progress is None:
        return bool(getattr(sys.stderr, "isatty", lambda: False)())
    return bool(progress)


@dataclass(frozen=True)
class Placement:
    """How the input path was put on the table: ``world_mm = scale * xy_mm + offset_mm``.

    Parameters
    ----------
    scale : float
        Table millimetres per input millimetre.
    offset_mm : tuple of float
        Translation, world frame, millimetres.
    fitted : bool
        True when the scale was reduced automatically to fit the workspace.
    """

    scale: float
    offset_mm: tuple[float, float]
    fitted: bool = False

    def to_world_mm(self, xy_mm: ArrayLike) -> np.ndarray:
        """Map input-frame points (n, 2) to the table (world frame, mm)."""
        return self.scale * np.asarray(xy_mm, dtype=float) + np.asarray(self.offset_mm)


@dataclass(frozen=True)
class SimulationSettings:
    """Options a simulation ran with (recorded in every :class:`RobotRun`).

    Parameters
    ----------
    control_rate_hz : float
        Rate at which references are sent to the servos (actual rate of the uniform grid).
    physics_substeps : int
        MuJoCo steps per control period.
    bandwidth_hz, pen_bandwidth_hz, damping_ratio : float
        Servo design (see :func:`dmpjoin.robot.model.set_servo_gains`).
    acceleration_feedforward : bool
        Whether the reference acceleration was fed forward too.
    kp, kv : tuple of float
        Resulting position and velocity gains per joint of :data:`JOINT_NAMES`.
    lift_mm : float
        Pen height above the table during pen-up travel.
    press_mm : float
        How far below the table top the pen-down reference lies (contact holds the tip on
        the surface, so this sets the pen pressure).
    lift_time_s : float
        Duration of a full lift or lowering ramp.
    ink_threshold_mm : float
        Tip height at or below which the pen leaves ink.
    lead_in_s, lead_out_s : float
        Still time before the first and after the last input sample.
    ik_tol_mm : float
        IK stopping criterion.
    """

    control_rate_hz: float
    physics_substeps: int
    bandwidth_hz: float
    pen_bandwidth_hz: float
    damping_ratio: float
    acceleration_feedforward: bool
    kp: tuple[float, ...]
    kv: tuple[float, ...]
    lift_mm: float
    press_mm: float
    lift_time_s: float
    ink_threshold_mm: float
    lead_in_s: float
    lead_out_s: float
    ik_tol_mm: float

    @property
    def physics_timestep_s(self) -> float:
        """MuJoCo's time step."""
        return 1.0 / (self.control_rate_hz * self.physics_substeps)

    def as_dict(self) -> dict[str, Any]:
        """Plain JSON-ready dictionary, with the physics time step added."""
        out = asdict(self)
        out["kp"] = list(self.kp)
        out["kv"] = list(self.kv)
        out["physics_timestep_s"] = self.physics_timestep_s
        out["controller"] = (
            "joint PD with velocity"
            + (" and acceleration" if self.acceleration_feedforward else "")
            + " feed-forward, zero-order hold"
        )
        out["integrator"] = "MuJoCo implicitfast"
        return out


@dataclass(frozen=True)
class PandaSettings:
    """Options a 7-joint run used (see :func:`dmpjoin.robot.panda_sim.simulate_panda`)."""

    control_rate_hz: float
    physics_substeps: int
    bandwidth_hz: float
    damping_ratio: float
    press_mm: float
    lift_mm: float
    lift_time_s: float
    ink_threshold_mm: float
    lead_in_s: float
    lead_out_s: float
    pen_hold: dict[str, Any]
    orientation_source: str

    @property
    def physics_timestep_s(self) -> float:
        """MuJoCo's time step."""
        return 1.0 / (self.control_rate_hz * self.physics_substeps)

    def as_dict(self) -> dict[str, Any]:
        """Plain JSON-ready dictionary, with the physics time step and controller added."""
        out = asdict(self)
        out["physics_timestep_s"] = self.physics_timestep_s
        out["controller"] = (
            "computed torque (mj_mulM inertia, qfrc_bias gravity and Coriolis, joint "
            "damping, pen spring) with joint PD feedback; the pen presses through its "
            "spring; zero-order hold"
        )
        out["ik"] = "mink FrameTask (tip site, 6-D) + PostureTask; DAQP"
        out["integrator"] = "MuJoCo implicitfast"
        return out


@dataclass(frozen=True)
class RobotRun:
    """Result of :func:`simulate_writing`: the arm's motion and what it drew.

    All arrays are time-first and read-only; ``n`` is the number of control samples.
    Positions on the table are in the world frame, millimetres (``placement`` maps the
    input path there: ``world_mm = scale * input_mm + offset_mm``).

    Parameters
    ----------
    t : array of shape (n,)
        Time, seconds, on the clock of the input path (the lead-in starts before ``t[0]``
        of the input, so it may be negative).
    q, qd : array of shape (n, 4)
        Joint positions and velocities (rad, rad/s; the pen lift in m, m/s), columns in
        the order of ``joint_names``, sampled at the start of each control period.
    q_ref, qd_ref : array of shape (n, 4)
        Commanded joint positions and velocities (the velocity feed-forward).
    tip_ref_mm : array of shape (n, 2)
        Commanded pen-tip path on the table.
    tip_mm : array of shape (n, 3)
        Actual pen-tip position (x, y, height above the table).
    pen_ref : array of bool, shape (n,)
        Commanded pen state (True = down, drawing).
    ink : array of bool, shape (n,)
        Whether the pen touched the table (left ink) at each sample.
    joint_names : tuple of str
        Column names of the joint arrays.
    placement : Placement
        Mapping from the input path to the table (or the surface).
    settings : SimulationSettings or PandaSettings
        Options used.
    wall_time_s : float
        Wall-clock seconds spent in the physics loop.
    ik_time_s : float
        Wall-clock seconds spent in inverse kinematics.
    model_xml : str
        The MJCF the run used (for rendering).
    arm : {"planar", "panda"}
        Which arm ran.
    surface : Surface, optional
        The 7-joint arm's writing surface; positions are then ``(u, v)`` on it and the
        height is along its normal (:mod:`dmpjoin.robot.surfaces`).
    tau : array of shape (n, n_joints), optional
        Commanded joint torques (N m).
    contact_force_n : array of shape (n,), optional
        Normal force between pen and surface.
    orientation_error_deg : array of shape (n,), optional
        Angle between the pen's orientation and its primitive's.
    velocity_limits, torque_limits : tuple of float, optional
        The arm's published limits, one per joint.
    reference_torque_peak : dict of str to float, optional
        What makes up the torque the 7-joint arm's reference needs at its peak, as checked
        before simulating (:meth:`dmpjoin.robot.torque_budget.TorqueParts.at`, with
        ``joint`` 1-7).
    """

    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    q_ref: np.ndarray
    qd_ref: np.ndarray
    tip_ref_mm: np.ndarray
    tip_mm: np.ndarray
    pen_ref: np.ndarray
    ink: np.ndarray
    joint_names: tuple[str, ...]
    placement: Placement
    settings: SimulationSettings | PandaSettings
    wall_time_s: float = field(default=0.0, compare=False)
    ik_time_s: float = field(default=0.0, compare=False)
    model_xml: str = field(default="", repr=False, compare=False)
    arm: str = "planar"
    surface: Any = None
    tau: np.ndarray | None = field(default=None, repr=False)
    contact_force_n: np.ndarray | None = field(default=None, repr=False)
    orientation_error_deg: np.ndarray | None = field(default=None, repr=False)
    velocity_limits: tuple[float, ...] | None = None
    torque_limits: tuple[float, ...] | None = None
    reference_torque_peak: dict[str, float] = field(default_factory=dict, compare=False)

    def __post_init__(self) -> None:
        n = len(np.asarray(self.t))
        optional = ("tau", "contact_force_n", "orientation_error_deg")
        names = ("t", "q", "qd", "q_ref", "qd_ref", "tip_ref_mm", "tip_mm", "pen_ref", "ink")
        for name in names + optional:
            if getattr(self, name) is None:
                continue
            value = _readonly(getattr(self, name))
            if value.shape[0] != n:
                raise ShapeMismatchError(f"RobotRun.{name} has {value.shape[0]} rows, t has {n}")
            object.__setattr__(self, name, value)

    @property
    def n_samples(self) -> int:
        """Number of control samples."""
        return len(self.t)

    @property
    def duration_s(self) -> float:
        """Simulated time, seconds."""
        return float(self.t[-1] - self.t[0])

    @property
    def tracking_error_mm(self) -> np.ndarray:
        """Planar distance between the actual and the commanded tip, array of shape (n,)."""
        diff = self.tip_mm[:, :2] - self.tip_ref_mm
        return np.asarray(np.hypot(diff[:, 0], diff[:, 1]))

    @property
    def joint_error(self) -> np.ndarray:
        """``q - q_ref``, array of shape (n, 4)."""
        return np.asarray(self.q - self.q_ref)

    @property
    def drawing(self) -> np.ndarray:
        """Samples where the pen is commanded down and left ink, array of bool (n,)."""
        return np.asarray(self.pen_ref & self.ink)

    @property
    def mean_error_mm(self) -> float:
        """Mean drawn-vs-commanded error over :attr:`drawing` samples (NaN if none)."""
        error = self.tracking_error_mm[self.drawing]
        return float(error.mean()) if error.size else math.nan

    @property
    def max_error_mm(self) -> float:
        """Largest drawn-vs-commanded error over :attr:`drawing` samples (NaN if none)."""
        error = self.tracking_error_mm[self.drawing]
        return float(error.max()) if error.size else math.nan

    @property
    def ink_coverage(self) -> float:
        """Fraction of pen-down samples that left ink (1.0 if there are none)."""
        n_down = int(np.count_nonzero(self.pen_ref))
        return float(np.count_nonzero(self.drawing) / n_down) if n_down else 1.0

    @property
    def stray_ink_mm(self) -> float:
        """Length of ink drawn while the pen was commanded up, mm."""
        stray = self.ink & ~self.pen_ref
        both = stray[1:] & stray[:-1]
        steps = np.diff(self.tip_mm[:, :2], axis=0)
        return float(np.hypot(steps[both, 0], steps[both, 1]).sum())

    @property
    def pen_down_times(self) -> np.ndarray:
        """Times at which commanded strokes start, array of shape (n_strokes,)."""
        starts, _ = mask_runs(self.pen_ref)
        return np.asarray(self.t[starts])

    @property
    def pen_up_times(self) -> np.ndarray:
        """Times at which commanded strokes end, array of shape (n_strokes,)."""
        _, ends = mask_runs(self.pen_ref)
        return np.asarray(self.t[ends])

    def ink_strokes_mm(self) -> list[np.ndarray]:
        """The drawn ink trace as polylines.

        Returns
        -------
        list of array of shape (n_points, 2)
            One polyline per contiguous run of ink samples, world frame, mm.
        """
        starts, ends = mask_runs(self.ink)
        return [self.tip_mm[a : b + 1, :2].copy() for a, b in zip(starts, ends, strict=True)]

    def tracking_summary(self) -> dict[str, Any]:
        """Tracking statistics while the pen is down, JSON-ready.

        Returns
        -------
        dict
            ``mean_error_mm``, ``max_error_mm``, ``rms_error_mm`` and ``p95_error_mm``
            (planar drawn-vs-commanded distance over samples where the pen is commanded
            down and left ink), ``ink_coverage``, ``stray_ink_mm``, sample counts, the
            targets and whether they are met.
        """
        error = self.tracking_error_mm[self.drawing]
        has = bool(error.size)
        mean = float(error.mean()) if has else None
        peak = float(error.max()) if has else None
        target_mean, target_max = self.targets_mm
        return {
            "mean_error_mm": mean,
            "max_error_mm": peak,
            "rms_error_mm": float(np.sqrt(np.mean(error**2))) if has else None,
            "p95_error_mm": float(np.percentile(error, 95)) if has else None,
            "n_samples": self.n_samples,
            "n_pen_down_samples": int(np.count_nonzero(self.pen_ref)),
            "n_drawing_samples": int(error.size),
            "ink_coverage": self.ink_coverage,
            "stray_ink_mm": self.stray_ink_mm,
            "n_strokes": len(self.pen_down_times),
            "target_mean_error_mm": target_mean,
            "target_max_error_mm": target_max,
            "meets_targets": bool(
                has
                and mean is not None
                and peak is not None
                and mean <= target_mean
                and peak <= target_max
            ),
        }

    @property
    def targets_mm(self) -> tuple[float, float]:
        """The arm's tracking targets (mean, max) while the pen is down, mm."""
        if self.arm == "planar":
            return TARGET_MEAN_ERROR_MM, TARGET_MAX_ERROR_MM
        return PANDA_TARGET_MEAN_ERROR_MM, PANDA_TARGET_MAX_ERROR_MM

    def limits_summary(self) -> dict[str, Any]:
        """Peak joint velocity and torque as fractions of the published limits, contact
        force while drawing, and orientation error (7-joint arm; empty for the planar one).

        Returns
        -------
        dict
            ``peak_velocity_fraction``, ``peak_torque_fraction`` (max over time of
            ``|value| / limit``, per joint and overall), ``contact_force_n`` (``mean``,
            ``min``, ``max`` over drawing samples, the ``band`` of
            :data:`PANDA_CONTACT_FORCE_BAND_N` and whether it stayed ``in_band``),
            ``orientation_error_deg`` (``mean``,
            ``max`` over the whole run) and whether the targets are met.
        """
        out: dict[str, Any] = {}
        if self.velocity_limits is not None:
            fraction = np.max(np.abs(self.qd) / np.asarray(self.velocity_limits), axis=0)
            out["peak_velocity_fraction"] = float(fraction.max())
            out["peak_velocity_fraction_per_joint"] = fraction.tolist()
        if self.torque_limits is not None and self.tau is not None:
            fraction = np.max(np.abs(self.tau) / np.asarray(self.torque_limits), axis=0)
            out["peak_torque_fraction"] = float(fraction.max())
            out["peak_torque_fraction_per_joint"] = fraction.tolist()
        if self.contact_force_n is not None:
            force = self.contact_force_n[self.drawing]
            low, high = PANDA_CONTACT_FORCE_BAND_N
            out["contact_force_n"] = (
                {
                    "mean": float(force.mean()),
                    "min": float(force.min()),
                    "max": float(force.max()),
                    "band": [low, high],
                    "in_band": bool(low <= force.min() and force.max() <= high),
                }
                if force.size
                else None
            )
        if self.orientation_error_deg is not None:
            out["orientation_error_deg"] = {
                "mean": float(self.orientation_error_deg.mean()),
                "max": float(self.orientation_error_deg.max()),
                "target_max": PANDA_TARGET_ORIENTATION_DEG,
            }
        return out
