"""The 7-joint arm's targets (issue 19) on "dmp": both surfaces, built-in speed and 2x.

Run: ``MUJOCO_GL=egl python bench/bench_robot_arm.py [TEXT] [--pivot-mm MM|none]``.
Prints, per surface and speed, the tracking error while the pen is down, the pen's
orientation error against its primitive, the peak joint velocity and torque as fractions
of Franka's published limits, the contact force while drawing and the wall time of the
simulation (no rendering); then, per joint, the peak velocity and torque fractions.  A
speed the arm cannot follow within the limits is refused before simulating, and the line
says why.  The tip's peak path acceleration is printed too (Franka publishes 13 m/s² as
the Cartesian limit).  Last, per surface and speed, what makes up the torque at the
reference's peak (joint and time named), each part as a signed fraction of that joint's
limit (:func:`dmpjoin.robot.torque_budget.torque_parts`): gravity, Coriolis, damping,
contact, the tip's acceleration, the pen's turning, J̇q̇, the redundant joint's own
motion, and the shares of the motors' armature and of the pen in them.
"""

from __future__ import annotations

import argparse
import time
from dataclasses import replace

import numpy as np
from scipy.interpolate import CubicSpline

from dmpjoin.handwriting import write
from dmpjoin.robot.errors import LimitsExceededError, UnreachableError
from dmpjoin.robot.panda_sim import simulate_panda
from dmpjoin.robot.pen_hold import PenHold, default_hold
from dmpjoin.robot.surfaces import SURFACE_KINDS
from dmpjoin.robot.torque_budget import SHARES, SUMMED

#: Column order of the torque breakdown.
PARTS = (*SUMMED, *SHARES)


def main(text: str = "dmp", pivot_mm: float | None = PenHold().pivot_mm) -> None:
    holds = {kind: replace(default_hold(kind), pivot_mm=pivot_mm) for kind in SURFACE_KINDS}
    for kind, hold in holds.items():
        print(f"pen hold on the {kind}: {hold.as_dict()}")
    peaks: list[tuple[str, float, dict[str, float]]] = []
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
                run = simulate_panda(
                    t, xy, pen, surface=surface, segment_times=junctions, hold=holds[surface]
                )
            except UnreachableError as error:
                print(f"{surface:<11} {factor:>4.0f}x  refused: {error} (path {peak:.0f} m/s2)")
                if isinstance(error, LimitsExceededError):
                    peaks.append((surface, factor, error.torque_parts))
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
            peaks.append((surface, factor, run.reference_torque_peak))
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
    print("\nreference's peak torque, parts as signed fractions of that joint's limit:")
    print("surface     speed joint   t_s   " + " ".join(f"{p:>8}" for p in ("total", *PARTS))
          + "  tip_m/s2 turn_rad/s2")  # fmt: skip
    for surface, factor, budget in peaks:
        print(
            f"{surface:<11} {factor:>4.0f}x {budget['joint']:>5.0f} {budget['t']:6.3f} "
            + " ".join(f"{budget[p]:+8.2f}" for p in ("total", *PARTS))
            + f"  {budget['tip_acceleration']:8.1f} {budget['turn_acceleration']:11.1f}"
        )


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("text", nargs="?", default="dmp")
    parser.add_argument(
        "--pivot-mm", default=None, help="PenHold.pivot_mm (a number, or 'none' for a fixed pen)"
    )
    args = parser.parse_args()
    pivot = PenHold().pivot_mm
    if args.pivot_mm is not None:
        pivot = None if args.pivot_mm.lower() == "none" else float(args.pivot_mm)
    main(args.text, pivot)
