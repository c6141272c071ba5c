"""The legibility report: the scores of :func:`legibility.check` and their verdicts.

Each score is one measured thing (a letter in a word, a pair of neighbours, a seam, a
connector, a junction); :class:`Report` holds them all with the targets of issue 18 and
names the worst letters and pairs, the ones to record again. The measures themselves are
in :mod:`dmpjoin.handwriting.legibility`.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

#: A letter keeps its shape when this share of its lone self is covered.
KEPT = 0.9
#: Neighbours touch when more than this share of the later letter lies near the earlier.
TOUCHING = 0.15
#: A connector whose ink leaves its two letters' box by more than this (x-heights)
#: swings out of the word.
STRAY = 0.5


@dataclass(frozen=True)
class LetterScore:
    """A letter of a word against the same letter alone: ``kept`` is its shape kept."""

    word: str
    position: int
    char: str
    form: str
    kept: float


@dataclass(frozen=True)
class PairScore:
    """Two neighbouring letters: ``near`` is the share of the later one near the earlier."""

    word: str
    position: int
    pair: str
    near: float

    @property
    def touching(self) -> bool:
        """More than ``TOUCHING`` of the later letter lies on the earlier one."""
        return self.near > TOUCHING


@dataclass(frozen=True)
class SeamScore:
    """A seam: its peak acceleration over the letters' 99th percentile."""

    word: str
    between: str
    ratio: float


@dataclass(frozen=True)
class StrayScore:
    """A connector: how far (x-heights) its ink leaves its two letters' box."""

    word: str
    between: str
    stray: float


@dataclass(frozen=True)
class JunctionScore:
    """A seam's lowest speed over its stroke's median; ``cusp``: the path turns back."""

    word: str
    between: str
    ratio: float
    cusp: bool


def _share(flags: Sequence[bool]) -> float:
    return float(np.mean(flags)) if len(flags) else float("nan")


@dataclass(frozen=True)
class Report:
    """The legibility of words written from a letter set (:func:`check`)."""

    set_name: str
    words: tuple[str, ...]
    letters: tuple[LetterScore, ...]
    pairs: tuple[PairScore, ...]
    seams: tuple[SeamScore, ...]
    junctions: tuple[JunctionScore, ...]
    tempo: float
    recorded_tempo: float
    word_gap: float
    strays: tuple[StrayScore, ...] = ()

    @property
    def shape_kept(self) -> float:
        """Share of the letters in words that keep ``KEPT`` of their lone shape."""
        return _share([s.kept >= KEPT for s in self.letters])

    @property
    def touching(self) -> float:
        """Share of neighbouring pairs that touch."""
        return _share([p.touching for p in self.pairs])

    @property
    def seam_ratio(self) -> float:
        """The largest seam acceleration over the letters' 99th percentile."""
        return max((s.ratio for s in self.seams), default=float("nan"))

    @property
    def median_seam_ratio(self) -> float:
        """The median seam ratio."""
        return float(np.median([s.ratio for s in self.seams])) if self.seams else float("nan")

    @property
    def junction_ratio(self) -> float:
        """The lowest junction speed over its stroke's median, away from cusps."""
        return min((j.ratio for j in self.junctions if not j.cusp), default=float("nan"))

    @property
    def connector_stray(self) -> float:
        """The farthest a connector's ink leaves its letters' box (x-heights)."""
        return max((c.stray for c in self.strays), default=0.0)

    @property
    def tempo_ratio(self) -> float:
        """Written over recorded pen-down speed."""
        return self.tempo / self.recorded_tempo

    def worst_letters(self, n: int = 5) -> list[tuple[str, str, float]]:
        """The ``n`` (glyph, form) with the lowest mean shape kept, with it."""
        groups: dict[tuple[str, str], list[float]] = {}
        for s in self.letters:
            groups.setdefault((s.char, s.form), []).append(s.kept)
        means = sorted((float(np.mean(v)), key) for key, v in groups.items())
        return [(char, form, mean) for mean, (char, form) in means[:n]]

    def worst_pairs(self, n: int = 5) -> list[PairScore]:
        """The ``n`` pairs whose later letter lies most on the earlier one."""
        return sorted(self.pairs, key=lambda p: -p.near)[:n]

    def summary(self) -> dict[str, float]:
        """The headline figures (the targets of issue 18)."""
        return {
            "shape_kept": self.shape_kept,
            "touching": self.touching,
            "seam_ratio": self.seam_ratio,
            "median_seam_ratio": self.median_seam_ratio,
            "junction_ratio": self.junction_ratio,
            "tempo_ratio": self.tempo_ratio,
            "word_gap": self.word_gap,
            "connector_stray": self.connector_stray,
        }

    def to_dict(self) -> dict[str, Any]:
        """Plain JSON values: the summary, every score, the worst letters and pairs."""
        return {
            "set": self.set_name,
            "words": list(self.words),
            "summary": self.summary(),
            "tempo": self.tempo,
            "recorded_tempo": self.recorded_tempo,
            "worst_letters": [
                {"char": c, "form": f, "kept": k} for c, f, k in self.worst_letters()
            ],
            "worst_pairs": [asdict(p) for p in self.worst_pairs()],
            "letters": [asdict(s) for s in self.letters],
            "pairs": [asdict(p) for p in self.pairs],
            "seams": [asdict(s) for s in self.seams],
            "junctions": [asdict(j) for j in self.junctions],
            "strays": [asdict(c) for c in self.strays],
        }

    def format(self) -> str:
        """The report as text: figures against their targets, worst letters and pairs."""
        lines = [
            f"legibility of {len(self.words)} words written from {self.set_name!r}:",
            f"  letters keeping >= {KEPT:.0%} of their shape  {self.shape_kept:7.1%}"
            "   (target >= 95 %)",
            f"  touching neighbours                   {self.touching:7.1%}"
            f"   (target <= 2 %, {len(self.pairs)} pairs)",
            f"  seam acceleration / letters' p99      {self.seam_ratio:7.2f}"
            f"   (target <= 1.2; median {self.median_seam_ratio:.2f})",
            f"  lowest junction speed / median        {self.junction_ratio:7.2f}"
            "   (target >= 0.5, away from cusps)",
            f"  tempo written / recorded              {self.tempo_ratio:7.2f}"
            f"   ({self.tempo:.2f} against {self.recorded_tempo:.2f} x-heights/s)",
            f"  clear space between words             {self.word_gap:7.2f}"
            "   x-heights (target >= 0.5)",
            f"  connector ink outside its letters' box {self.connector_stray:6.2f}"
            f"   x-heights (target <= {STRAY:g})",
            "  worst letters (glyph, form, shape kept): "
            + ", ".join(f"{c} {f} {k:.0%}" for c, f, k in self.worst_letters()),
            "  worst pairs (share of the later letter on the earlier): "
            + ", ".join(f"{p.pair} in {p.word!r} {p.near:.0%}" for p in self.worst_pairs()),
        ]
        return "\n".join(lines)
