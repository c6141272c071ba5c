"""G-code output for GRBL-style pen plotters, and a small reader for tests.

The program is in millimetres and absolute coordinates (``G21 G90 G94``). Each pen-down
stroke is a rapid ``G0`` to its start, the pen-down command and a dwell, ``G1`` moves
whose feed rate follows the handwriting's own speed, then the pen-up command and a dwell.
"""

from __future__ import annotations

import os
import re
from collections.abc import Sequence
from pathlib import Path
from typing import Any, Literal

import numpy as np

from .._atomic import atomic_write_text
from .._validation import FloatArray, positive_float
from ..errors import FileFormatError, InvalidParameterError
from ..handwriting.model import Handwriting
from ._geometry import bounding_box, check_decimals, format_number, simplify_indices

__all__ = ["handwriting_to_gcode", "parse_gcode", "write_gcode"]

Anchor = Literal["origin", "lower-left"]


def _normalise(command: str) -> str:
    """Upper case, comments removed, single spaces (to compare pen commands)."""
    command = re.sub(r"\([^)]*\)", " ", command.split(";", 1)[0])
    return " ".join(command.upper().split())


def _check_command(command: str, name: str) -> str:
    if not isinstance(command, str) or not _normalise(command) or "\n" in command:
        raise InvalidParameterError(f"{name} must be one non-empty G-code line, got {command!r}")
    return command.strip()


def _comment(text: str) -> str:
    """``text`` made safe for a ``;`` comment (ASCII, one line)."""
    flat = " ".join(text.split())
    return flat.encode("ascii", "backslashreplace").decode("ascii")


def handwriting_to_gcode(
    hw: Handwriting,
    *,
    pen_up: str = "M3 S0",
    pen_down: str = "M3 S1000",
    dwell_s: float = 0.15,
    origin: Sequence[float] = (0.0, 0.0),
    scale: float = 1.0,
    anchor: Anchor = "origin",
    tau: float = 1.0,
    feed_min: float = 60.0,
    feed_max: float = 6000.0,
    tolerance_mm: float = 0.01,
    decimals: int = 3,
    park: Sequence[float] | None = None,
) -> str:
    """The pen-down strokes of ``hw`` as a G-code program.

    Parameters
    ----------
    hw : Handwriting
    pen_up, pen_down : str, default="M3 S0", "M3 S1000"
        One G-code line each (a servo on the spindle PWM for GRBL; for a Z-axis pen
        use e.g. ``"G0 Z5"`` and ``"G1 Z0 F1000"``).
    dwell_s : float, default=0.15
        Pause after each pen command for the pen to settle (``G4 P<seconds>``, GRBL's
        unit); 0 writes no dwell.
    origin : (float, float), default=(0, 0)
        Plotter position (mm) of the anchor point.
    scale : float, default=1.0
        Plotter mm per handwriting mm.
    anchor : {"origin", "lower-left"}, default="origin"
        Which handwriting point goes to ``origin``: the left end of the first baseline,
        or the lower-left corner of the strokes' bounding box (all coordinates then
        ``>= origin``).
    tau : float, default=1.0
        Temporal scaling: the plotter takes ``tau`` times as long as the handwriting
        (before the feed rate is clipped).
    feed_min, feed_max : float, default=60, 6000
        Bounds of the feed rate (mm/min).
    tolerance_mm : float, default=0.01
        Samples within this distance (plotter mm) of the simplified path are dropped
        (Ramer–Douglas–Peucker with segment distances, so the written path stays within
        ``tolerance_mm`` of the trajectory, plus the rounding of ``decimals``).
    decimals : int, default=3
        Decimals of the coordinates (0.001 mm).
    park : (float, float), optional
        Plotter position to move to at the end (pen up), e.g. ``(0, 0)``.

    Returns
    -------
    str
        The program, one command per line, ``;`` comments.

    Notes
    -----
    The plotter position of a handwriting point ``p`` is ``origin + scale * (p - a)``
    with ``a`` the anchor. The feed of each ``G1`` move is its chord length divided by
    the time the trajectory takes between its end samples (times ``tau``), so the
    plotter keeps the handwriting's timing, including the slow-down at sharp turns,
    unless a bound clips it. Feed rates are whole mm/min and written only when they
    change (F is modal).
    """
    up = _check_command(pen_up, "pen_up")
    down = _check_command(pen_down, "pen_down")
    dwell = positive_float(dwell_s, "dwell_s", allow_zero=True)
    factor = positive_float(scale, "scale")
    tau = positive_float(tau, "tau")
    lo_feed = positive_float(feed_min, "feed_min")
    hi_feed = positive_float(feed_max, "feed_max")
    if hi_feed < lo_feed:
        raise InvalidParameterError(f"feed_max ({feed_max}) must be >= feed_min ({feed_min})")
    tolerance = positive_float(tolerance_mm, "tolerance_mm", allow_zero=True)
    digits = check_decimals(decimals)
    offset = np.asarray(origin, dtype=float).reshape(-1)
    if offset.shape != (2,) or not np.all(np.isfinite(offset)):
        raise InvalidParameterError(f"origin must be two finite numbers, got {origin!r}")
    paths = [np.asarray(stroke.trajectory.y[:, :2]) for stroke in hw.strokes]
    xmin, ymin, xmax, ymax = bounding_box(paths)
    if anchor == "origin":
        anchor_point = np.zeros(2)
    elif anchor == "lower-left":
        anchor_point = np.array([xmin, ymin])
    else:
        raise InvalidParameterError(f"anchor must be 'origin' or 'lower-left', got {anchor!r}")

    def plotter(xy: FloatArray) -> FloatArray:
        return np.asarray(offset + factor * (xy - anchor_point))

    def xy_words(point: FloatArray) -> str:
        return f"X{format_number(point[0], digits)} Y{format_number(point[1], digits)}"

    lo_box = plotter(np.array([xmin, ymin]))
    hi_box = plotter(np.array([xmax, ymax]))
    lines = [
        "; dmpjoin handwriting",
        f"; text: {_comment(hw.text)}",
        f"; scale {format_number(factor, 6)}, tau {format_number(tau, 6)}, "
        f"feed {format_number(lo_feed, 1)}..{format_number(hi_feed, 1)} mm/min",
        f"; extent X{format_number(lo_box[0], digits)}..{format_number(hi_box[0], digits)} "
        f"Y{format_number(lo_box[1], digits)}..{format_number(hi_box[1], digits)} mm",
        f"; pen-down strokes: {len(hw.strokes)}",
        "G21 ; millimetres",
        "G90 ; absolute coordinates",
        "G94 ; feed in mm/min",
        up,
    ]
    dwell_line = [f"G4 P{format_number(dwell, 3)}"] if dwell > 0 else []
    lines += dwell_line
    for index, (stroke, xy) in enumerate(zip(hw.strokes, paths, strict=True)):
        if xy.shape[0] == 0:
            continue
        points = plotter(xy)
        t = stroke.trajectory.t
        keep = simplify_indices(points, tolerance)
        lines.append(
            f"; stroke {index}: {_comment(stroke.letters)} "
            f"(t {stroke.start_time:.3f}..{stroke.end_time:.3f} s)"
        )
        lines.append(f"G0 {xy_words(points[keep[0]])}")
        lines.append(down)
        lines += dwell_line
        last_words = xy_words(points[keep[0]])
        last_feed: int | None = None
        chords = np.linalg.norm(np.diff(points[keep], axis=0), axis=1)
        times = tau * np.diff(t[keep])
        with np.errstate(divide="ignore", invalid="ignore"):
            feeds = np.where(times > 0, 60.0 * chords / times, hi_feed)
        feeds = np.clip(np.rint(np.clip(feeds, lo_feed, hi_feed)), 1, None)
        for k, feed in zip(keep[1:], feeds, strict=True):
            words = xy_words(points[k])
            if words == last_words:
                continue  # zero length after rounding
            move = f"G1 {words}"
            if last_feed is None or int(feed) != last_feed:
                last_feed = int(feed)
                move += f" F{last_feed}"
            lines.append(move)
            last_words = words
        lines.append(up)
        lines += dwell_line
    if park is not None:
        park_xy = np.asarray(park, dtype=float).reshape(-1)
        if park_xy.shape != (2,) or not np.all(np.isfinite(park_xy)):
            raise InvalidParameterError(f"park must be two finite numbers, got {park!r}")
        lines.append(f"G0 {xy_words(park_xy)}")
    lines += ["; end", ""]
    return "\n".join(lines)


def write_gcode(hw: Handwriting, path: str | os.PathLike[str], **options: Any) -> Path:
    """Write :func:`handwriting_to_gcode` (keyword ``options``) to ``path`` atomically."""
    text = handwriting_to_gcode(hw, **options)
    atomic_write_text(path, text)
    return Path(path)


_WORD = re.compile(r"([A-Z])\s*([-+]?(?:\d+\.?\d*|\.\d+))")


def parse_gcode(
    text: str, *, pen_up: str = "M3 S0", pen_down: str = "M3 S1000"
) -> list[FloatArray]:
    """Pen-down polylines of a G-code program, in plotter coordinates.

    A polyline starts at the position where the pen goes down and collects every
    ``G0``/``G1`` end point until the pen goes up (a line equal to ``pen_up`` /
    ``pen_down`` after removing comments and case). Motion modes are modal.

    Parameters
    ----------
    text : str
        The program.
    pen_up, pen_down : str
        The pen commands the program was written with.

    Returns
    -------
    list of array of shape (n_points, 2)

    Raises
    ------
    FileFormatError
        Inches (``G20``), relative coordinates (``G91``) or arcs (``G2``/``G3``), which
        this reader does not handle, or a malformed word.
    """
    up = _normalise(pen_up)
    down = _normalise(pen_down)
    x = y = 0.0
    motion: int | None = None
    pen_is_down = False
    polylines: list[FloatArray] = []
    current: list[tuple[float, float]] = []
    for number, raw in enumerate(text.splitlines(), start=1):
        line = _normalise(raw)
        if not line:
            continue
        if line == down:
            if not pen_is_down:
                pen_is_down = True
                current = [(x, y)]
            continue
        if line == up:
            if pen_is_down:
                polylines.append(np.array(current, dtype=float))
            pen_is_down = False
            continue
        words = _WORD.findall(line)
        if "".join(f"{a}{b}" for a, b in words) != line.replace(" ", ""):
            raise FileFormatError(f"G-code line {number}: cannot parse {raw.strip()!r}")
        codes = {letter: value for letter, value in words if letter not in "GM"}
        for letter, value in words:
            if letter != "G":
                continue
            g = float(value)
            if g in (20.0, 91.0, 2.0, 3.0):
                raise FileFormatError(
                    f"G-code line {number}: G{value} (inches, relative or arcs) is not supported"
                )
            if g in (0.0, 1.0):
                motion = int(g)
        if motion is not None and ("X" in codes or "Y" in codes):
            x = float(codes.get("X", x))
            y = float(codes.get("Y", y))
            if pen_is_down:
                current.append((x, y))
    if pen_is_down:
        polylines.append(np.array(current, dtype=float))
    return polylines
