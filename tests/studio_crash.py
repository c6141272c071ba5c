"""Kill a studio change mid-way (kill -9 aimed at its k-th file operation) and check the
project afterwards: the tests and bench/bench_studio_crash.py use it.

A child process opens the project, counts the file-system mutations the change makes
(``os.replace``, ``os.rename``, ``os.link``, ``os.unlink``, ``os.rmdir``) and SIGKILLs
itself just before the k-th; the parent then opens the project again (which recovers)
and compares its files with the states before and after the change.
"""

from __future__ import annotations

import hashlib
import io
import json
import os
import shutil
import signal
import subprocess
import sys
import zipfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any

HERE = Path(__file__).resolve().parent

CHILD = r"""
import json, os, signal, sys
sys.path.insert(0, {here!r})
kill_at = int(sys.argv[2])
from dmpjoin.studio.project import Project
from studio_crash import operate
project = Project(sys.argv[1])
count = [0]
def counted(real):
    def call(*args, **kwargs):
        count[0] += 1
        if count[0] == kill_at:
            os.kill(os.getpid(), signal.SIGKILL)
        return real(*args, **kwargs)
    return call
for name in ("replace", "rename", "link", "unlink", "rmdir"):
    setattr(os, name, counted(getattr(os, name)))
operate(project, sys.argv[3])
print(json.dumps({{"mutations": count[0]}}))
"""


def tree(root: Path) -> dict[str, str]:
    """Every file of the project that is its content (not the learned set, not scratch)."""
    out = {}
    for path in sorted(root.rglob("*")):
        rel = path.relative_to(root).as_posix()
        if path.is_file() and not rel.startswith((".studio/txn", ".studio/scratch")):
            if rel == ".studio/letterset.json":
                continue
            out[rel] = hashlib.sha256(path.read_bytes()).hexdigest()
    return out


def leftovers(root: Path) -> list[str]:
    """Files a finished or recovered project should not hold."""
    found = []
    for path in root.rglob("*"):
        rel = path.relative_to(root).as_posix()
        if path.is_file() and (
            rel.startswith((".studio/txn/", ".studio/scratch/", ".studio/import/"))
            or path.name.endswith(".tmp")
        ):
            found.append(rel)
    return found


def _page_strokes(char: str, n: int, seed: int) -> list[dict[str, Any]]:
    from studio_client import page_stroke

    strokes = []
    for k in range(n):
        s = page_stroke(char, 0, seed=seed + k, variation=0.03)
        s["t"] = [t + 3000.0 * k for t in s["t"]]
        strokes.append(s)
    return strokes


def operate(project: Any, op: str) -> None:
    """The change whose kills are measured (on a project made by :func:`prepare`)."""
    if op == "save":  # sample 1 of n: two strokes over one
        project.save_sample("n", 1, _page_strokes("n", 2, seed=5))
    elif op == "delete":  # sample 0 of three: samples 1 and 2 move down
        project.delete_sample("n", 0)
    elif op == "clear":
        project.clear("u")
    elif op == "import":
        project.import_archive((project.root.parent / "archive.zip").read_bytes(), replace=True)
    elif op == "learn":
        project.learn()
    else:
        raise ValueError(op)


def prepare(root: Path, glyphs: str = "nu", samples: int = 3) -> None:
    """A project with ``samples`` samples of each glyph, entry/exit points for ``u``, and
    ``archive.zip`` beside it (another project, for the import)."""
    from dmpjoin.studio.project import Project

    if root.exists():
        shutil.rmtree(root)
    project = Project(root)
    for char in glyphs:
        for k in range(samples):
            project.save_sample(char, k, _page_strokes(char, 1, seed=k))
    project.set_points("u", {"entry": [1.0, 2.0]})
    other = root.parent / "other"
    if other.exists():
        shutil.rmtree(other)
    second = Project(other)
    for k in range(2):
        second.save_sample("m", k, _page_strokes("m", 1, seed=10 + k))
    (root.parent / "archive.zip").write_bytes(second.export())
    shutil.rmtree(other)


def run(root: Path, op: str, kill_at: int) -> dict[str, Any] | None:
    """Run ``op`` in a child killed before its ``kill_at``-th mutation (0: never).

    Returns
    -------
    dict or None
        ``{"mutations": n}`` if the child finished (``kill_at`` > n), else None.
    """
    code = CHILD.format(here=str(HERE))
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(HERE), *sys.path])}
    result = subprocess.run(
        [sys.executable, "-c", code, str(root), str(kill_at), op],
        capture_output=True,
        text=True,
        env=env,
        timeout=300,
    )
    if result.returncode == -signal.SIGKILL:
        return None
    if result.returncode != 0:
        raise RuntimeError(f"child failed: {result.stderr[-2000:]}")
    return json.loads(result.stdout.strip().splitlines()[-1])  # type: ignore[no-any-return]


def check(root: Path, before: dict[str, str], after: dict[str, str]) -> str | None:
    """Open the project (it recovers) and say what is wrong with it, None if nothing."""
    from dmpjoin.handwriting.letterformat import load_letters
    from dmpjoin.studio.project import Project

    Project(root)
    now = tree(root)
    if now != before and now != after:
        new = sorted(k for k in {*now, *after} if now.get(k) != before.get(k))
        old = sorted(k for k in {*now, *before} if now.get(k) != after.get(k))
        return f"a mix of before and after: changed {new[:4]}, not changed {old[:4]}"
    left = leftovers(root)
    if left:
        return f"left behind: {left[:6]}"
    learned = root / ".studio" / "letterset.json"
    if learned.exists():
        try:
            load_letters(learned)
        except Exception as exc:
            return f"letterset.json unreadable: {exc}"
    return None


def archive_names(data: bytes) -> list[str]:
    return zipfile.ZipFile(io.BytesIO(data)).namelist()


@dataclass(frozen=True)
class Trial:
    """One change ``op`` on a prepared project, run once to the end (:func:`trial`):
    ``before`` and ``after`` are its trees, ``mutations`` its file operations."""

    root: Path
    pristine: Path
    op: str
    before: dict[str, str]
    after: dict[str, str]
    mutations: int

    def kill_at(self, k: int) -> dict[str, Any] | None:
        """The project reset to ``pristine``, then ``op`` killed at its ``k``-th
        mutation (:func:`run`)."""
        shutil.rmtree(self.root)
        shutil.copytree(self.pristine, self.root)
        return run(self.root, self.op, k)

    def check(self) -> str | None:
        """:func:`check` of the project against the states before and after ``op``."""
        return check(self.root, self.before, self.after)


def trial(base: Path, op: str) -> Trial:
    """Prepare a project in ``base`` (:func:`prepare`, a pristine copy beside it) and
    run ``op`` to the end on a third copy, to learn its trees and mutation count."""
    root, reference, pristine = base / "p", base / "ref", base / "pristine"
    for folder in (root, reference, pristine):
        if folder.exists():
            shutil.rmtree(folder)
    prepare(root)
    shutil.copytree(root, pristine)
    shutil.copytree(root, reference)
    before = tree(root)
    finished = run(reference, op, 0)
    if finished is None:
        raise RuntimeError(f"{op} was killed with no kill asked for")
    after = tree(reference)
    if check(reference, after, after) is not None:
        raise RuntimeError(f"{op} run to its end left an inconsistent project")
    return Trial(root, pristine, op, before, after, int(finished["mutations"]))
