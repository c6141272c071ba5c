"""The legibility measures (dmpjoin.handwriting.legibility) and ``dmpjoin letters check``,
on real letters recorded one at a time (tests/data: UJIpenchars2 and LASA)."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import pytest

from dmpjoin.cli import main
from dmpjoin.errors import InvalidParameterError
from dmpjoin.handwriting.legibility import (
    KEPT,
    check,
    near_share,
    shape_kept,
    words_for,
)
from dmpjoin.handwriting.userset import learn_letters
from dmpjoin.handwriting.writer import write_traced

DATA = Path(__file__).parent / "data"
UJI = DATA / "ujipenchars2" / "W01"
LASA = DATA / "lasa-letters"


def _loop(n: int = 400) -> np.ndarray:
    """An 'l'-like loop, 2 x-heights (20 mm) tall, then down to the baseline."""
    u = np.linspace(0.0, 1.0, n)
    return np.column_stack([5 * np.sin(2 * np.pi * u), 20 * np.sin(np.pi * u)])


def test_a_letter_covers_itself_at_any_translation() -> None:
    path = _loop()
    assert shape_kept(path, path, 10.0) == 1.0
    # far off and no hint: the centroids bring it back, ICP finishes
    assert shape_kept(path, path + np.array([37.0, -12.0]), 10.0) == 1.0


def test_a_letter_that_lost_its_second_half_does_not_keep_its_shape() -> None:
    path = _loop()
    half = path[: len(path) // 2]  # up the loop to its top: the way down is gone
    kept = shape_kept(path, half, 10.0)
    # as placed, the share of the middle 80 % of the arc length within 1 mm of the ink;
    # the best translation cannot cover the mirrored half much better
    s = np.concatenate([[0], np.cumsum(np.linalg.norm(np.diff(path, axis=0), axis=1))])
    middle = path[(s >= 0.1 * s[-1]) & (s <= 0.9 * s[-1])]
    from scipy.spatial import cKDTree

    as_placed = np.mean(cKDTree(half).query(middle)[0] <= 1.0)
    assert as_placed - 0.02 <= kept <= as_placed + 0.15
    assert kept < KEPT


def test_near_share_of_neighbours() -> None:
    path = _loop()
    assert near_share(path, path, 10.0) == 1.0
    assert near_share(path + np.array([30.0, 0.0]), path, 10.0) == 0.0
    # within 0.1 x-height (1 mm) everywhere: all near; 2 mm off: none
    assert near_share(path + np.array([0.9, 0.0]), path, 10.0) > 0.95
    assert near_share(path + np.array([0.0, 25.0]), path, 10.0) == 0.0


@pytest.fixture(scope="module")
def lasa():
    return learn_letters(LASA, extend=False)


def test_trace_names_the_pieces_of_each_stroke(lasa) -> None:
    hw, trace = write_traced("cnw", lasa)
    assert len(trace.pieces) == len(hw.strokes) == 1
    letters = [i for i in trace.pieces[0] if i >= 0]
    assert letters == [0, 1, 2]
    assert len(trace.pieces[0]) == len(hw.strokes[0].junction_times) + 1
    assert sorted(trace.origins) == [0, 1, 2]
    assert trace.origins[0][0] < trace.origins[1][0] < trace.origins[2][0]


def test_check_reports_every_letter_pair_and_seam(lasa) -> None:
    report = check(lasa, ["cnw", "nwz"])
    assert [s.char for s in report.letters] == list("cnwnwz")
    assert [s.form for s in report.letters[:3]] == ["initial", "medial", "final"]
    assert [p.pair for p in report.pairs] == ["cn", "nw", "nw", "wz"]
    assert all(0.0 <= s.kept <= 1.0 for s in report.letters)
    assert len(report.seams) == len(report.junctions) >= 4
    assert report.word_gap > 0
    data = json.loads(json.dumps(report.to_dict()))
    assert set(data["summary"]) >= {"shape_kept", "touching", "seam_ratio", "junction_ratio"}
    assert "worst letters" in report.format()


def test_words_for_the_set(lasa) -> None:
    words = words_for(lasa)
    assert set("".join(words)) >= set("cjlnprswz")
    assert all(set(w) <= set(lasa.letters) for w in words)
    with pytest.raises(InvalidParameterError, match="no glyph for 'e'"):
        words_for(lasa, ["crew"])
    with pytest.raises(InvalidParameterError, match="no words"):
        words_for(lasa, [" "])


def test_cli_letters_check(tmp_path: Path, capsys) -> None:
    words = tmp_path / "words.txt"
    words.write_text("crs\nnwz pl\n")
    out = tmp_path / "report.json"
    assert main(["letters", "check", str(LASA), "--words", str(words), "--json", str(out)]) == 0
    text = capsys.readouterr().out
    assert "letters keeping >= 90% of their shape" in text
    assert "worst pairs" in text
    assert json.loads(out.read_text())["words"] == ["crs", "nwz", "pl"]
    words.write_text("hello\n")
    assert main(["letters", "check", str(LASA), "--words", str(words)]) != 0
    assert "no glyph for 'e', 'h', 'o'" in capsys.readouterr().err


def test_uji_letters_are_complete() -> None:
    """The UJIpenchars2 folder learns all 26 lower-case letters (two samples each)."""
    letters = learn_letters(UJI, extend=False)
    assert letters.characters == "abcdefghijklmnopqrstuvwxyz"
    assert letters["a"].distributions["isolated"].n_demos == 2


def test_the_builtin_letters_keep_their_shape_in_words() -> None:
    """Every letter of the built-in set, in every form, keeps its shape in words (the
    medial and final e kept 85 % while their joined path left the e's bar out)."""
    from dmpjoin.handwriting.builtin import builtin_letters

    report = check(builtin_letters(), ["hello", "apple", "tree", "over", "eve"])
    kept = {(s.char, s.form): s.kept for s in report.letters}
    assert {("e", form) for form in ("initial", "medial", "final")} <= set(kept)
    assert min(kept.values()) >= KEPT, kept


def test_words_are_a_space_apart_from_their_connectors_ink_too(tmp_path: Path) -> None:
    """The connector into an s, which the studio recordings enter at its top right,
    swings past the s's own ink: counted in the word's edge (layout: the reach of its
    connectors), the next word still starts the set's ``space`` (0.8 x-height) of clear
    ink away (it was 0.68 x-height after "ws", the word's edge taken from its last
    letter's ink alone)."""
    source = DATA / "studio-recorded" / "letters"
    root = tmp_path / "nsw"
    root.mkdir()
    shutil.copy(source / "letters.json", root / "letters.json")
    for char in "nsw":
        for path in source.glob(f"{char}.*.csv"):
            shutil.copy(path, root / path.name)
    letters = learn_letters(root, extend=False)
    space = letters.space / letters.x_height
    for words in (["ws", "n"], ["n", "ws"]):
        gap = check(letters, words).summary()["word_gap"]
        assert 0.95 * space <= gap, (words, gap)
