"""The ``format``/``version`` header that every dmpjoin JSON document is checked against.

Primitive JSON, distribution JSON and letter-set JSON share one check
(``dmpjoin._strict.format_version``); each loader must refuse a bad header with the
same specific errors, before it reads any other field.
"""

from __future__ import annotations

import json
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest

import dmpjoin
from dmpjoin.errors import FileFormatError, UnsupportedVersionError
from dmpjoin.formats import distribution
from dmpjoin.formats import primitive as primitive_format
from dmpjoin.handwriting import letterformat

LOADERS: list[tuple[str, str, int, Callable[[Any, str], Any]]] = [
    (
        "primitive",
        primitive_format.FORMAT,
        primitive_format.VERSION,
        primitive_format.primitive_from_dict,
    ),
    (
        "distribution",
        distribution.FORMAT,
        distribution.VERSION,
        distribution.distribution_from_dict,
    ),
    ("letter set", letterformat.FORMAT, letterformat.VERSION, letterformat.letters_from_dict),
]


@pytest.mark.parametrize(
    ("what", "fmt", "current", "loader"), LOADERS, ids=[w for w, *_ in LOADERS]
)
@pytest.mark.parametrize(
    ("header", "error", "message"),
    [
        ([1, 2], FileFormatError, r"^doc: expected a JSON object, got list$"),
        (
            {"format": "something-else", "version": 1},
            FileFormatError,
            r"not a dmpjoin {what} \(format 'something-else'\)",
        ),
        ({"version": 1}, FileFormatError, r"not a dmpjoin {what} \(format None\)"),
        ({"format": "{fmt}"}, FileFormatError, r"^doc: invalid format version None$"),
        ({"format": "{fmt}", "version": "1"}, FileFormatError, r"invalid format version '1'"),
        ({"format": "{fmt}", "version": True}, FileFormatError, r"invalid format version True"),
        ({"format": "{fmt}", "version": 0}, FileFormatError, r"invalid format version 0"),
        (
            {"format": "{fmt}", "version": "newer"},
            UnsupportedVersionError,
            r"^doc: {what} format version {newer} is newer than this dmpjoin reads"
            r" \({current}\); upgrade dmpjoin$",
        ),
    ],
    ids=["list", "other-format", "no-format", "no-version", "string", "bool", "zero", "newer"],
)
def test_every_loader_refuses_a_bad_header(
    what: str,
    fmt: str,
    current: int,
    loader: Callable[[Any, str], Any],
    header: Any,
    error: type,
    message: str,
) -> None:
    if isinstance(header, dict):
        header = {k: (v.format(fmt=fmt) if isinstance(v, str) else v) for k, v in header.items()}
        if header.get("version") == "newer":
            header["version"] = current + 1
    pattern = message.format(what=what, newer=current + 1, current=current)
    with pytest.raises(error, match=pattern):
        loader(header, "doc")


def test_load_names_the_file_and_the_kind_of_a_newer_file(tmp_path: Path) -> None:
    """Through ``dmpjoin.load`` (which dispatches on ``format``) for both kinds it reads."""
    for fmt, current, what in (
        (primitive_format.FORMAT, primitive_format.VERSION, "primitive"),
        (distribution.FORMAT, distribution.VERSION, "distribution"),
    ):
        path = tmp_path / f"{what}.json"
        path.write_text(json.dumps({"format": fmt, "version": current + 1}))
        with pytest.raises(
            UnsupportedVersionError,
            match=rf"{what}\.json: {what} format version {current + 1} is newer",
        ):
            dmpjoin.load(path)
