"""The reproduction's figures (matplotlib, Agg, imported lazily; nothing is shown).

Each function draws one figure of the paper, paper-faithful settings beside the project's
best, and writes it as a PNG atomically. Figures are :class:`matplotlib.figure.Figure`
objects not registered with pyplot, so nothing leaks between calls.
"""

from __future__ import annotations

import io
import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from .._atomic import atomic_write_bytes
from .._validation import FloatArray
from ..errors import MissingDependencyError
from ..render.plot import free_inset
from .experiments import Case, Study
from .methods import METHOD_KEYS
from .signals import Fig1Signals, Fig2Signals

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

    from ..penpath import Handwriting

#: Resolution of the PNG files.
DPI = 110
START_COLOR = "tab:red"
END_COLOR = "tab:green"
TARGET_STYLE: dict[str, Any] = {"color": "0.55", "linewidth": 2.2, "alpha": 0.6}
METHOD_COLORS = {
    "simple_steep": "tab:blue",
    "simple_shallow": "tab:orange",
    "overlap": "tab:purple",
}
SHORT_LABELS = {
    "simple_steep": "simple steep",
    "simple_shallow": "simple shallow",
    "overlap": "overlap",
}
TICK_LABELS = {"simple_steep": "steep", "simple_shallow": "shallow", "overlap": "overlap"}
SETTINGS_TITLES = {
    "paper": "paper settings (delta rule, n = 15)",
    "improved": "improved (lstsq, n = 50, boundary velocities)",
}
WORD_TITLES = {"paper": "paper settings (delta rule, n = 15)", "improved": "built-in letters"}


def _figure(**kwargs: Any) -> Figure:
    try:
        from matplotlib.figure import Figure
    except ImportError as exc:  # pragma: no cover - matplotlib is a dependency
        raise MissingDependencyError("figures need matplotlib: pip install matplotlib") from exc
    return Figure(**kwargs)


def save(fig: Figure, path: str | os.PathLike[str]) -> Path:
    """Render ``fig`` as PNG into memory and write it atomically to ``path``."""
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=DPI)
    target = Path(path)
    atomic_write_bytes(target, buffer.getvalue())
    return target


def _mark_path(ax: Axes, y: FloatArray, t: FloatArray, junctions: FloatArray) -> None:
    """Start (red), end (green) and junction (circles) points on a 2-D path."""
    ax.plot(*y[0], "o", color=START_COLOR, markersize=5, zorder=5)
    ax.plot(*y[-1], "o", color=END_COLOR, markersize=5, zorder=5)
    for time in junctions:
        point = [np.interp(time, t, y[:, d]) for d in range(2)]
        ax.plot(*point, "o", markerfacecolor="none", markeredgecolor="k", markersize=8, zorder=6)


#: Width and height of Fig. 2's path inset (axes fractions).
INSET_SIZE = (0.36, 0.55)


# ---------------------------------------------------------------------------- Fig. 1
def figure_1(signals: Fig1Signals, path: str | os.PathLike[str]) -> Path:
    """Fig. 1: goal functions (A) and gates (B) of the original and the modified DMP.

    The project's default sigmoid steepness (100 per second, 0.5 per sample at 200 Hz) is
    drawn dashed beside the paper's.
    """
    from .. import systems
    from ..primitive import DEFAULT_GATE_STEEPNESS

    fig = _figure(figsize=(9.0, 3.4), layout="constrained")
    ax_goal, ax_gate = fig.subplots(1, 2)
    p = signals.params
    t = signals.t
    ax_goal.plot(t, signals.goal_original, label=f"original: delayed (α_g = {p['alpha_g']:g})")
    ax_goal.plot(t, signals.goal_modified, label="modified: piecewise linear")
    ax_goal.axhline(p["g"], color="0.7", linewidth=0.6)
    ax_goal.set(title="A  goal function r", xlabel="t (samples)", ylabel="r")
    ax_gate.plot(t, signals.gate_original, label=f"exponential (α_v^e = {p['alpha_v_e']:g})")
    ax_gate.plot(t, signals.gate_modified, label=f"sigmoid (α_v^s = {p['alpha_v_s']:g})")
    default = systems.sigmoid_gate(t, p["T"], DEFAULT_GATE_STEEPNESS / 200.0)
    ax_gate.plot(t, default, "--", color="tab:orange", linewidth=0.9, label="sigmoid, project")
    ax_gate.set(title="B  gate v", xlabel="t (samples)", ylabel="v")
    for ax in (ax_goal, ax_gate):
        ax.axvline(p["T"], color="0.6", linestyle=":", linewidth=0.8)
        ax.legend(fontsize=7, loc="center right")
    return save(fig, path)


# ---------------------------------------------------------------------------- Fig. 2
def figure_2(panels: Mapping[str, Fig2Signals], path: str | os.PathLike[str]) -> Path:
    """Fig. 2: gate, goal, weighted kernels, x position (with the path inset), x velocity.

    Parameters
    ----------
    panels : mapping of settings name to Fig2Signals
        One column per settings (paper, improved).
    """
    fig = _figure(figsize=(5.2 * len(panels), 10.0), layout="constrained")
    axes = np.atleast_2d(fig.subplots(5, len(panels), sharex="col", squeeze=False))
    titles = ("A  gate v", "B  goal r (x)", "C  ψ w v (x)", "D  x position", "E  x velocity")
    for column, (settings, s) in enumerate(panels.items()):
        col = axes[:, column]
        col[0].plot(s.t, s.gate, color="k")
        col[1].plot(s.t, s.goal, color="k")
        cmap = ["tab:blue", "tab:red", "tab:green", "tab:orange"]
        for k in range(s.weighted_kernels.shape[1]):
            color = cmap[int(s.segment_of_kernel[k]) % len(cmap)]
            col[2].plot(s.t, s.weighted_kernels[:, k], color=color, linewidth=0.7)
        col[3].plot(s.t, s.position, color="k")
        col[4].plot(s.t, s.velocity, color="k")
        for row, ax in enumerate(col):
            for time in s.junction_times:
                ax.axvline(time, color="0.5", linestyle=":", linewidth=0.8)
            ax.set_title(titles[row], loc="left", fontsize=9)
        col[0].set_title(SETTINGS_TITLES.get(settings, settings), fontsize=9, loc="right")
        col[3].set_ylabel("mm")
        col[4].set(ylabel="mm/s", xlabel="t (s)")
        inset = col[3].inset_axes(free_inset(col[3], s.t, s.position, INSET_SIZE))
        inset.plot(s.path[:, 0], s.path[:, 1], color="k", linewidth=0.8)
        _mark_path(inset, s.path, s.t, s.junction_times)
        inset.set_aspect("equal")
        inset.set_xticks([])
        inset.set_yticks([])
    return save(fig, path)


# ---------------------------------------------------------------------------- Fig. 3
def figure_3(studies: Mapping[str, Study], case: str, path: str | os.PathLike[str]) -> Path:
    """Fig. 3: one couplet joined by each method: path (left) and velocities (right).

    Parameters
    ----------
    studies : mapping of settings name to Study
        Studies containing ``case``.
    case : str
        Name of the couplet, e.g. ``"ab"``.
    """
    n_cols = 2 * len(studies)
    fig = _figure(figsize=(3.6 * n_cols, 8.0), layout="constrained")
    axes = fig.subplots(3, n_cols, squeeze=False)
    rows = {"simple_steep": "A", "simple_shallow": "B", "overlap": "C"}
    for block, (settings, study) in enumerate(studies.items()):
        target = next(c for c in study.cases if c.name == case)
        demo = target.demo
        t_target = demo.t - demo.t[0]
        for row, key in enumerate(METHOD_KEYS):
            outcome = study.outcome(key, case)
            traj = outcome.fitted.trajectory
            keep = traj.t <= demo.duration + 1e-9
            ax_pos, ax_vel = axes[row, 2 * block], axes[row, 2 * block + 1]
            ax_pos.plot(demo.y[:, 0], demo.y[:, 1], **TARGET_STYLE, label="target")
            ax_pos.plot(traj.y[keep, 0], traj.y[keep, 1], color=METHOD_COLORS[key], linewidth=1)
            _mark_path(ax_pos, traj.y[keep], traj.t[keep], traj.junction_times)
            ax_pos.set_aspect("equal")
            ax_pos.set_title(
                f"{rows[key]}  {SHORT_LABELS[key]}: d_pos {outcome.d_pos:.2g} mm",
                loc="left",
                fontsize=8,
            )
            velocity = demo.velocity
            for d, style in ((0, "-"), (1, "--")):
                ax_vel.plot(t_target, velocity[:, d], style, **TARGET_STYLE)
                ax_vel.plot(
                    traj.t[keep], traj.yd[keep, d], style, color=METHOD_COLORS[key], linewidth=1
                )
            for time in traj.junction_times:
                ax_vel.axvline(time, color="k", linestyle=":", linewidth=0.8)
            ax_vel.set_title(
                f"ẋ (solid), ẏ (dashed): d_vel {outcome.d_vel:.2g} mm/s", loc="left", fontsize=8
            )
            ax_vel.set_ylabel("mm/s", fontsize=8)
            if row == 2:
                ax_vel.set_xlabel("t (s)")
                ax_pos.set_xlabel("x (mm)")
        axes[0, 2 * block].annotate(
            SETTINGS_TITLES.get(settings, settings),
            (0.0, 1.25),
            xycoords="axes fraction",
            fontsize=10,
            fontweight="bold",
        )
    return save(fig, path)


# ---------------------------------------------------------------------------- Fig. 4
def _case_grid(fig: Any, spec: Any, cases: Sequence[Case], n_cols: int) -> None:
    """Small multiples of the targets with their junction points (red)."""
    n_rows = int(np.ceil(len(cases) / n_cols))
    grid = spec.subgridspec(n_rows, n_cols, wspace=0.05, hspace=0.25)
    for index, case in enumerate(cases):
        ax = fig.add_subplot(grid[index // n_cols, index % n_cols])
        y = case.demo.y
        ax.plot(y[:, 0], y[:, 1], color="k", linewidth=0.8)
        ax.plot(*y[case.cut], "o", color=START_COLOR, markersize=4)
        ax.set_aspect("equal", adjustable="datalim")
        ax.set_xticks([])
        ax.set_yticks([])
        ax.set_title(case.name, fontsize=7, pad=1.5)
        for side in ax.spines.values():
            side.set_visible(False)


def _bars(ax: Axes, summary: Mapping[str, Any], metric: str, unit: str, title: str) -> None:
    """Bars of the mean with 95 % CI error bars, one per method, and test p-values."""
    keys = [k for k in METHOD_KEYS if k in summary["methods"]]
    means = np.array([summary["methods"][k][metric]["mean"] for k in keys])
    ci = np.array([summary["methods"][k][metric]["ci95"] for k in keys])
    errors = np.vstack([means - ci[:, 0], ci[:, 1] - means])
    x = np.arange(len(keys))
    ax.bar(
        x,
        means,
        yerr=np.maximum(errors, 0.0),
        capsize=4,
        color=[METHOD_COLORS[k] for k in keys],
        alpha=0.8,
    )
    ax.set_xticks(x, [TICK_LABELS[k] for k in keys], fontsize=8)
    ax.set_ylabel(unit, fontsize=8)
    ax.set_title(title, loc="left", fontsize=9)
    lines = []
    for test in summary["tests"]:
        if test["metric"] == metric and test["a"] == "overlap":
            lines.append(f"overlap vs {TICK_LABELS[test['b']]}: p = {test['p_value']:.1e}")
    ax.set_xlabel("\n".join(lines), fontsize=7)
    top = float(np.max(ci[:, 1])) if ci.size else 1.0
    ax.set_ylim(0.0, 1.1 * top if top > 0 else 1.0)


def figure_4(
    summaries: Mapping[str, Mapping[str, Any]],
    cases: Sequence[Case],
    path: str | os.PathLike[str],
    *,
    title: str = "couplets",
    n_cols: int = 5,
) -> Path:
    """Fig. 4: the cases with their junctions (A), mean d_pos (B) and d_vel (C) with 95 % CI.

    Parameters
    ----------
    summaries : mapping of settings name to a :func:`summarize_study` result
    cases : sequence of Case
        The targets drawn in panel A.
    title : str, default="couplets"
    n_cols : int, default=5
        Columns of the grid of panel A.
    """
    n_rows = int(np.ceil(len(cases) / n_cols))
    fig = _figure(figsize=(12.0, 0.6 + 1.0 * n_rows + 3.4), layout="constrained")
    outer = fig.add_gridspec(2, 1, height_ratios=[1.0 * n_rows, 3.4])
    _case_grid(fig, outer[0], cases, n_cols)
    bars = outer[1].subgridspec(1, 2 * len(summaries), wspace=0.1)
    for block, (settings, summary) in enumerate(summaries.items()):
        name = "paper" if settings == "paper" else "improved"
        ax_pos = fig.add_subplot(bars[0, 2 * block])
        ax_vel = fig.add_subplot(bars[0, 2 * block + 1])
        _bars(ax_pos, summary, "d_pos", "mm", f"B  d_pos, {name}")
        _bars(ax_vel, summary, "d_vel", "mm/s", f"C  d_vel, {name}")
    fig.suptitle(f"A  {len(cases)} {title}, junctions in red", x=0.02, ha="left", fontsize=10)
    return save(fig, path)


# ---------------------------------------------------------------------------- Fig. 5
def figure_5(
    letters: Mapping[str, FloatArray],
    words: Mapping[str, Mapping[str, Handwriting]],
    path: str | os.PathLike[str],
    titles: Mapping[str, str] | None = None,
) -> Path:
    """Fig. 5: the letters used (A), the words' paths (B, D) and velocity profiles (C, E).

    Parameters
    ----------
    letters : mapping of character to array of shape (n, 2)
        The demonstrations of the letters used (mm).
    words : mapping of settings name to mapping of word to Handwriting
        The written words per settings.
    titles : mapping of settings name to str, optional
        Column descriptions.
    """
    titles = WORD_TITLES if titles is None else titles
    settings_names = list(words)
    word_names = list(next(iter(words.values())))
    n_cols = len(settings_names)
    fig = _figure(figsize=(6.0 * n_cols, 2.2 + 4.4 * len(word_names)), layout="constrained")
    outer = fig.add_gridspec(
        1 + 2 * len(word_names), n_cols, height_ratios=[1.2, *([1.5, 1.4] * len(word_names))]
    )
    letter_grid = outer[0, :].subgridspec(1, max(1, len(letters)))
    for index, (char, xy) in enumerate(letters.items()):
        ax = fig.add_subplot(letter_grid[0, index])
        ax.plot(xy[:, 0], xy[:, 1], color="k", linewidth=1)
        ax.plot(*xy[0], "o", color=START_COLOR, markersize=3)
        ax.plot(*xy[-1], "o", color=END_COLOR, markersize=3)
        ax.set_aspect("equal", adjustable="datalim")
        ax.set_xticks([])
        ax.set_yticks([])
        ax.set_title(f"A  {char}" if index == 0 else char, fontsize=9)
    panel = iter("BCDE")
    for w, word in enumerate(word_names):
        pos_label, vel_label = next(panel, "?"), next(panel, "?")
        for c, settings in enumerate(settings_names):
            writing = words[settings][word]
            ax_pos = fig.add_subplot(outer[1 + 2 * w, c])
            ax_vel = fig.add_subplot(outer[2 + 2 * w, c])
            for stroke in writing.strokes:
                traj = stroke.trajectory
                ax_pos.plot(traj.y[:, 0], traj.y[:, 1], color="k", linewidth=1)
                _mark_path(ax_pos, traj.y, traj.t, traj.junction_times)
                ax_vel.plot(traj.t, traj.yd[:, 0], color="tab:blue", linewidth=0.9)
                ax_vel.plot(traj.t, traj.yd[:, 1], color="tab:orange", linewidth=0.9)
                ax_vel.plot(traj.t, traj.speed, color="k", linewidth=0.8)
                for time in traj.junction_times:
                    ax_vel.axvline(time, color="0.5", linestyle=":", linewidth=0.8)
            ax_pos.set_aspect("equal", adjustable="datalim")
            ax_pos.set_title(
                f"{pos_label}  “{word}”, {titles.get(settings, settings)}",
                loc="left",
                fontsize=8,
            )
            ax_vel.set_title(
                f"{vel_label}  ẋ (blue), ẏ (orange), speed (black)", loc="left", fontsize=8
            )
            ax_vel.set(xlabel="t (s)", ylabel="mm/s")
            ax_pos.set_ylabel("mm")
    return save(fig, path)
