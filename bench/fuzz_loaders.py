"""Fuzz campaign: mutated files through every loader and the CLI, counting what goes wrong.

Each loader gets ``--n`` mutated inputs (default 10,000) made from a valid seed file by
byte-level mutations (bit flips, hostile bytes, deleted, repeated or truncated ranges,
spliced tokens such as ``1e999``, ``[[[[``, ``true``) and structure-aware ones (a value
in the JSON replaced by a bool, a string, ``1e300``, ``-1``, ``1e-300``, a deep list, a
5,000-digit integer; arrays of another dtype or shape; hostile glyph file names; in the
plotter files, SVG, G-code and path CSV, a number replaced or a construct inserted from
``PLOTTER_TOKENS``: ``1e999``, curve commands, ``transform``, entities, ``G20``); a
valid joined primitive with one field changed or its fields' relations edited
(:func:`mutate_joined`); a valid ``.npz`` with zip flag bits or the compression method
changed in one header (:func:`mutate_zip_flags`). One
worker process per loader runs the inputs in order under ``RLIMIT_AS`` = 4 GiB; the
parent kills a worker that spends more than 10 s on one input (a *hang*) and restarts it
at the next input.

An outcome is one of

``accepted``      loaded, and its use is finite (a primitive's rollout on at most
                  ``ORACLE_SAMPLES`` samples, a distribution's
                  mean and a sample rolled out, a demonstration's fitted rollout, every
                  primitive of a letter set rolled out, every polyline read back
                  from a plotter file);
``refused``       a documented error: ``FileFormatError``, ``InvalidDemonstrationError``
                  (and subclasses), ``ResourceLimitError``, ``UnstableStepError``;
                  for the CLI, exit status 2 with one ``dmpjoin: error:`` line;
``undocumented``  any other exception (the count that must be 0);
``absurd``        accepted, but with non-finite output, a primitive whose rollout
                  leaves the box of its start and goals by more than ``ABSURD_RATIO``
                  (10^4) times its extent, or (cache) a modified cache used without a
                  warning;
``hang``          more than 10 s on one input; ``crash``: the worker died.

Run (one core, about an hour for all loaders at the default size)::

    .venv/bin/python bench/fuzz_loaders.py [--n 10000] [--loaders a,b] [--seed 0]
        [--out bench/fuzz_results.json]

``--worker`` is internal (the parent starts the workers with it).
"""

from __future__ import annotations

import argparse
import contextlib
import copy
import io
import json
import os
import resource
import selectors
import shutil
import subprocess
import sys
import tempfile
import time
import warnings
from collections import Counter
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

ADDRESS_SPACE = 4 << 30
TIMEOUT = 10.0
TOKENS = (
    b"1e999",
    b"-1e308",
    b"1e-320",
    b"NaN",
    b"Infinity",
    b"true",
    b"null",
    b'"1"',
    b"[[[[[[[[",
    b"]]]]",
    b"{",
    b"}",
    b",",
    b":",
    b'"',
    b"\\",
    b"9" * 400,
    b"0" * 5000,
    b"-0",
    b"1j",
    b"\x00",
    b"\xff\xfe",
    b"\n",
    b"\r",
)
HOSTILE_VALUES: tuple[Any, ...] = (
    True,
    False,
    None,
    "1",
    "",
    [],
    {},
    0,
    -1,
    1e300,
    -1e300,
    1e-300,
    5e-324,
    2**70,
    1.0000001,
    [1e300] * 3,
    [[1, 2], [3]],
    [[[[[[[[[[1]]]]]]]]]],
)


# ----------------------------------------------------------------------------- seeds
def _demo() -> tuple[np.ndarray, np.ndarray]:
    t = np.linspace(0.0, 0.5, 101)
    y = np.stack([40 * t, 5 * np.sin(2 * np.pi * t)], axis=1)
    return t, y


def seed_primitive(directory: Path) -> Path:
    from dmpjoin import Demonstration, ModifiedDMP, fit, save

    t, y = _demo()
    return save(fit(Demonstration(t, y), ModifiedDMP(n_kernels=8)), directory / "seed.json")


def seed_joined(directory: Path) -> Path:
    """Two halves of the demonstration, fitted and joined: a two-segment primitive."""
    from dmpjoin import Demonstration, ModifiedDMP, fit, join, save

    t, y = _demo()
    first, second = Demonstration(t, y).split(50)
    parts = [fit(part, ModifiedDMP(n_kernels=8)) for part in (first, second)]
    return save(join(parts), directory / "seed.json")


def seed_distribution(directory: Path) -> Path:
    from dmpjoin import Demonstration, ModifiedDMP, fit_distribution, save

    t, y = _demo()
    demos = [Demonstration(t * (1 + 0.1 * k), y * (1 + 0.05 * k) + k) for k in range(3)]
    return save(fit_distribution(demos, ModifiedDMP(n_kernels=6)), directory / "seed.json")


def seed_csv(directory: Path) -> Path:
    t, y = _demo()
    path = directory / "seed.csv"
    rows = "\n".join(
        f"{float(a)!r},{float(b)!r},{float(c)!r}" for a, (b, c) in zip(t, y, strict=True)
    )
    path.write_text("t,x,y\n" + rows + "\n", encoding="utf-8")
    return path


def seed_npy(directory: Path) -> Path:
    t, y = _demo()
    np.save(directory / "seed.npy", np.column_stack([t, y]))
    return directory / "seed.npy"


def seed_npz(directory: Path) -> Path:
    t, y = _demo()
    np.savez_compressed(directory / "seed.npz", t=t, y=y, start_velocity=np.zeros(2))
    return directory / "seed.npz"


def seed_demo_json(directory: Path) -> Path:
    t, y = _demo()
    path = directory / "seed.json"
    path.write_text(json.dumps({"t": t.tolist(), "y": y.tolist(), "names": ["x", "y"]}))
    return path


def _small_letters() -> Any:
    from dmpjoin.handwriting.builtin import build_builtin

    return build_builtin(characters="ai", kinds=("modified",))


def seed_letters(directory: Path) -> Path:
    from dmpjoin.handwriting.letterformat import save_letters

    return save_letters(_small_letters(), directory / "seed.json")


def seed_sampled_letters(directory: Path) -> Path:
    """A user set learned from three samples per glyph: its glyphs carry distributions,
    stored with the compact covariance (``covariance_factor``, ``covariance_diagonal``)."""
    from dmpjoin.handwriting.letterformat import save_letters
    from dmpjoin.handwriting.userset import learn_letters

    folder = directory / "sampled"
    folder.mkdir()
    rng = np.random.default_rng(5)
    t = np.linspace(0.0, 0.4, 81)
    for sample in range(3):
        r, w = 3 * (1 + 0.05 * rng.normal()), 4 * (1 + 0.05 * rng.normal())
        a = np.stack([4 + r * np.cos(2 * np.pi * t / 0.4), 4 + w * np.sin(2 * np.pi * t / 0.4)], 1)
        name = "a.0.csv" if sample == 0 else f"a.0.{sample}.csv"
        table = np.column_stack([t * (1 + 0.05 * sample), a])
        np.savetxt(folder / name, table, delimiter=",", header="t,x,y", comments="")
    meta = {"version": 2, "name": "fuzz", "x_height": 8.0, "glyphs": {"a": {"joins": [True, True]}}}
    (folder / "letters.json").write_text(json.dumps(meta))
    return save_letters(learn_letters(folder, extend=False), directory / "seed.json")


def seed_folder(directory: Path) -> Path:
    folder = directory / "seed"
    folder.mkdir()
    t = np.linspace(0.0, 0.4, 81)
    a = np.stack([4 + 3 * np.cos(2 * np.pi * t / 0.4), 4 + 4 * np.sin(2 * np.pi * t / 0.4)], 1)
    np.savetxt(
        folder / "a.0.csv", np.column_stack([t, a]), delimiter=",", header="t,x,y", comments=""
    )
    dot = np.stack([np.full(5, 2.0), np.linspace(12, 12.5, 5)], 1)
    (folder / "i.1.json").write_text(
        json.dumps({"t": np.linspace(0, 0.04, 5).tolist(), "y": dot.tolist()})
    )
    stem = np.stack([np.full(41, 2.0), np.linspace(8, 0, 41)], 1)
    np.save(folder / "i.0.npy", np.column_stack([np.linspace(0, 0.2, 41), stem]))
    meta = {"name": "fuzz", "x_height": 8.0, "glyphs": {"a": {"joins": [True, True]}}}
    (folder / "letters.json").write_text(json.dumps(meta))
    return folder


def _small_writing() -> Any:
    from dmpjoin.handwriting import write

    return write("ai ia", _small_letters(), width=12.0)


def seed_svg(directory: Path) -> Path:
    from dmpjoin.render import write_svg

    return write_svg(_small_writing(), directory / "seed.svg")


def seed_gcode(directory: Path) -> Path:
    from dmpjoin.render import write_gcode

    return write_gcode(_small_writing(), directory / "seed.gcode")


def seed_path_csv(directory: Path) -> Path:
    from dmpjoin.render import write_path_csv

    return write_path_csv(_small_writing(), directory / "seed.csv")


# ----------------------------------------------------------------------------- mutations
def mutate_bytes(data: bytes, rng: np.random.Generator) -> bytes:
    """One to four byte-level edits of ``data``."""
    buf = bytearray(data)
    for _ in range(int(rng.integers(1, 5))):
        n = len(buf)
        op = int(rng.integers(0, 7))
        i = int(rng.integers(0, max(1, n)))
        if op == 0 and n:
            buf[i] ^= 1 << int(rng.integers(0, 8))
        elif op == 1 and n:
            buf[i] = int(rng.choice(list(b'\x00\xff"[]{},:-.e0123456789')))
        elif op == 2:
            token = TOKENS[int(rng.integers(0, len(TOKENS)))]
            buf[i:i] = token
        elif op == 3 and n:
            del buf[i : i + int(rng.integers(1, 64))]
        elif op == 4 and n:
            chunk = buf[i : i + int(rng.integers(1, 256))]
            buf[i:i] = chunk * int(rng.integers(1, 20))
        elif op == 5 and n:
            del buf[i:]
        elif n:
            j = int(rng.integers(0, n))
            buf[i], buf[j] = buf[j], buf[i]
    return bytes(buf)


def _paths(value: Any, prefix: tuple[Any, ...] = ()) -> list[tuple[Any, ...]]:
    out = [prefix]
    if isinstance(value, dict):
        for key, item in value.items():
            out += _paths(item, (*prefix, key))
    elif isinstance(value, list) and value:
        for index in {0, len(value) - 1}:
            out += _paths(value[index], (*prefix, index))
    return out


def mutate_json(data: bytes, rng: np.random.Generator) -> bytes:
    """A value somewhere in the JSON document replaced by a hostile one (or scaled)."""
    doc = json.loads(data)
    for _ in range(int(rng.integers(1, 3))):
        paths = _paths(doc)[1:]
        if not paths:
            break
        path = paths[int(rng.integers(0, len(paths)))]
        parent = doc
        for key in path[:-1]:
            parent = parent[key]
        current = parent[path[-1]]
        choice = int(rng.integers(0, 4))
        if choice == 0 and isinstance(current, int | float) and not isinstance(current, bool):
            new: Any = current * float(10.0 ** rng.integers(-300, 300))
        elif choice == 1 and isinstance(parent, dict):
            del parent[path[-1]]
            continue
        elif choice == 2 and isinstance(current, list):
            new = current[: int(rng.integers(0, len(current) + 1))]
        else:
            new = copy.deepcopy(HOSTILE_VALUES[int(rng.integers(0, len(HOSTILE_VALUES)))])
        parent[path[-1]] = new
    return json.dumps(doc).encode()


def _numeric_leaves(value: Any, prefix: tuple[Any, ...] = ()) -> list[tuple[Any, ...]]:
    """Paths to every number in a JSON document (every element of every array)."""
    if isinstance(value, bool):
        return []
    if isinstance(value, int | float):
        return [prefix]
    if isinstance(value, dict):
        return [
            p for k, v in value.items() if k != "info" for p in _numeric_leaves(v, (*prefix, k))
        ]
    if isinstance(value, list):
        return [p for i, v in enumerate(value) for p in _numeric_leaves(v, (*prefix, i))]
    return []


def _extent(doc: dict[str, Any]) -> float:
    points = np.array([doc["segment_starts"][0], *doc["segment_goals"]], dtype=float)
    return max(float(np.max(np.ptp(points, axis=0))), 1.0)


def _relational_edit(doc: dict[str, Any], rng: np.random.Generator) -> None:
    """An edit that keeps every field in its own range but changes how they relate."""
    e = _extent(doc)
    big = float(10.0 ** rng.uniform(-3, 13))
    sign = 1.0 if rng.random() < 0.5 else -1.0
    cfg = doc["config"]
    m = len(doc["segment_durations"])
    op = int(rng.integers(0, 11))
    if op == 0 and m > 1:  # a segment that does not start where the previous one ended
        j = int(rng.integers(1, m))
        d = int(rng.integers(0, len(doc["segment_starts"][j])))
        doc["segment_starts"][j][d] = doc["segment_goals"][j - 1][d] + sign * big * e
    elif op == 1:  # a goal moved: the next segment no longer continues it
        j = int(rng.integers(0, m))
        doc["segment_goals"][j][0] += sign * big * e
    elif op == 2:  # timing: one segment much shorter or longer
        j = int(rng.integers(0, m))
        doc["segment_durations"][j] *= float(10.0 ** rng.uniform(-6, 6))
    elif op == 3:  # dt against the duration
        doc["dt"] = sum(doc["segment_durations"]) * float(10.0 ** rng.uniform(-3, 2))
    elif op == 4:  # kernels shifted in time
        shift = float(rng.uniform(-3, 3))
        doc["centres"] = [c + shift for c in doc["centres"]]
    elif op == 5:
        name = "start_velocity" if rng.random() < 0.5 else "end_velocity"
        d = int(rng.integers(0, len(doc[name])))
        doc[name][d] = sign * big * e
    elif op == 6:
        cfg["alpha_w"] = sign * float(10.0 ** rng.uniform(-3, 6))
    elif op == 7:  # under-damped: beta_z far above alpha_z / 4
        cfg["beta_z"] = float(cfg["alpha_z"]) * float(10.0 ** rng.uniform(-2, 4))
    elif op == 8:
        cfg["alpha_z"] = float(10.0 ** rng.uniform(-5, 6))
    elif op == 9:
        scale = float(10.0 ** rng.uniform(-3, 12))
        doc["weights"] = [[w * scale for w in row] for row in doc["weights"]]
    else:  # two segments swapped (durations and ends)
        if m > 1:
            for name in ("segment_durations", "segment_starts", "segment_goals"):
                doc[name] = doc[name][::-1]


def mutate_joined(data: bytes, rng: np.random.Generator) -> bytes:
    """A valid joined primitive with one field changed, or its fields' relations edited.

    One field: a number anywhere in the document (an array element, a config field,
    ``dt``) scaled by ``10^k`` (k in [-12, 12]), negated, zeroed, or shifted by ``10^k``
    times the movement's extent. Relational: a segment that does not continue the
    previous one, a moved goal, a segment's duration or ``dt`` against the duration,
    shifted kernels, velocities, ``alpha_w``, ``alpha_z``/``beta_z`` or the weights out of
    proportion to the extent, swapped segments.
    """
    doc = json.loads(data)
    if rng.random() < 0.5:
        leaves = _numeric_leaves(doc)
        path = leaves[int(rng.integers(0, len(leaves)))]
        parent = doc
        for key in path[:-1]:
            parent = parent[key]
        current = float(parent[path[-1]])
        op = int(rng.integers(0, 4))
        if op == 0:
            new = current * float(10.0 ** rng.integers(-12, 13))
        elif op == 1:
            new = -current
        elif op == 2:
            new = 0.0
        else:
            new = current + float(10.0 ** rng.integers(-6, 13)) * _extent(doc)
        parent[path[-1]] = (
            int(new)
            if isinstance(parent[path[-1]], int) and new.is_integer() and abs(new) < 1e15
            else new
        )
    else:
        for _ in range(int(rng.integers(1, 3))):
            _relational_edit(doc, rng)
    return json.dumps(doc).encode()


#: Zip general-purpose flag bits: encrypted, (compression options), data descriptor,
#: compressed patched data, strong encryption, UTF-8 names, masked local headers.
ZIP_FLAG_BITS = (0, 1, 2, 3, 5, 6, 11, 13)


def mutate_zip_flags(data: bytes, rng: np.random.Generator) -> bytes:
    """A valid archive with flag bits set, or another compression method, in one header."""
    buf = bytearray(data)
    headers = [("local", i) for i in _find_all(buf, b"PK\x03\x04")]
    headers += [("central", i) for i in _find_all(buf, b"PK\x01\x02")]
    for _ in range(int(rng.integers(1, 3))):
        where, at = headers[int(rng.integers(0, len(headers)))]
        flags = at + (6 if where == "local" else 8)
        method = at + (8 if where == "local" else 10)
        if rng.random() < 0.8:
            bit = ZIP_FLAG_BITS[int(rng.integers(0, len(ZIP_FLAG_BITS)))]
            buf[flags + bit // 8] ^= 1 << (bit % 8)
        else:
            value = int(rng.choice([1, 6, 9, 12, 14, 93, 95, 98, 99, 255]))
            buf[method : method + 2] = value.to_bytes(2, "little")
    return bytes(buf)


def _find_all(buf: bytearray, needle: bytes) -> list[int]:
    found, start = [], 0
    while (index := buf.find(needle, start)) >= 0:
        found.append(index)
        start = index + 1
    return found


def mutate_array_file(data: bytes, rng: np.random.Generator, kind: str) -> bytes:
    """A ``.npy``/``.npz`` with arrays of another dtype, shape or value range."""
    with np.errstate(all="ignore"):
        return _mutated_arrays(rng, kind)


def _mutated_arrays(rng: np.random.Generator, kind: str) -> bytes:
    t, y = _demo()
    arrays = {"t": t, "y": y}
    for _ in range(int(rng.integers(1, 3))):
        key = "t" if rng.random() < 0.4 else "y"
        array = arrays[key]
        op = int(rng.integers(0, 6))
        if op == 0:
            array = array.astype(
                [np.complex128, np.bool_, np.float16, np.int8, np.uint64, "U3"][
                    int(rng.integers(0, 6))
                ]
            )
        elif op == 1:
            array = array.reshape(-1)[: int(rng.integers(0, array.size + 1))]
        elif op == 2:
            with np.errstate(all="ignore"):
                array = array * np.float64(10.0) ** int(rng.integers(-320, 320))
        elif op == 3 and array.size:
            array = array.copy()
            array.reshape(-1)[int(rng.integers(0, array.size))] = [np.nan, np.inf, -1e308][
                int(rng.integers(0, 3))
            ]
        elif op == 4:
            array = np.sort(rng.uniform(-1.0, 1.0, size=array.shape[0])) * 1e308
        else:
            array = np.tile(array, (int(rng.integers(1, 4)),) + (1,) * (array.ndim - 1))
        arrays[key] = array
    buffer = io.BytesIO()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        if kind == "npy":
            try:
                np.save(buffer, np.column_stack([arrays["t"], arrays["y"]]))
            except (ValueError, TypeError):
                np.save(buffer, arrays["y"])
        else:
            np.savez(buffer, **arrays)
    out = buffer.getvalue()
    return mutate_bytes(out, rng) if rng.random() < 0.3 else out


def mutate_csv(data: bytes, rng: np.random.Generator) -> bytes:
    lines = data.decode().splitlines()
    for _ in range(int(rng.integers(1, 4))):
        i = int(rng.integers(0, len(lines)))
        cells = lines[i].split(",")
        j = int(rng.integers(0, len(cells)))
        cells[j] = [
            "1e999",
            "nan",
            "-inf",
            "1j",
            "",
            "1_0",
            "0x10",
            "9" * 5000,
            "1e-300",
            "true",
            '"3"',
            cells[j] * 3,
        ][int(rng.integers(0, 12))]
        lines[i] = ",".join(cells)
    return ("\n".join(lines) + "\n").encode()


#: Hostile pieces of plotter files: numbers, path commands, XML and G-code constructs.
PLOTTER_TOKENS = (
    "1e999",
    "-1e999",
    "nan",
    "1e-320",
    "9" * 400,
    "-",
    ".",
    "1e",
    " C 1 2 3 4 5 6",
    " A 1 1 0 0 1 2 2",
    " Z 3",
    " M",
    ' transform="scale(2)"',
    "<g>" * 200,
    '<!DOCTYPE s [<!ENTITY a "aaaaaaaaaa"><!ENTITY b "&a;&a;&a;&a;&a;&a;&a;&a;">]>',
    "&b;",
    "<![CDATA[",
    "\nG20\n",
    "\nG91\n",
    "\nG2 X1 Y1 I1 J0\n",
    "\nM3 S1000\n",
    "\nM5\n",
    "\nG1 X\n",
    "\nG1 X1e999 Y-1e999\n",
    "\n$H\n",
    " (comment",
    " ; comment",
    "\u2028",
    "\x00",
)


def mutate_text(data: bytes, rng: np.random.Generator) -> bytes:
    """Plotter text (SVG, G-code, path CSV) with a number replaced by a hostile one, or a
    hostile construct inserted, one to three times."""
    import re

    text = data.decode()
    for _ in range(int(rng.integers(1, 4))):
        numbers = list(re.finditer(r"-?\d+(?:\.\d+)?", text))
        token = PLOTTER_TOKENS[int(rng.integers(0, len(PLOTTER_TOKENS)))]
        if numbers and rng.random() < 0.5:
            m = numbers[int(rng.integers(0, len(numbers)))]
            text = text[: m.start()] + token + text[m.end() :]
        else:
            i = int(rng.integers(0, len(text) + 1))
            text = text[:i] + token + text[i:]
    return text.encode("utf-8", "surrogatepass")


def mutation(data: bytes, rng: np.random.Generator, kind: str) -> bytes:
    """Byte-level half of the time, structure-aware otherwise.

    A structure-aware mutator that cannot apply (a string array cast to int, a seed that
    is no longer JSON) falls back to byte-level edits.
    """
    if kind == "joined":  # structure-aware only: one field or the relations edited
        return mutate_joined(data, rng)
    if kind == "npz" and rng.random() < 0.2:
        return mutate_zip_flags(data, rng)
    if rng.random() < 0.5:
        return mutate_bytes(data, rng)
    try:
        if kind in ("npy", "npz"):
            return mutate_array_file(data, rng, kind)
        if kind == "csv":
            return mutate_csv(data, rng)
        if kind == "text":
            return mutate_text(data, rng)
        return mutate_json(data, rng)
    except Exception:  # the mutator's own failure, not the loader's
        return mutate_bytes(data, rng)


# ----------------------------------------------------------------------------- oracles
def documented() -> tuple[type[BaseException], ...]:
    from dmpjoin.errors import (
        FileFormatError,
        InvalidDemonstrationError,
        ResourceLimitError,
        UnstableStepError,
    )

    return (FileFormatError, InvalidDemonstrationError, ResourceLimitError, UnstableStepError)


#: An accepted primitive whose rollout leaves the box of its start and goals by more
#: than this many times its extent is absurd (the loaders' relations allow 1000 x for
#: each of the forcing term, the velocities and a segment's gap).
ABSURD_RATIO = 1e6


#: The oracle rolls a primitive out on at most this many samples (its own dt, or a
#: coarser one for a longer movement: a 43,000 s movement at 5 ms, 8.6 million samples,
#: is within limits.max_samples but takes ~10 s to roll out).
ORACLE_SAMPLES = 200_000


def finite_rollout(primitive: Any, around: Any = None) -> bool:
    """Every rollout value finite and near the movement (a documented refusal is fine).

    Near: within ``ABSURD_RATIO`` times the extent of the box of the primitive's start and
    goals, or of the points ``around`` (a fitted demonstration's samples) when given.
    """
    dt = max(primitive.dt, primitive.duration / ORACLE_SAMPLES)
    try:
        trajectory = primitive.rollout(dt=dt)
    except documented():
        return True
    finite = bool(
        np.isfinite(trajectory.y).all()
        and np.isfinite(trajectory.yd).all()
        and np.isfinite(trajectory.ydd).all()
    )
    points = np.concatenate([primitive.segment_starts[:1], primitive.segment_goals])
    if around is not None:
        points = np.concatenate([points, np.asarray(around)])
    low, high = points.min(axis=0), points.max(axis=0)
    extent = max(float(np.max(high - low)), 1.0)
    outside = np.maximum(low - trajectory.y, trajectory.y - high).max(initial=0.0)
    return finite and float(outside) <= ABSURD_RATIO * extent


def check_primitive(path: Path) -> str:
    """A primitive file (or a distribution: its mean and one sample) rolls out finite."""
    from dmpjoin import PrimitiveDistribution, load

    loaded = load(path)
    if isinstance(loaded, PrimitiveDistribution):
        try:
            rolled = [loaded.mean(), loaded.sample(np.random.default_rng(0))]
        except documented():
            return "accepted"
        return "accepted" if all(finite_rollout(p) for p in rolled) else "absurd"
    return "accepted" if finite_rollout(loaded) else "absurd"


def check_demo(path: Path) -> str:
    from dmpjoin import ModifiedDMP, fit, read_demonstration

    demo = read_demonstration(path)
    if not (np.isfinite(demo.y).all() and np.isfinite(demo.t).all()):
        return "absurd"
    try:
        primitive = fit(demo, ModifiedDMP(n_kernels=8))
    except documented():
        return "accepted"
    return "accepted" if finite_rollout(primitive, around=demo.y) else "absurd"


def _set_finite(letters: Any) -> bool:
    for letter in letters.letters.values():
        for kinds in (*letter.forms.values(), *letter.extras):
            if not all(finite_rollout(p) for p in kinds.values()):
                return False
    return True


def check_letters(path: Path) -> str:
    from dmpjoin.handwriting import load_letters

    return "accepted" if _set_finite(load_letters(path)) else "absurd"


def check_sampled_letters(path: Path) -> str:
    """A set with distributions: its primitives, and each distribution's mean and one
    sample, roll out finite."""
    from dmpjoin.handwriting import load_letters

    letters = load_letters(path)
    if not _set_finite(letters):
        return "absurd"
    for letter in letters.letters.values():
        for dist in letter.distributions.values():
            try:
                rolled = [dist.mean(), dist.sample(np.random.default_rng(0))]
            except documented():
                continue
            if not all(finite_rollout(p) for p in rolled):
                return "absurd"
    return "accepted"


def check_folder(path: Path) -> str:
    from dmpjoin.handwriting.userset import learn_letters

    return "accepted" if _set_finite(learn_letters(path, extend=False)) else "absurd"


def _finite_polylines(polylines: Any) -> bool:
    return all(p.ndim == 2 and p.shape[1] == 2 and np.isfinite(p).all() for p in polylines)


def check_svg(path: Path) -> str:
    from dmpjoin.render import read_svg_paths

    return "accepted" if _finite_polylines(read_svg_paths(path)) else "absurd"


def check_gcode(path: Path) -> str:
    """The program's text (undecodable bytes replaced: parse_gcode reads text) parsed."""
    from dmpjoin.render import parse_gcode

    text = path.read_bytes().decode("utf-8", errors="replace")
    return "accepted" if _finite_polylines(parse_gcode(text)) else "absurd"


def check_path_csv(path: Path) -> str:
    from dmpjoin.render import read_path_csv

    t, xy, pen = read_path_csv(path)
    ok = all(np.isfinite(a).all() for a in (t, xy, pen)) and xy.shape == (len(t), 2)
    return "accepted" if ok and np.isin(pen, (0.0, 1.0)).all() else "absurd"


class CacheHarness:
    """The letter cache with a fast builder: a 2-glyph set stands in for the built-in one."""

    def __init__(self, directory: Path) -> None:
        from dmpjoin.handwriting import builtin as module
        from dmpjoin.handwriting import font

        self.module = module
        self.reference = _small_letters()
        font.BUILTIN_CHARACTERS = "ai"
        module.build_builtin = lambda *args, **kwargs: self.reference
        self.directory = directory / "cache"
        module.LETTER_SETS.clear()
        module.builtin_letters(cache=self.directory)
        self.file = next(self.directory.glob("letters-*.json"))
        self.canonical = module.letters_to_dict(self.reference)

    def check(self, data: bytes) -> str:
        self.file.write_bytes(data)
        self.module.LETTER_SETS.clear()
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            letters = self.module.builtin_letters(cache=self.directory)
        rebuilt = any(issubclass(w.category, self.module.LetterCacheWarning) for w in caught)
        if rebuilt:
            return "refused" if letters is self.reference else "absurd"
        same = self.module.letters_to_dict(letters) == self.canonical
        return "accepted" if same else "absurd"


CLI_COMMANDS: dict[str, Callable[[str, Path], list[str]]] = {
    "fit": lambda path, out: ["fit", path, "-o", str(out / "m.json")],
    "rollout": lambda path, out: ["rollout", path, "-o", str(out / "r.csv")],
    "write": lambda path, out: [
        "write",
        "ai",
        "--letters",
        path,
        "-o",
        str(out / "w"),
        "--format",
        "csv",
    ],
    "learn": lambda path, out: ["letters", "learn", path, "-o", str(out / "l.json"), "--no-extend"],
}


def check_cli(path: Path, command: str) -> str:
    """``dmpjoin <command>`` on the input: exit 0, or 2 with exactly one error line."""
    from dmpjoin.cli import main

    stderr = io.StringIO()
    with contextlib.redirect_stderr(stderr), contextlib.redirect_stdout(io.StringIO()):
        status = main(CLI_COMMANDS[command](str(path), path.parent))
    lines = [line for line in stderr.getvalue().splitlines() if line.startswith("dmpjoin: error")]
    if status == 0:
        return "accepted"
    return "refused" if status == 2 and len(lines) == 1 else "undocumented"


# ----------------------------------------------------------------------------- loaders
PLOTTER_CHECKS: dict[str, Callable[[Path], str]] = {
    "svg-paths": check_svg,
    "gcode": check_gcode,
    "path-csv": check_path_csv,
}
LOADERS: dict[str, tuple[Callable[[Path], Path], str, str]] = {
    # name: (seed maker, mutation kind, suffix)
    "primitive-json": (seed_primitive, "json", ".json"),
    "joined-primitive-json": (seed_joined, "joined", ".json"),
    "distribution-json": (seed_distribution, "json", ".json"),
    "demo-csv": (seed_csv, "csv", ".csv"),
    "demo-npy": (seed_npy, "npy", ".npy"),
    "demo-npz": (seed_npz, "npz", ".npz"),
    "demo-json": (seed_demo_json, "json", ".json"),
    "letters-json": (seed_letters, "json", ".json"),
    "sampled-letters-json": (seed_sampled_letters, "json", ".json"),
    "letter-cache": (seed_letters, "json", ".json"),
    "user-folder": (seed_folder, "folder", ""),
    "cli-fit": (seed_csv, "csv", ".csv"),
    "cli-rollout": (seed_primitive, "json", ".json"),
    "cli-write": (seed_letters, "json", ".json"),
    "cli-learn": (seed_folder, "folder", ""),
    "svg-paths": (seed_svg, "text", ".svg"),
    "gcode": (seed_gcode, "text", ".gcode"),
    "path-csv": (seed_path_csv, "csv", ".csv"),
}
GLYPH_NAMES = (
    "u110000",
    "uD800",
    "u0000",
    "u0020",
    "..",
    "a b",
    "ab",
    "u00e9",
    "U+0041",
    "period",
    "\u2028",
    "x" * 300,
)


def _folder_input(seed: Path, work: Path, rng: np.random.Generator) -> Path:
    folder = work / "in"
    shutil.rmtree(folder, ignore_errors=True)
    shutil.copytree(seed, folder)
    files = sorted(folder.iterdir())
    target = files[int(rng.integers(0, len(files)))]
    if rng.random() < 0.15 and target.name != "letters.json":
        name = GLYPH_NAMES[int(rng.integers(0, len(GLYPH_NAMES)))]
        with contextlib.suppress(OSError):
            target.rename(folder / f"{name}.0{target.suffix}")
        return folder
    kind = {".csv": "csv", ".npy": "npy", ".json": "json"}[target.suffix]
    target.write_bytes(mutation(target.read_bytes(), rng, kind))
    return folder


def worker(name: str, start: int, count: int, seed: int, work: Path) -> None:
    """Run inputs ``start .. count - 1`` of one loader, a result line per input."""
    resource.setrlimit(resource.RLIMIT_AS, (ADDRESS_SPACE, ADDRESS_SPACE))
    warnings.simplefilter("ignore")
    import logging

    logging.disable(logging.CRITICAL)
    make_seed, kind, suffix = LOADERS[name]
    work.mkdir(parents=True, exist_ok=True)
    seed_path = make_seed(work)
    cache = CacheHarness(work) if name == "letter-cache" else None
    source = cache.file if cache is not None else seed_path
    seed_bytes = b"" if source.is_dir() else source.read_bytes()
    errors = documented()
    for index in range(start, count):
        rng = np.random.default_rng([seed, index])
        if kind == "folder":
            folder = _folder_input(seed_path, work, rng)
        else:
            data = mutation(seed_bytes, rng, kind)
        started = time.perf_counter()
        try:
            if kind == "folder":
                cli = name == "cli-learn"
                outcome = check_cli(folder, "learn") if cli else check_folder(folder)
            else:
                if cache is not None:
                    outcome = cache.check(data)
                else:
                    path = work / f"input{suffix}"
                    path.write_bytes(data)
                    if name.startswith("cli-"):
                        outcome = check_cli(path, name[4:])
                    elif name in ("primitive-json", "joined-primitive-json", "distribution-json"):
                        outcome = check_primitive(path)
                    elif name == "letters-json":
                        outcome = check_letters(path)
                    elif name == "sampled-letters-json":
                        outcome = check_sampled_letters(path)
                    elif name in PLOTTER_CHECKS:
                        outcome = PLOTTER_CHECKS[name](path)
                    else:
                        outcome = check_demo(path)
            detail = ""
        except errors as exc:
            outcome, detail = "refused", type(exc).__name__
        except BaseException as exc:
            outcome, detail = "undocumented", f"{type(exc).__name__}: {str(exc)[:200]}"
        seconds = time.perf_counter() - started
        print(json.dumps([index, outcome, detail, round(seconds, 4)]), flush=True)


def run_loader(name: str, n: int, seed: int, work: Path) -> dict[str, Any]:
    """Drive workers for one loader, restarting after hangs and crashes."""
    counts: Counter[str] = Counter()
    examples: dict[str, list[str]] = {}
    slowest = 0.0
    index = 0
    started = time.perf_counter()
    while index < n:
        command = [
            sys.executable,
            __file__,
            "--worker",
            name,
            "--start",
            str(index),
            "--n",
            str(n),
            "--seed",
            str(seed),
            "--work",
            str(work / name),
        ]
        (work / name).mkdir(parents=True, exist_ok=True)
        log = (work / name / "stderr.log").open("a")
        process = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=log, text=True)
        assert process.stdout is not None
        selector = selectors.DefaultSelector()
        selector.register(process.stdout, selectors.EVENT_READ)
        while index < n:
            if not selector.select(timeout=TIMEOUT + 20.0):  # seeds build before input 0
                process.kill()
                counts["hang"] += 1
                examples.setdefault("hang", []).append(str(index))
                index += 1
                break
            line = process.stdout.readline()
            if not line:
                process.wait()
                counts["crash"] += 1
                last = (work / name / "stderr.log").read_text().strip().splitlines()[-1:]
                examples.setdefault("crash", []).append(
                    f"{index}: exit {process.returncode} {' '.join(last)[:200]}"
                )
                index += 1
                break
            number, outcome, detail, seconds = json.loads(line)
            slowest = max(slowest, seconds)
            if seconds > TIMEOUT:
                outcome = "hang"
            counts[outcome] += 1
            if (
                outcome in ("undocumented", "absurd", "hang")
                and len(examples.get(outcome, [])) < 10
            ):
                examples.setdefault(outcome, []).append(f"{number}: {detail}")
            index = number + 1
        process.kill()
        process.wait()
        log.close()
    return {
        "inputs": n,
        "counts": dict(sorted(counts.items())),
        "examples": examples,
        "slowest_input_s": round(slowest, 3),
        "wall_s": round(time.perf_counter() - started, 1),
    }


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=10_000, help="inputs per loader")
    parser.add_argument("--loaders", default=",".join(LOADERS), help="comma-separated")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", default=None, help="write the results as JSON here")
    parser.add_argument("--worker", help=argparse.SUPPRESS)
    parser.add_argument("--start", type=int, default=0, help=argparse.SUPPRESS)
    parser.add_argument("--work", help=argparse.SUPPRESS)
    args = parser.parse_args()
    os.environ.setdefault("MPLBACKEND", "Agg")
    if args.worker:
        worker(args.worker, args.start, args.n, args.seed, Path(args.work))
        return 0
    results: dict[str, Any] = {"n_per_loader": args.n, "seed": args.seed, "loaders": {}}
    with tempfile.TemporaryDirectory(prefix="dmpjoin-fuzz-") as tmp:
        for name in args.loaders.split(","):
            result = run_loader(name, args.n, args.seed, Path(tmp))
            results["loaders"][name] = result
            print(
                f"{name:15s} {json.dumps(result['counts'])} slowest "
                f"{result['slowest_input_s']} s, {result['wall_s']} s",
                flush=True,
            )
            for outcome, items in result["examples"].items():
                print(f"    {outcome}: {items}", flush=True)
    if args.out:
        Path(args.out).write_text(json.dumps(results, indent=1) + "\n", encoding="utf-8")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
