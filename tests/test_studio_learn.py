"""Learning what can be learned: a refused glyph is listed (file, problem), the rest learned."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from dmpjoin.errors import FileFormatError
from dmpjoin.handwriting import write
from dmpjoin.handwriting.userset import Refusal, learn_available, learn_letters
from recorded import make_folder


@pytest.fixture(scope="module")
def clean(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return make_folder(tmp_path_factory.mktemp("clean") / "hand", "niu", samples=2, variation=0.03)


def _copy(src: Path, dst: Path) -> Path:
    dst.mkdir()
    for path in src.iterdir():
        (dst / path.name).write_bytes(path.read_bytes())
    return dst


def test_nothing_refused_is_learn_letters(clean: Path) -> None:
    letters, refused = learn_available(clean)
    assert refused == ()
    strict = learn_letters(clean)
    assert letters.characters == strict.characters == "inu"
    np.testing.assert_array_equal(
        write("nun in", letters).strokes[0].trajectory.y,
        write("nun in", strict).strokes[0].trajectory.y,
    )


def test_refused_files_are_listed_and_the_rest_learned(clean: Path, tmp_path: Path) -> None:
    folder = _copy(clean, tmp_path / "hand")
    (folder / "u.0.1.csv").write_text("t,x,y\n0,1\n", encoding="utf-8")  # malformed
    (folder / "i.1.1.csv").unlink()  # the dot of sample 1 missing
    (folder / "zz.0.csv").write_text("t,x,y\n0,1,2\n", encoding="utf-8")  # not a glyph
    (folder / "bad name.csv").write_text("t,x,y\n", encoding="utf-8")
    letters, refused = learn_available(folder)
    assert letters.characters == "n"
    assert [(r.glyph, r.file) for r in refused] == [
        (None, "bad name.csv"),
        ("i", None),
        ("u", "u.0.1.csv"),
        ("zz", "zz.0.csv"),
    ]
    problems = {r.file or r.glyph: r.problem for r in refused}
    assert problems["u.0.1.csv"] == "line 2 has 2 fields, the header has 3"
    assert "every stroke of glyph 'i' needs the same number of samples" in problems["i"]
    assert problems["zz.0.csv"].startswith("unknown glyph name 'zz'")
    assert problems["bad name.csv"].startswith("stroke files are named")
    # no message carries the folder's path
    assert all(str(folder) not in r.problem for r in refused)
    # the learned glyph is the one the strict loader learns alone
    only_n = tmp_path / "only-n"
    only_n.mkdir()
    for path in folder.glob("n.*"):
        (only_n / path.name).write_bytes(path.read_bytes())
    (only_n / "letters.json").write_bytes((folder / "letters.json").read_bytes())
    np.testing.assert_array_equal(
        write("nn", letters).strokes[0].trajectory.y,
        write("nn", learn_letters(only_n)).strokes[0].trajectory.y,
    )
    # the strict loader still refuses the folder, naming the first problem
    with pytest.raises(FileFormatError, match=r"bad name\.csv: stroke files are named"):
        learn_letters(folder)


def test_glyph_level_learning_errors_are_refusals(clean: Path, tmp_path: Path) -> None:
    folder = _copy(clean, tmp_path / "hand")
    meta = json.loads((folder / "letters.json").read_text(encoding="utf-8"))
    # an entry after the exit, and an unknown field: both problems of one glyph each
    meta["glyphs"] = {"n": {"entry": [8.5, 4.2], "exit": [1.5, 4.2]}, "u": {"colour": "red"}}
    (folder / "letters.json").write_text(json.dumps(meta), encoding="utf-8")
    letters, refused = learn_available(folder)
    assert letters.characters == "i"
    assert refused == (
        Refusal("n", None, "glyph 'n' in letters.json: the entry point comes after the exit point"),
        Refusal("u", None, "glyph 'u' in letters.json: unknown field(s) colour"),
    )
    assert refused[0].as_dict() == {
        "glyph": "n",
        "file": None,
        "problem": "glyph 'n' in letters.json: the entry point comes after the exit point",
    }


def test_nothing_learnable(clean: Path, tmp_path: Path) -> None:
    folder = tmp_path / "hand"
    folder.mkdir()
    (folder / "letters.json").write_bytes((clean / "letters.json").read_bytes())
    (folder / "n.0.csv").write_text("t,x,y\n0,1\n", encoding="utf-8")
    with pytest.raises(
        FileFormatError, match=r"no glyph could be learned \(n.0.csv: line 2 has 2 fields"
    ):
        learn_available(folder)
    (folder / "n.0.csv").unlink()
    with pytest.raises(FileFormatError, match=r"no glyph could be learned \(\)"):
        learn_available(folder)
    # the folder as a whole is still checked first
    (folder / "letters.json").write_text("{", encoding="utf-8")
    with pytest.raises(FileFormatError, match=r"letters\.json"):
        learn_available(folder)


def test_cli_letters_learn_skip_invalid(clean: Path, tmp_path: Path, capsys) -> None:
    from dmpjoin.cli import main
    from dmpjoin.handwriting import load_letters

    folder = _copy(clean, tmp_path / "hand")
    (folder / "u.0.1.csv").write_text("t,x,y\n0,1\n", encoding="utf-8")
    target = tmp_path / "set.json"
    # strict by default: the first problem is the error
    assert main(["letters", "learn", str(folder), "-o", str(target)]) == 2
    assert "u.0.1.csv: line 2 has 2 fields, the header has 3" in capsys.readouterr().err
    assert not target.exists()
    assert main(["letters", "learn", str(folder), "-o", str(target), "--skip-invalid"]) == 0
    out, err = capsys.readouterr()
    assert err == "dmpjoin: skipped u.0.1.csv: line 2 has 2 fields, the header has 3\n"
    assert "2 glyphs (in)" in out
    letters, _ = learn_available(folder)
    np.testing.assert_array_equal(
        write("nin", load_letters(target)).strokes[0].trajectory.y,
        write("nin", letters).strokes[0].trajectory.y,
    )


def test_the_review_has_each_joined_form(clean: Path, tmp_path: Path) -> None:
    from dmpjoin.studio.project import Project

    letters, report = Project(_copy(clean, tmp_path / "hand")).learn()
    for name, glyph in report["glyphs"].items():
        letter = letters[glyph["char"]]
        assert sorted(glyph["forms"]) == ["final", "initial", "medial"], name
        isolated = letter.primitive("isolated", "modified").rollout().y
        origin = np.asarray(glyph["learned"][0]) - isolated[0]  # on the isolated one's origin
        for form, drawn in glyph["forms"].items():
            rollout = letter.primitive(form, "modified").rollout().y + origin
            np.testing.assert_allclose(drawn[0], rollout[0], atol=0.01)
            np.testing.assert_allclose(drawn[-1], rollout[-1], atol=0.01)
            assert 20 <= len(drawn) <= 250


def test_a_sample_learn_leaves_out_is_warned_with_learns_reasons(tmp_path: Path) -> None:
    """The per-sample warnings of the Learn page name the reasons of Learn's own
    odd-sample check (learncheck.odd_samples), for the sample it left out."""
    from dmpjoin.studio.project import Project
    from studio_client import page_stroke

    project = Project(tmp_path / "p")
    for k in range(3):
        stroke = page_stroke("n", 0, seed=k, variation=0.03)
        if k == 2:  # written three times slower
            stroke["t"] = [3.0 * t for t in stroke["t"]]
        project.save_sample("n", k, [stroke])
    _, report = project.learn()
    flags = report["checks"]["flags"]
    assert [(f["glyph"], f["sample"]) for f in flags] == [("n", 2)]
    warnings = report["glyphs"]["n"]["warnings"]
    assert warnings[0] == warnings[1] == []
    assert warnings[2] == [f"left out of the mean: {r}" for r in flags[0]["reasons"]]
    assert "as long as its siblings" in warnings[2][0]


def test_the_review_places_a_glyph_on_the_samples_learn_kept(tmp_path: Path) -> None:
    """The odd n (three times slower) is also written half an x-height farther left: the
    learned n is drawn over the two samples kept, as the loader placed it (the origin of
    both is the leftmost point of the samples kept; the review's own, from every sample,
    put it 50 px left of them)."""
    from dmpjoin.studio.project import Project
    from studio_client import page_stroke

    project = Project(tmp_path / "p")
    for k in range(3):
        stroke = page_stroke("n", 0, seed=k, variation=0.03)
        if k == 2:
            stroke["t"] = [3.0 * t for t in stroke["t"]]
            stroke["x"] = [x - 50.0 for x in stroke["x"]]
        project.save_sample("n", k, [stroke])
    _, report = project.learn()
    assert [f["sample"] for f in report["checks"]["flags"]] == [2]
    glyph = report["glyphs"]["n"]
    learned = np.asarray(glyph["learned"])
    kept = np.concatenate([np.asarray(glyph["recorded"][k]) for k in (0, 1)])
    odd = np.asarray(glyph["recorded"][2])
    assert odd[:, 0].min() < kept[:, 0].min() - 40.0
    assert abs(learned[:, 0].min() - kept[:, 0].min()) < 5.0  # px, of a 100 px x-height
