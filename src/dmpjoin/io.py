"""Primitive files: a versioned, documented JSON format (no pickle), written atomically.

Format (version 1)
------------------
A JSON object::

    {
      "format": "dmpjoin-primitive",
      "version": 1,
      "kind": "modified" | "original",
      "config": {...hyper-parameters, rates per second...},
      "weights": [[...], ...],            # (n_kernels, n_dims)
      "centres": [...], "widths": [...],  # (n_kernels,)
      "segment_durations": [...],         # (m,) seconds at tau = 1
      "segment_starts": [[...]], "segment_goals": [[...]],   # (m, n_dims)
      "start_velocity": [...], "end_velocity": [...],        # (n_dims,)
      "dt": 0.005, "names": ["x", "y"],
      "info": {...}                       # how it was made (free-form, JSON values)
    }

Floats are written with ``repr`` precision, so a saved primitive loads bit-identical.

A :class:`~dmpjoin.distribution.PrimitiveDistribution` is saved with ``"format":
"dmpjoin-distribution"`` (its fields: :func:`dmpjoin.distribution.distribution_to_dict`);
:func:`load` returns whichever the file holds.
"""

from __future__ import annotations

import dataclasses
import json
import os
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from ._atomic import atomic_write_text
from .errors import DmpjoinError, FileFormatError, UnsupportedVersionError
from .primitive import ModifiedDMP, OriginalDMP, Primitive

if TYPE_CHECKING:
    from .distribution import PrimitiveDistribution

__all__ = ["FORMAT", "VERSION", "load", "primitive_from_dict", "primitive_to_dict", "save"]

FORMAT = "dmpjoin-primitive"
VERSION = 1
_ARRAYS = (
    "weights",
    "centres",
    "widths",
    "segment_durations",
    "segment_starts",
    "segment_goals",
    "start_velocity",
    "end_velocity",
)
_CONFIGS: dict[str, type[ModifiedDMP] | type[OriginalDMP]] = {
    "modified": ModifiedDMP,
    "original": OriginalDMP,
}


def _json_safe(value: Any) -> Any:
    if isinstance(value, dict):
        return {str(k): _json_safe(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_json_safe(v) for v in value]
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, float) and not np.isfinite(value):
        return None
    if value is None or isinstance(value, str | int | float | bool):
        return value
    return str(value)


def primitive_to_dict(primitive: Primitive) -> dict[str, Any]:
    """The JSON-ready dictionary of a primitive (format version 1)."""
    if not isinstance(primitive, Primitive):
        raise TypeError(f"expected a Primitive, got {type(primitive).__name__}")
    data: dict[str, Any] = {
        "format": FORMAT,
        "version": VERSION,
        "kind": primitive.kind,
        "config": dataclasses.asdict(primitive.config),
    }
    for name in _ARRAYS:
        data[name] = getattr(primitive, name).tolist()
    data["dt"] = primitive.dt
    data["names"] = list(primitive.names)
    data["info"] = _json_safe(primitive.info)
    return data


def primitive_from_dict(data: Any, source: str = "<data>") -> Primitive:
    """Rebuild a primitive from :func:`primitive_to_dict` output, validating everything.

    Raises
    ------
    FileFormatError
        Not a dmpjoin primitive, a missing or malformed field.
    UnsupportedVersionError
        Written by a newer version of the format.
    """
    if not isinstance(data, dict):
        raise FileFormatError(f"{source}: expected a JSON object, got {type(data).__name__}")
    if data.get("format") != FORMAT:
        raise FileFormatError(f"{source}: not a dmpjoin primitive (format {data.get('format')!r})")
    version = data.get("version")
    if not isinstance(version, int) or isinstance(version, bool) or version < 1:
        raise FileFormatError(f"{source}: invalid format version {version!r}")
    if version > VERSION:
        raise UnsupportedVersionError(
            f"{source}: format version {version} is newer than this dmpjoin reads ({VERSION}); "
            "upgrade dmpjoin"
        )
    missing = [k for k in ("kind", "config", "dt", *_ARRAYS) if k not in data]
    if missing:
        raise FileFormatError(f"{source}: missing field(s) {', '.join(missing)}")
    kind = data["kind"]
    if kind not in _CONFIGS:
        raise FileFormatError(f"{source}: unknown primitive kind {kind!r}")
    try:
        config = _CONFIGS[kind](**data["config"])
        arrays = {name: np.asarray(data[name], dtype=float) for name in _ARRAYS}
        return Primitive(
            config=config,
            dt=float(data["dt"]),
            names=tuple(str(n) for n in data.get("names", ())),
            info=dict(data.get("info") or {}),
            **arrays,
        )
    except (DmpjoinError, TypeError, ValueError) as exc:
        raise FileFormatError(f"{source}: invalid primitive ({exc})") from None


def save(primitive: Primitive | PrimitiveDistribution, path: str | os.PathLike[str]) -> Path:
    """Write ``primitive`` (or a distribution) to ``path`` as JSON, atomically.

    A failed write leaves no file.

    Returns
    -------
    Path
        The path written.
    """
    from . import distribution  # it builds on this module

    if isinstance(primitive, distribution.PrimitiveDistribution):
        data = distribution.distribution_to_dict(primitive)
    else:
        data = primitive_to_dict(primitive)
    text = json.dumps(data, indent=1, allow_nan=False)
    target = Path(path)
    atomic_write_text(target, text + "\n")
    return target


def load(path: str | os.PathLike[str]) -> Any:
    """Read a primitive (or a distribution) written by :func:`save`.

    Returns
    -------
    Primitive or PrimitiveDistribution
        As the file's ``format`` says.

    Raises
    ------
    FileNotFoundError
        No such file.
    FileFormatError
        Malformed or truncated JSON, or not a valid primitive.
    UnsupportedVersionError
        A newer format version.
    """
    source = Path(path)
    try:
        text = source.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise FileNotFoundError(f"no such model file: {source}") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise FileFormatError(f"{source}: cannot read ({exc})") from None
    try:
        data = json.loads(text)
    except json.JSONDecodeError as exc:
        raise FileFormatError(f"{source}: malformed or truncated JSON ({exc})") from None
    from . import distribution  # it builds on this module

    if isinstance(data, dict) and data.get("format") == distribution.FORMAT:
        return distribution.distribution_from_dict(data, str(source))
    return primitive_from_dict(data, str(source))
