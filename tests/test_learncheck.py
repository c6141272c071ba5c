"""Learning that an odd sample cannot break (issue 18, item 5).

Three samples of a glyph recorded alone (tests/recorded.py), one of them odd as real
recordings are: 3x slower, a mouse at 60 Hz (its positions on whole pixels), or jittery.
The odd sample is flagged with the reason and left out, and every form of every glyph
stays within its samples' extent plus 0.5 x-height. A form that fails its check refuses
the glyph with a message naming glyph, form and sample, and nothing is written.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from dmpjoin.errors import FileFormatError
from dmpjoin.handwriting import cli as hw_cli
from dmpjoin.handwriting import learncheck, write
from dmpjoin.handwriting.learncheck import MARGIN
from dmpjoin.handwriting.userset import learn_available, learn_report
from recorded import BASELINE, X_HEIGHT, record, write_csv

ODD = {
    "slow": ({"slow": 3.0}, "as long as its siblings"),
    "mouse": ({"rate": 60.0, "jitter": 0.5, "slow": 1.3}, "Hz, its siblings at"),
    "jitter": ({}, "jitters by"),
}


def _folder(
    root: Path,
    chars: str,
    odd: str | None,
    odd_chars: str = "o",
    odd_sample: int = 2,
    seeds: dict[str, tuple[int, ...]] | None = None,
) -> Path:
    """Three samples of each glyph (``seeds[char]``: those of the seeds given, written as
    samples 0, 1, ...), the ``odd_sample``-th of each of ``odd_chars`` made ``odd``."""
    root.mkdir(parents=True, exist_ok=True)
    for char in chars:
        for k, seed in enumerate((seeds or {}).get(char, (0, 1, 2))):
            is_odd = odd is not None and k == odd_sample and char in odd_chars
            kwargs = ODD[odd][0] if (odd and is_odd) else {}
            table = record(char, 0, seed=seed, variation=0.03, **kwargs)
            if odd and is_odd:
                rng = np.random.default_rng(seed)
                if odd == "jitter":
                    table[:, 1:] += rng.normal(0.0, 0.03 * X_HEIGHT, table[:, 1:].shape)
                if odd == "mouse":  # whole pixels of a 100 px x-height
                    table[:, 1:] = np.round(table[:, 1:] * 25.0) / 25.0
            write_csv(root / (f"{char}.0.csv" if k == 0 else f"{char}.0.{k}.csv"), table)
    meta = {"version": 2, "x_height": X_HEIGHT, "baseline": BASELINE}
    (root / "letters.json").write_text(json.dumps(meta), encoding="utf-8")
    return root


@pytest.mark.parametrize("odd", sorted(ODD))
def test_an_odd_sample_is_flagged_left_out_and_every_form_stays_in_bounds(
    tmp_path: Path, odd: str
) -> None:
    letters, report = learn_report(_folder(tmp_path / odd, "on", odd))
    assert [(f.glyph, f.sample) for f in report.flags] == [("o", 2)]
    assert ODD[odd][1] in "; ".join(report.flags[0].reasons)
    forms = {(c.glyph, c.form, c.kind): c for c in report.forms}
    assert len(forms) == 2 * 4 * 2  # two glyphs, four forms, two kinds: all checked
    for check in forms.values():
        assert check.ok and check.overshoot <= MARGIN, check
        assert check.samples == ((0, 1) if check.glyph == "o" else (0, 1, 2))
    # written in a word, the o stays within its line
    hw = write("noon on", letters, x_height=10.0)
    ys = np.concatenate([s.trajectory.y[:, 1] for s in hw.strokes])
    assert ys.max() <= 10.0 * (1.0 + MARGIN) and ys.min() >= -10.0 * MARGIN
    json.dumps(report.to_dict())  # plain JSON for the studio


def test_the_tempo_comes_from_the_samples_kept(tmp_path: Path) -> None:
    """Sample 0 of the o, 3x slower than its siblings, is left out of the tempo too: the
    set learns the tempo of the same folder without that sample."""
    odd_first, _ = learn_report(_folder(tmp_path / "odd", "on", "slow", odd_sample=0))
    without, report = learn_report(
        _folder(tmp_path / "kept", "on", None, seeds={"o": (1, 2)}), strict=True
    )
    assert report.flags == []
    for letters in (odd_first, without):
        assert letters.timing.writing_speed is not None  # recorded faster than learned
    # learned at LEARN_SPEED (the odd sample 0 gave twice that: 15.7 units/s against 8.0)
    assert odd_first.speed == pytest.approx(without.speed, rel=1e-9)
    assert odd_first.timing.writing_speed == pytest.approx(without.timing.writing_speed, rel=1e-9)


def test_an_odd_sample_moves_no_origin(tmp_path: Path) -> None:
    """The odd o (3x slower) also written half an x-height farther left: the glyph's
    origin (its leftmost point) comes from the samples kept, so the o is placed as if
    that sample had never been recorded (it was 2 units off: the odd sample's left)."""
    odd = _folder(tmp_path / "odd", "on", "slow")
    table = record("o", 0, seed=2, variation=0.03, slow=3.0, offset=1.0 - 0.5 * X_HEIGHT)
    write_csv(odd / "o.0.2.csv", table)
    with_odd, report = learn_report(odd)
    without, _ = learn_report(_folder(tmp_path / "kept", "on", None, seeds={"o": (0, 1)}))
    assert [(f.glyph, f.sample) for f in report.flags] == [("o", 2)]
    for form in ("isolated", "medial"):
        placed = with_odd["o"].primitive(form, "modified").rollout().y
        alone = without["o"].primitive(form, "modified").rollout().y
        np.testing.assert_allclose(placed, alone, rtol=0, atol=1e-9 * X_HEIGHT)
    np.testing.assert_allclose(with_odd["o"].reference[0], without["o"].reference[0], atol=1e-12)


def test_three_alike_samples_flag_nothing(tmp_path: Path) -> None:
    _, report = learn_report(_folder(tmp_path / "fine", "o", None))
    assert report.flags == []
    assert all(c.ok and c.ridge == 0.0 for c in report.forms)
    assert max(c.fit_error for c in report.forms) < 2.0  # % of the x-height


def test_a_form_that_fails_is_refused_and_nothing_is_written(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    folder = _folder(tmp_path / "hand", "o", None)
    # a bound no fit can meet: every form fails its weight check, ridge or not
    monkeypatch.setattr(learncheck, "MAX_WEIGHT_RATIO", 1e-3)
    with pytest.raises(FileFormatError, match=r"o\.0(\.\d)?\.csv: glyph 'o', form isolated"):
        learn_report(folder, strict=True)
    with pytest.raises(FileFormatError, match=r"farthest sample: [012] \(re-record it\)"):
        learn_report(folder, strict=True)
    target = tmp_path / "set.json"
    parser = __import__("argparse").ArgumentParser(prog="dmpjoin")
    hw_cli.register(parser.add_subparsers(dest="command"))
    args = parser.parse_args(["letters", "learn", str(folder), "-o", str(target)])
    with pytest.raises(FileFormatError, match="form isolated"):
        args.handler(args)
    assert not target.exists()
    with pytest.raises(FileFormatError, match="no glyph could be learned"):
        learn_available(folder)


def test_the_cli_prints_the_report(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    folder = _folder(tmp_path / "hand", "o", "slow")
    target = tmp_path / "set.json"
    parser = __import__("argparse").ArgumentParser(prog="dmpjoin")
    hw_cli.register(parser.add_subparsers(dest="command"))
    args = parser.parse_args(["letters", "learn", str(folder), "-o", str(target)])
    assert args.handler(args) == 0
    out = capsys.readouterr().out
    assert "glyph 'o' sample 2 left out: lasts" in out
    assert "glyph 'o': worst form" in out and "fit error" in out
