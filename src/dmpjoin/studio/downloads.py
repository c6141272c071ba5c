"""The studio's downloads: SVG, G-code, PNG and the pen path, on a page of the user's choice.

``GET /api/download/{svg,gcode,png,csv}?text=...`` takes the write panel's settings
(``method``, ``variation``, ``seed``) and the page's, as the CLI's ``dmpjoin write``:

* ``page``: ``a3``, ``a4`` (default), ``a5``, ``a6``, ``letter``, ``legal``, ``WxH`` in
  mm, or ``fit`` (the text's box plus the margins: any text fits);
* ``size``: the x-height in mm (default 10, 1..100);
* ``margin``: mm on every side (default 10, 0..100).

The lines are wrapped to the page's width less its margins
(:func:`dmpjoin.render.page.default_width`), so a long text takes more lines instead of
being refused; a text taller than the page is refused (422) with a message that names
the page, the x-height that fits the text on it (:func:`fitting_size`) and ``fit``. The
page shows the message (it fetches each download before saving it).

The PNG is the ink alone (pen-down strokes, no velocity panels), at most
``PNG_MAX_PIXELS`` pixels on its long side, drawn as one line collection, so it stays
fast for the longest text the studio takes (``LIMITS.text`` characters). The SVG, G-code
and PNG are built in memory (the CSV in a temporary folder).
"""

from __future__ import annotations

import io
import math
from collections.abc import Callable
from typing import Any

import numpy as np

from ..penpath import Handwriting
from .records import ProjectError

#: Downloads: format -> (file name offered, media type).
DOWNLOADS = {
    "svg": ("handwriting.svg", "image/svg+xml"),
    "png": ("handwriting.png", "image/png"),
    "gcode": ("handwriting.gcode", "text/plain"),
    "csv": ("path.csv", "text/csv"),
}
#: Pixels on the long side of a PNG download, at most.
PNG_MAX_PIXELS = 3000
#: Writes at most to find an x-height that fits a page (:func:`fitting_size`).
FIT_TRIES = 3
#: Pixels per mm of a PNG download (before the cap).
PNG_PX_PER_MM = 8.0


def _number(params: dict[str, str], name: str, default: float, low: float, high: float) -> float:
    text = params.get(name, "")
    if text == "":
        return default
    try:
        value = float(text)
    except ValueError:
        raise ProjectError(f"{name} must be a number, got {text[:40]!r}", 400) from None
    if not math.isfinite(value) or not low <= value <= high:
        raise ProjectError(f"{name} must be a number in {low:g}..{high:g}, got {text[:40]!r}")
    return value


def download_options(params: dict[str, str]) -> dict[str, Any]:
    """The page settings of a download (module doc): ``page``, ``x_height``, ``margin_mm``
    and the line ``width`` (mm; None for ``fit``: one line per line of text).

    Raises
    ------
    ProjectError
        A value out of its range, or an unknown page (422).
    """
    from ..errors import InvalidParameterError
    from ..render.page import default_width, page_size

    x_height = _number(params, "size", 10.0, 1.0, 100.0)
    margin = _number(params, "margin", 10.0, 0.0, 100.0)
    try:
        page = page_size(params.get("page", "a4")[:40] or "a4")
        width = default_width(page, margin, x_height)
    except InvalidParameterError as exc:
        raise ProjectError(str(exc)) from None
    return {"page": page, "x_height": x_height, "margin_mm": margin, "width": width}


def fitting_size(
    hw: Handwriting, options: dict[str, Any], rewrite: Callable[[float], Handwriting]
) -> float | None:
    """The largest x-height (mm, a multiple of 0.5, at least 1) found to fit the text
    on the page, or None: ``rewrite(size)`` writes it at ``size``.

    The text's height grows about as the square of the x-height (taller lines, and more
    of them on the same width), so ``size * sqrt(room / height)`` is tried, then a tenth
    less, :data:`FIT_TRIES` writes at most; only a size that was written and fits is
    named.
    """
    page, margin = options["page"], options["margin_mm"]
    room = page.height - 2 * margin
    size = float(options["x_height"])
    for _ in range(FIT_TRIES):
        height = float(np.ptp(np.concatenate([s.trajectory.y[:, 1] for s in hw.strokes])))
        size = math.floor(2.0 * size * min(0.9, math.sqrt(room / max(height, 1e-9)))) / 2.0
        if size < 1.0:
            return None
        hw = rewrite(size)
        if _fits(hw, options):
            return size
    return None


def _fits(hw: Handwriting, options: dict[str, Any]) -> bool:
    from ..render import prepare_outputs

    placement = {"page": options["page"], "margin_mm": options["margin_mm"]}
    try:
        prepare_outputs(hw, ["svg"], svg=placement)
    except ValueError as exc:
        if "does not fit page" in str(exc):
            return False
        raise
    return True


def render_download(
    hw: Handwriting,
    fmt: str,
    options: dict[str, Any],
    rewrite: Callable[[float], Handwriting] | None = None,
) -> bytes:
    """The bytes of one download of ``hw`` (module doc); ``rewrite(size)`` writes the
    text at another x-height, to name one that fits in the refusal (:func:`fitting_size`).

    Raises
    ------
    ProjectError
        The text does not fit the page (SVG, G-code): 422 with the page's and the text's
        sizes, the x-height that fits (if one was found) and ``page 'fit'``.
    """
    from ..render import prepare_outputs

    placement = {"page": options["page"], "margin_mm": options["margin_mm"]}
    if fmt in ("svg", "gcode"):
        try:
            prepared = prepare_outputs(hw, [fmt], **{fmt: placement})
        except ValueError as exc:
            if "does not fit page" not in str(exc):
                raise
            size = None if rewrite is None else fitting_size(hw, options, rewrite)
            fits = f"x-height {size:g} mm fits it on this page; " if size is not None else ""
            raise ProjectError(f"{exc} ({fits}page 'fit' takes any text)") from None
        return prepared.texts[fmt].encode("utf-8")
    if fmt == "png":
        return ink_png(hw)
    if fmt == "csv":
        import tempfile
        from pathlib import Path

        from ..render import write_path_csv

        with tempfile.TemporaryDirectory() as folder:
            return write_path_csv(hw, Path(folder) / "path.csv").read_bytes()
    raise ProjectError(f"unknown download {fmt!r}", 404)


def ink_png(hw: Handwriting, max_pixels: int = PNG_MAX_PIXELS) -> bytes:
    """The pen-down strokes of ``hw`` as a PNG (black ink on white, equal aspect)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.collections import LineCollection
    from matplotlib.figure import Figure

    lines = [np.asarray(s.trajectory.y[:, :2]) for s in hw.strokes]
    points = np.concatenate(lines) if lines else np.zeros((1, 2))
    low, high = points.min(axis=0), points.max(axis=0)
    pad = 0.05 * max(float(np.max(high - low)), 1.0)
    low, high = low - pad, high + pad
    extent = np.maximum(high - low, 1e-6)
    scale = min(PNG_PX_PER_MM, max_pixels / float(extent.max()))
    dpi = 100.0
    fig = Figure(figsize=(extent[0] * scale / dpi, extent[1] * scale / dpi), dpi=dpi)
    FigureCanvasAgg(fig)
    ax = fig.add_axes((0.0, 0.0, 1.0, 1.0))
    ax.add_collection(
        LineCollection(lines, colors="black", linewidths=max(0.6, 0.05 * scale), capstyle="round")
    )
    ax.set_xlim(low[0], high[0])
    ax.set_ylim(low[1], high[1])
    ax.set_aspect("equal")
    ax.set_axis_off()
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=dpi)
    return buffer.getvalue()
