"""Legibility of words written from real letters recorded one at a time (issue 18).

``.venv/bin/python bench/bench_legibility.py [--out bench/results_legibility.json]
[--figure docs/images/legibility.png]`` learns each letter folder below, writes words
from its own letters (:func:`dmpjoin.handwriting.legibility.check`) and prints the
targets' table:

* ``tests/data/ujipenchars2/W01``: UJIpenchars2 writer W01, a-z, 2 samples each (CC BY 4.0;
  ``bench/letter_data.py`` builds it from the excerpt beside it);
* ``tests/data/lasa-letters``: LASA's human pen shapes as letters (c j l n p r s w z);
* ``tests/data/studio-recorded/letters`` when present: a-z recorded through the studio;
* the built-in Hershey set, for comparison.

The recorded tempo is measured on the folder's own files (every sample of every main
stroke, its at-rest ends trimmed as Learn trims them), in x-heights per second.
``--figure`` draws the same words from every set, one row per set.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "src"))

from dmpjoin import read_demonstration  # noqa: E402
from dmpjoin.handwriting import recording  # noqa: E402
from dmpjoin.handwriting.builtin import builtin_letters  # noqa: E402
from dmpjoin.handwriting.legibility import Report, check  # noqa: E402
from dmpjoin.handwriting.letters import LetterSet  # noqa: E402
from dmpjoin.handwriting.userset import learn_letters  # noqa: E402

FOLDERS = {
    "UJIpenchars2 W01": ROOT / "tests" / "data" / "ujipenchars2" / "W01",
    "LASA letters": ROOT / "tests" / "data" / "lasa-letters",
    "studio recorded": ROOT / "tests" / "data" / "studio-recorded" / "letters",
}
#: Words drawn in the figure (where the set has their letters).
FIGURE_WORDS = ("hello world", "garden", "quick jumps", "little people")
TARGETS = {
    "shape_kept": ">= 0.95",
    "touching": "<= 0.02",
    "seam_ratio": "<= 1.2",
    "junction_ratio": ">= 0.5",
    "tempo_ratio": "0.67-1.5",
    "word_gap": ">= 0.5",
    "connector_stray": "<= 0.5",
}


def recorded_tempo(folder: Path) -> float:
    """Mean pen-down speed (x-heights/s) of a folder's main strokes as recorded."""
    meta = json.loads((folder / "letters.json").read_text())
    length = duration = 0.0
    for path in sorted(folder.glob("*.0.*")):
        if path.suffix.lower() not in (".csv", ".npy", ".npz", ".json"):
            continue
        demo = recording.trim_rest(read_demonstration(path), strict=False)
        length += float(np.linalg.norm(np.diff(demo.y, axis=0), axis=1).sum())
        duration += demo.duration
    return length / duration / float(meta["x_height"])


def sets() -> list[tuple[str, LetterSet, float | None]]:
    """Every letter set of the benchmark, with its recorded tempo (None: the set's)."""
    out: list[tuple[str, LetterSet, float | None]] = []
    for name, folder in FOLDERS.items():
        if (folder / "letters.json").is_file():
            out.append((name, learn_letters(folder, extend=False), recorded_tempo(folder)))
    out.append(("built-in", builtin_letters(), None))
    return out


def table(rows: list[tuple[str, Report, float]]) -> str:
    head = ["set", "words", "letters", *TARGETS, "seams<=1.2", "check s"]
    lines = [" | ".join(head), " | ".join("---" for _ in head)]
    lines.append(" | ".join(["target", "", "", *TARGETS.values(), "", ""]))
    for name, report, seconds in rows:
        figures = report.summary()
        within = np.mean([s.ratio <= 1.2 for s in report.seams]) if report.seams else np.nan
        lines.append(
            " | ".join(
                [
                    name,
                    str(len(report.words)),
                    str(len(report.letters)),
                    *(f"{figures[key]:.3g}" for key in TARGETS),
                    f"{within:.0%}",
                    f"{seconds:.1f}",
                ]
            )
        )
    return "\n".join(lines)


def figure(letter_sets: list[tuple[str, LetterSet, float | None]], path: Path) -> None:
    """The figure words written from every set, a row each."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from dmpjoin.handwriting import write

    fig, axes = plt.subplots(len(letter_sets), 1, figsize=(12, 1.9 * len(letter_sets)))
    for ax, (name, letters, _) in zip(np.atleast_1d(axes), letter_sets, strict=True):
        words = [w for w in FIGURE_WORDS if all(c in letters or c == " " for c in w)]
        text = "  ".join(words) or "".join(sorted(letters.letters))[:12]
        hw = write(text, letters, x_height=10.0, width=1e4)
        for stroke in hw.strokes:
            ax.plot(*stroke.trajectory.y.T, color="k", lw=1.2)
        ax.set_aspect("equal")
        ax.axis("off")
        ax.set_title(name, loc="left", fontsize=10)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=90)
    plt.close(fig)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=None, help="JSON of every figure")
    parser.add_argument("--figure", type=Path, default=None, help="PNG of the words")
    args = parser.parse_args()
    letter_sets = sets()
    rows = []
    results = {}
    for name, letters, tempo in letter_sets:
        start = time.perf_counter()
        report = check(letters, recorded_tempo=tempo)
        seconds = time.perf_counter() - start
        rows.append((name, report, seconds))
        results[name] = {
            **report.summary(),
            "words": list(report.words),
            "worst_letters": report.worst_letters(8),
            "worst_pairs": [(p.word, p.pair, p.near) for p in report.worst_pairs(8)],
            "check_seconds": seconds,
        }
    print(table(rows))
    for name, report, _ in rows:
        print(f"\n{name}\n{report.format()}")
    if args.out:
        args.out.write_text(json.dumps(results, indent=1, default=float) + "\n")
    if args.figure:
        figure(letter_sets, args.figure)


if __name__ == "__main__":
    main()
