"""Figures of the paper reproduction: what their captions promise is what is drawn."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from matplotlib.colors import to_rgba
from matplotlib.figure import Figure

from dmpjoin.paper import figures
from dmpjoin.render.plot import SIGNALS_INSET_SIZE, free_inset


def _covered(ax, bounds, x, y) -> int:
    """Curve points inside the inset's bounds (axes fractions)."""
    (x0, x1), (y0, y1) = ax.get_xlim(), ax.get_ylim()
    u, v = (x - x0) / (x1 - x0), (y - y0) / (y1 - y0)
    cx, cy, w, h = bounds
    return int(np.sum((u >= cx) & (u <= cx + w) & (v >= cy) & (v <= cy + h)))


@pytest.mark.parametrize(
    "curve",
    [
        lambda t: 10 + 25 * t / t[-1],  # rises to the upper right: the lower right is free
        lambda t: 35 - 25 * t / t[-1],  # falls to the lower right: the upper right is free
        lambda t: 20 + 15 * np.sin(12 * t),  # fills the whole height: the limits must grow
        lambda t: 20 + 0 * t,  # flat through the middle
    ],
)
@pytest.mark.parametrize("size", [figures.INSET_SIZE, SIGNALS_INSET_SIZE])
def test_the_path_inset_covers_no_point_of_the_curve(curve, size) -> None:
    """Fig. 2's inset and ``dmpjoin plot``'s (one function places both)."""
    t = np.linspace(0.0, 3.7, 500)
    y = curve(t)
    ax = Figure().subplots()
    ax.plot(t, y)
    bounds = free_inset(ax, t, y, size)
    assert _covered(ax, bounds, t, y) == 0
    assert bounds[2:] == size


def test_fig5_draws_the_speed_in_black_as_its_caption_says(
    monkeypatch: pytest.MonkeyPatch, tmp_path: Path
) -> None:
    from dmpjoin.handwriting import write
    from dmpjoin.handwriting.builtin import build_builtin

    letters = build_builtin(characters="dm", kinds=("modified",))
    hw = write("dm", letters)
    drawn: list[Figure] = []
    monkeypatch.setattr(figures, "save", lambda fig, path: drawn.append(fig) or Path(path))
    figures.figure_5({"d": np.zeros((2, 2))}, {"improved": {"dm": hw}}, tmp_path / "f.png")
    (fig,) = drawn
    speed = hw.strokes[0].trajectory.speed
    lines = [
        line
        for ax in fig.axes
        for line in ax.get_lines()
        if np.shape(line.get_ydata()) == speed.shape and np.allclose(line.get_ydata(), speed)
    ]
    assert lines, "no speed curve drawn"
    titles = [ax.get_title(loc="left") for ax in fig.axes]
    assert any("speed (black)" in title for title in titles)
    for line in lines:
        assert to_rgba(line.get_color(), line.get_alpha()) == to_rgba("k")
