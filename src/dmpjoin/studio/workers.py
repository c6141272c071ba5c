"""The studio's writers: ``POST /api/write`` in a pool of worker processes.

Writing is Python and numpy that holds the interpreter lock: in the server's own
threads, 16 concurrent writes would take turns on one core however many the machine
has. :func:`write_json` hands each write to one of :data:`WORKERS` processes (spawned,
not forked: the server runs threads). A worker reads the learned set from its file
(``.studio/letterset.json``, written atomically by each Learn) the first time it is
asked for it and again when the file changed (its size, time and inode), and keeps its
own connectors and joined strokes (:data:`dmpjoin.handwriting.strokejoin.JOINED`) between
requests. What goes to a worker and back is plain data: the request's options, and the
JSON-ready answer.

After a Learn, :func:`warm` has every worker read the new set before Learn answers, so
the first write after it does not pay the worker's start and the strict reading of the
file: each worker takes one warm-up task and waits at a barrier until all have (a worker
that waits takes no other task). The warm-up also computes what every write needs of each
letter (:func:`prepare`); a write still learns the connectors of the letter pairs it
meets for the first time. A worker imports what writing imports on first use as it
starts (:func:`~dmpjoin.handwriting.writer.load_dependencies`), not at its first write.
The studio starts the warm-up as soon as the Learn's child has saved the set, while the
child reviews it (:func:`start_warm`).

A worker that dies is replaced: its request answers 500 (with an id in the log), the
next ones go to a fresh pool.
"""

from __future__ import annotations

import logging
import multiprocessing
import os
import threading
import warnings
from concurrent.futures import Future, ProcessPoolExecutor
from concurrent.futures.process import BrokenProcessPool
from pathlib import Path
from typing import Any

import numpy as np

from ..handwriting.quality import junction_speed_ratios
from ..penpath import Handwriting

logger = logging.getLogger("dmpjoin.studio")

#: Worker processes writing for the studio (at most the machine's cores, and 2).
WORKERS = max(1, min(2, os.cpu_count() or 1))

#: Longest wait (s) of a worker at the warm-up barrier for the others.
WARM_SECONDS = 30.0

_LOCK = threading.Lock()
_POOL: ProcessPoolExecutor | None = None
#: In a worker: the barrier its pool's warm-ups meet at (from the pool's initializer).
_BARRIER: Any = None
#: In a worker: the letter sets it read, by path, with the file's identity.
_SETS: dict[str, tuple[tuple[int, int, int], Any]] = {}


def _identity(path: Path) -> tuple[int, int, int]:
    info = path.stat()
    return info.st_size, info.st_mtime_ns, info.st_ino


def _start_worker(barrier: Any) -> None:
    global _BARRIER
    from .._threads import limit_blas_threads
    from ..handwriting.writer import load_dependencies

    limit_blas_threads()  # many small products: one BLAS thread per worker
    # what the first write would import (0.25 s): a Learn starts the writers (start),
    # so they import it while its child learns
    load_dependencies()
    _BARRIER = barrier


def _warm(letters_path: str, source: str | None = None) -> int:
    """In a worker: read the set at ``letters_path`` (from ``source``: :func:`warm`) and
    :func:`prepare` it, then wait for the other workers."""
    prepare(_letters(letters_path, source))
    try:
        _BARRIER.wait(WARM_SECONDS)
    except threading.BrokenBarrierError:  # a worker did not come (it died): go on
        _BARRIER.reset()
    return os.getpid()


def _letters(path: str, source: str | None = None) -> Any:
    """The letter set saved at ``path`` (read again when the file changed); ``source``:
    read it from this file, kept as ``path``'s by the file's identity (:func:`warm`)."""
    from ..handwriting.cache import share_connectors
    from ..handwriting.letterformat import load_letters

    read = source or path
    try:
        identity = _identity(Path(read))
    except FileNotFoundError:
        if read == path:
            raise
        read = path  # renamed meanwhile: the Learn is done, its file is ``path``
        identity = _identity(Path(read))
    kept = _SETS.get(path)
    if kept is None or kept[0] != identity:
        if len(_SETS) >= 4 and kept is None:
            _SETS.clear()
        # a set learned again keeps the connectors this worker learned for the last one
        letters = share_connectors(load_letters(read), None if kept is None else kept[1])
        kept = (identity, letters)
        _SETS[path] = kept
    return kept[1]


def prepare(letters: Any, kind: str = "modified") -> None:
    """Compute what every write with ``letters`` needs of each letter, whatever its
    text: the ink the layout places it by (:attr:`~dmpjoin.handwriting.letters.Letter.ink`)
    and the end accelerations of each form's ``kind`` primitive
    (:func:`~dmpjoin.handwriting.plan.kept_end_accelerations`); both are kept."""
    from ..handwriting.plan import kept_end_accelerations

    for letter in letters.letters.values():
        letter.ink  # noqa: B018 - a cached property: computed here, kept on the letter
        for forms in letter.forms.values():
            if kind in forms:
                kept_end_accelerations(forms[kind], 0.0)


def _write(letters_path: str, options: dict[str, Any], compare: bool) -> dict[str, Any]:
    """In a worker: the answer of ``POST /api/write`` but ``stale`` (the server's)."""
    from ..handwriting import write
    from ..handwriting.writer import default_speed, missing_characters

    letters = _letters(letters_path)
    chosen = {**options, "letters": letters}
    # the person's own tempo: as many x-heights per second as recorded
    chosen["speed"] = default_speed(letters, options["x_height"])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        out: dict[str, Any] = {"overlap": handwriting_json(write(**chosen))}
        out["missing"] = list(missing_characters(options["text"], letters))
        if compare:
            simple = {**chosen, "method": "simple", "kind": "original"}
            if "original" not in letters.kinds():
                simple["kind"] = "modified"
            out["simple"] = handwriting_json(write(**simple))
    return out


def handwriting_json(hw: Handwriting, rate_limit: int = 4000) -> dict[str, Any]:
    """What the page animates: pen-down strokes and pen-up moves with time, and junctions.

    Each stroke is ``{"t": [s], "x": [px], "y": [px, up], "speed": [px/s],
    "junctions": [s]}`` decimated to at most ``rate_limit`` samples in all.
    """
    total = sum(len(s.trajectory.t) for s in hw.strokes) + sum(len(m.t) for m in hw.travels)
    step = max(1, total // rate_limit)
    pieces = [(s.trajectory.t, s.trajectory.y, s.trajectory.speed) for s in hw.strokes]
    pieces += [(m.t, m.y, m.speed) for m in hw.travels]
    kept = []
    for t, y, speed in pieces:  # every step-th sample and the last one
        index = np.arange(0, len(t), step)
        if index[-1] != len(t) - 1:
            index = np.append(index, len(t) - 1)
        kept.append(np.column_stack([t[index], y[index, 0], y[index, 1], speed[index]]))
    # rounded and listed at once, then cut into the pieces
    table = np.concatenate(kept)
    columns = [np.round(table[:, 0], 4).tolist()]
    columns += [np.round(table[:, k], 3).tolist() for k in (1, 2, 3)]
    ends = np.cumsum([len(k) for k in kept]).tolist()
    packed = [
        dict(zip(("t", "x", "y", "speed"), (c[start:end] for c in columns), strict=True))
        for start, end in zip([0, *ends[:-1]], ends, strict=True)
    ]
    strokes = packed[: len(hw.strokes)]
    travels = packed[len(hw.strokes) :]
    for item, stroke in zip(strokes, hw.strokes, strict=True):
        item["junctions"] = np.round(np.asarray(stroke.junction_times), 4).tolist()
        item["letters"] = stroke.letters
    # junction speeds only: the distance from the references (quality.font_distance) is
    # quadratic in the samples and not needed to show the writing
    ratios = np.concatenate([junction_speed_ratios(s) for s in hw.strokes])
    return {
        "strokes": strokes,
        "travels": travels,
        "duration": float(max(s.trajectory.t[-1] for s in hw.strokes)),
        "quality": {
            "n_strokes": len(hw.strokes),
            "n_junctions": int(ratios.size),
            "min_junction_ratio": float(ratios.min()) if ratios.size else None,
            "mean_junction_ratio": float(ratios.mean()) if ratios.size else None,
        },
    }


def _pool() -> ProcessPoolExecutor:
    """The worker pool, started on first use."""
    global _POOL
    with _LOCK:
        if _POOL is None:
            context = multiprocessing.get_context("spawn")
            _POOL = ProcessPoolExecutor(
                WORKERS,
                context,
                initializer=_start_worker,
                initargs=(context.Barrier(WORKERS),),
            )
        return _POOL


def _drop(pool: ProcessPoolExecutor) -> None:
    """Forget a broken ``pool``: the next call starts a fresh one."""
    global _POOL
    with _LOCK:
        if _POOL is pool:
            _POOL = None
    pool.shutdown(wait=False, cancel_futures=True)


def write_json(letters_path: Path, options: dict[str, Any], compare: bool) -> dict[str, Any]:
    """Write in a worker process (module doc): the overlap (and, with ``compare``, the
    simple) joining of ``options`` (:func:`~dmpjoin.handwriting.write`'s arguments but
    ``letters`` and ``speed``) with the set saved at ``letters_path``; ``missing``."""
    pool = _pool()
    try:
        return pool.submit(_write, str(letters_path), options, compare).result()
    except BrokenProcessPool:
        _drop(pool)
        raise


class Warming:
    """Warm-ups under way (:func:`start_warm`); :meth:`wait` for them."""

    def __init__(self, pool: ProcessPoolExecutor, futures: list[Future[int]]) -> None:
        self._pool = pool
        self._futures = futures

    def wait(self) -> set[int]:
        """The process ids of the workers that read the set: all :data:`WORKERS` of
        them, or fewer when the warm-up failed (a worker died, the barrier timed out,
        the file cannot be read); a failed warm-up is logged and changes nothing, as the
        next write reads the set itself and answers any error as its own."""
        ready: set[int] = set()
        for future in self._futures:
            try:
                ready.add(future.result())
            except BrokenProcessPool:
                _drop(self._pool)
            except Exception as exc:  # the write that follows answers it as documented
                logger.warning("studio: warming the writers failed: %r", exc)
        return ready


def start_warm(letters_path: Path, source: Path | None = None) -> Warming:
    """Have every worker read the set saved at ``letters_path`` (module doc), from
    ``source`` when given: a file that becomes ``letters_path`` by a rename (the same
    inode, size and time), as a Learn's does, so its writers read it while the Learn
    finishes (:func:`~dmpjoin.studio.learner.run`'s ``saved``)."""
    pool = _pool()
    read = None if source is None else str(source)
    futures = [pool.submit(_warm, str(letters_path), read) for _ in range(WORKERS)]
    return Warming(pool, futures)


def warm(letters_path: Path) -> set[int]:
    """Have every worker read the set saved at ``letters_path`` now (module doc).

    Returns
    -------
    set of int
        As :meth:`Warming.wait`.
    """
    return start_warm(letters_path).wait()


def _ready() -> int:
    return os.getpid()


def start() -> None:
    """Start the worker processes now, without waiting for them (a Learn does, so that
    they have started, imported and are ready to read the new set when it is saved)."""
    pool = _pool()
    try:
        for _ in range(WORKERS):
            pool.submit(_ready)
    except BrokenProcessPool:
        _drop(pool)
    except Exception as exc:  # only a head start: the writes start them, or answer why
        logger.warning("studio: starting the writers failed: %r", exc)


def shutdown() -> None:
    """Stop the worker processes (they start again at the next write)."""
    global _POOL
    with _LOCK:
        pool, _POOL = _POOL, None
    if pool is not None:
        pool.shutdown(wait=True, cancel_futures=True)
