"""Feedback on a learned project: per glyph its fit, thumbnails, points and warnings."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ..demonstration import Demonstration, read_demonstration
from ..errors import FileFormatError
from ..handwriting import recording
from ..handwriting.learncheck import SampleFlag
from ..handwriting.letterfolder import Refusal, glyph_char, glyph_left
from ..handwriting.letters import FORMS, LetterSet
from ..handwriting.quality import polyline_distance
from .records import GUIDES, Guides, csv_stroke


def refused_json(refusal: Refusal) -> dict[str, Any]:
    """A refused glyph for the page: its character when the name is valid, and the
    sample of the file at fault when it is a stroke file (for a one-click re-record)."""
    try:
        char = glyph_char(refusal.glyph) if refusal.glyph is not None else None
    except FileFormatError:
        char = None
    parsed = csv_stroke(refusal.file or "")
    sample = parsed.sample if parsed else None
    return {**refusal.as_dict(), "char": char, "sample": sample}


# --------------------------------------------------------------------------- review
def _thumbnail(y: np.ndarray, n: int = 120) -> list[list[float]]:
    step = max(1, len(y) // n)
    return np.round(np.concatenate([y[::step], y[-1:]]), 2).tolist()


def sample_warnings(
    demos: Sequence[Demonstration],
    x_height: float,
    flags: Sequence[SampleFlag] = (),
    guides: Guides = GUIDES,
) -> list[list[str]]:
    """Reasons why samples of a glyph's main stroke look wrong (one list per sample).

    * **too short**: less than 0.1 s or a path shorter than 0.3 x-heights;
    * **outside the guides**: above the ascender or below the descender by more than
      ``guides.margin`` x-heights;
    * **left out of the mean**: the reasons of Learn's odd-sample check
      (:func:`dmpjoin.handwriting.learncheck.odd_samples`: duration, sample rate, shape,
      jitter against the glyph's other samples), ``flags`` being the glyph's.
    """
    h = x_height
    scale = h / guides.x_height
    out: list[list[str]] = [[] for _ in demos]
    for k, demo in enumerate(demos):
        length = float(np.linalg.norm(np.diff(demo.y, axis=0), axis=1).sum())
        if demo.duration < 0.1 or length < 0.3 * h:
            out[k].append(f"too short ({demo.duration:.2f} s, {length / h:.2f} x-heights)")
        top, bottom = float(demo.y[:, 1].max()), float(demo.y[:, 1].min())
        if (
            top > (guides.ascender + guides.margin * guides.x_height) * scale
            or bottom < (guides.descender - guides.margin * guides.x_height) * scale
        ):
            out[k].append("outside the guides (above the ascender or below the descender)")
    for flag in flags:
        if 0 <= flag.sample < len(out):
            out[flag.sample].extend(f"left out of the mean: {r}" for r in flag.reasons)
    return out


def review(
    root: Path, letters: LetterSet, meta: dict[str, Any], flags: Sequence[SampleFlag] = ()
) -> dict[str, Any]:
    """Per-glyph feedback on a learned project (see :meth:`Project.learn`); ``flags``:
    the samples Learn left out (:attr:`~dmpjoin.handwriting.learncheck.LearnReport.flags`)."""
    x_height = float(meta["x_height"])
    baseline = float(meta.get("baseline", 0.0))
    files: dict[str, dict[int, Path]] = {}
    every: dict[str, list[Path]] = {}
    sample_of: dict[Path, int] = {}
    for path in root.iterdir():
        parsed = csv_stroke(path.name)
        if parsed:
            every.setdefault(parsed.glyph, []).append(path)
            sample_of[path] = parsed.sample
        if parsed and parsed.stroke == 0:
            files.setdefault(parsed.glyph, {})[parsed.sample] = path
    kept: dict[Path, Demonstration] = {}

    def trimmed(path: Path) -> Demonstration:
        """The recording of ``path`` without its rest (each file read and trimmed once:
        stroke 0 serves the fit and the glyph's origin)."""
        if path not in kept:
            kept[path] = recording.trim_rest(read_demonstration(path), strict=False)
        return kept[path]

    glyphs: dict[str, Any] = {}
    for name, samples in sorted(files.items()):
        try:
            char = glyph_char(name)
        except FileFormatError:
            continue  # not a glyph's file: listed among the refused ones
        letter = letters.letters.get(char)
        if letter is None:
            continue
        demos = [trimmed(samples[k]) for k in sorted(samples)]
        isolated = letter.primitive("isolated", "modified")
        rollout = isolated.rollout().y  # the studio's sets are in the recording's units
        # the glyph's origin as the loader places it: leftmost point of every stroke of
        # the samples Learn kept (a flag's sample is a position among the main strokes)
        order = sorted(samples)
        odd = {order[f.sample] for f in flags if f.glyph == char and 0 <= f.sample < len(order)}
        left = glyph_left(
            (trimmed(p).y[:, 0] for p in every[name] if sample_of[p] not in odd),
            meta.get("glyphs", {}).get(name, {}).get("left"),
        )
        origin = np.array([left, baseline])
        # how far the samples are from the learned stroke, along the path (not in time:
        # the samples' own tempo differs)
        fit = float(np.mean([polyline_distance(d.y, rollout + origin).mean() for d in demos]))
        points = {}
        given = meta.get("glyphs", {}).get(name, {})
        if letter.joins_left or letter.joins_right:
            entry, exit_ = recording.join_points(demos[0])
            points = {
                "entry": given.get("entry") or np.round(demos[0].y[entry], 2).tolist(),
                "exit": given.get("exit") or np.round(demos[0].y[exit_], 2).tolist(),
                "automatic": [
                    name not in meta.get("glyphs", {}) or "entry" not in given,
                    name not in meta.get("glyphs", {}) or "exit" not in given,
                ],
            }
        # the joined forms as written inside a word, on the same origin as the isolated
        # one, so the page shows what joining keeps of the letter (a d's bowl)
        forms = {
            form: _thumbnail(letter.primitive(form, "modified").rollout().y + origin)
            for form in FORMS[1:]
            if form in letter.forms
        }
        glyphs[name] = {
            "char": char,
            "samples": len(demos),
            "fit_error": fit / x_height * 100.0,
            "learned": _thumbnail(rollout + origin),
            "forms": forms,
            "recorded": [_thumbnail(d.y) for d in demos],
            "points": points,
            "warnings": sample_warnings(demos, x_height, [f for f in flags if f.glyph == char]),
        }
    return {"glyphs": glyphs, "x_height": x_height, "characters": letters.characters}
