"""How the arm holds the pen: a person's tilt, leaning toward the writing direction.

A right-handed writer's pen leans back from the paper's normal by a fairly constant tilt,
its top pointing along the line of writing and a little towards the writer, and turning a
few degrees as the strokes go up and down.  :class:`PenHold` states that rule with its
defaults:

* ``tilt_deg = 30``: angle between the pen's axis and the surface normal;
* ``lean_deg = 25``: azimuth of the pen's top in the surface plane, measured from the
  writing direction ``+u`` towards the writer (``-v``).  Each surface's default hold
  (:func:`default_hold`) takes its own: on the table 60° (the top over the writer's right
  shoulder), with which the arm writes at twice the built-in speed within Franka's limits
  (with the text 500 mm away: at 25° joint 3 needs 1.04 times its torque limit, at 45°
  0.99, at 60° 0.96, at 90° joint 1 1.09 times); on the whiteboard 25°: at 45° the pen's
  contact force stayed below 1 N for 25 ms at the built-in speed (0.00 N at its lowest);
* ``variation_deg = 8``: the azimuth turns by up to this much with the up/down component of
  the tip's velocity, smoothed over ``smoothing_s = 0.15`` s (a Gaussian of that standard
  deviation) and taken against the path's typical smoothed speed (its 90th percentile),
  softly saturated by ``tanh``;
* ``roll_deg = 180``: how the holder is turned about the pen's axis (a round pen writes the
  same at any roll, so this only chooses the arm's posture).  At 0 the inverse kinematics
  put the table's arm in a twisted posture (base turned 69°, upper arm turned back 51°)
  whose joint 5 needed 6.0 times its torque limit at twice the built-in speed; at 180 the
  arm writes from straight behind the pen (base turned 7°) and needs 1.3 times;
* ``pivot_mm = 550`` and ``glide_s = 0.15``: the hand glides along the line (the tip path
  smoothed by a Gaussian of standard deviation ``glide_s``), and within a letter the pen
  turns about a point ``pivot_mm`` up its axis above the gliding hand, as when the arm, not
  the fingers, moves a held pen: a tip ``d`` mm off the gliding point tilts the pen by
  about ``d / pivot_mm`` rad, its top moving ``1 - L / pivot_mm`` times as far as the tip
  at height ``L``.  On "dmp" (10 mm x-height) that turns the pen by at most 1.4° (1.7°
  at twice the speed).  A pen held at a fixed angle (``pivot_mm=None``) makes the wrist
  counter-rotate every acceleration of the arm; at twice the built-in speed that alone
  needs 1.4 times the torque the Panda has (see docs/robot.md).

:func:`pen_orientations` turns a tip path into the pen's orientation, a unit quaternion per
sample (scalar first).  The pen's frame is the tip site's: ``z`` along the pen towards the
tip, ``x`` in the plane of the pen and the normal, pointing away from the surface.  The
orientation is then learned as a pose primitive per letter and joined
(:mod:`dmpjoin.robot.pen_pose`), whose rollout the arm follows.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from dmpjoin.errors import InvalidParameterError


@dataclass(frozen=True)
class PenHold:
    """The pen-holding rule (see the module docstring for the meaning of each angle)."""

    tilt_deg: float = 30.0
    lean_deg: float = 25.0
    variation_deg: float = 8.0
    smoothing_s: float = 0.15
    roll_deg: float = 180.0
    pivot_mm: float | None = 550.0
    glide_s: float = 0.15

    def __post_init__(self) -> None:
        if not (5.0 <= self.tilt_deg <= 60.0):
            raise InvalidParameterError(f"tilt_deg must lie in [5, 60], got {self.tilt_deg!r}")
        if not (math.isfinite(self.lean_deg) and 0.0 <= self.variation_deg <= 30.0):
            raise InvalidParameterError("lean_deg must be finite, variation_deg in [0, 30]")
        if not math.isfinite(self.roll_deg):
            raise InvalidParameterError(f"roll_deg must be finite, got {self.roll_deg!r}")
        if not self.smoothing_s > 0:
            raise InvalidParameterError(f"smoothing_s must be positive, got {self.smoothing_s!r}")
        if self.pivot_mm is not None and not (math.isfinite(self.pivot_mm) and self.pivot_mm >= 50):
            raise InvalidParameterError(
                f"pivot_mm must be None or at least 50 mm, got {self.pivot_mm!r}"
            )
        if not (math.isfinite(self.glide_s) and self.glide_s > 0):
            raise InvalidParameterError(f"glide_s must be positive, got {self.glide_s!r}")

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready."""
        return asdict(self)


#: The lean each surface's default hold takes (:func:`default_hold`), degrees.
SURFACE_LEAN_DEG: dict[str, float] = {"table": 60.0, "whiteboard": 25.0}


def default_hold(kind: str) -> PenHold:
    """The hold the arm uses on a surface unless told otherwise: :class:`PenHold` with the
    surface's :data:`SURFACE_LEAN_DEG` (the module docstring says why each)."""
    return PenHold(lean_deg=SURFACE_LEAN_DEG.get(kind, PenHold.lean_deg))


def _smoothstep(u: np.ndarray) -> np.ndarray:
    """Quintic 0→1 ramp on [0, 1] with zero first and second derivatives at both ends."""
    return np.asarray(u**3 * (10.0 - 15.0 * u + 6.0 * u**2))


def matrices_to_quaternions(rotations: np.ndarray) -> np.ndarray:
    """Unit quaternions (w, x, y, z), w >= 0 first then sign-continuous, of rotations (n, 3, 3).

    Shepperd's method, vectorised: each row takes the largest of the four candidate
    denominators, so it is accurate for every rotation.
    """
    r = np.asarray(rotations, dtype=float)
    trace = r[:, 0, 0] + r[:, 1, 1] + r[:, 2, 2]
    candidates = np.stack([trace, r[:, 0, 0], r[:, 1, 1], r[:, 2, 2]], axis=1)
    pick = np.argmax(candidates, axis=1)
    q = np.empty((len(r), 4))
    for case in range(4):
        rows = pick == case
        m = r[rows]
        if case == 0:
            s = 2.0 * np.sqrt(1.0 + trace[rows])
            q[rows] = np.stack(
                [s / 4, (m[:, 2, 1] - m[:, 1, 2]) / s, (m[:, 0, 2] - m[:, 2, 0]) / s,
                 (m[:, 1, 0] - m[:, 0, 1]) / s], axis=1)  # fmt: skip
        elif case == 1:
            s = 2.0 * np.sqrt(1.0 + m[:, 0, 0] - m[:, 1, 1] - m[:, 2, 2])
            q[rows] = np.stack(
                [(m[:, 2, 1] - m[:, 1, 2]) / s, s / 4, (m[:, 0, 1] + m[:, 1, 0]) / s,
                 (m[:, 0, 2] + m[:, 2, 0]) / s], axis=1)  # fmt: skip
        elif case == 2:
            s = 2.0 * np.sqrt(1.0 + m[:, 1, 1] - m[:, 0, 0] - m[:, 2, 2])
            q[rows] = np.stack(
                [(m[:, 0, 2] - m[:, 2, 0]) / s, (m[:, 0, 1] + m[:, 1, 0]) / s, s / 4,
                 (m[:, 1, 2] + m[:, 2, 1]) / s], axis=1)  # fmt: skip
        else:
            s = 2.0 * np.sqrt(1.0 + m[:, 2, 2] - m[:, 0, 0] - m[:, 1, 1])
            q[rows] = np.stack(
                [(m[:, 1, 0] - m[:, 0, 1]) / s, (m[:, 0, 2] + m[:, 2, 0]) / s,
                 (m[:, 1, 2] + m[:, 2, 1]) / s, s / 4], axis=1)  # fmt: skip
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    if len(q):
        q[0] *= 1.0 if q[0, 0] >= 0 else -1.0
        flips = np.cumprod(np.where(np.sum(q[1:] * q[:-1], axis=1) < 0, -1.0, 1.0))
        q[1:] *= flips[:, None]
    return q


def quaternion_angle(a: ArrayLike, b: ArrayLike) -> np.ndarray:
    """Rotation angle (rad) between unit quaternions ``a`` and ``b`` (n, 4), sign-blind."""
    dot = np.abs(np.sum(np.asarray(a, float) * np.asarray(b, float), axis=-1))
    return np.asarray(2.0 * np.arccos(np.clip(dot, 0.0, 1.0)))


def pen_orientations(
    t: ArrayLike, uv_mm: ArrayLike, frame: ArrayLike, hold: PenHold | None = None
) -> np.ndarray:
    """The pen's orientation along a tip path, by the rule of :class:`PenHold`.

    Parameters
    ----------
    t : array of shape (n,)
        Uniform sample times, seconds.
    uv_mm : array of shape (n, 2)
        Tip path on the surface (pen-up travel included, so the orientation is continuous
        through every pen lift).
    frame : array of shape (3, 3)
        Rows ``u, v, n`` of the surface (:attr:`dmpjoin.robot.surfaces.Surface.frame`).
    hold : PenHold, optional

    Returns
    -------
    array of shape (n, 4)
        Unit quaternions of the tip site in the world, scalar first, sign-continuous.
    """
    from scipy.ndimage import gaussian_filter1d

    hold = hold or PenHold()
    times = np.asarray(t, dtype=float)
    uv = np.asarray(uv_mm, dtype=float)
    dt = float(times[1] - times[0])
    velocity = np.gradient(uv, dt, axis=0)
    sigma = hold.smoothing_s / dt
    smooth = gaussian_filter1d(velocity, sigma, axis=0, mode="nearest")
    speed = np.linalg.norm(smooth, axis=1)
    # The smoothed up/down velocity against the path's typical smoothed speed, softly
    # saturated into (-1, 1): slow, because the smoothing removes the loops' oscillation.
    typical = max(1e-9, float(np.percentile(speed, 90)))
    updown = np.tanh(smooth[:, 1] / typical)
    # Still before the first and after the last sample: fade in and out over 3 σ.
    span = min(3.0 * hold.smoothing_s, 0.5 * float(times[-1] - times[0]))
    rise = np.clip((times - times[0]) / span, 0.0, 1.0)
    fall = np.clip((times[-1] - times) / span, 0.0, 1.0)
    updown *= _smoothstep(rise) * _smoothstep(fall)
    azimuth = np.radians(hold.lean_deg + hold.variation_deg * updown)
    rows = np.asarray(frame, dtype=float)
    quats = _orientations(azimuth, rows, hold)
    if hold.pivot_mm is None:
        return quats
    glide = gaussian_filter1d(uv, hold.glide_s / dt, axis=0, mode="nearest")
    return _pivot(quats, uv - glide, rows, hold.pivot_mm)


def _pivot(
    quats: np.ndarray, offset_mm: np.ndarray, frame: np.ndarray, pivot_mm: float
) -> np.ndarray:
    """Turn each pen (quaternions (n, 4)) about the point ``pivot_mm`` up its axis so that
    its tip moves by ``offset_mm`` (n, 2, surface coordinates) while that point stays: the
    smallest rotation taking the axis ``top`` to ``pivot_mm * top - offset``."""
    from scipy.spatial.transform import Rotation

    pens = Rotation.from_quat(quats[:, [1, 2, 3, 0]])
    top = -pens.as_matrix()[:, :, 2]
    offset = offset_mm @ frame[:2]
    turned = pivot_mm * top - offset
    turned /= np.linalg.norm(turned, axis=1, keepdims=True)
    axis = np.cross(top, turned)
    sine = np.linalg.norm(axis, axis=1, keepdims=True)
    angle = np.arctan2(sine, np.sum(top * turned, axis=1, keepdims=True))
    rotvec = np.where(sine > 1e-15, axis / np.maximum(sine, 1e-300) * angle, 0.0)
    return matrices_to_quaternions((Rotation.from_rotvec(rotvec) * pens).as_matrix())


def nominal_orientation(frame: ArrayLike, hold: PenHold | None = None) -> np.ndarray:
    """The pen's orientation without variation (azimuth ``lean_deg``), shape (4,)."""
    hold = hold or PenHold()
    rows = np.asarray(frame, dtype=float)
    return _orientations(np.radians([hold.lean_deg]), rows, hold)[0]


def _orientations(azimuth: np.ndarray, frame: np.ndarray, hold: PenHold) -> np.ndarray:
    """Tip-site quaternions for lean azimuths (n,) at the hold's tilt and roll on a surface."""
    tilt = math.radians(hold.tilt_deg)
    u, v, n = frame
    lean = np.cos(azimuth)[:, None] * u - np.sin(azimuth)[:, None] * v
    top = math.cos(tilt) * n + math.sin(tilt) * lean  # unit vector from tip to the pen's top
    z = -top
    x = n - np.sum(n * z, axis=1, keepdims=True) * z
    x /= np.linalg.norm(x, axis=1, keepdims=True)
    y = np.cross(z, x)
    roll = math.radians(hold.roll_deg)  # the holder turned about the pen's axis
    x, y = math.cos(roll) * x + math.sin(roll) * y, math.cos(roll) * y - math.sin(roll) * x
    return matrices_to_quaternions(np.stack([x, y, z], axis=2))
