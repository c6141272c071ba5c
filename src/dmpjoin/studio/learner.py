"""The studio's Learn in a child process, within a time and memory budget.

:meth:`~dmpjoin.studio.project.Project.learn` has a child (``python -m
dmpjoin.studio.learner``) learn a snapshot of the project folder: it learns it
(:func:`~dmpjoin.handwriting.userset.learn_report`), writes ``letterset.json``
(:func:`~dmpjoin.handwriting.letterformat.save_letters`) into ``OUT`` and says so on its
standard output (``saved``), reviews it (:func:`~dmpjoin.studio.review.review`) and writes

* ``report.json``, exit status 0; or
* ``error.json``: ``{"error": message}`` for a folder the library refuses
  (:class:`~dmpjoin.errors.DmpjoinError`), ``{"error": ..., "errno": n}`` for an
  ``OSError``, ``{"error": ..., "memory": true}`` past :data:`LEARN_MEMORY`; exit status 3.

The studio reads the saved set (and its writers do) while the child reviews it
(:func:`run`'s ``saved``). The child takes its job (``[SNAPSHOT, OUT]``, one JSON line)
on its standard input, so the next one is started, and has imported what it needs,
while a Learn runs (:data:`SPARE`): a Learn after the first does not wait for a
Python to start.

Why a process: Learn is seconds to minutes of Python and numpy that would hold the
server's interpreter lock, so every write and page load would wait for it; in its own
process it uses another core, its address space is limited (``RLIMIT_AS`` =
:data:`LEARN_MEMORY`), and the studio stops it after :data:`LEARN_SECONDS`. The child
exits by itself when the studio is gone (its parent process changes) or closes its
standard input without a job.
"""

from __future__ import annotations

import atexit
import json
import os
import resource
import subprocess
import sys
import tempfile
import threading
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

#: Seconds a Learn may take (wall clock) before the studio stops it (a 413 answer).
LEARN_SECONDS = 300.0
#: Address space of the Learn process (bytes); past it the Learn is a 413 answer.
LEARN_MEMORY = 2 * 2**30
LETTERS = "letterset.json"
REPORT = "report.json"
ERROR = "error.json"
#: What the child prints once ``letterset.json`` is written.
SAVED = "saved"

_LOCK = threading.Lock()
#: The child started for the next Learn (module doc) and the file of its errors, or None.
SPARE: tuple[subprocess.Popen[bytes], Any] | None = None


class LearnFailed(Exception):
    """A Learn the child could not finish: ``status`` (413, 422) and the message."""

    def __init__(self, message: str, status: int = 422) -> None:
        super().__init__(message)
        self.status = status


def _start() -> tuple[subprocess.Popen[bytes], Any]:
    """A child waiting for its job, and the file its errors go to (a temporary file, not
    a pipe that could fill while the parent waits for ``saved``)."""
    errors = tempfile.TemporaryFile()
    child = subprocess.Popen(
        [sys.executable, "-m", "dmpjoin.studio.learner"],
        stdin=subprocess.PIPE,
        stdout=subprocess.PIPE,
        stderr=errors,
    )
    return child, errors


def _take() -> tuple[subprocess.Popen[bytes], Any]:
    """The spare child if it is still waiting, else a new one; a spare for the next
    Learn is started either way."""
    global SPARE
    with _LOCK:
        taken, SPARE = SPARE, None
        if taken is not None and taken[0].poll() is not None:
            _close(taken)  # it died meanwhile
            taken = None
        if taken is None:
            taken = _start()
        SPARE = _start()
    return taken


def shutdown() -> None:
    """End the spare child (the studio stops); the next Learn starts one again."""
    global SPARE
    with _LOCK:
        taken, SPARE = SPARE, None
    if taken is not None:
        _close(taken)


atexit.register(shutdown)  # a spare left at exit: ended, not left to its watch thread


def _close(taken: tuple[subprocess.Popen[bytes], Any]) -> None:
    child, errors = taken
    if child.stdin is not None and not child.stdin.closed:
        child.stdin.close()  # no job: it exits
    try:
        child.wait(timeout=10)
    except subprocess.TimeoutExpired:
        child.kill()
        child.wait()
    if child.stdout is not None:
        child.stdout.close()
    errors.close()


def run(
    snapshot: Path,
    out: Path,
    seconds: float = LEARN_SECONDS,
    saved: Callable[[Path], None] | None = None,
) -> tuple[Any, dict[str, Any]]:
    """Learn ``snapshot`` in a child process; ``out/letterset.json`` holds the set after.

    Once the child has written the set, this reads it (strictly:
    :func:`~dmpjoin.handwriting.letterformat.load_letters`) while the child reviews it.

    Parameters
    ----------
    snapshot, out : Path
    seconds : float
        The time budget (wall clock, from the job's start).
    saved : callable, optional
        Called with the path of ``letterset.json`` once the child has written it, before
        it is read here; what it raises stops the child and is raised.

    Returns
    -------
    LetterSet, dict
        The set and the report (:meth:`~dmpjoin.studio.project.Project.learn`).

    Raises
    ------
    LearnFailed
        The library refused the folder (422), or the Learn went past
        :data:`LEARN_SECONDS` or :data:`LEARN_MEMORY` (413).
    OSError
        The child could not read or write the files (its errno), or not start.
    FileFormatError
        The set the child wrote does not load.
    RuntimeError
        The child failed otherwise (its last output lines).
    """
    from ..handwriting.letterformat import load_letters

    out.mkdir(parents=True, exist_ok=True)
    letters = None
    child, errors = _take()
    expired = threading.Event()

    def stop() -> None:
        expired.set()
        child.kill()

    timer = threading.Timer(seconds, stop)
    timer.daemon = True
    assert child.stdin is not None and child.stdout is not None
    try:
        try:
            child.stdin.write((json.dumps([str(snapshot), str(out)]) + "\n").encode())
            child.stdin.close()
        except BrokenPipeError:  # it died before its job: its output says why
            pass
        timer.start()
        line = child.stdout.readline().decode("utf-8", "replace").strip()
        if line == SAVED:
            if saved is not None:
                saved(out / LETTERS)
            letters = load_letters(out / LETTERS)
        child.wait()
    except BaseException:
        child.kill()
        raise
    finally:
        timer.cancel()
        child.wait()
        child.stdout.close()
        errors.seek(0)
        stderr = errors.read()
        errors.close()
    if expired.is_set():
        for name in (LETTERS, REPORT):
            (out / name).unlink(missing_ok=True)
        raise LearnFailed(
            f"Learn took longer than {seconds:g} s and was stopped: learn fewer glyphs "
            "or samples at a time",
            413,
        )
    if child.returncode == 0:
        report: dict[str, Any] = json.loads((out / REPORT).read_text(encoding="utf-8"))
        return (letters if letters is not None else load_letters(out / LETTERS)), report
    error = out / ERROR
    if child.returncode == 3 and error.is_file():
        failed = json.loads(error.read_text(encoding="utf-8"))
        if "errno" in failed:
            raise OSError(int(failed["errno"]), str(failed["error"]))
        raise LearnFailed(str(failed["error"]), 413 if failed.get("memory") else 422)
    tail = stderr.decode("utf-8", "replace").strip().splitlines()[-3:]
    raise RuntimeError(f"the Learn process exited with {child.returncode}: {' | '.join(tail)}")


def _exit_with_parent() -> None:
    """Exit when the process that started this one is gone (the studio was killed)."""
    parent = os.getppid()

    def watch() -> None:
        while True:
            time.sleep(0.5)
            if os.getppid() != parent:
                os._exit(1)

    threading.Thread(target=watch, daemon=True).start()


def main(argv: list[str]) -> int:
    """The child: import, then learn the job read from standard input (module doc);
    ``argv`` (``SNAPSHOT OUT``) gives the job instead."""
    _exit_with_parent()
    resource.setrlimit(resource.RLIMIT_AS, (LEARN_MEMORY, LEARN_MEMORY))
    from .._atomic import atomic_write_text
    from .._threads import limit_blas_threads
    from ..errors import DmpjoinError
    from ..handwriting.letterfolder import read_metadata
    from ..handwriting.letterformat import save_letters
    from ..handwriting.userset import learn_report
    from .review import refused_json, review

    limit_blas_threads()
    if argv:
        snapshot, out = Path(argv[0]), Path(argv[1])
    else:
        job = sys.stdin.readline()
        if not job:
            return 0  # a spare the studio did not need
        snapshot, out = (Path(p) for p in json.loads(job))

    def failed(body: dict[str, Any]) -> int:
        atomic_write_text(out / ERROR, json.dumps(body))
        return 3

    try:
        meta = read_metadata(snapshot)
        letters, checked = learn_report(snapshot, extend=False)
        save_letters(letters, out / LETTERS)
        print(SAVED, flush=True)  # the studio reads the set while it is reviewed
        report = review(snapshot, letters, meta, checked.flags)
        report["refused"] = [refused_json(r) for r in checked.refused]
        # the samples left out as odd and every form's check (learncheck.LearnReport)
        report["checks"] = {k: v for k, v in checked.to_dict().items() if k != "refused"}
        atomic_write_text(out / REPORT, json.dumps(report, allow_nan=False))
    except DmpjoinError as exc:
        return failed({"error": str(exc)})
    except MemoryError:
        return failed(
            {"error": f"Learn needed more than {LEARN_MEMORY / 2**30:g} GiB", "memory": True}
        )
    except OSError as exc:
        return failed({"error": exc.strerror or str(exc), "errno": exc.errno or 0})
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
