"""Benchmark: a 1000-character paragraph written end to end with the letter set cached.

Measures ``dmpjoin.handwriting.write`` (loading the cached letter set from disk, laying
out, joining every word by overlapping kernels and rolling it out at 200 Hz, pen-up
travel) on a 1000-character paragraph, in a fresh letter cache that is built first and
then read back (the in-memory copy is dropped before each timed run). The target is
under 2 s. Also prints the tempo, the longest speed plateau and the quality figures of
overlap and simple joining.

BLAS runs single-threaded (as in the CLI): the work is many small solves, on which
threads only contend. ``--threads`` lets BLAS use its default.

Run: ``.venv/bin/python bench/bench_handwriting.py [--repeat N] [--cache-dir DIR]``
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time

from threadpoolctl import threadpool_limits

from dmpjoin.handwriting import builtin_letters, quality, write
from dmpjoin.handwriting.cache import LETTER_SETS

PANGRAMS = (
    "the quick brown fox jumps over the lazy dog",
    "Pack my box with five dozen liquor jugs.",
    "How vexingly quick daft zebras jump!",
    "Sphinx of black quartz, judge my vow.",
    "The five boxing wizards jump quickly.",
)


def paragraph(n_chars: int = 1000) -> str:
    """A paragraph of exactly ``n_chars`` characters built from pangrams."""
    words: list[str] = []
    index = 0
    while len(" ".join(words)) < n_chars:
        words.extend(PANGRAMS[index % len(PANGRAMS)].split())
        index += 1
    return " ".join(words)[:n_chars].rstrip() + "."


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--chars", type=int, default=1000)
    parser.add_argument("--cache-dir", default=None, help="default: a fresh temporary dir")
    parser.add_argument("--threads", action="store_true", help="BLAS with its default threads")
    args = parser.parse_args()
    if args.threads:
        return run(args)
    with threadpool_limits(limits=1, user_api="blas"):
        return run(args)


def run(args: argparse.Namespace) -> int:
    """Measure and print."""
    text = paragraph(args.chars)
    with tempfile.TemporaryDirectory() as tmp:
        cache = args.cache_dir or tmp
        start = time.perf_counter()
        builtin_letters(cache=cache)
        build = time.perf_counter() - start
        times = []
        for _ in range(args.repeat):
            LETTER_SETS.clear()
            start = time.perf_counter()
            hw = write(text, cache_dir=cache)
            times.append(time.perf_counter() - start)
        LETTER_SETS.clear()
        start = time.perf_counter()
        builtin_letters(cache=cache)
        load = time.perf_counter() - start
        q = quality(hw)
        simple = quality(write(text, method="simple", kind="original", cache_dir=cache))
    samples = sum(s.trajectory.n_steps for s in hw.strokes)
    print(f"text: {len(text)} characters, {len(text.split())} words")
    print(f"letter set: built in {build:.2f} s, loaded from the cache in {load * 1e3:.0f} ms")
    print(
        f"write (cache load + layout + join + rollout), best of {args.repeat}: "
        f"{min(times):.3f} s (median {statistics.median(times):.3f} s; target < 2 s)"
    )
    print(
        f"written: {hw.duration:.1f} s of writing, {len(hw.strokes)} strokes, "
        f"{q.n_junctions} junctions, {samples} pen-down samples at 200 Hz"
    )
    print(
        f"tempo {q.letters_per_second:.2f} letters/s (target >= 1.5); longest speed plateau "
        f"(within ±1 %, rest excepted) {1e3 * q.longest_plateau:.0f} ms (target <= 30 ms)"
    )
    print(
        f"overlap: min junction-speed ratio {q.min_junction_ratio:.3f}, "
        f"mean {q.mean_junction_ratio:.3f}; font distance {100 * q.font_distance:.2f} % "
        "of the x-height"
    )
    print(
        f"simple (original DMPs): min junction-speed ratio {simple.min_junction_ratio:.3f}, "
        f"mean {simple.mean_junction_ratio:.3f}; font distance "
        f"{100 * simple.font_distance:.2f} % of the x-height"
    )
    return 0 if min(times) < 2.0 else 1


if __name__ == "__main__":
    raise SystemExit(main())
