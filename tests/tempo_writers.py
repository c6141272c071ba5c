"""Every writer of the package run on a user letter folder, for the tempo checks.

Each writer takes ``(text, folder, x_height_mm, tmp)`` and returns the pen-down strokes
it writes as a list of ``(t, xy)`` (s, mm): the library's :func:`write`, ``dmpjoin write``
(its path.csv), ``vpype dmpjoin`` (the Handwriting the plugin draws), ``dmpjoin robot``
(the timed path handed to the arm's simulation, which is not run) and the studio's
``POST /api/write`` (at its 10 mm x-height). Shared by tests/test_tempo_units.py and
bench/bench_tempo.py.
"""

from __future__ import annotations

import shutil
from collections.abc import Callable
from pathlib import Path
from unittest import mock

import numpy as np

from dmpjoin import read_demonstration
from dmpjoin.handwriting import recording
from dmpjoin.handwriting.letterformat import save_letters
from dmpjoin.handwriting.userset import learn_letters

Strokes = list[tuple[np.ndarray, np.ndarray]]


def recorded_rate(folder: Path) -> float:
    """Mean pen speed of the folder's main strokes as recorded (rest trimmed), in
    x-heights per second: what a writer should reproduce by default."""
    import json

    x_height = float(json.loads((folder / "letters.json").read_text())["x_height"])
    length = duration = 0.0
    for path in sorted(folder.glob("*.0.csv")) + sorted(folder.glob("*.0.*.csv")):
        demo = recording.trim_rest(read_demonstration(path), strict=False)
        length += float(np.linalg.norm(np.diff(demo.y, axis=0), axis=1).sum())
        duration += demo.duration
    return length / duration / x_height


def pen_down_rate(strokes: Strokes, x_height: float) -> float:
    """Mean pen-down speed of ``strokes`` in x-heights per second."""
    length = sum(float(np.linalg.norm(np.diff(xy, axis=0), axis=1).sum()) for _, xy in strokes)
    duration = sum(float(t[-1] - t[0]) for t, _ in strokes)
    return length / duration / x_height


def written_rate(written: tuple[Strokes, float]) -> float:
    return pen_down_rate(*written)


_SETS: dict[Path, Path] = {}


def _set(folder: Path, tmp: Path) -> Path:
    """The folder learned once (``dmpjoin letters learn``'s JSON)."""
    if folder not in _SETS:
        target = tmp / f"{folder.name}-set.json"
        save_letters(learn_letters(folder, extend=False), target)
        _SETS[folder] = target
    return _SETS[folder]


def _split(t: np.ndarray, xy: np.ndarray, pen: np.ndarray) -> Strokes:
    """Pen-down runs of a timed path."""
    down = pen > 0.5
    edges = np.flatnonzero(np.diff(np.concatenate([[0], down.astype(int), [0]])))
    return [(t[a:b], xy[a:b]) for a, b in zip(edges[::2], edges[1::2], strict=True) if b - a > 1]


def library(text: str, folder: Path, x_height: float, tmp: Path) -> tuple[Strokes, float]:
    from dmpjoin.handwriting import write

    hw = write(text, _set(folder, tmp), x_height=x_height)
    return [(s.trajectory.t, s.trajectory.y) for s in hw.strokes], x_height


def cli(text: str, folder: Path, x_height: float, tmp: Path) -> tuple[Strokes, float]:
    from dmpjoin.cli import main
    from dmpjoin.render import read_path_csv

    out = tmp / f"cli-{folder.name}-{x_height:g}"
    shutil.rmtree(out, ignore_errors=True)
    argv = ["write", text, "--letters", str(_set(folder, tmp)), "-o", str(out)]
    code = main([*argv, "--format", "csv", "--x-height", str(x_height)])
    if code != 0:
        raise RuntimeError(f"dmpjoin write exited with {code}")
    return _split(*read_path_csv(out / "path.csv")), x_height


def vpype_plugin(text: str, folder: Path, x_height: float, tmp: Path) -> tuple[Strokes, float]:
    import vpype_cli

    import dmpjoin.handwriting as handwriting
    from dmpjoin.handwriting import writer

    drawn = []
    original = writer.write

    def spy(*args: object, **kwargs: object) -> object:
        drawn.append(original(*args, **kwargs))  # type: ignore[arg-type]
        return drawn[-1]

    # the plugin calls dmpjoin.handwriting.write (the writer module's write)
    with mock.patch.object(writer, "write", spy), mock.patch.object(handwriting, "write", spy):
        vpype_cli.execute(
            f'dmpjoin --letters "{_set(folder, tmp)}" --x-height {x_height:g}mm "{text}"'
        )
    (hw,) = drawn
    return [(s.trajectory.t, s.trajectory.y) for s in hw.strokes], x_height


class _Given(Exception):
    """The timed path the arm was given (raised to skip the simulation)."""


def robot(text: str, folder: Path, x_height: float, tmp: Path) -> tuple[Strokes, float]:
    import dmpjoin.robot as arm
    from dmpjoin.robot.cli import write_with_robot

    def given(t: np.ndarray, xy: np.ndarray, pen: np.ndarray, **_: object) -> None:
        raise _Given(t, xy, pen)

    with mock.patch.object(arm, "simulate_writing", given):
        try:
            # the planar arm: both arms are given the same handwriting.timed_path()
            write_with_robot(
                text,
                tmp / "robot",
                letters=str(_set(folder, tmp)),
                x_height=x_height,
                arm="planar",
            )
        except _Given as path:
            return _split(*path.args), x_height
    raise RuntimeError("the arm was given no path")


def studio(text: str, folder: Path, x_height: float, tmp: Path) -> tuple[Strokes, float]:
    """The studio writes at its own 10 mm x-height (``x_height`` is not asked)."""
    from studio_client import request, running

    project = tmp / f"studio-{folder.name}"
    if not project.exists():
        shutil.copytree(folder, project)
    with running(project) as server:
        status, out = request(server, "POST", "/api/learn")
        assert status == 200, out
        status, out = request(server, "POST", "/api/write", {"text": text})
        assert status == 200, out
    strokes = [
        (np.asarray(s["t"]), np.column_stack([s["x"], s["y"]])) for s in out["overlap"]["strokes"]
    ]
    return strokes, 10.0


WRITERS: dict[str, Callable[[str, Path, float, Path], tuple[Strokes, float]]] = {
    "library": library,
    "cli": cli,
    "vpype": vpype_plugin,
    "robot": robot,
    "studio": studio,
}
