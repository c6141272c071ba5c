"""One glyph of a user letter-set folder, learned (:func:`learn_glyph`).

Its strokes as read (:func:`~dmpjoin.handwriting.letterfolder.read_glyph`) are slowed to
the learning tempo (:mod:`.userset`, "Tempo"), placed from the glyph's origin (its
leftmost point, the odd samples left out) on the baseline and cut into forms
(isolated, initial, medial, final): each the whole letter, re-timed to be moving at a
joining end (:func:`~dmpjoin.handwriting.forms.moving_ends`), or cut at an entry or exit
point the metadata gives. The samples that differ from their siblings are left out
(:func:`~dmpjoin.handwriting.learncheck.odd_samples`), and every form is learned from the
others and checked (:func:`~dmpjoin.handwriting.learncheck.learn_form`).
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from .._strict import brief
from ..demonstration import Demonstration
from ..distribution import PrimitiveDistribution
from ..errors import DmpjoinError, FileFormatError
from ..primitive import Primitive
from . import forms, recording
from .learncheck import FormCheck, LearnReport, SampleFlag, learn_form, learn_samples
from .letterfolder import METADATA, glyph_left, number, point
from .letters import FORM_ENDS, FORMS, Letter


def slowed(demo: Demonstration, stretch: float) -> Demonstration:
    """The stroke played ``stretch`` times slower (see "Tempo" in :mod:`.userset`)."""
    if stretch == 1.0:
        return demo
    return Demonstration(
        demo.t * stretch,
        demo.y,
        demo.velocity[0] / stretch,
        demo.velocity[-1] / stretch,
        demo.names,
    )


def _cut(demo: Demonstration, start: int, stop: int, path: Path) -> Demonstration:
    """The piece ``[start, stop]`` (inclusive) with the velocities at the cuts."""
    try:
        return recording.cut(demo, start, stop)
    except DmpjoinError:
        raise FileFormatError(
            f"{path}: the piece between entry and exit has too few samples"
        ) from None


def _join_cuts(
    main: Demonstration, meta: dict[str, Any], where: str, to_stroke: Any, path: Path
) -> tuple[tuple[int | None, int | None], tuple[bool, bool]]:
    """Entry and exit samples of the main stroke, from the metadata or automatic, and
    whether each is automatic.

    A point in the metadata is cut at the nearest sample; ``null`` means no cut (the
    letter joins from rest there); a missing field means the automatic point
    (:func:`~dmpjoin.handwriting.recording.join_points`), up to which the whole letter
    is re-timed instead of cut (:func:`~dmpjoin.handwriting.forms.moving_ends`).
    """
    try:
        auto = recording.join_points(main)
    except DmpjoinError as exc:
        raise FileFormatError(f"{path}: {exc}") from None
    out: list[int | None] = []
    automatic: list[bool] = []
    for side, field_name in enumerate(("entry", "exit")):
        automatic.append(field_name not in meta)
        if field_name not in meta:
            out.append(auto[side])
        elif meta[field_name] is None:
            out.append(None)
        else:
            target = to_stroke(point(meta[field_name], f"{where}: {field_name}"))
            out.append(int(np.argmin(np.linalg.norm(main.y - target, axis=1))))
    return (out[0], out[1]), (automatic[0], automatic[1])


def _forms(
    main: Demonstration,
    meta: dict[str, Any],
    where: str,
    joins: list[bool],
    to_stroke: Any,
    path: Path,
    x_height: float | None = None,
) -> dict[str, Demonstration]:
    """The main stroke's piece for every form it has (see "Entry and exit points"):
    the whole letter, re-timed to move at an automatic joining end, cut at a point the
    metadata gives."""
    n = main.n_samples
    (entry, exit_), automatic = (
        _join_cuts(main, meta, where, to_stroke, path)
        if joins[0] or joins[1]
        else ((None, None), (False, False))
    )
    if entry is not None and exit_ is not None and entry >= exit_:
        raise FileFormatError(f"{where}: the entry point comes after the exit point")
    pieces: dict[str, Demonstration] = {}
    # one re-timing per piece: its forms share their lead-in, lead-out and speed
    retimers: dict[tuple[int, int], forms.MovingEnds] = {}
    for form in FORMS if (joins[0] or joins[1]) else ("isolated",):
        moving_in, moving_out = FORM_ENDS[form]
        a = entry if (moving_in and joins[0] and entry is not None) else 0
        b = exit_ if (moving_out and joins[1] and exit_ is not None) else n - 1
        # an end given in the metadata is cut there; an automatic one re-timed
        cut_a = a if a > 0 and not automatic[0] else 0
        cut_b = b if b < n - 1 and not automatic[1] else n - 1
        piece = main if (cut_a, cut_b) == (0, n - 1) else _cut(main, cut_a, cut_b, path)
        retime_in = a - cut_a if a > 0 and automatic[0] else None
        retime_out = b - cut_a if b < n - 1 and automatic[1] else None
        if retime_in is not None or retime_out is not None:
            retime = retimers.setdefault((cut_a, cut_b), forms.MovingEnds(piece, x_height))
            piece = retime(retime_in, retime_out)
        pieces[form] = piece
    return pieces


def learn_glyph(
    char: str,
    read: list[list[Demonstration]],
    files: list[list[Path]],
    meta: dict[str, Any],
    x_height: float,
    origin: tuple[float, float],
    scale: float,
    kernel_rate: float,
    stretch: float = 1.0,
    report: LearnReport | None = None,
    flags: Sequence[SampleFlag] = (),
) -> Letter:
    """One glyph from its strokes as read (:func:`~.letterfolder.read_glyph`), ``files``
    naming them; ``meta`` already checked (:func:`~.letterfolder.check_glyph_meta`). Its
    odd samples, ``flags`` (:func:`~dmpjoin.handwriting.learncheck.odd_samples`), are left
    out and every form is checked (:mod:`~dmpjoin.handwriting.learncheck`), into
    ``report``."""
    where = f"glyph {char!r} in {METADATA}"
    # raw[stroke][sample]
    raw = [[slowed(d, stretch) for d in samples] for samples in read]
    # the samples that differ from their siblings are left out (never averaged in), of
    # the glyph's origin too: an odd sample written farther left would move every other
    keep = [k for k in range(len(read[0])) if k not in {f.sample for f in flags}]
    raw = [[samples[k] for k in keep] for samples in raw]
    all_x = np.concatenate([d.y[:, 0] for samples in raw for d in samples])
    given = number(meta["left"], f"{where}: left") if "left" in meta else None
    left = glyph_left((d.y[:, 0] for samples in raw for d in samples), given)
    files = [[samples[k] for k in keep] for samples in files]
    if report is not None:
        report.flags.extend(flags)
    shift = np.array([left, 0.0])
    strokes = [
        [
            Demonstration(d.t, (d.y - shift) * scale, d.velocity[0] * scale, d.velocity[-1] * scale)
            for d in samples
        ]
        for samples in raw
    ]
    default_joins = char.isascii() and char.islower()
    joins = meta.get("joins", [default_joins, default_joins])
    if (
        not isinstance(joins, list)
        or len(joins) != 2
        or not all(isinstance(j, bool) for j in joins)
    ):
        raise FileFormatError(f"{where}: 'joins' must be two booleans, got {brief(joins)}")
    if "advance" in meta:
        advance = number(meta["advance"], f"{where}: advance", positive=True) * scale
    elif joins[1]:
        # joined on the right, the next letter starts where this one ends (as in a font);
        # with several samples, where they end on average
        advance = float(np.mean([d.y[-1, 0] for d in strokes[0]]))
    else:
        advance = float((all_x.max() - left) + 0.1 * x_height) * scale

    def to_stroke(point: np.ndarray) -> np.ndarray:
        return np.asarray((point - [left, origin[1]]) * scale)

    # pieces[sample][form]
    pieces = [
        _forms(main, meta, where, joins, to_stroke, path, x_height * scale)
        for main, path in zip(strokes[0], files[0], strict=True)
    ]
    forms: dict[str, dict[str, Primitive]] = {}
    distributions: dict[str, PrimitiveDistribution] = {}
    learned: dict[tuple[int, ...], dict[str, Primitive]] = {}
    spreads: dict[tuple[int, ...], PrimitiveDistribution] = {}
    checks: list[FormCheck] = []
    for form in pieces[0]:
        demos = [p[form] for p in pieces]
        key = tuple(id(d) for d in demos)
        if key not in learned:
            learned[key], spread, found = learn_form(
                char, form, demos, keep, x_height * scale, kernel_rate
            )
            checks.extend(found)
            if spread is not None:
                spreads[key] = spread
        forms[form] = learned[key]
        if key in spreads:
            distributions[form] = spreads[key]
    if report is not None:
        report.forms.extend(checks)
    for check in checks:
        if check.problem is not None:
            path = files[0][keep.index(check.worst_sample)]
            raise FileFormatError(f"{path}: {check.problem}")
    extras = tuple(learn_samples(samples, kernel_rate)[0] for samples in strokes[1:])
    first = pieces[0]
    # written joined on the left, the letter runs from its entry to its end (or its exit)
    joined_ref = (
        first["final"].y if "final" in first and first["final"] is not strokes[0][0] else None
    )
    return Letter(
        char,
        advance,
        joins[0],
        joins[1],
        forms,
        extras,
        tuple(samples[0].y for samples in strokes),
        joined_ref,
        distributions,
    )
