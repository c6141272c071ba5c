"""The studio's Learn in a child process, within a time and memory budget.

:meth:`~dmpjoin.studio.project.Project.learn` runs ``python -m dmpjoin.studio.learner
SNAPSHOT OUT`` on a snapshot of the project folder: the child learns it
(:func:`~dmpjoin.handwriting.userset.learn_report`), reviews it
(:func:`~dmpjoin.studio.review.review`) and writes into ``OUT``

* ``letterset.json`` (:func:`~dmpjoin.handwriting.letterformat.save_letters`) and
  ``report.json``, exit status 0; or
* ``error.json``: ``{"error": message}`` for a folder the library refuses
  (:class:`~dmpjoin.errors.DmpjoinError`), ``{"error": ..., "errno": n}`` for an
  ``OSError``, ``{"error": ..., "memory": true}`` past :data:`LEARN_MEMORY`; exit status 3.

Why a process: Learn is seconds to minutes of Python and numpy that would hold the
server's interpreter lock, so every write and page load would wait for it; in its own
process it uses another core, its address space is limited (``RLIMIT_AS`` =
:data:`LEARN_MEMORY`), and the studio stops it after :data:`LEARN_SECONDS`. The child
exits by itself when the studio is gone (its parent process changes).
"""

from __future__ import annotations

import json
import os
import resource
import subprocess
import sys
import threading
import time
from pathlib import Path
from typing import Any

#: Seconds a Learn may take (wall clock) before the studio stops it (a 413 answer).
LEARN_SECONDS = 300.0
#: Address space of the Learn process (bytes); past it the Learn is a 413 answer.
LEARN_MEMORY = 2 * 2**30
LETTERS = "letterset.json"
REPORT = "report.json"
ERROR = "error.json"


class LearnFailed(Exception):
    """A Learn the child could not finish: ``status`` (413, 422) and the message."""

    def __init__(self, message: str, status: int = 422) -> None:
        super().__init__(message)
        self.status = status


def run(snapshot: Path, out: Path, seconds: float = LEARN_SECONDS) -> dict[str, Any]:
    """Learn ``snapshot`` in a child process; ``out/letterset.json`` holds the set after.

    Returns
    -------
    dict
        The report (:meth:`~dmpjoin.studio.project.Project.learn`).

    Raises
    ------
    LearnFailed
        The library refused the folder (422), or the Learn went past
        :data:`LEARN_SECONDS` or :data:`LEARN_MEMORY` (413).
    OSError
        The child could not read or write the files (its errno), or not start.
    RuntimeError
        The child failed otherwise (its last output lines).
    """
    out.mkdir(parents=True, exist_ok=True)
    with subprocess.Popen(
        [sys.executable, "-m", "dmpjoin.studio.learner", str(snapshot), str(out)],
        stdin=subprocess.DEVNULL,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
    ) as child:
        try:
            _, stderr = child.communicate(timeout=seconds)
        except subprocess.TimeoutExpired:
            child.kill()
            child.communicate()
            raise LearnFailed(
                f"Learn took longer than {seconds:g} s and was stopped: learn fewer glyphs "
                "or samples at a time",
                413,
            ) from None
    if child.returncode == 0:
        report: dict[str, Any] = json.loads((out / REPORT).read_text(encoding="utf-8"))
        return report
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
    """The child: learn ``argv[0]``, write into ``argv[1]`` (module doc)."""
    _exit_with_parent()
    snapshot, out = Path(argv[0]), Path(argv[1])
    resource.setrlimit(resource.RLIMIT_AS, (LEARN_MEMORY, LEARN_MEMORY))
    from .._atomic import atomic_write_text
    from .._threads import limit_blas_threads
    from ..errors import DmpjoinError
    from ..handwriting.letterfolder import read_metadata
    from ..handwriting.letterformat import save_letters
    from ..handwriting.userset import learn_report
    from .review import refused_json, review

    limit_blas_threads()

    def failed(body: dict[str, Any]) -> int:
        atomic_write_text(out / ERROR, json.dumps(body))
        return 3

    try:
        meta = read_metadata(snapshot)
        letters, checked = learn_report(snapshot, extend=False)
        report = review(snapshot, letters, meta, checked.flags)
        report["refused"] = [refused_json(r) for r in checked.refused]
        # the samples left out as odd and every form's check (learncheck.LearnReport)
        report["checks"] = {k: v for k, v in checked.to_dict().items() if k != "refused"}
        save_letters(letters, out / LETTERS)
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
