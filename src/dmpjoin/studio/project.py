"""A studio project: a user letter-set folder, written sample by sample.

The project folder *is* the user letter-set layout of
:mod:`dmpjoin.handwriting.userset` (version 2), so ``dmpjoin letters learn DIR`` learns
the same set as the studio's Learn::

    DIR/
      letters.json            x_height and baseline of the page's guide lines (px)
      a.0.csv  a.0.1.csv ...  stroke 0 of "a", samples 0, 1, ... (t s, x px, y px up)
      i.1.csv  i.1.1.csv ...  stroke 1 (the dot), samples 0, 1, ...
      u0041.0.csv             "A" (capitals by code point: case-insensitive file systems)
      .studio/raw/a.0.1.json  what the page recorded for a.0.1.csv: time (ms), position
                              (px, y down), pressure and pointer type of every event
      .studio/letterset.json  the last learned letter set (``dmpjoin write --letters``)
      .studio/txn/, .studio/scratch/   changes being made, snapshots being learned

CSV coordinates are the page's CSS pixels, x right and y **up** from the baseline guide,
time in s from the sample's first pen-down; the loader ignores the dot-files.

**Consistency.** Every change is one :class:`~dmpjoin.studio.journal.Change`: all or
nothing across its files, fsynced before the request answers, finished or rolled back
when the project is opened after a crash. Changes are serialised by
:attr:`Project.lock`. **Learning** reads a snapshot (hard links, taken under the lock)
outside the lock; meanwhile writing uses the last learned set, reported as *stale*, and
Learns asked for meanwhile share one more run (docs/studio.md, "Concurrent requests").

A ``letters.json`` that is not valid JSON, larger than ``LIMITS.metadata`` or of a
newer layout version makes the project refuse every change with a message naming the
file (it is never overwritten).
"""

from __future__ import annotations

import itertools
import json
import os
import shutil
import threading
from collections.abc import Callable
from pathlib import Path
from typing import Any

from .._atomic import fsync_directory
from ..demonstration import read_demonstration
from ..errors import DmpjoinError
from ..handwriting.cache import share_connectors
from ..handwriting.letterfolder import (
    LAYOUT_VERSION,
    METADATA,
    glyph_char,
    read_metadata,
    stroke_file_name,
)
from ..handwriting.letters import LetterSet
from . import archive, learner
from .journal import Change, recover, scratch, snapshot
from .records import (
    GUIDES,
    LEARNED,
    LIMITS,
    RAW,
    Learned,
    ProjectError,
    Stroke,
    check_name,
    csv_stroke,
    meta_bytes,
    numbers,
    read_raw,
    sample_index,
    stroke_csv,
)


class Project:
    """A project folder (module doc).

    Parameters
    ----------
    root : path-like
        Created with a ``letters.json`` for the default guides if missing or empty;
        what a crash left in it is finished or rolled back
        (:func:`~dmpjoin.studio.journal.recover`, listed in :attr:`recovered`).
    baseline : float, default=330.0
        y (px, down) of the baseline guide on the page's writing area.

    Raises
    ------
    ProjectError
        ``root`` exists and is not a folder.
    """

    def __init__(self, root: str | Path, baseline: float = 330.0) -> None:
        self.root = Path(root)
        self.baseline = float(baseline)
        #: Serialises the changes (and the reads that must see whole ones).
        self.lock = threading.RLock()
        self._learning = threading.Lock()
        #: Changes committed since the project was opened.
        self.generation = 0
        self._learned: Learned | None = None
        self._attempt: tuple[int, ProjectError] | None = None
        self._meta: tuple[tuple[int, ...], str] | None = None
        if self.root.exists() and not self.root.is_dir():
            raise ProjectError(f"{self.root} is not a folder", 400)
        self.root.mkdir(parents=True, exist_ok=True)
        self.recovered = recover(self.root)
        if not (self.root / METADATA).exists():
            change = Change(self.root)
            change.put(
                METADATA,
                meta_bytes(
                    {
                        "version": LAYOUT_VERSION,
                        "name": self.root.name or "my hand",
                        "x_height": GUIDES.x_height,
                        "baseline": 0.0,
                        "units": "px",
                    }
                ),
            )
            change.commit()

    # ------------------------------------------------------------------ learned set
    @property
    def learned(self) -> LetterSet | None:
        """The last learned letter set (None before the first Learn)."""
        learned = self._learned
        return None if learned is None else learned.letters

    @property
    def stale(self) -> bool:
        """Whether the project's files changed since :attr:`learned` was learned."""
        learned = self._learned
        return learned is not None and learned.fingerprint != self.fingerprint()

    def fingerprint(self) -> int:
        """A hash of what Learn reads: name, size, time and inode of letters.json and of
        every stroke file (an atomic replacement changes the inode and the time)."""
        items = []
        for path in self.root.iterdir():
            if path.name == METADATA or csv_stroke(path.name):
                try:
                    info = path.stat()
                except FileNotFoundError:  # removed meanwhile
                    continue
                items.append((path.name, info.st_size, info.st_mtime_ns, info.st_ino))
        return hash(tuple(sorted(items)))

    # ------------------------------------------------------------------ metadata
    def meta(self) -> dict[str, Any]:
        """letters.json, validated (corrupt, too large or newer: ProjectError 409, file
        untouched); read again only when the file changed."""
        path = self.root / METADATA
        try:
            info = path.stat()
        except FileNotFoundError:
            info = None
        if info is not None and info.st_size > LIMITS.metadata:
            raise ProjectError(
                f"{path} is larger than {LIMITS.metadata} bytes; the project is left as it is",
                409,
            )
        key = () if info is None else (info.st_mtime_ns, info.st_size, info.st_ino)
        cached = self._meta
        if cached is None or cached[0] != key:
            try:
                cached = (key, json.dumps(read_metadata(self.root)))
            except DmpjoinError as exc:
                raise ProjectError(f"{exc}; the project is left as it is", 409) from None
            self._meta = cached
        data: dict[str, Any] = json.loads(cached[1])  # a fresh copy: callers change it
        return data

    # ------------------------------------------------------------------ reading
    def _files(self) -> dict[str, dict[int, dict[int, Path]]]:
        found: dict[str, dict[int, dict[int, Path]]] = {}
        for path in self.root.iterdir():
            parsed = csv_stroke(path.name)
            if not parsed or not path.is_file():
                continue
            glyph = found.setdefault(parsed.glyph, {})
            glyph.setdefault(parsed.sample, {})[parsed.stroke] = path
        return found

    @staticmethod
    def _raw(name: str, stroke: int, sample: int) -> Path:
        return RAW / f"{name}.{stroke}.{sample}.json"

    @staticmethod
    def _stroke(name: str, stroke: int, sample: int) -> Path:
        return Path(stroke_file_name(name, stroke, sample))

    def state(self) -> dict[str, Any]:
        """Everything the page shows: guides, and every glyph's samples as recorded."""
        with self.lock:
            meta = self.meta()
            glyphs: dict[str, Any] = {}
            for name, samples in sorted(self._files().items()):
                try:
                    char = check_name(name)
                except ProjectError:
                    continue  # written by hand, not by the studio: left alone
                listed = []
                for sample in sorted(samples):
                    listed.append(
                        [
                            read_raw(self.root / self._raw(name, stroke, sample))
                            for stroke in sorted(samples[sample])
                        ]
                    )
                glyphs[name] = {"char": char, "samples": listed}
            return {
                "name": meta.get("name", self.root.name),
                "guides": {**GUIDES.__dict__, "baseline_px": self.baseline},
                "glyphs": glyphs,
                "learned": self.learned is not None,
                "stale": self.stale,
                "points": meta.get("glyphs", {}),
            }

    # ------------------------------------------------------------------ writing
    def _commit(self, change: Change) -> None:
        change.commit()
        self.generation += 1

    def save_sample(self, name: str, index: int, strokes: Any) -> dict[str, Any]:
        """Write (or overwrite) sample ``index`` of a glyph: one CSV per stroke + raw.

        Parameters
        ----------
        name : str
            The glyph's file name (:func:`file_name`).
        index : int
            0 .. one past the glyph's last sample.
        strokes : list of dict
            ``{"t": [ms], "x": [px], "y": [px, down], "pressure": [0..1],
            "pointer": "pen" | "touch" | "mouse"}`` in writing order.

        Raises
        ------
        ProjectError
            Anything malformed (nothing is written then), or a gap in the numbering.
        """
        check_name(name)
        index = sample_index(index)
        if not isinstance(strokes, list) or not strokes:
            raise ProjectError("strokes must be a non-empty list")
        if len(strokes) > LIMITS.strokes:
            raise ProjectError(f"at most {LIMITS.strokes} strokes per sample", 413)
        parsed = [Stroke.parse(s, f"stroke {i}") for i, s in enumerate(strokes)]
        t0 = float(parsed[0].t[0])
        if any(float(s.t[0]) < t0 for s in parsed) or any(
            float(b.t[0]) <= float(a.t[-1]) for a, b in itertools.pairwise(parsed)
        ):
            raise ProjectError("strokes must follow each other in time")
        if (float(parsed[-1].t[-1]) - t0) / 1000.0 > LIMITS.duration:
            raise ProjectError(f"a sample may last at most {LIMITS.duration:g} s")
        with self.lock:
            self.meta()
            samples = self._files().get(name, {})
            if index > len(samples):
                raise ProjectError(
                    f"sample {index} of {glyph_char(name)!r} would leave a gap: it has "
                    f"{len(samples)} sample(s)"
                )
            change = Change(self.root)
            for stroke, data in enumerate(parsed):
                change.put(
                    self._stroke(name, stroke, index),
                    stroke_csv(data, t0, self.baseline).encode(),
                )
                change.put(self._raw(name, stroke, index), json.dumps(data.as_dict()).encode())
            for stroke in samples.get(index, {}):
                if stroke >= len(parsed):
                    change.remove(self._stroke(name, stroke, index))
                    change.remove(self._raw(name, stroke, index))
            self._commit(change)
            return {"glyph": name, "sample": index, "strokes": len(parsed)}

    def delete_sample(self, name: str, index: int) -> dict[str, Any]:
        """Remove sample ``index``; the later samples move down by one (no gaps). The
        glyph's last sample takes its entry/exit points in letters.json with it."""
        check_name(name)
        index = sample_index(index)
        with self.lock:
            meta = self.meta()
            samples = self._files().get(name, {})
            if index not in samples:
                raise ProjectError(f"{glyph_char(name)!r} has no sample {index}", 404)
            change = Change(self.root)
            count = max(samples) + 1
            for sample in range(index, count):
                after = samples.get(sample + 1, {})
                for stroke in samples.get(sample, {}):
                    if stroke not in after:
                        change.remove(self._stroke(name, stroke, sample))
                        change.remove(self._raw(name, stroke, sample))
                for stroke in after:
                    change.put(self._stroke(name, stroke, sample), after[stroke])
                    raw = self.root / self._raw(name, stroke, sample + 1)
                    if raw.is_file():
                        change.put(self._raw(name, stroke, sample), raw)
                    else:
                        change.remove(self._raw(name, stroke, sample))
            if len(samples) == 1 and name in meta.get("glyphs", {}):
                del meta["glyphs"][name]
                change.put(METADATA, meta_bytes(meta))
            self._commit(change)
            return {"glyph": name, "samples": len(samples) - 1}

    def clear(self, name: str) -> dict[str, Any]:
        """Remove every sample of a glyph (and its entry/exit points)."""
        check_name(name)
        with self.lock:
            meta = self.meta()
            change = Change(self.root)
            for sample, strokes in self._files().get(name, {}).items():
                for stroke in strokes:
                    change.remove(self._stroke(name, stroke, sample))
                    change.remove(self._raw(name, stroke, sample))
            if name in meta.get("glyphs", {}):
                del meta["glyphs"][name]
                change.put(METADATA, meta_bytes(meta))
            self._commit(change)
            return {"glyph": name, "samples": 0}

    def set_points(self, name: str, points: Any) -> dict[str, Any]:
        """Set or reset a glyph's entry/exit points (recording px, y up; None: automatic).

        ``points`` is ``{"entry": [x, y] | None, "exit": [x, y] | None}``; a missing or
        None value goes back to the automatic point.
        """
        check_name(name)
        if not isinstance(points, dict) or not set(points) <= {"entry", "exit"}:
            raise ProjectError("points must be an object with 'entry' and/or 'exit'")
        clean: dict[str, list[float]] = {}
        for key, value in points.items():
            if value is None:
                continue
            clean[key] = numbers(value, key, 2).tolist()
        with self.lock:
            meta = self.meta()
            glyphs = meta.setdefault("glyphs", {})
            entry = {k: v for k, v in glyphs.get(name, {}).items() if k not in ("entry", "exit")}
            entry.update(clean)
            if entry:
                glyphs[name] = entry
            else:
                glyphs.pop(name, None)
            change = Change(self.root)
            change.put(METADATA, meta_bytes(meta))
            self._commit(change)
            return {"glyph": name, **clean}

    # ------------------------------------------------------------------ snapshots
    def _snapshot(self, what: str, raw: bool) -> tuple[Path, list[str]]:
        """letters.json, the stroke files (and the raw records) linked into a scratch
        folder (:func:`~dmpjoin.studio.journal.snapshot`); call it under the lock."""
        names = [METADATA]
        for samples in self._files().values():
            for strokes in samples.values():
                names.extend(path.name for path in strokes.values())
        if raw and (self.root / RAW).is_dir():
            names.extend(
                (RAW / path.name).as_posix()
                for path in sorted((self.root / RAW).iterdir())
                if path.suffix == ".json" and path.is_file()
            )
        return snapshot(self.root, what, names), names

    # ------------------------------------------------------------------ learning
    def learn(
        self, saved: Callable[[Path], None] | None = None
    ) -> tuple[LetterSet, dict[str, Any]]:
        """Learn the set (:func:`~dmpjoin.handwriting.userset.learn_report`) and review it.

        Every glyph that can be learned is; a glyph whose files the loader refuses is
        left out and listed with the file and the reason. A Learn asked for while one
        runs waits for it; if that one learned the files as they are now
        (:meth:`fingerprint`), its result is the answer, else the first waiter learns
        once more for all (module doc).

        Parameters
        ----------
        saved : callable, optional
            Called with the new set's file once the child wrote it, while it reviews the
            set (:func:`~dmpjoin.studio.learner.run`); it is renamed into place after.

        Returns
        -------
        LetterSet, dict
            The set (also saved as ``.studio/letterset.json``) and per glyph: fit error
            (mean distance of the samples from the learned stroke, % of x-height),
            thumbnails (``learned``: isolated; ``forms``: the joined forms), points,
            warnings per sample; ``"refused"``: ``{"glyph", "char", "file", "problem"}``
            each; ``"checks"``: the odd samples left out and every form's check
            (:meth:`~dmpjoin.handwriting.learncheck.LearnReport.to_dict`).

        Raises
        ------
        ProjectError
            No samples yet, or no glyph could be learned (the reasons).
        """
        with self._learning:
            with self.lock:
                self.meta()
                current = self.fingerprint()
                done = self._learned
                if done is not None and done.fingerprint == current:
                    return done.letters, done.report  # learned meanwhile, by another request
                if self._attempt is not None and self._attempt[0] == current:
                    raise self._attempt[1]
                if not self._files():
                    raise ProjectError("nothing to learn yet: record some glyphs first", 409)
                folder, _ = self._snapshot("learn", raw=False)
            out = folder.with_name(folder.name + ".out")
            try:
                # in a child process, within LEARN_SECONDS and LEARN_MEMORY (learner)
                try:
                    letters, report = learner.run(folder, out, saved=saved)
                except learner.LearnFailed as exc:
                    error = ProjectError(str(exc).replace(str(folder), str(self.root)), exc.status)
                    self._attempt = (current, error)
                    raise error from None
                os.replace(out / learner.LETTERS, self.root / LEARNED)
                fsync_directory(self.root / LEARNED.parent)
            finally:
                shutil.rmtree(folder, ignore_errors=True)
                shutil.rmtree(out, ignore_errors=True)
            self._learned = Learned(
                share_connectors(letters, None if done is None else done.letters), current, report
            )
            return self._learned.letters, report

    # ------------------------------------------------------------------ archive
    def export(self) -> bytes:
        """The whole project as one zip file (letters.json, strokes, raw records)."""
        with self.lock:
            self.meta()
            folder, names = self._snapshot("export", raw=True)
        try:
            return archive.pack(folder, names)
        finally:
            shutil.rmtree(folder, ignore_errors=True)

    def import_archive(self, data: bytes, replace: bool = False) -> dict[str, Any]:
        """Read a project exported by :meth:`export` into this one.

        The archive is checked and unpacked outside the lock
        (:func:`~dmpjoin.studio.archive.unpack`: names, sizes, caps), letters.json and
        each stroke file are read as the loader reads them; only then are the files
        committed, all at once. A project that has samples is only replaced with
        ``replace=True``; the files it had and the archive has not are removed.

        Raises
        ------
        ProjectError
            Not a zip file, a member outside the layout, too large, or invalid content.
        """
        folder = scratch(self.root, "import")
        try:
            names = archive.unpack(data, folder)
            try:
                read_metadata(folder)
                for name in names:
                    if name.endswith(".csv"):
                        read_demonstration(folder / name)
            except DmpjoinError as exc:
                message = str(exc).replace(str(folder), "the archive")
                raise ProjectError(f"invalid project archive: {message}") from None
            with self.lock:
                self.meta()
                files = self._files()
                if files and not replace:
                    raise ProjectError(
                        "the project already has samples; import with replace to overwrite it",
                        409,
                    )
                change = Change(self.root)
                for samples in files.values():
                    for strokes in samples.values():
                        for path in strokes.values():
                            change.remove(path.name)
                if (self.root / RAW).is_dir():
                    for path in (self.root / RAW).iterdir():
                        change.remove((RAW / path.name).as_posix())
                for name in names:
                    change.put(name, folder / name)
                self._commit(change)
        finally:
            shutil.rmtree(folder, ignore_errors=True)
        return {"files": len(names)}
