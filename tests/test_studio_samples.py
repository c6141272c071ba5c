"""Several samples per glyph: the folder layout, per-glyph distributions, write(variation)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from dmpjoin import Demonstration, read_demonstration
from dmpjoin.errors import (
    FileFormatError,
    InvalidParameterError,
    NoVariationWarning,
    UnsupportedVersionError,
)
from dmpjoin.handwriting import load_letters, quality, recording, save_letters, write
from dmpjoin.handwriting.quality import polyline_distance
from dmpjoin.handwriting.userset import learn_letters
from recorded import make_folder, record, write_csv


@pytest.fixture(scope="module")
def sampled(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """n, i (with its dot), u: three samples each, written with visible variation."""
    return make_folder(
        tmp_path_factory.mktemp("samples") / "hand",
        "niu",
        samples=3,
        variation=0.06,
        meta={"version": 2},
    )


def test_samples_give_a_distribution_per_form(sampled: Path) -> None:
    letters = learn_letters(sampled)
    n = letters["n"]
    assert set(n.distributions) == set(n.forms)
    dist = n.distributions["medial"]
    assert dist.n_demos == 3
    assert dist.std.max() > 0
    # the dot of the i is an extra stroke (mean of its samples), no distribution
    assert len(letters["i"].extras) == 1


def test_write_with_variation(sampled: Path, tmp_path: Path) -> None:
    letters = learn_letters(sampled)
    mean = write("nun", letters)
    zero = write("nun", letters, variation=0.0, seed=5)
    np.testing.assert_array_equal(mean.strokes[0].trajectory.y, zero.strokes[0].trajectory.y)
    a = write("nun", letters, variation=1.0, seed=1)
    b = write("nun", letters, variation=1.0, seed=1)
    c = write("nun", letters, variation=1.0, seed=2)
    np.testing.assert_array_equal(a.strokes[0].trajectory.y, b.strokes[0].trajectory.y)
    assert not np.array_equal(a.strokes[0].trajectory.y, c.strokes[0].trajectory.y)
    # the spread grows with variation
    far = [
        np.abs(
            write("nun", letters, variation=v, seed=3).strokes[0].trajectory.y[-1]
            - mean.strokes[0].trajectory.y[-1]
        ).max()
        for v in (0.5, 2.0)
    ]
    assert far[0] < far[1]
    # varied words still join at speed
    assert quality(a).min_junction_ratio >= 0.5
    # the distributions survive the letter-set JSON
    loaded = load_letters(save_letters(letters, tmp_path / "set.json"))
    again = write("nun", loaded, variation=1.0, seed=1)
    np.testing.assert_allclose(again.strokes[0].trajectory.y, a.strokes[0].trajectory.y, atol=1e-9)


@pytest.mark.parametrize(
    ("change", "message"),
    [
        # a bool or a numeric string where a number belongs: np.asarray(..., float) took
        # both, the strict reading names the field
        (lambda d: d["covariance_factor"][0].__setitem__(0, True), "covariance_factor must be"),
        (lambda d: d["covariance_factor"][1].__setitem__(3, "0.5"), "covariance_factor must be"),
        (lambda d: d["covariance_diagonal"].__setitem__(2, None), "covariance_diagonal must be"),
        (lambda d: [row.pop() for row in d["covariance_factor"]], "covariance_factor must be an"),
        (lambda d: d.update(covariance_factor=[1.0, 2.0]), "covariance_factor must be an"),
        (lambda d: d.pop("covariance_diagonal"), "missing field 'covariance_diagonal'"),
        (lambda d: d.update(shrinkage="0.2"), "shrinkage must be a number"),
        # a diagonal below what the factor gives: not positive semi-definite
        (
            lambda d: d.update(covariance_diagonal=[0.0] * len(d["covariance_diagonal"])),
            "positive semi-definite",
        ),
    ],
)
def test_a_letter_sets_compact_covariance_is_read_strictly(
    sampled: Path, tmp_path: Path, change, message
) -> None:
    path = save_letters(learn_letters(sampled), tmp_path / "set.json")
    data = json.loads(path.read_text(encoding="utf-8"))
    spread = data["letters"]["n"]["distributions"]["medial"]
    assert len(spread["covariance_factor"]) == 2  # rank n_demos - 1 = 2
    change(spread)
    path.write_text(json.dumps(data), encoding="utf-8")
    with pytest.raises(FileFormatError, match=message):
        load_letters(path)


def test_negative_variation(sampled: Path) -> None:
    letters = learn_letters(sampled)
    with pytest.raises(InvalidParameterError, match="variation must be finite and >= 0"):
        write("nu", letters, variation=-0.5)


def test_one_sample_folders_read_as_before(tmp_path: Path) -> None:
    letters = learn_letters(make_folder(tmp_path / "one", "nu"))
    assert not letters["n"].distributions
    # Asking for variation where no glyph has a spread says so, and writes the mean letters.
    with pytest.warns(NoVariationWarning, match="variation 1 changes nothing: no letter"):
        varied = write("nu", letters, variation=1.0, seed=0)
    assert varied.strokes[0].trajectory.y == pytest.approx(
        write("nu", letters).strokes[0].trajectory.y
    )


def _copy(src: Path, dst: Path) -> Path:
    dst.mkdir()
    for path in src.iterdir():
        (dst / path.name).write_bytes(path.read_bytes())
    return dst


@pytest.mark.parametrize(
    ("damage", "error", "message"),
    [
        (lambda f: (f / "i.1.2.csv").unlink(), FileFormatError, "same number of samples"),
        (
            lambda f: (f / "n.0.2.csv").rename(f / "n.0.5.csv"),
            FileFormatError,
            r"samples of stroke 0 of glyph 'n' must be numbered 0\.\.2 without gaps",
        ),
        (
            lambda f: write_csv(f / "n.0.0.csv", record("n")),
            FileFormatError,
            "sample 0 of stroke 0 of 'n' given twice",
        ),
        (
            lambda f: (f / "letters.json").write_text(
                json.dumps({"x_height": 4.0, "version": 3}), encoding="utf-8"
            ),
            UnsupportedVersionError,
            "letter folder version 3 is newer",
        ),
        (
            lambda f: (f / "letters.json").write_text(
                json.dumps({"x_height": 4.0, "version": "2"}), encoding="utf-8"
            ),
            FileFormatError,
            "'version' must be a positive integer",
        ),
    ],
)
def test_malformed_sample_layouts(sampled: Path, tmp_path: Path, damage, error, message) -> None:
    folder = _copy(sampled, tmp_path / "copy")
    damage(folder)
    with pytest.raises(error, match=message):
        learn_letters(folder)


def test_cli_write_variation(sampled: Path, tmp_path: Path, capsys) -> None:
    from dmpjoin.cli import main

    target = tmp_path / "set.json"
    assert main(["letters", "learn", str(sampled), "-o", str(target)]) == 0
    paths = []
    for name, seed in (("a", "3"), ("b", "3"), ("c", "4")):
        out = tmp_path / name
        argv = ["write", "nun", "--letters", str(target), "-o", str(out), "--format", "csv"]
        assert main([*argv, "--variation", "1", "--seed", seed]) == 0
        paths.append((out / "path.csv").read_text(encoding="utf-8"))
    assert paths[0] == paths[1] != paths[2]
    capsys.readouterr()
    argv = [
        "write",
        "nun",
        "--letters",
        str(target),
        "-o",
        str(tmp_path / "d"),
        "--variation",
        "-1",
    ]
    assert main(argv) == 2
    assert "variation must be finite and >= 0" in capsys.readouterr().err


def test_kernels_of_several_samples_follow_their_mean_duration() -> None:
    from dmpjoin import Demonstration
    from dmpjoin.handwriting.learncheck import learn_samples as _learn_samples

    t = np.linspace(0.0, 1.0, 201)
    shape = np.column_stack([t, np.sin(np.pi * t)])
    demos = [Demonstration(t * k, shape) for k in (1.0, 1.4, 2.2)]
    learned, spread = _learn_samples(demos, 30.0)
    mean = (1.0 + 1.4 + 2.2) / 3
    # ceil(30 x 1.533) = 46 kernels, not sample 0's ceil(30 x 1.0) = 30
    assert learned["modified"].config.n_kernels == 46
    assert learned["original"].config.n_kernels == 46
    assert learned["original"].config.alpha_v == pytest.approx(3.0 / mean)
    assert spread is not None and spread.template.config.n_kernels == 46


def test_letter_kernels_from_the_mean_duration_of_its_samples(tmp_path: Path) -> None:
    one = make_folder(tmp_path / "one", "n")
    several = make_folder(tmp_path / "several", "n")
    table = np.loadtxt(one / "n.0.csv", delimiter=",", skiprows=1)
    # the same sample played 1.5 and 2 times slower: mean duration 1.5 x sample 0's
    for k, slower in ((1, 1.5), (2, 2.0)):
        write_csv(several / f"n.0.{k}.csv", np.column_stack([table[:, 0] * slower, table[:, 1:]]))
    alone = learn_letters(one)["n"].forms["isolated"]["modified"]
    together = learn_letters(several)["n"].forms["isolated"]["modified"]
    # the samples as learned: at-rest ends trimmed, all played slower by the same factor
    # (from sample 0, the same in both folders), so alone.duration / trimmed[0] is it
    trimmed = [
        recording.trim_rest(read_demonstration(several / name), strict=False).duration
        for name in ("n.0.csv", "n.0.1.csv", "n.0.2.csv")
    ]
    assert trimmed[2] > 1.5 * trimmed[0]
    mean = float(np.mean(trimmed)) * alone.duration / trimmed[0]
    assert together.config.n_kernels == int(np.ceil(30.0 * mean))
    assert together.config.n_kernels > alone.config.n_kernels


@pytest.mark.parametrize("char", "nium")
@pytest.mark.parametrize("rest", [0.1, 0.25])
def test_samples_are_cut_where_the_pen_starts_and_stops(char: str, rest: float) -> None:
    """Every sample of a glyph loses its rest the same way, so their mean is their shape.

    The smoothed speed at rest is not exactly zero (it falls towards the rest's far end):
    trimming once followed it into the rest, keeping 60-140 ms of it in some samples and
    none in others, and the mean of such samples (averaged in normalised time) cut the
    corners of an "n" by twice the samples' own distance.
    """
    for seed in range(6):
        table = record(char, seed=seed, variation=0.03, rest=rest)
        demo = Demonstration(table[:, 0], table[:, 1:])
        moving = np.flatnonzero(np.any(table[:, 1:] != table[0, 1:], axis=1))
        still = np.flatnonzero(np.any(table[:, 1:] != table[-1, 1:], axis=1))
        onset, stop = table[moving[0] - 1, 0], table[still[-1] + 1, 0]  # the synthetic pen's
        first, last = recording.moving_span(demo)  # samples of demo (resampled uniformly)
        assert abs(demo.t[first] - onset) < 0.03, (seed, demo.t[first] - onset)
        assert abs(demo.t[last] - stop) < 0.03, (seed, demo.t[last] - stop)
        trimmed = recording.trim_rest(demo)
        assert trimmed.duration == pytest.approx(demo.t[last] - demo.t[first])


def test_the_mean_of_two_samples_lies_between_them(tmp_path: Path) -> None:
    letters = learn_letters(make_folder(tmp_path / "two", "n", samples=2, variation=0.03, rest=0.1))
    mean = letters["n"].primitive("isolated", "modified").rollout().y
    demos = [
        recording.trim_rest(read_demonstration(tmp_path / "two" / name))
        for name in ("n.0.csv", "n.0.1.csv")
    ]
    left = min(d.y[:, 0].min() for d in demos)
    between = polyline_distance(demos[0].y, demos[1].y).mean()
    for demo in demos:
        # about half the samples' distance from each (was 1.07 times it)
        assert polyline_distance(demo.y, mean + np.array([left, 2.0])).mean() < 0.6 * between
