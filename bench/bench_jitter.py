"""Letters recorded alone with a jittery pen: junction speed and shape per jitter level.

For jitter of 0, 0.25, 0.5, 0.75 and 1 % of the x-height (standard deviation, on every
sample, at rest too) on the synthetic letters "nimua" recorded from rest (as in
``tests/test_recording_jitter.py``, whose helpers this reuses): learned with
``learn_letters`` and written with ``write``, for "nin ini", "minimum" and "aua", the
lowest junction speed over the stroke's median (target >= 0.50) and the largest
distance of a letter from the same letter recorded without jitter, outside the
connecting parts, in % of the x-height (target <= 3 %). ``--raw`` adds the same run
without the smoothing of the jitter (``recording.denoise`` replaced by the identity),
the behaviour before it.

Run: ``.venv/bin/python bench/bench_jitter.py [--seeds 17 18 19] [--raw]`` (about 15 s
per seed and mode here).
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tests"))

from dmpjoin import read_demonstration  # noqa: E402
from dmpjoin.handwriting import quality, recording, write  # noqa: E402
from dmpjoin.handwriting.userset import learn_letters  # noqa: E402
from recorded import X_HEIGHT  # noqa: E402
from test_recording_jitter import LEVELS, WORDS, _folder, _shape_errors  # noqa: E402


def run(shift: int, root: Path) -> Iterator[str]:
    clean = _folder(root / f"clean{shift}", 0.0, shift)
    for level in LEVELS:
        folder = _folder(root / f"jitter{shift}-{level}", level, shift)
        demos = [read_demonstration(p) for p in sorted(folder.glob("*.0.csv"))]
        noise = np.mean([recording.noise_level(d) for d in demos]) / X_HEIGHT
        windows = [recording.smoothing_window(d) for d in demos]
        letters = learn_letters(folder)
        cells = []
        for text in WORDS:
            ratio = quality(write(text, letters)).min_junction_ratio
            try:
                shape = (
                    f"{100 * max(e for _, e in _shape_errors(text, letters, folder, clean)):.1f} %"
                )
            except ValueError:  # a written letter nowhere near its recorded body
                shape = "none near"
            cells.append(f"{ratio:.2f} / {shape}")
        yield (
            f"| {100 * level:.2f} % | {100 * noise:.2f} % | {min(windows)}-{max(windows)} | "
            + " | ".join(cells)
            + " |"
        )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, nargs="+", default=[17], help="jitter seeds")
    parser.add_argument("--raw", action="store_true", help="also without the smoothing")
    args = parser.parse_args()
    header = (
        "| jitter | measured | window | "
        + " | ".join(f'"{w}" ratio / shape' for w in WORDS)
        + " |\n|"
        + "---|" * (3 + len(WORDS))
    )
    modes = [("smoothed", False)] + ([("raw (no smoothing)", True)] if args.raw else [])
    with tempfile.TemporaryDirectory() as tmp:
        for name, raw in modes:
            for shift in args.seeds:
                print(f"\n{name}, jitter seed {shift}\n{header}", flush=True)
                with pytest.MonkeyPatch.context() as patch:
                    if raw:
                        patch.setattr(recording, "denoise", lambda demo: demo)
                    for row in run(shift, Path(tmp) / f"{name[:3]}{shift}"):
                        print(row, flush=True)


if __name__ == "__main__":
    main()
