"""Write a :class:`~dmpjoin.robot.simulate.RobotRun` to a folder of files (all atomic)."""

from __future__ import annotations

import io
import json
import math
import os
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from dmpjoin._atomic import atomic_write_bytes, atomic_write_text
from dmpjoin.errors import InvalidParameterError
from dmpjoin.robot.render import (
    FrameRenderer,
    View,
    encode_gif,
    encode_png,
    frame_indices,
    save_joint_velocity_plot,
)
from dmpjoin.robot.run import RobotRun, use_progress

#: Identifies ``tracking.json`` files (with a ``version`` field beside it).
TRACKING_FORMAT = "dmpjoin.robot.tracking"


def joints_csv(run: RobotRun) -> str:
    """The joint trajectories as CSV text: ``t, q_<joint>..., qd_<joint>...``.

    Units: seconds; rad and rad/s for the revolute joints; m and m/s for ``pen_lift``.

    Parameters
    ----------
    run : RobotRun

    Returns
    -------
    str
    """
    header = ",".join(
        [
            "t",
            *(f"q_{name}" for name in run.joint_names),
            *(f"qd_{name}" for name in run.joint_names),
        ]
    )
    buffer = io.StringIO()
    np.savetxt(
        buffer,
        np.column_stack([run.t, run.q, run.qd]),
        delimiter=",",
        fmt="%.9g",
        header=header,
        comments="",
    )
    return buffer.getvalue()


def _jsonable(value: Any) -> Any:
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, dict):
        return {key: _jsonable(item) for key, item in value.items()}
    if isinstance(value, list | tuple):
        return [_jsonable(item) for item in value]
    return value


def tracking_report(run: RobotRun) -> dict[str, Any]:
    """Contents of ``tracking.json``: tracking statistics, settings, placement, timing.

    Parameters
    ----------
    run : RobotRun

    Returns
    -------
    dict
        JSON-ready (NaN and infinities become ``null``).
    """
    simulated = run.duration_s
    report: dict[str, Any] = {
        "format": TRACKING_FORMAT,
        "version": 1,
        "error_definition": (
            "planar distance between the simulated pen tip and the commanded tip path at "
            "the same control sample, over samples where the pen is commanded down and "
            "the tip touches the table (height <= ink_threshold_mm); millimetres on the table"
        ),
        **run.tracking_summary(),
        "arm": run.arm,
        "n_joints": sum(1 for name in run.joint_names if name != "pen_lift"),
        "surface": run.surface.as_dict() if run.surface is not None else "table",
        **run.limits_summary(),
        "joint_names": list(run.joint_names),
        "max_joint_error": {
            name: float(np.abs(run.joint_error[run.pen_ref, j]).max())
            if run.pen_ref.any()
            else None
            for j, name in enumerate(run.joint_names)
        },
        "settings": run.settings.as_dict(),
        "placement": {
            "scale": run.placement.scale,
            "offset_mm": list(run.placement.offset_mm),
            "fitted": run.placement.fitted,
            "world_mm": "scale * input_mm + offset_mm",
        },
        "timing": {
            "simulated_s": simulated,
            "physics_wall_s": run.wall_time_s,
            "ik_wall_s": run.ik_time_s,
            "realtime_factor": simulated / run.wall_time_s if run.wall_time_s > 0 else None,
        },
        "units": {
            "t": "s",
            "revolute joints": "rad, rad/s, N m",
            "pen_lift": "m, m/s (0 = tip on the table)",
            "errors": "mm",
        },
    }
    return dict(_jsonable(report))


def write_robot_outputs(
    run: RobotRun,
    outdir: str | os.PathLike[str],
    *,
    frames: bool = True,
    gif: bool = True,
    junction_times: ArrayLike | None = None,
    fps: float = 15.0,
    max_frames: int = 300,
    width: int = 640,
    height: int = 480,
    view: View = "closeup",
    png_every_s: float = 0.5,
    progress: bool | None = None,
    mp4: bool | None = None,
) -> dict[str, Path]:
    """Write a run's data and pictures into ``outdir``.

    Files: ``joints.csv`` (:func:`joints_csv`), ``tracking.json``
    (:func:`tracking_report`), ``joint_velocities.png`` (with pen changes and
    ``junction_times`` marked), and when asked ``writing.gif`` (the whole run at ``fps``)
    and ``frames/frame_NNNN.png`` (one rendered frame every ``png_every_s`` of simulated
    time, plus the last).  For the 7-joint arm (a run on a surface) the GIF and
    ``writing.mp4`` show the whole arm in perspective, the frames the ink straight on, and
    ``overview.png`` and ``ink_top.png`` are the last frame of each view.  Every file is
    written atomically.

    Parameters
    ----------
    run : RobotRun
    outdir : path-like
        Created if missing.
    frames : bool, default=True
        Write PNG frames.
    gif : bool, default=True
        Write the animated GIF.
    junction_times : array of shape (n_junctions,), optional
        Junction times to mark on the velocity plot.
    fps : float, default=15.0
        GIF frame rate (frames per simulated second).
    max_frames : int, default=300
        Cap on the GIF's frames (the rate is lowered for long runs).
    width, height : int, default=640, 480
        Frame size.
    view : {"closeup", "overview"}, default="closeup"
    png_every_s : float, default=0.5
        Spacing of the PNG frames in simulated seconds.
    progress : bool, optional
        tqdm progress bar; default only when stderr is a terminal.
    mp4 : bool, optional
        Write ``writing.mp4`` (imageio-ffmpeg); default: for the 7-joint arm.

    Returns
    -------
    dict of str to Path
        ``"joints"``, ``"tracking"``, ``"joint_velocities"``, and ``"gif"``, ``"mp4"``,
        ``"frames"`` (the folder), ``"overview"`` and ``"ink_top"`` when written.

    Raises
    ------
    MissingDependencyError
        If frames or a GIF are asked for and no OpenGL back end works; nothing is
        written in that case.
    """
    if not png_every_s > 0:
        raise InvalidParameterError(f"png_every_s must be positive, got {png_every_s!r}")
    out = Path(outdir)
    arm_view = run.surface is not None
    video = arm_view if mp4 is None else bool(mp4)
    moving = gif or video
    # Making the renderers first lets a missing GL back end fail before anything is written.
    renderer = (
        FrameRenderer(run, width=width, height=height, view=view) if frames or moving else None
    )
    # The 7-joint arm's animation shows the whole arm in perspective; its stills the ink.
    mover = (
        FrameRenderer(run, width=width, height=height, view="overview")
        if arm_view and moving and renderer is not None
        else renderer
    )
    out.mkdir(parents=True, exist_ok=True)
    try:
        paths: dict[str, Path] = {"joints": out / "joints.csv", "tracking": out / "tracking.json"}
        atomic_write_text(paths["joints"], joints_csv(run))
        atomic_write_text(paths["tracking"], json.dumps(tracking_report(run), indent=2) + "\n")
        paths["joint_velocities"] = save_joint_velocity_plot(
            run, out / "joint_velocities.png", junction_times=junction_times
        )
        if renderer is None or mover is None:
            return paths
        shown = frame_indices(run, fps, max_frames) if moving else np.zeros(0, dtype=int)
        stills = frame_indices(run, 1.0 / png_every_s) if frames else np.zeros(0, dtype=int)
        if moving and frames:
            # Use the animation frame nearest to each still's time, so nothing renders twice.
            stills = shown[np.abs(shown[None, :] - stills[:, None]).argmin(axis=1)]
        shown_set, still_set = set(shown.tolist()), set(stills.tolist())
        moving_frames: list[np.ndarray] = []
        n_stills = 0
        from tqdm.auto import tqdm

        for index in tqdm(
            sorted(shown_set | still_set),
            desc="rendering",
            unit="frame",
            disable=not use_progress(progress),
            leave=False,
        ):
            image = mover.render(index) if index in shown_set else None
            if image is not None:
                moving_frames.append(image)
            if index in still_set:
                still = image if image is not None and mover is renderer else None
                still = renderer.render(index) if still is None else still
                name = f"frame_{n_stills:04d}.png"
                atomic_write_bytes(out / "frames" / name, encode_png(still))
                n_stills += 1
        if frames:
            paths["frames"] = out / "frames"
        rate = (len(moving_frames) - 1) / run.duration_s if len(moving_frames) > 1 else fps
        if gif:
            paths["gif"] = out / "writing.gif"
            atomic_write_bytes(paths["gif"], encode_gif(moving_frames, rate))
        if video:
            from dmpjoin.robot.media import encode_mp4

            paths["mp4"] = out / "writing.mp4"
            atomic_write_bytes(paths["mp4"], encode_mp4(moving_frames, rate))
        if arm_view:
            last = run.n_samples - 1
            paths["overview"] = out / "overview.png"
            atomic_write_bytes(paths["overview"], encode_png(mover.render(last)))
            paths["ink_top"] = out / "ink_top.png"
            atomic_write_bytes(paths["ink_top"], encode_png(renderer.render(last)))
        return paths
    finally:
        if mover is not None and mover is not renderer:
            mover.close()
        if renderer is not None:
            renderer.close()
