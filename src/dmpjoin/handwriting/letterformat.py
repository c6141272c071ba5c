"""The letter-set file format: versioned JSON (``dmpjoin-letterset``, docs/formats.md),
every field validated on load; old versions still load.
"""

from __future__ import annotations

import json
import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from .._atomic import atomic_write_text
from .._strict import brief, format_version, numbers, parse_json, read_bytes, real
from .._validation import FloatArray
from ..distribution import PrimitiveDistribution
from ..errors import DmpjoinError, FileFormatError
from ..formats import (
    distribution_from_dict,
    distribution_to_dict,
    primitive_from_dict,
    primitive_to_dict,
)
from ..primitive import Primitive
from .letterlearn import KINDS
from .letters import FORMS, Letter, LetterSet
from .timing import TimingModel

FORMAT = "dmpjoin-letterset"
#: Version 2 stores every speed in x-heights per second (version 1: set units/s).
VERSION = 2
#: Fields holding a speed: of the set (over its ``x_height``) and of its timing (over
#: the timing's ``x_height``).
_SPEEDS = ("speed", "gain")
_TIMING_SPEEDS = ("speed", "writing_speed")


def _prim_dict(p: Primitive) -> dict[str, Any]:
    data = primitive_to_dict(p)
    data.pop("info", None)
    if "reference" in p.info:
        data["info"] = {"reference": p.info["reference"]}
    return data


def _spread_to_dict(dist: PrimitiveDistribution) -> dict[str, Any]:
    """A distribution as in its own JSON (:func:`dmpjoin.formats.distribution_to_dict`),
    the covariance stored compactly: ``Sigma = (1 - lambda) F^T F`` with its diagonal
    replaced by ``covariance_diagonal`` (how :func:`dmpjoin.fit_distribution` shrinks the
    sample covariance ``F^T F`` of rank ``n_demos - 1``); ``F`` is ``covariance_factor``
    (r, p). A glyph's 4 forms so take kilobytes, not megabytes."""
    data = distribution_to_dict(dist)
    cov = np.asarray(dist.covariance)
    lam = float(dist.shrinkage)
    diagonal = np.diag(cov).copy()
    factor = np.zeros((0, cov.shape[0]))
    if lam < 1.0:
        sample = (cov - lam * np.diag(diagonal)) / (1.0 - lam)
        values, vectors = np.linalg.eigh(sample)
        keep = values > 1e-12 * max(float(values.max()), 0.0)
        factor = (vectors[:, keep] * np.sqrt(values[keep])).T
    del data["covariance"]
    data["covariance_factor"] = factor.tolist()
    data["covariance_diagonal"] = diagonal.tolist()
    return data


def _spread_from_dict(data: Any, source: str) -> PrimitiveDistribution:
    """Rebuild a distribution written by :func:`_spread_to_dict` (or in full).

    ``covariance_factor`` and ``covariance_diagonal`` are read as strictly as every
    other array (:func:`~dmpjoin._strict.numbers`); the covariance they make goes to the
    distribution's reader as an array, whose checks it passes like a listed one.
    """
    if isinstance(data, dict) and "covariance_factor" in data:
        if "covariance_diagonal" not in data:
            raise FileFormatError(f"{source}: missing field 'covariance_diagonal'")
        diagonal = numbers(data["covariance_diagonal"], f"{source}: covariance_diagonal", ndim=1)
        factor = numbers(data["covariance_factor"], f"{source}: covariance_factor")
        lam = real(data.get("shrinkage", 0.0), f"{source}: shrinkage", low=0.0, high=1.0)
        p = diagonal.size
        if factor.size == 0:  # a shrinkage of 1 keeps no factor: []
            factor = factor.reshape(0, p)
        elif factor.ndim != 2 or factor.shape[1] != p:
            raise FileFormatError(
                f"{source}: covariance_factor must be an (r, {p}) array (p: the length of "
                f"covariance_diagonal), got shape {factor.shape}"
            )
        cov = (1.0 - lam) * factor.T @ factor
        cov[np.diag_indices_from(cov)] = diagonal
        data = {k: v for k, v in data.items() if not k.startswith("covariance_")}
        data["covariance"] = cov
    return distribution_from_dict(data, source)


def letters_to_dict(letters: LetterSet, key: Mapping[str, Any] | None = None) -> dict[str, Any]:
    """The JSON-ready dictionary of a letter set (format version 2: speeds unit-free, in
    x-heights per second)."""
    from .. import __version__

    timing = letters.timing.as_dict()
    for name in _TIMING_SPEEDS:
        value = getattr(letters.timing, name)
        timing[name] = None if value is None else value / letters.timing.x_height
    return {
        "format": FORMAT,
        "version": VERSION,
        "dmpjoin_version": __version__,
        "key": dict(key or {}),
        "name": letters.name,
        "x_height": letters.x_height,
        "speed": letters.speed / letters.x_height,
        "space": letters.space,
        "gain": letters.gain / letters.x_height,
        "kernel_rate": letters.kernel_rate,
        "timing": timing,
        "info": letters.info,
        **({} if letters.spacing is None else {"spacing": letters.spacing}),
        "letters": {
            char: {
                "advance": letter.advance,
                "joins": [letter.joins_left, letter.joins_right],
                "forms": {
                    form: {kind: _prim_dict(p) for kind, p in kinds.items()}
                    for form, kinds in letter.forms.items()
                },
                "extras": [
                    {kind: _prim_dict(p) for kind, p in extra.items()} for extra in letter.extras
                ],
                "reference": [np.round(r, 6).tolist() for r in letter.reference],
                "joined_reference": None
                if letter.joined_reference is None
                else np.round(letter.joined_reference, 6).tolist(),
                **(
                    {
                        "distributions": {
                            form: _spread_to_dict(d) for form, d in letter.distributions.items()
                        }
                    }
                    if letter.distributions
                    else {}
                ),
            }
            for char, letter in letters.letters.items()
        },
    }


def _require(data: Mapping[str, Any], name: str, source: str, kind: type | tuple[type, ...]) -> Any:
    if name not in data:
        raise FileFormatError(f"{source}: missing field {name!r}")
    value = data[name]
    if not isinstance(value, kind) or (isinstance(value, bool) and kind is not bool):
        raise FileFormatError(f"{source}: field {name!r} has the wrong type")
    return value


def _prims(data: Any, source: str) -> dict[str, Primitive]:
    if not isinstance(data, dict) or not data:
        raise FileFormatError(f"{source}: expected an object of primitives by kind")
    out = {}
    for kind, item in data.items():
        if kind not in KINDS:
            raise FileFormatError(f"{source}: unknown kind {kind!r}")
        prim = primitive_from_dict(item, f"{source}.{kind}")
        if prim.kind != kind or prim.n_dims != 2:
            raise FileFormatError(f"{source}.{kind}: not a 2-D {kind} primitive")
        out[kind] = prim
    return out


def letters_from_dict(data: Any, source: str = "<data>") -> LetterSet:
    """Rebuild a letter set from :func:`letters_to_dict` output, validating everything.

    Raises
    ------
    FileFormatError
        Not a letter set, or any malformed field.
    UnsupportedVersionError
        A newer format version.
    """
    version = format_version(data, source, format=FORMAT, current=VERSION, what="letter set")
    try:
        values = {
            name: real(_require(data, name, source, (int, float)), f"{source}: {name}", **spec)
            for name, spec in _SCALAR_RANGES.items()
        }
        timing = _timing(_require(data, "timing", source, dict), source, version)
        if version >= 2:  # speeds in x-heights/s (version 1: set units/s, as in memory)
            for name in _SPEEDS:
                values[name] *= values["x_height"]
        entries = _require(data, "letters", source, dict)
        if len(entries) > MAX_GLYPHS:
            raise FileFormatError(f"{source}: {len(entries):,} letters, above {MAX_GLYPHS:,}")
        max_advance = MAX_ADVANCE * values["x_height"]
        if values["space"] > max_advance:
            raise FileFormatError(f"{source}: space {values['space']:g} above {max_advance:g}")
        letters: dict[str, Letter] = {}
        for char, item in entries.items():
            if len(char) != 1 or not char.isprintable() or char.isspace():
                raise FileFormatError(f"{source}: invalid character key {brief(char)}")
            where = f"{source}: letter {char!r}"
            if not isinstance(item, dict):
                raise FileFormatError(f"{where}: expected an object")
            joins = _require(item, "joins", where, list)
            if len(joins) != 2 or not all(isinstance(j, bool) for j in joins):
                raise FileFormatError(f"{where}: 'joins' must be two booleans")
            forms_data = _require(item, "forms", where, dict)
            unknown = sorted(set(forms_data) - set(FORMS))
            if unknown or "isolated" not in forms_data:
                raise FileFormatError(
                    f"{where}: forms must include 'isolated' and be among {FORMS}, "
                    f"got {brief(sorted(forms_data))}"
                )
            forms = {form: _prims(p, f"{where}.{form}") for form, p in forms_data.items()}
            extras_data = _require(item, "extras", where, list)
            extras = tuple(_prims(p, f"{where}.extra{i}") for i, p in enumerate(extras_data))
            reference = tuple(
                _points(r, f"{where}: reference {i}")
                for i, r in enumerate(_require(item, "reference", where, list))
            )
            joined_ref = item.get("joined_reference")
            joined_reference = (
                None if joined_ref is None else _points(joined_ref, f"{where}: joined_reference")
            )
            advance = real(
                _require(item, "advance", where, (int, float)),
                f"{where}: advance",
                low=0.0,
                high=max_advance,
            )
            spreads = item.get("distributions") or {}
            if not isinstance(spreads, dict) or not set(spreads) <= set(forms):
                raise FileFormatError(f"{where}: 'distributions' must be an object by form")
            distributions = {
                form: _spread_from_dict(d, f"{where}.distributions.{form}")
                for form, d in spreads.items()
            }
            letters[char] = Letter(
                char,
                advance,
                joins[0],
                joins[1],
                forms,
                extras,
                reference,
                joined_reference,
                distributions,
            )
        name = data.get("name", "letters")
        if not isinstance(name, str) or len(name) > 200:
            raise FileFormatError(f"{source}: name must be a string of at most 200 characters")
        info = data.get("info")
        if info is not None and not isinstance(info, dict):
            raise FileFormatError(f"{source}: info must be an object")
        return LetterSet(
            name=name,
            letters=letters,
            x_height=values["x_height"],
            speed=values["speed"],
            space=values["space"],
            timing=timing,
            gain=values["gain"],
            kernel_rate=values["kernel_rate"],
            info=dict(info or {}),
            spacing=_spacing(data.get("spacing"), source),
        )
    except FileFormatError:
        raise
    except (DmpjoinError, TypeError, ValueError, KeyError) as exc:
        raise FileFormatError(f"{source}: invalid letter set ({exc})") from None


#: Ranges of a letter set's scalars (mm, mm/s, gains, kernels per second).
_SCALAR_RANGES: dict[str, dict[str, Any]] = {
    "x_height": {"low": 0.0, "high": 1e6, "open_low": True},
    "speed": {"low": 0.0, "high": 1e6, "open_low": True},
    "space": {"low": 0.0, "high": 1e7},
    "gain": {"low": 0.0, "high": 1e6, "open_low": True},
    "kernel_rate": {"low": 0.0, "high": 1e4, "open_low": True},
}
#: Largest advance (and space) of a glyph, in x-heights.
MAX_ADVANCE = 50.0
#: Most glyphs a letter set may hold.
MAX_GLYPHS = 10_000


def _spacing(value: Any, source: str) -> float | None:
    """The optional clear space between letters (x-heights); files without it: None."""
    if value is None:
        return None
    return real(value, f"{source}: spacing", low=0.0, high=MAX_ADVANCE)


def _timing(data: dict[str, Any], source: str, version: int = VERSION) -> TimingModel:
    """A timing model from untrusted JSON: every field a real number (two for the range).

    ``writing_speed`` may be null; files from before it existed were written at their own
    speed, so a missing one is null too. From version 2 on, ``speed`` and
    ``writing_speed`` are in x-heights per second (of the timing's ``x_height``).
    """
    values: dict[str, Any] = {"writing_speed": None}
    for name, value in data.items():
        where = f"{source}: timing.{name}"
        if name == "speed_range":
            if not isinstance(value, list) or len(value) != 2:
                raise FileFormatError(f"{where} must be two numbers")
            values[name] = tuple(real(v, where) for v in value)
        elif name == "writing_speed" and value is None:
            values[name] = None
        else:
            values[name] = real(value, where)
    if version >= 2:
        height = values.get("x_height", TimingModel.x_height)
        for name in _TIMING_SPEEDS:
            if values.get(name) is not None:
                values[name] *= height
    return TimingModel(**values)


def _points(value: Any, where: str) -> FloatArray:
    """An (n, 2) array of finite points from untrusted JSON."""
    points = numbers(value, where)
    if points.size == 0:
        return points.reshape(0, 2)
    if points.ndim != 2 or points.shape[1] != 2:
        raise FileFormatError(f"{where} must be a list of [x, y] points")
    return points


def save_letters(
    letters: LetterSet, path: str | os.PathLike[str], key: Mapping[str, Any] | None = None
) -> Path:
    """Write a letter set as JSON, atomically.

    Returns
    -------
    Path
    """
    target = Path(path)
    text = json.dumps(letters_to_dict(letters, key), separators=(",", ":"), allow_nan=False)
    atomic_write_text(target, text + "\n")
    return target


def _read_json(path: Path) -> Any:
    return parse_json(read_bytes(path, "letter set"), path)


def load_letters(path: str | os.PathLike[str]) -> LetterSet:
    """Read a letter set written by :func:`save_letters` (``dmpjoin letters learn``).

    Raises
    ------
    FileNotFoundError
        No such file.
    FileFormatError
        Malformed or truncated content.
    UnsupportedVersionError
        A newer format version.
    """
    source = Path(path)
    if not source.is_file():
        raise FileNotFoundError(f"no such letter set: {source}")
    return letters_from_dict(_read_json(source), str(source))
