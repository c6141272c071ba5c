"""The 7-joint arm's targets (issue 19) on "dmp": both surfaces, built-in speed and 2x.

Run: ``MUJOCO_GL=egl python bench/bench_robot_arm.py [TEXT]``.  Prints, per surface and
speed, the tracking error while the pen is down, the pen's orientation error against its
primitive, the peak joint velocity and torque as fractions of Franka's published limits,
the contact force while drawing and the wall time of the simulation (no rendering); then,
per joint, the peak velocity and torque fractions.  A speed the arm cannot follow within
the limits is refused before simulating, and the line says why.  The tip's peak path
acceleration is printed too (Franka publishes 13 m/s² as the Cartesian limit).
"""

from __future__ import annotations

import sys
import time

import numpy as np
from scipy.interpolate import CubicSpline

from dmpjoin.handwriting import write
from dmpjoin.robot.errors import LimitsExceededError, UnreachableError
from dmpjoin.robot.panda_sim import simulate_panda


def main(text: str = "dmp") -> None:
    print(
        "surface     speed  mean_mm  max_mm  orient_deg  vel_frac  torque_frac  "
        "force_N(min-max)  wall_s"
    )
    for surface in ("table", "whiteboard"):
        for factor in (1.0, 2.0):
            hw = write(text, None, "overlap", speed=150.0 * factor)
            t, xy, pen = hw.timed_path()
            spline = CubicSpline(t, xy, axis=0, bc_type="clamped")
            fine = np.linspace(t[0], t[-1], int((t[-1] - t[0]) * 1000) + 1)
            peak = float(np.linalg.norm(spline(fine, 2), axis=1).max()) / 1000.0
            junctions = np.concatenate([s.junction_times for s in hw.strokes])
            clock = time.perf_counter()
            try:
                run = simulate_panda(t, xy, pen, surface=surface, segment_times=junctions)
            except UnreachableError as error:
                print(f"{surface:<11} {factor:>4.0f}x  refused: {error} (path {peak:.0f} m/s2)")
                if isinstance(error, LimitsExceededError):
                    for name, needed in (
                        ("velocity", error.velocity_fraction),
                        ("torque", error.torque_fraction),
                    ):
                        print(
                            f"{'':>11}needs {name:>8} per joint: "
                            + " ".join(f"{v:.2f}" for v in needed)
                        )
                continue
            wall = time.perf_counter() - clock
            summary, limits = run.tracking_summary(), run.limits_summary()
            force = limits["contact_force_n"]
            print(
                f"{surface:<11} {factor:>4.0f}x  {summary['mean_error_mm']:7.3f}  "
                f"{summary['max_error_mm']:6.3f}  {limits['orientation_error_deg']['max']:10.4f}  "
                f"{limits['peak_velocity_fraction']:8.2f}  {limits['peak_torque_fraction']:11.2f}  "
                f"{force['min']:6.2f}-{force['max']:.2f}        {wall:6.1f}  (path {peak:.0f} m/s2)"
            )
            for name in ("velocity", "torque"):
                fractions = limits[f"peak_{name}_fraction_per_joint"]
                print(f"{'':>18}{name:>9} per joint: " + " ".join(f"{v:.2f}" for v in fractions))


if __name__ == "__main__":
    main(*sys.argv[1:2])
