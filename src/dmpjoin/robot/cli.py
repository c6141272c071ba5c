"""``dmpjoin robot "TEXT" -o DIR``: the simulated arm writes handwritten text (CLI plug-in)."""

from __future__ import annotations

import argparse
import math
from pathlib import Path
from typing import Any

import numpy as np


def _pair(text: str) -> tuple[float, float]:
    try:
        values = [float(v) for v in text.split(",")]
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected X,Y in mm, got {text!r}") from None
    if len(values) != 2:
        raise argparse.ArgumentTypeError(f"expected X,Y in mm, got {text!r}")
    return values[0], values[1]


def _triple(text: str) -> tuple[float, float, float]:
    try:
        values = [float(v) for v in text.split(",")]
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected X,Y,Z in mm, got {text!r}") from None
    if len(values) != 3:
        raise argparse.ArgumentTypeError(f"expected X,Y,Z in mm, got {text!r}")
    return values[0], values[1], values[2]


def write_with_robot(
    text: str,
    outdir: str | Path,
    *,
    method: str = "overlap",
    letters: str | None = None,
    x_height: float = 10.0,
    speed: float | None = None,
    width: float = 180.0,
    size_mm: float | None = None,
    origin: tuple[float, float] | None = None,
    frames: bool = True,
    gif: bool = True,
    progress: bool | None = None,
    arm: str = "panda",
    surface: str = "table",
    surface_at: tuple[float, float, float] | None = None,
    surface_size: tuple[float, float] | None = None,
    mp4: bool = True,
    compare_joining: bool = False,
) -> dict[str, Path]:
    """Write ``text`` as handwriting, then have the simulated arm draw it.

    ``arm="panda"`` (default) is the 7-joint arm on ``surface`` (``"table"`` or
    ``"whiteboard"``, centred at ``surface_at`` mm with ``surface_size`` mm, ``origin`` then
    in surface coordinates); ``arm="planar"`` the 3-joint planar arm on its table.
    Returns the paths written (joint CSV, tracking JSON, frames, GIF, MP4 for the 7-joint
    arm, and the joint velocity plot with the junctions of the commanded handwriting
    marked).  ``compare_joining`` also runs the other joining method and writes
    ``joining.png``: per method, the written word beside the joint velocities with the
    junctions marked (the paper's Fig. 5 F/G analogue).
    """
    from ..errors import InvalidParameterError
    from ..handwriting import write
    from . import simulate_writing, write_robot_outputs

    if arm not in ("panda", "planar"):
        raise InvalidParameterError(f"arm must be 'panda' or 'planar', got {arm!r}")
    if arm == "panda":
        from ._mujoco import import_mujoco
        from .pen_ik import import_mink
        from .surfaces import make_surface

        import_mujoco()
        import_mink()
        place = make_surface(surface, centre_mm=surface_at, size_mm=surface_size)

    if method not in ("overlap", "simple"):
        raise InvalidParameterError(f"method must be 'overlap' or 'simple', got {method!r}")

    def simulate(joining: str) -> tuple[Any, np.ndarray]:
        handwriting = write(
            text,
            letters,
            "simple" if joining == "simple" else "overlap",
            x_height=x_height,
            speed=speed,
            width=width,
        )
        t, xy, pen = handwriting.timed_path()
        junctions = np.concatenate([s.junction_times for s in handwriting.strokes] or [np.zeros(0)])
        if arm == "panda":
            from .panda_sim import simulate_panda

            return simulate_panda(
                t,
                xy,
                pen,
                surface=place,
                size_mm=size_mm,
                origin_mm=(0.0, 0.0) if origin is None else origin,
                segment_times=junctions if junctions.size else None,
            ), junctions
        return simulate_writing(
            t, xy, pen, size_mm=size_mm, origin=origin, progress=progress
        ), junctions

    run, junctions = simulate(method)
    # the run keeps the path's clock (it starts lead_in_s before the first sample)
    paths = write_robot_outputs(
        run,
        outdir,
        frames=frames,
        gif=gif,
        mp4=mp4 and gif and arm == "panda",
        junction_times=junctions,
        progress=progress,
    )
    if compare_joining:
        from .media import save_joining_figure

        other = "simple" if method == "overlap" else "overlap"
        other_run, other_junctions = simulate(other)
        paths["joining"] = save_joining_figure(
            [(method, run, junctions), (other, other_run, other_junctions)][:: 1 if method ==
             "overlap" else -1],
            Path(outdir) / "joining.png",
        )  # fmt: skip
    summary = run.tracking_summary()
    print(
        f"{text!r} ({method}) by the {arm} arm: tracking error mean "
        f"{summary['mean_error_mm']:.3f} mm, max {summary['max_error_mm']:.3f} mm while the "
        "pen is down"
    )
    limits = run.limits_summary()
    if limits:
        force = limits["contact_force_n"] or {"mean": math.nan, "min": math.nan, "max": math.nan}
        print(
            f"peak joint velocity {limits['peak_velocity_fraction']:.2f} and torque "
            f"{limits['peak_torque_fraction']:.2f} of the limits; pen force "
            f"{force['mean']:.2f} N ({force['min']:.2f}-{force['max']:.2f}); pen orientation "
            f"within {limits['orientation_error_deg']['max']:.3f} deg of its primitive"
        )
    for name, path in paths.items():
        print(f"{path}  ({name})")
    return paths


def _robot(args: argparse.Namespace) -> int:
    if not args.text.strip():
        from ..errors import InvalidParameterError

        raise InvalidParameterError("nothing to write: the text is empty")
    write_with_robot(
        args.text,
        args.output,
        method=args.method,
        letters=args.letters,
        x_height=args.x_height,
        speed=args.speed,
        width=args.width,
        size_mm=args.size,
        origin=args.origin,
        frames=not args.no_frames,
        gif=not args.no_gif,
        arm=args.arm,
        surface=args.surface,
        surface_at=args.surface_at,
        surface_size=args.surface_size,
        mp4=not args.no_mp4,
        compare_joining=args.compare_joining,
    )
    return 0


def register(subparsers: Any) -> None:
    """Add ``dmpjoin robot``."""
    p = subparsers.add_parser(
        "robot",
        help="write text with the simulated arm (needs the robot extra)",
        description="Write TEXT as handwriting and simulate an arm drawing it in MuJoCo (a "
        "7-joint Franka Emika Panda by default, or the 3-joint planar arm): "
        "joints.csv, tracking.json, frames/, writing.gif, joint_velocities.png.",
    )
    p.add_argument("--arm", choices=("panda", "planar"), default="panda",
                   help="panda (7 joints, default) or planar (3 joints)")  # fmt: skip
    p.add_argument("--surface", choices=("table", "whiteboard"), default="table",
                   help="the 7-joint arm's writing surface (default table)")  # fmt: skip
    p.add_argument("--surface-at", type=_triple, default=None,
                   help="centre of the surface's face X,Y,Z (mm, world frame)")  # fmt: skip
    p.add_argument("--surface-size", type=_pair, default=None,
                   help="surface width,height (mm)")  # fmt: skip
    p.add_argument("text", help="the text to write")
    p.add_argument("-o", "--output", required=True, help="output directory")
    p.add_argument("--method", choices=("overlap", "simple"), default="overlap")
    p.add_argument("--letters", default=None, help="letter set JSON (default: built in)")
    p.add_argument("--x-height", type=float, default=10.0, help="x-height in mm (default 10)")
    p.add_argument("--speed", type=float, default=None, help="writing speed in mm/s")
    p.add_argument("--width", type=float, default=180.0, help="line width in mm (default 180)")
    p.add_argument(
        "--size",
        type=float,
        default=None,
        help="scale the text so its larger side is this long (mm)",
    )
    p.add_argument(
        "--origin",
        type=_pair,
        default=None,
        help="text centre X,Y (mm): on the planar arm's table, or U,V on the surface",
    )
    p.add_argument("--no-frames", action="store_true", help="skip the PNG frames")
    p.add_argument("--no-gif", action="store_true", help="skip the animated GIF")
    p.add_argument(
        "--no-mp4", action="store_true", help="skip the MP4 (7-joint arm; --no-gif skips it too)"
    )
    p.add_argument(
        "--compare-joining",
        action="store_true",
        help="also run the other joining method and write joining.png (word beside joint "
        "velocities, junctions marked, for overlap and simple joining)",
    )
    p.set_defaults(handler=_robot)
