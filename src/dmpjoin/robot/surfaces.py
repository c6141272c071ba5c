"""Writing surfaces for the 7-joint arm: a horizontal table and a vertical whiteboard.

A surface is a rectangle in the world with its own frame: ``u`` runs along the line of
writing (to the right as seen by the robot, which stands at the origin facing +x), ``v`` up
the page, and ``n`` is the normal pointing out of the surface towards the pen.  For both
surfaces ``u`` is the world's -y axis; the table's ``v`` is +x (away from the robot) and its
``n`` is +z; the whiteboard's ``v`` is +z (up) and its ``n`` is -x (towards the robot).
Positions on a surface are ``(u, v)`` in millimetres from its centre; heights ``h`` are
millimetres along ``n`` above it.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike

from dmpjoin.errors import InvalidParameterError

SurfaceKind = Literal["table", "whiteboard"]
#: The surfaces :func:`make_surface` builds.
SURFACE_KINDS: tuple[str, ...] = ("table", "whiteboard")

#: Default centre (world frame, mm) and size (u × v, mm) of each surface.  The table is the
#: plane the robot stands on, the paper 450 mm in front of it (at twice the built-in speed
#: joint 3 needs 0.93 of its torque limit there, 0.96 at 500 mm); the whiteboard hangs
#: 550 mm in front of the robot, its centre 550 mm above the robot's base, a little above
#: the shoulder (333 mm), as a person writes at a board at about shoulder height (at 450 mm
#: joint 2 needs 1.17 of its limit at twice the built-in speed, lifting and lowering the
#: arm through every stroke).
DEFAULTS_MM: dict[str, tuple[tuple[float, float, float], tuple[float, float]]] = {
    "table": ((450.0, 0.0, 0.0), (420.0, 297.0)),
    "whiteboard": ((550.0, 0.0, 550.0), (600.0, 400.0)),
}

_FRAMES: dict[str, np.ndarray] = {
    # rows: u, v, n in world coordinates
    "table": np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]]),
    "whiteboard": np.array([[0.0, -1.0, 0.0], [0.0, 0.0, 1.0], [-1.0, 0.0, 0.0]]),
}

#: Thickness of the surface's box (m); its top face is the writing plane.
THICKNESS_M = 0.02


@dataclass(frozen=True)
class Surface:
    """A placed writing surface.

    Parameters
    ----------
    kind : {"table", "whiteboard"}
    centre_mm : tuple of 3 float
        World position of the centre of its writing face, mm.
    size_mm : tuple of 2 float
        Width along ``u`` and height along ``v``, mm.
    """

    kind: str
    centre_mm: tuple[float, float, float]
    size_mm: tuple[float, float]

    def __post_init__(self) -> None:
        if self.kind not in SURFACE_KINDS:
            raise InvalidParameterError(
                f"surface must be one of {', '.join(SURFACE_KINDS)}, got {self.kind!r}"
            )

    @property
    def frame(self) -> np.ndarray:
        """Rows ``u, v, n`` (unit vectors, world frame), array of shape (3, 3)."""
        return _FRAMES[self.kind].copy()

    @property
    def normal(self) -> np.ndarray:
        """Unit normal pointing towards the pen, array of shape (3,)."""
        return _FRAMES[self.kind][2].copy()

    @property
    def centre_m(self) -> np.ndarray:
        """Centre of the writing face, metres, array of shape (3,)."""
        return np.asarray(self.centre_mm, dtype=float) / 1000.0

    def to_world_m(self, uv_mm: ArrayLike, h_mm: ArrayLike = 0.0) -> np.ndarray:
        """World positions (m) of surface points ``uv_mm`` (n, 2) at heights ``h_mm`` (n,)."""
        uv = np.asarray(uv_mm, dtype=float) / 1000.0
        h = np.broadcast_to(np.asarray(h_mm, dtype=float) / 1000.0, uv.shape[:-1])
        frame = _FRAMES[self.kind]
        return np.asarray(
            self.centre_m
            + uv[..., :1] * frame[0]
            + uv[..., 1:2] * frame[1]
            + h[..., None] * frame[2]
        )

    def to_surface_mm(self, world_m: ArrayLike) -> np.ndarray:
        """Surface coordinates ``(u, v, h)`` in mm of world points (n, 3) in metres."""
        local = (np.asarray(world_m, dtype=float) - self.centre_m) @ _FRAMES[self.kind].T
        return np.asarray(local * 1000.0)

    def contains(self, uv_mm: ArrayLike) -> np.ndarray:
        """Whether surface points (n, 2), mm, lie on the surface's rectangle."""
        uv = np.asarray(uv_mm, dtype=float)
        half = np.asarray(self.size_mm) / 2.0
        return np.asarray(np.all(np.abs(uv) <= half, axis=-1))

    def mjcf(self) -> str:
        """The surface as an MJCF geom (a thin box whose top face is the writing plane)."""
        frame = _FRAMES[self.kind]
        centre = self.centre_m - frame[2] * THICKNESS_M / 2.0
        # MuJoCo's box axes: x along u, y along v, z along n (a right-handed frame).
        xaxis, yaxis = frame[0], frame[1]
        half = np.asarray(self.size_mm) / 2000.0
        values = " ".join(f"{v:.6g}" for v in (*xaxis, *yaxis))
        return (
            f'<geom name="surface" type="box" pos="{centre[0]:.6g} {centre[1]:.6g} '
            f'{centre[2]:.6g}" size="{half[0]:.6g} {half[1]:.6g} {THICKNESS_M / 2:.6g}" '
            f'xyaxes="{values}" material="paper" contype="3" conaffinity="1" '
            'friction="0.1 0.005 0.0001"/>'
        )

    def as_dict(self) -> dict[str, object]:
        """JSON-ready description."""
        return {
            "kind": self.kind,
            "centre_mm": list(self.centre_mm),
            "size_mm": list(self.size_mm),
            "u": _FRAMES[self.kind][0].tolist(),
            "v": _FRAMES[self.kind][1].tolist(),
            "normal": _FRAMES[self.kind][2].tolist(),
        }


def make_surface(
    kind: str = "table",
    *,
    centre_mm: Sequence[float] | None = None,
    size_mm: Sequence[float] | None = None,
) -> Surface:
    """Build a table or a whiteboard, by default where the robot writes on it comfortably.

    Parameters
    ----------
    kind : {"table", "whiteboard"}, default="table"
    centre_mm : sequence of 3 float, optional
        World position of the centre of the writing face; default in :data:`DEFAULTS_MM`.
    size_mm : sequence of 2 float, optional
        Width (along the line) and height (up the page), mm.

    Returns
    -------
    Surface

    Raises
    ------
    InvalidParameterError
        For an unknown kind, or a centre or size that is not finite (and positive).
    """
    if kind not in SURFACE_KINDS:
        raise InvalidParameterError(
            f"surface must be one of {', '.join(SURFACE_KINDS)}, got {kind!r}"
        )
    default_centre, default_size = DEFAULTS_MM[kind]
    centre = tuple(float(v) for v in (default_centre if centre_mm is None else centre_mm))
    size = tuple(float(v) for v in (default_size if size_mm is None else size_mm))
    if len(centre) != 3 or not all(math.isfinite(v) for v in centre):
        raise InvalidParameterError(f"surface centre must be X,Y,Z in mm, got {centre_mm!r}")
    if len(size) != 2 or not all(math.isfinite(v) and v > 0 for v in size):
        raise InvalidParameterError(f"surface size must be two positive mm, got {size_mm!r}")
    return Surface(kind, (centre[0], centre[1], centre[2]), (size[0], size[1]))
