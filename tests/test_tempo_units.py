"""One unit for tempo (issue 18, item 4): a user set is written at the person's pen speed.

A set's speeds are stored in x-heights per second (letter-set JSON version 2; version 1
files, in set units/s, still read), and every writer (library, ``dmpjoin write``,
``vpype dmpjoin``, ``dmpjoin robot``, the studio) writes a user set by default at the
recorded mean pen speed in x-heights per second, at any x-height, whatever unit the
recording used: a tablet's (x-height 30 units) or the studio's page (x-height 100 px).
Before, the set's units/s were taken as mm/s: the studio set played 10x too fast at a
10 mm x-height and was refused at 5 mm; the tablet set 3.25x.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from dmpjoin.handwriting import load_letters, write
from dmpjoin.handwriting.letterformat import letters_from_dict, letters_to_dict
from dmpjoin.handwriting.userset import learn_letters
from dmpjoin.handwriting.writer import default_speed, writing_rate
from recorded import make_folder
from tempo_writers import WRITERS, recorded_rate, written_rate

#: The issue's band for mean pen-down speed over the recording's pen speed.
BAND = (0.67, 1.5)
#: Unit sizes of the recordings (tests/recorded.py's x-height is 4 units).
UNITS = {"tablet": 7.5, "studio": 25.0}
TEXT = "hello world"


@pytest.fixture(scope="module")
def folders(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    root = tmp_path_factory.mktemp("tempo")
    return {name: make_folder(root / name, "helowrd", units=u) for name, u in UNITS.items()}


@pytest.fixture(scope="module")
def work(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return tmp_path_factory.mktemp("writers")


@pytest.mark.parametrize("unit", sorted(UNITS))
@pytest.mark.parametrize("writer", sorted(WRITERS))
def test_every_writer_keeps_the_recorded_pen_speed(
    folders: dict[str, Path], work: Path, unit: str, writer: str
) -> None:
    folder = folders[unit]
    recorded = recorded_rate(folder)
    heights = (10.0,) if writer == "studio" else (5.0, 20.0)  # the studio writes at 10 mm
    for height in heights:
        ratio = written_rate(WRITERS[writer](TEXT, folder, height, work)) / recorded
        assert BAND[0] <= ratio <= BAND[1], (writer, unit, height, ratio)


def test_speeds_are_stored_in_x_heights_per_second(folders: dict[str, Path]) -> None:
    tablet = learn_letters(folders["tablet"], extend=False)
    studio = learn_letters(folders["studio"], extend=False)
    # the same recordings in two units: the same tempo, unit-free
    assert writing_rate(tablet) == pytest.approx(writing_rate(studio), rel=0.02)
    assert default_speed(studio, 5.0) == pytest.approx(5.0 * writing_rate(studio))
    data = letters_to_dict(studio)
    assert data["version"] == 2
    assert data["timing"]["writing_speed"] == pytest.approx(writing_rate(studio))
    assert data["speed"] == pytest.approx(studio.speed / studio.x_height)
    again = letters_from_dict(json.loads(json.dumps(data)))
    assert again.speed == pytest.approx(studio.speed)
    assert again.timing.writing_speed == pytest.approx(studio.timing.writing_speed)


def test_version_1_files_still_read_in_set_units(folders: dict[str, Path], tmp_path: Path) -> None:
    studio = learn_letters(folders["studio"], extend=False)
    data = letters_to_dict(studio)
    # a version 1 file stored the speeds in the set's units per second
    old = {**data, "version": 1, "speed": studio.speed, "gain": studio.gain}
    old["timing"] = studio.timing.as_dict()
    path = tmp_path / "old.json"
    path.write_text(json.dumps(old), encoding="utf-8")
    loaded = load_letters(path)
    assert loaded.speed == pytest.approx(studio.speed)
    assert writing_rate(loaded) == pytest.approx(writing_rate(studio))
    one = write("hello", loaded, x_height=7.0)
    two = write("hello", studio, x_height=7.0)
    assert one.duration == pytest.approx(two.duration, rel=1e-9)


def test_builtin_tempo_is_unit_free(letters) -> None:
    # 15 x-heights/s: 150 mm/s at 10 mm, 75 mm/s at 5 mm (the same letters per second)
    assert writing_rate(letters) == pytest.approx(15.0)
    ten, five = write("minimum", letters), write("minimum", letters, x_height=5.0)
    assert five.duration == pytest.approx(ten.duration, rel=1e-6)
