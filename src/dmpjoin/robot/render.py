"""Pictures of a :class:`~dmpjoin.robot.simulate.RobotRun`: frames, GIF and a joint plot.

Frames are rendered offscreen by MuJoCo, which needs an OpenGL back end chosen with the
environment variable ``MUJOCO_GL`` before MuJoCo is first imported: ``egl`` (Debian
packages ``libegl1 libopengl0 libgl1-mesa-dri``) or ``osmesa`` (``libosmesa6``).  When
neither is set and there is no display, :mod:`dmpjoin.robot` chooses ``egl``.  The drawn
ink is added to every frame as thin capsules lying on the table.

The joint-velocity plot uses matplotlib's object API only (no ``pyplot`` state).
"""

from __future__ import annotations

import io
import math
import os
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, Literal

import numpy as np
from numpy.typing import ArrayLike

from dmpjoin._atomic import atomic_write_bytes
from dmpjoin.errors import InvalidParameterError, MissingDependencyError
from dmpjoin.robot._mujoco import import_mujoco, missing_gl_error
from dmpjoin.robot.model import load_model
from dmpjoin.robot.references import mask_runs
from dmpjoin.robot.run import RobotRun

if TYPE_CHECKING:
    from matplotlib.axes import Axes

View = Literal["overview", "closeup"]

INK_RGBA = np.array([0.05, 0.10, 0.45, 1.0], dtype=np.float32)
#: Ink seen while the pen was commanded up (stray ink), drawn in red so it stands out.
STRAY_RGBA = np.array([0.85, 0.10, 0.10, 1.0], dtype=np.float32)
COMMAND_RGBA = np.array([0.95, 0.60, 0.10, 0.55], dtype=np.float32)


@dataclass(frozen=True)
class _InkSegments:
    """Ink as line segments: endpoints (m, 3) in metres and the sample index of each end."""

    start: np.ndarray
    end: np.ndarray
    sample: np.ndarray
    stray: np.ndarray


def _ink_segments(run: RobotRun, spacing_mm: float, height_mm: float) -> _InkSegments:
    """Decimate the ink trace to points at least ``spacing_mm`` apart, as segments."""
    starts: list[np.ndarray] = []
    ends: list[np.ndarray] = []
    samples: list[np.ndarray] = []
    stray: list[np.ndarray] = []
    first, last = mask_runs(run.ink)
    for a, b in zip(first, last, strict=True):
        idx = np.arange(a, b + 1)
        xy = run.tip_mm[idx, :2]
        arc = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(xy, axis=0).T))])
        keep = np.unique(np.searchsorted(arc, np.arange(0.0, arc[-1], spacing_mm)))
        keep = np.unique(np.append(keep, len(idx) - 1))
        if len(keep) < 2:
            keep = np.array([0, len(idx) - 1])
        if run.surface is not None:
            pts = run.surface.to_world_m(xy[keep], np.full(len(keep), height_mm))
        else:
            pts = np.column_stack([xy[keep], np.full(len(keep), height_mm)]) / 1000.0
        starts.append(pts[:-1])
        ends.append(pts[1:])
        samples.append(idx[keep[1:]])
        stray.append(~run.pen_ref[idx[keep[1:]]])
    if not starts:
        empty = np.zeros((0, 3))
        return _InkSegments(empty, empty, np.zeros(0, dtype=int), np.zeros(0, dtype=bool))
    return _InkSegments(
        np.concatenate(starts),
        np.concatenate(ends),
        np.concatenate(samples),
        np.concatenate(stray),
    )


class FrameRenderer:
    """Offscreen renderer of a run's frames (owns an OpenGL context; close it when done).

    Parameters
    ----------
    run : RobotRun
        The simulation to show.
    width, height : int, default=640, 480
        Frame size in pixels (at most 1280 × 960, the model's offscreen buffer).
    view : {"closeup", "overview"}, default="closeup"
        ``"closeup"`` frames the writing and the pen; ``"overview"`` the whole arm.
    ink_width_mm : float, default=0.8
        Drawn line width.
    ink_style : {"line", "capsule"}, default="line"
        ``"line"`` draws the ink as OpenGL lines (fast; the width is converted to pixels at
        the writing, at least 1.5 px); ``"capsule"`` as thin 3-D capsules lying on the
        table (nicer, several times slower under software rendering).
    ink_spacing_mm : float, default=0.5
        The ink trace is decimated to points about this far apart.
    max_ink_segments : int, default=5000
        Upper bound on the ink segments (the spacing grows for long texts).

    Raises
    ------
    MissingDependencyError
        If MuJoCo is missing, or no OpenGL context can be created (the message names the
        ``MUJOCO_GL`` value and the Debian package that fix it).
    """

    def __init__(
        self,
        run: RobotRun,
        *,
        width: int = 640,
        height: int = 480,
        view: View = "closeup",
        ink_width_mm: float = 0.8,
        ink_style: Literal["line", "capsule"] = "line",
        ink_spacing_mm: float = 0.5,
        max_ink_segments: int = 5000,
    ) -> None:
        if view not in ("overview", "closeup"):
            raise InvalidParameterError(f"view must be 'overview' or 'closeup', got {view!r}")
        if not (16 <= width <= 1280 and 16 <= height <= 960):
            raise InvalidParameterError(
                f"frame size must be between 16×16 and 1280×960, got {width}×{height}"
            )
        if not (ink_width_mm > 0 and ink_spacing_mm > 0 and max_ink_segments >= 1):
            raise InvalidParameterError(
                "ink_width_mm, ink_spacing_mm and max_ink_segments must be positive"
            )
        if ink_style not in ("line", "capsule"):
            raise InvalidParameterError(f"ink_style must be 'line' or 'capsule', got {ink_style!r}")
        self._mujoco = import_mujoco()
        mujoco = self._mujoco
        self.run = run
        self.model = (
            mujoco.MjModel.from_xml_string(run.model_xml) if run.model_xml else load_model(None)
        )
        self.data = mujoco.MjData(self.model)
        self._qadr = np.array([int(self.model.joint(n).qposadr[0]) for n in run.joint_names])
        length = sum(float(np.hypot(*np.diff(s, axis=0).T).sum()) for s in run.ink_strokes_mm())
        spacing = max(ink_spacing_mm, length / max_ink_segments)
        self._ink = _ink_segments(run, spacing, height_mm=0.05)
        self._ink_width_mm = ink_width_mm
        self._ink_style = ink_style
        self._px_per_m = 1.0
        max_geom = int(self.model.ngeom + len(self._ink.start) + 200)
        try:
            self._renderer = mujoco.Renderer(self.model, height, width, max_geom=max_geom)
        except MissingDependencyError:
            raise
        except Exception as error:  # MuJoCo raises FatalError, ImportError, AttributeError…
            raise missing_gl_error(error) from error
        self.camera = self._camera(view)
        if ink_style == "line":
            self._ink_type = mujoco.mjtGeom.mjGEOM_LINE
            self._ink_size = max(1.5, ink_width_mm / 1000.0 * self._px_per_m)
        else:
            self._ink_type = mujoco.mjtGeom.mjGEOM_CAPSULE
            self._ink_size = ink_width_mm / 2000.0

    def _camera(self, view: View) -> Any:
        mujoco = self._mujoco
        camera = mujoco.MjvCamera()
        camera.type = mujoco.mjtCamera.mjCAMERA_FREE
        drawn = (
            self.run.tip_ref_mm[self.run.pen_ref] if self.run.pen_ref.any() else self.run.tip_ref_mm
        )
        lo, hi = drawn.min(axis=0) / 1000.0, drawn.max(axis=0) / 1000.0
        centre = (lo + hi) / 2.0
        extent = float(max(hi[0] - lo[0], 0.02))
        aspect = self._renderer.width / self._renderer.height
        if self.run.surface is not None:
            return self._surface_camera(view, centre * 1000.0, extent, hi[1] - lo[1], aspect)
        if view == "closeup":
            # Nearly top-down through a narrow field of view, from high above the arm, with
            # +y (away from the base) up in the image, so the text reads normally.
            self.model.vis.global_.fovy = 20.0
        fovy = math.radians(float(self.model.vis.global_.fovy))
        if view == "closeup":
            fit = 1.3 * max(extent / aspect, float(hi[1] - lo[1]), 0.015)
            camera.lookat[:] = (centre[0], centre[1], 0.0)
            camera.distance = fit / (2.0 * math.tan(fovy / 2.0))
            camera.azimuth = 90.0
            camera.elevation = -80.0
        else:
            camera.lookat[:] = (centre[0] * 0.7, centre[1] * 0.7, 0.02)
            camera.distance = 0.75
            camera.azimuth = 90.0
            camera.elevation = -58.0
        # Pixels per metre at the look-at point, to size line-drawn ink.
        self._px_per_m = self._renderer.height / (2.0 * camera.distance * math.tan(fovy / 2.0))
        return camera

    def _surface_camera(
        self, view: View, centre_mm: np.ndarray, extent: float, height: float, aspect: float
    ) -> Any:
        """Camera for a run on a surface: straight at the ink, or the whole arm in perspective."""
        mujoco = self._mujoco
        surface = self.run.surface
        camera = mujoco.MjvCamera()
        camera.type = mujoco.mjtCamera.mjCAMERA_FREE
        centre = surface.to_world_m(centre_mm[None, :], 0.0)[0]
        if view == "closeup":
            self.model.vis.global_.fovy = 20.0
            fovy = math.radians(20.0)
            fit = 1.3 * max(extent / aspect, float(height), 0.015)
            camera.lookat[:] = centre
            camera.distance = fit / (2.0 * math.tan(fovy / 2.0))
            # Looking against the normal with "up the page" up in the image.
            camera.azimuth = 0.0
            camera.elevation = -89.0 if surface.kind == "table" else -2.0
        else:
            fovy = math.radians(float(self.model.vis.global_.fovy))
            share = 0.65 if surface.kind == "table" else 0.85
            camera.lookat[:] = (share * centre[0], share * centre[1], max(0.22, 0.6 * centre[2]))
            camera.distance = 1.25
            # From the front right of the robot over a table; from behind its right
            # shoulder for a whiteboard, whose writing faces the robot.
            camera.azimuth = 145.0 if surface.kind == "table" else -55.0
            camera.elevation = -22.0 if surface.kind == "table" else -15.0
        self._px_per_m = self._renderer.height / (2.0 * camera.distance * math.tan(fovy / 2.0))
        return camera

    def render(self, index: int) -> np.ndarray:
        """Render the state at control sample ``index`` with the ink drawn so far.

        Parameters
        ----------
        index : int
            Sample of :attr:`run`.

        Returns
        -------
        array of uint8, shape (height, width, 3)
        """
        mujoco = self._mujoco
        self.data.qpos[self._qadr] = self.run.q[index]
        mujoco.mj_forward(self.model, self.data)
        self._renderer.update_scene(self.data, camera=self.camera)
        scene = self._renderer.scene
        count = int(np.searchsorted(self._ink.sample, index, side="right"))
        count = min(count, scene.maxgeom - scene.ngeom)
        size = np.zeros(3)
        pos = np.zeros(3)
        mat = np.eye(3).ravel()
        for k in range(count):
            geom = scene.geoms[scene.ngeom]
            rgba = STRAY_RGBA if self._ink.stray[k] else INK_RGBA
            mujoco.mjv_initGeom(geom, self._ink_type, size, pos, mat, rgba)
            mujoco.mjv_connector(
                geom, self._ink_type, self._ink_size, self._ink.start[k], self._ink.end[k]
            )
            scene.ngeom += 1
        return np.asarray(self._renderer.render())

    def close(self) -> None:
        """Release the OpenGL context."""
        self._renderer.close()

    def __enter__(self) -> FrameRenderer:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def frame_indices(run: RobotRun, fps: float, max_frames: int | None = None) -> np.ndarray:
    """Control samples shown at ``fps`` frames per second (first and last included).

    Parameters
    ----------
    run : RobotRun
    fps : float
        Frames per simulated second.
    max_frames : int, optional
        Cap on the number of frames (the rate is lowered to meet it).

    Returns
    -------
    array of int, shape (n_frames,)
    """
    if not fps > 0:
        raise InvalidParameterError(f"fps must be positive, got {fps!r}")
    n = math.floor(run.duration_s * fps) + 1
    if max_frames is not None:
        n = max(2, min(n, int(max_frames)))
    times = np.linspace(run.t[0], run.t[-1], n)
    return np.asarray(np.clip(np.searchsorted(run.t, times), 0, run.n_samples - 1))


def encode_png(frame: np.ndarray) -> bytes:
    """PNG bytes of an RGB frame of shape (height, width, 3)."""
    import imageio.v3 as iio

    return bytes(iio.imwrite("<bytes>", frame, extension=".png"))


def encode_gif(frames: Sequence[np.ndarray], fps: float) -> bytes:
    """Animated, looping GIF bytes of RGB frames (each of shape (height, width, 3))."""
    import imageio.v3 as iio

    if not frames:
        raise InvalidParameterError("a GIF needs at least one frame")
    return bytes(
        iio.imwrite("<bytes>", np.stack(frames), extension=".gif", duration=1000.0 / fps, loop=0)
    )


def plot_joint_velocities(
    run: RobotRun, *, junction_times: ArrayLike | None = None, ax: Axes | None = None
) -> Axes:
    """Plot the arm's joint velocities against time, with pen changes and junctions marked.

    Solid lines are the simulated velocities ``qd`` of the shoulder, elbow and wrist
    (rad/s), dashed lines the commanded ``qd_ref``; shaded spans are pen-down strokes,
    purple solid / red dash-dotted lines the pen-down / pen-up times, grey dotted lines
    the ``junction_times``.  (The pen lift is not drawn: its state is the shading.)

    Parameters
    ----------
    run : RobotRun
    junction_times : array of shape (n_junctions,), optional
        Times (on the run's clock) of joins between primitives.
    ax : matplotlib Axes, optional
        Where to draw; a new figure is made (without pyplot) when omitted.

    Returns
    -------
    matplotlib Axes
    """
    if ax is None:
        from matplotlib.figure import Figure

        ax = Figure(figsize=(11, 4.5), layout="constrained").add_subplot()
    colours = ("tab:blue", "tab:orange", "tab:green", "tab:red", "tab:purple", "tab:brown",
               "tab:pink")  # fmt: skip
    revolute = [j for j, name in enumerate(run.joint_names) if name != "pen_lift"]
    for j, colour in zip(revolute, colours, strict=False):
        ax.plot(run.t, run.qd[:, j], color=colour, lw=1.2, label=f"{run.joint_names[j]}")
        ax.plot(run.t, run.qd_ref[:, j], color=colour, lw=0.9, ls="--", alpha=0.8)
    for a, b in zip(run.pen_down_times, run.pen_up_times, strict=True):
        ax.axvspan(a, b, color="0.85", alpha=0.5, lw=0)
    for k, value in enumerate(run.pen_down_times):
        ax.axvline(value, color="tab:purple", lw=1.0, label="pen down" if k == 0 else None)
    for k, value in enumerate(run.pen_up_times):
        ax.axvline(value, color="tab:red", lw=1.0, ls="-.", label="pen up" if k == 0 else None)
    if junction_times is not None:
        for k, value in enumerate(np.asarray(junction_times, dtype=float).ravel()):
            ax.axvline(value, color="0.3", lw=0.8, ls=":", label="junction" if k == 0 else None)
    ax.plot([], [], color="0.2", ls="--", lw=0.9, label="commanded")
    ax.set_xlabel("time (s)")
    ax.set_ylabel("joint velocity (rad/s)")
    ax.set_title("Joint velocities (solid: simulated, dashed: commanded; grey: pen down)")
    ax.set_xlim(run.t[0], run.t[-1])
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize="small")
    ax.grid(alpha=0.3)
    return ax


def save_joint_velocity_plot(
    run: RobotRun,
    path: str | os.PathLike[str],
    *,
    junction_times: ArrayLike | None = None,
    dpi: int = 120,
) -> Path:
    """Write :func:`plot_joint_velocities` to a PNG file atomically.

    Parameters
    ----------
    run : RobotRun
    path : path-like
    junction_times : array of shape (n_junctions,), optional
    dpi : int, default=120

    Returns
    -------
    Path
        ``path``.
    """
    ax = plot_joint_velocities(run, junction_times=junction_times)
    buffer = io.BytesIO()
    figure = ax.get_figure(root=True)
    if figure is None:  # pragma: no cover - an Axes always belongs to a figure here
        raise InvalidParameterError("the plot has no figure to save")
    figure.savefig(buffer, format="png", dpi=dpi)
    atomic_write_bytes(path, buffer.getvalue())
    return Path(path)
