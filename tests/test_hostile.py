"""Hostile input: resource limits, strict loaders, the verified cache, bounded messages.

Every case of issue 10 has a test here; the property-based fuzz tests (hypothesis, a few
dozen examples each so that ``make test`` stays fast) use the mutators and oracles of
``bench/fuzz_loaders.py``, whose full campaign runs 10,000 inputs per loader.
"""

from __future__ import annotations

import importlib.util
import json
import os
import signal
import subprocess
import sys
import warnings
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from dmpjoin import (
    Demonstration,
    ModifiedDMP,
    Primitive,
    fit,
    fit_distribution,
    join,
    join_simple,
    limits,
    load,
    read_demonstration,
    save,
)
from dmpjoin._atomic import STALE_SECONDS, atomic_write_text, remove_stale_temporaries
from dmpjoin.cli import main
from dmpjoin.errors import (
    MAX_MESSAGE_CHARS,
    FileFormatError,
    InvalidDemonstrationError,
    InvalidParameterError,
    NonFiniteError,
    ResourceLimitError,
    ShapeMismatchError,
)
from dmpjoin.handwriting import LetterSet, load_letters, write
from dmpjoin.handwriting import builtin as builtin_module
from dmpjoin.handwriting import cache as cache_module
from dmpjoin.handwriting.builtin import LetterCacheWarning, builtin_letters
from dmpjoin.handwriting.cache import LETTER_SETS
from dmpjoin.handwriting.userset import glyph_char, learn_letters

#: The issue's gap.csv: three stamps 1 ns apart, then one a second later.
GAP_CSV = "t,x,y\n0,0,0\n1e-9,1,1\n2e-9,2,1\n3e-9,3,2\n1,4,2\n"
BENCH = Path(__file__).resolve().parent.parent / "bench" / "fuzz_loaders.py"


def _fuzz_module() -> Any:
    spec = importlib.util.spec_from_file_location("fuzz_loaders", BENCH)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules["fuzz_loaders"] = module
    spec.loader.exec_module(module)
    return module


fuzz = _fuzz_module()


def _model_dict(primitive: Primitive, tmp_path: Path) -> dict[str, Any]:
    data: dict[str, Any] = json.loads(save(primitive, tmp_path / "m.json").read_text())
    return data


def _write_json(path: Path, data: Any) -> Path:
    path.write_text(json.dumps(data), encoding="utf-8")
    return path


# ----------------------------------------------------------------------- resource limits
def test_limits_are_validated_and_scoped() -> None:
    with pytest.raises(InvalidParameterError, match="max_samples must be a positive integer"):
        limits.Limits(max_samples=0)
    with pytest.raises(InvalidParameterError, match="unknown limit"):
        with limits.override(max_everything=3):
            pass
    before = limits.current()
    with limits.override(max_samples=10) as inside:
        assert limits.current() is inside and inside.max_samples == 10
    assert limits.current() == before == limits.Limits()


def test_rollout_samples_are_limited(modified: Primitive) -> None:
    with pytest.raises(ResourceLimitError, match=r"max_samples = 10,000,000"):
        modified.rollout(extra_time=1e6)
    with pytest.raises(ResourceLimitError, match="max_samples"):
        modified.rollout(dt=1e-9)
    n = modified.rollout().n_steps
    with limits.override(max_samples=n - 1), pytest.raises(ResourceLimitError):
        modified.rollout()
    with limits.override(max_samples=n):
        assert modified.rollout().n_steps == n


def test_rollout_refuses_underflowing_time_and_nan_gain(modified: Primitive) -> None:
    with pytest.raises(InvalidParameterError, match="below 1e-09 s"):
        modified.rollout(tau=1e-300)
    with pytest.raises(InvalidParameterError, match="not finite"):
        modified.rollout(tau=1e308, extra_time=1e308)
    with pytest.raises(InvalidParameterError, match="alpha_w must be a finite number"):
        modified.rollout(alpha_w=float("nan"))


def test_fit_kernels_and_response_size_are_limited(demo: Demonstration) -> None:
    with pytest.raises(ResourceLimitError, match=r"100,000 kernels.*max_kernels = 2,000"):
        fit(demo, ModifiedDMP(n_kernels=100_000))
    cells = (15 + 2) * demo.n_samples
    with limits.override(max_fit_cells=cells - 1), pytest.raises(ResourceLimitError, match="cells"):
        fit(demo, ModifiedDMP(n_kernels=15))
    with limits.override(max_fit_cells=cells):
        fit(demo, ModifiedDMP(n_kernels=15))


def test_resampling_is_not_driven_by_one_tiny_interval(tmp_path: Path) -> None:
    gap = tmp_path / "gap.csv"
    gap.write_text(GAP_CSV)
    with pytest.raises(InvalidDemonstrationError, match="too irregular to resample"):
        read_demonstration(gap)
    # a burst of close stamps: at most RESAMPLE_FACTOR times the samples given
    t = np.concatenate([np.linspace(0, 1e-3, 70), np.linspace(0.01, 1.0, 30)])
    demo = Demonstration(t, np.stack([t, np.sin(t)], axis=1))
    assert demo.n_samples == 4 * t.shape[0]
    with limits.override(max_samples=100), pytest.raises(ResourceLimitError, match="resampling"):
        Demonstration(t, np.stack([t, np.sin(t)], axis=1))


def test_join_refit_cost_follows_the_parts_samples(demo: Demonstration) -> None:
    slow = fit(demo, ModifiedDMP(n_kernels=15))  # 1 s at 200 Hz
    t = np.linspace(0.0, 2e-3, 201)  # 2 ms at 100 kHz: one grid at its dt would be 5e5 samples
    y = np.stack([t * 1e3, np.sin(t * 1e3)], axis=1) + slow.goal
    fast = fit(Demonstration(t, y), ModifiedDMP(n_kernels=15))
    with limits.override(max_samples=2_000):  # the parts hold 201 + 201 samples
        joined = join([slow, fast])
    assert np.isfinite(joined.weights).all()
    with limits.override(max_samples=300), pytest.raises(ResourceLimitError, match="join refit"):
        join([slow, fast])


def test_join_simple_total_is_limited(modified: Primitive) -> None:
    n = modified.rollout().n_steps
    with limits.override(max_samples=3 * n), pytest.raises(ResourceLimitError, match="join_simple"):
        join_simple([modified] * 4)
    with limits.override(max_samples=3 * n):
        assert join_simple([modified] * 2).n_steps < 3 * n


def test_write_limits(letters: LetterSet) -> None:
    with pytest.raises(ResourceLimitError, match="max_characters = 10,000"):
        write("a" * 10_001, letters)
    with pytest.raises(ResourceLimitError, match="writing the text needs"):
        write("dmp", letters, x_height=1e6, speed=150.0)  # 1e-4 x-heights/s
    with limits.override(max_characters=3), pytest.raises(ResourceLimitError):
        write("dmpj", letters)
    assert write("dmp", letters).strokes


def test_file_size_is_checked_before_reading(tmp_path: Path, modified: Primitive) -> None:
    path = save(modified, tmp_path / "m.json")
    size = path.stat().st_size
    with limits.override(max_file_bytes=size - 1):
        with pytest.raises(ResourceLimitError, match="max_file_bytes"):
            load(path)
    with limits.override(max_file_bytes=size):
        assert load(path) == modified


@pytest.mark.parametrize(
    ("text", "match"),
    [
        ("[" * 100_000 + "]" * 100_000, "nested 100000 deep"),
        ('{"t": [' + "9" * 400 + "]}", "a number of 400 characters"),
        ('{"t": [' + "1" * 5000 + "]}", "a number of 5,000 characters"),
        ('{"t": [NaN]}', "NaN is not a finite number"),
        ('{"t": "\\u', "malformed or truncated JSON"),
    ],
)
def test_json_bounds_in_every_json_loader(tmp_path: Path, text: str, match: str) -> None:
    path = tmp_path / "x.json"
    path.write_text(text)
    folder = tmp_path / "folder"
    folder.mkdir()
    (folder / "letters.json").write_text(text)
    for reader in (load, read_demonstration, load_letters, learn_letters):
        target = folder if reader is learn_letters else path
        with pytest.raises(FileFormatError, match=match):
            reader(target)


# ----------------------------------------------------------------------- strict loaders
@pytest.mark.parametrize(
    ("change", "match"),
    [
        (lambda d: d.update(kind=[]), r"unknown primitive kind \[\]"),
        (lambda d: d.update(dt=1e-9), r"dt must lie in \[1e-06"),
        (lambda d: d.update(dt=1e-300), r"dt must lie in"),
        (lambda d: d.update(dt=True), "dt must be a number, got True"),
        (lambda d: d.update(segment_durations=[1e300]), "segment_durations must lie in"),
        (lambda d: d.update(widths=[1e-300] * 15), r"widths must lie in \[1e-06"),
        (lambda d: d.update(weights=[[1e300, 0.0]] * 15), r"weights must lie in"),
        (lambda d: d.update(weights=[[True, 0.0]] * 15), "found bool"),
        (lambda d: d.update(names=[1, 2]), "names must be a list of strings"),
        (lambda d: d.update(info=[]), "info must be an object"),
        (lambda d: d["config"].update(tau="1"), "config.tau must be a number, got '1'"),
        (lambda d: d["config"].update(alpha_z=True), "config.alpha_z must be a number, got True"),
        (lambda d: d["config"].update(alpha_w=1e300), r"config.alpha_w must lie in"),
        (lambda d: d["config"].update(n_kernels=1.5), "n_kernels must be an integer"),
        (lambda d: d["config"].update(integrator=[]), "integrator must be one of"),
        (lambda d: d.update(format="x" * 500_000), "not a dmpjoin primitive"),
    ],
)
def test_primitive_files_are_strict(
    tmp_path: Path, modified: Primitive, change: Any, match: str
) -> None:
    data = _model_dict(modified, tmp_path)
    change(data)
    with pytest.raises(FileFormatError, match=match) as caught:
        load(_write_json(tmp_path / "bad.json", data))
    message = str(caught.value)
    assert len(message) <= MAX_MESSAGE_CHARS and "\n" not in message


def test_a_rollout_of_what_load_accepts_is_finite(tmp_path: Path, original: Primitive) -> None:
    data = _model_dict(original, tmp_path)
    data["widths"] = [1e12] * 15  # the narrowest phase kernels a file may hold
    data["weights"] = [[1e12, -1e12]] * 15
    data["config"]["alpha_z"] = 1e6
    loaded = load(_write_json(tmp_path / "edge.json", data))
    assert np.isfinite(loaded.rollout().y).all()


def test_demonstration_files_are_strict(tmp_path: Path) -> None:
    t = np.linspace(0, 1, 11)
    y = np.stack([t, t**2], axis=1)
    np.savez(tmp_path / "c.npz", t=t, y=y + 1j)
    with pytest.raises(FileFormatError, match="not complex128 data"):
        read_demonstration(tmp_path / "c.npz")
    np.savez(tmp_path / "b.npz", t=t, y=y > 0.5)
    with pytest.raises(FileFormatError, match="not bool data"):
        read_demonstration(tmp_path / "b.npz")
    wide = {"t": [-1e308, 0, 1, 1e308], "y": [0, 1, 2, 3]}
    with pytest.raises(FileFormatError, match=r"t must lie in"):
        read_demonstration(_write_json(tmp_path / "wide.json", wide))
    with pytest.raises(NonFiniteError, match=r"time span t.* overflows"):
        Demonstration(np.array([-1e308, 0, 1, 1e308]), np.arange(4.0))
    with pytest.raises(InvalidDemonstrationError, match="mean sample interval must be at least"):
        Demonstration(np.arange(5) * 1e-300, np.arange(5.0))
    with pytest.raises(FileFormatError, match=r"dt must lie in"):
        read_demonstration(_write_json(tmp_path / "dt.json", {"dt": 1e-300, "y": [0, 1, 2, 3]}))
    with pytest.raises(FileFormatError, match="dt must be a number"):
        read_demonstration(_write_json(tmp_path / "dt2.json", {"dt": "0.1", "y": [0, 1, 2, 3]}))
    with pytest.raises(FileFormatError, match="names must be a list of non-empty strings"):
        read_demonstration(
            _write_json(tmp_path / "n.json", {"dt": 0.1, "y": [0, 1, 2, 3], "names": [3]})
        )
    (tmp_path / "o.json").write_text('{"t": [0, 1e400, 2, 3], "y": [0, 1, 2, 3]}')
    with pytest.raises(FileFormatError, match="t holds NaN or infinite values"):
        read_demonstration(tmp_path / "o.json")
    csv = tmp_path / "big.csv"
    csv.write_text("t,x\n0,0\n1,1e13\n2,2\n3,3\n")
    with pytest.raises(FileFormatError, match=r"values must lie in \[-1e\+12"):
        read_demonstration(csv)


def test_npz_and_npy_damage_is_a_format_error(tmp_path: Path) -> None:
    t = np.linspace(0, 1, 50)
    np.savez_compressed(tmp_path / "d.npz", t=t, y=np.sin(t))
    data = bytearray((tmp_path / "d.npz").read_bytes())
    data[len(data) // 3] ^= 0xFF
    (tmp_path / "e.npz").write_bytes(data)
    with pytest.raises(FileFormatError, match=r"e\.npz: cannot read demonstration"):
        read_demonstration(tmp_path / "e.npz")
    np.save(tmp_path / "a.npy", np.stack([t, t], axis=1))
    header = bytearray((tmp_path / "a.npy").read_bytes())
    header[20:30] = b"(((((((((("
    (tmp_path / "h.npy").write_bytes(header)
    with pytest.raises(FileFormatError, match=r"h\.npy: cannot read demonstration"):
        read_demonstration(tmp_path / "h.npy")


def test_npy_header_cannot_claim_more_than_the_file_holds(tmp_path: Path) -> None:
    np.save(tmp_path / "a.npy", np.zeros((50, 3)))
    data = (
        (tmp_path / "a.npy").read_bytes().replace(b"'shape': (50, 3)", b"'shape': (999999999, 3)")
    )
    (tmp_path / "big.npy").write_bytes(data)
    with pytest.raises(FileFormatError, match=r"truncated: the \.npy header declares"):
        read_demonstration(tmp_path / "big.npy")


def test_glyph_names_outside_unicode_are_refused(tmp_path: Path) -> None:
    with pytest.raises(FileFormatError, match=r"'u110000' is beyond the last Unicode .* U\+10FFFF"):
        glyph_char("u110000")
    for name in ("uD800", "u0000", "u0020"):
        with pytest.raises(FileFormatError, match="unknown glyph name"):
            glyph_char(name)
    assert glyph_char("u00e9") == "é"
    folder = tmp_path / "set"
    folder.mkdir()
    (folder / "letters.json").write_text('{"x_height": 1}')
    (folder / "u110000.0.csv").write_text("t,x,y\n0,0,0\n0.1,1,1\n0.2,2,1\n0.3,3,0\n")
    # the error names the file
    with pytest.raises(FileFormatError, match=r"set[/\\]u110000\.0\.csv: glyph name 'u110000'"):
        learn_letters(folder, extend=False)


def test_a_stroke_stretched_in_time_is_refused_before_learning(tmp_path: Path) -> None:
    folder = tmp_path / "slow"
    folder.mkdir()
    (folder / "letters.json").write_text('{"x_height": 1}')
    t = np.linspace(0.0, 0.4e4, 81)  # a 0.4 s stroke stretched 10^4 times: 1.2e5 kernels
    rows = "\n".join(f"{a!r},{np.cos(a / 1e4):.6f},{np.sin(a / 1e4):.6f}" for a in t.tolist())
    (folder / "o.0.csv").write_text("t,x,y\n" + rows + "\n")
    with pytest.raises(ResourceLimitError, match="max_kernels = 2,000"):
        learn_letters(folder, extend=False)


# ----------------------------------------------------------------------- verified cache
@pytest.fixture
def fast_cache(letters: LetterSet, monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> Path:
    """A cache of the session's set in ``tmp_path``, rebuilt by handing that set back."""
    monkeypatch.setattr(builtin_module, "build_builtin", lambda *a, **k: letters)
    LETTER_SETS.clear()
    builtin_letters(cache=tmp_path)
    LETTER_SETS.clear()
    return next(tmp_path.glob("letters-*.json"))


def _rebuilt_with_warning(directory: Path, match: str) -> LetterSet:
    LETTER_SETS.clear()
    with pytest.warns(LetterCacheWarning, match=match):
        return builtin_letters(cache=directory)


def test_cache_edit_that_still_parses_is_rebuilt(fast_cache: Path, letters: LetterSet) -> None:
    text = fast_cache.read_text()
    at = text.index('"weights":[[') + len('"weights":[[')
    digit = next(i for i in range(at, at + 40) if text[i].isdigit())
    edited = text[:digit] + str((int(text[digit]) + 1) % 10) + text[digit + 1 :]
    fast_cache.write_text(edited)
    rebuilt = _rebuilt_with_warning(fast_cache.parent, "does not match its digest")
    assert rebuilt is letters
    assert fast_cache.read_text() == text  # rewritten from the rebuilt set


def test_cache_with_swapped_letters_or_recomputed_digest_is_rebuilt(fast_cache: Path) -> None:
    stored, body = cache_module._split_digest(fast_cache.read_bytes())
    data = json.loads(body)
    data["letters"]["a"], data["letters"]["b"] = data["letters"]["b"], data["letters"]["a"]
    swapped = json.dumps(data, separators=(",", ":"))
    fast_cache.write_text(f'{{"{cache_module.CACHE_DIGEST}":"{stored}",' + swapped[1:])
    _rebuilt_with_warning(fast_cache.parent, "does not match its digest")
    # a consistent digest does not make invalid content usable: it is validated too
    data = json.loads(fast_cache.read_text())
    data["letters"]["a"]["advance"] = 1e300
    del data[cache_module.CACHE_DIGEST]
    cache_module.write_digested(fast_cache, json.dumps(data))
    _rebuilt_with_warning(fast_cache.parent, "advance must lie in")
    LETTER_SETS.clear()
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert write("ab", builtin_letters(cache=fast_cache.parent)).strokes  # valid again


# ----------------------------------------------------------------------- small items
def test_shape_mismatch_is_an_invalid_demonstration() -> None:
    assert issubclass(ShapeMismatchError, InvalidDemonstrationError)
    with pytest.raises(InvalidDemonstrationError, match="they must match"):
        Demonstration(np.arange(5.0), np.arange(4.0))


def test_error_messages_are_one_bounded_line() -> None:
    error = FileFormatError("x" * 500_000 + "\nsecond line\r\x0b\u2028")
    assert len(str(error)) <= MAX_MESSAGE_CHARS
    assert str(error).isprintable() and str(error).endswith("\\u2028")


def test_long_output_names_and_stale_temporaries(tmp_path: Path) -> None:
    target = tmp_path / ("n" * 250 + ".json")
    atomic_write_text(target, "{}")
    assert target.read_text() == "{}" and os.listdir(tmp_path) == [target.name]
    stale = tmp_path / f".{target.name[:100]}.dmpjoin-{2**22 + 12345}-x1.tmp"
    alive = tmp_path / f".{target.name[:100]}.dmpjoin-{os.getpid()}-x2.tmp"
    other = tmp_path / ".unrelated.tmp"
    for path in (stale, alive, other):
        path.write_text("partial")
        os.utime(path, (1.0, 1.0))
    young = tmp_path / f".{target.name[:100]}.dmpjoin-{2**22 + 12346}-x3.tmp"
    young.write_text("partial")  # too recent: maybe another host's writer
    assert remove_stale_temporaries(target) == [stale]
    assert alive.exists() and other.exists() and young.exists()
    os.utime(young, (1.0, 1.0))
    atomic_write_text(target, "[]")  # every write cleans up first
    assert not young.exists() and STALE_SECONDS > 0


def test_temporary_file_of_a_killed_writer_is_cleaned(tmp_path: Path) -> None:
    target = tmp_path / "out.json"
    code = (
        "import sys, time\n"
        "from dmpjoin._atomic import atomic_open\n"
        "with atomic_open(sys.argv[1]) as handle:\n"
        "    handle.write('partial'); handle.flush(); print('open', flush=True); time.sleep(60)\n"
    )
    child = subprocess.Popen(
        [sys.executable, "-c", code, str(target)], stdout=subprocess.PIPE, text=True
    )
    assert child.stdout is not None and child.stdout.readline().strip() == "open"
    child.send_signal(signal.SIGKILL)
    child.wait()
    (leftover,) = tmp_path.glob(f".out.json.dmpjoin-{child.pid}-*.tmp")
    assert not target.exists()
    os.utime(leftover, (1.0, 1.0))  # older than STALE_SECONDS
    atomic_write_text(target, "{}")
    assert sorted(os.listdir(tmp_path)) == ["out.json"]


def test_several_demonstration_fits_are_sized(demo: Demonstration) -> None:
    cells = (15 + 2) * 2 * demo.n_samples
    with limits.override(max_fit_cells=cells - 1):
        with pytest.raises(ResourceLimitError, match="max_fit_cells"):
            fit([demo, demo], ModifiedDMP(n_kernels=15))
        with pytest.raises(ResourceLimitError, match="max_fit_cells"):
            fit_distribution([demo, demo], ModifiedDMP(n_kernels=15))
    with limits.override(max_fit_cells=cells):
        assert np.isfinite(fit([demo, demo], ModifiedDMP(n_kernels=15)).weights).all()


def test_cli_refuses_hostile_input_in_one_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    gap = tmp_path / "gap.csv"
    gap.write_text(GAP_CSV)
    assert main(["fit", str(gap), "-o", str(tmp_path / "x.json")]) == 2
    assert not (tmp_path / "x.json").exists()
    deep = tmp_path / "deep.json"
    deep.write_text("[" * 100_000)
    assert main(["rollout", str(deep), "-o", str(tmp_path / "x.csv")]) == 2
    long_name = tmp_path / ("\n" + "x" * 5000 + ".json")
    assert main(["info", str(long_name)]) == 2  # an OSError's message is bounded too
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 3 and all(line.startswith("dmpjoin: error: ") for line in err)
    assert max(map(len, err)) <= len("dmpjoin: error: ") + MAX_MESSAGE_CHARS


# ----------------------------------------------------------------------- fuzz (hypothesis)
FUZZ = settings(
    max_examples=25,
    deadline=None,
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
    database=None,
    derandomize=True,  # the same examples in every run (CI); the campaign explores widely
)
FILE_LOADERS = (
    "primitive-json",
    "distribution-json",
    "demo-csv",
    "demo-npy",
    "demo-npz",
    "demo-json",
    "letters-json",
)
CHECKS = {
    "primitive-json": fuzz.check_primitive,
    "distribution-json": fuzz.check_primitive,
    "letters-json": fuzz.check_letters,
}


@pytest.fixture(scope="module")
def seeds(tmp_path_factory: pytest.TempPathFactory) -> dict[str, bytes]:
    out = {}
    for name in (*FILE_LOADERS, "cli-fit", "cli-rollout", "cli-write"):
        directory = tmp_path_factory.mktemp(name)
        out[name] = fuzz.LOADERS[name][0](directory).read_bytes()
    return out


def _outcome(check: Any, *args: Any) -> str:
    try:
        return str(check(*args))
    except fuzz.documented():
        return "refused"


@pytest.mark.parametrize("name", FILE_LOADERS)
@FUZZ
@given(seed=st.integers(0, 2**32 - 1))
def test_fuzz_loaders_raise_only_documented_errors(
    name: str, seed: int, seeds: dict[str, bytes], tmp_path: Path
) -> None:
    _, kind, suffix = fuzz.LOADERS[name]
    path = tmp_path / f"input{suffix}"
    path.write_bytes(fuzz.mutation(seeds[name], np.random.default_rng(seed), kind))
    assert _outcome(CHECKS.get(name, fuzz.check_demo), path) in ("accepted", "refused")


@pytest.mark.parametrize("command", ["fit", "rollout", "write"])
@FUZZ
@given(seed=st.integers(0, 2**32 - 1))
def test_fuzz_cli_exits_cleanly(
    command: str, seed: int, seeds: dict[str, bytes], tmp_path: Path
) -> None:
    _, kind, suffix = fuzz.LOADERS[f"cli-{command}"]
    path = tmp_path / f"input{suffix}"
    path.write_bytes(fuzz.mutation(seeds[f"cli-{command}"], np.random.default_rng(seed), kind))
    assert fuzz.check_cli(path, command) in ("accepted", "refused")


@FUZZ
@given(seed=st.integers(0, 2**32 - 1))
def test_fuzz_user_folders(seed: int, tmp_path_factory: pytest.TempPathFactory) -> None:
    work = tmp_path_factory.mktemp("folder")
    folder = fuzz._folder_input(fuzz.seed_folder(work), work, np.random.default_rng(seed))
    assert _outcome(fuzz.check_folder, folder) in ("accepted", "refused")


@FUZZ
@given(
    value=st.recursive(
        st.none() | st.booleans() | st.floats() | st.integers() | st.text(max_size=5),
        lambda children: (
            st.lists(children, max_size=4)
            | st.dictionaries(st.text(max_size=5), children, max_size=4)
        ),
        max_leaves=20,
    )
)
def test_fuzz_any_json_value_in_a_primitive_field(
    value: Any, tmp_path_factory: pytest.TempPathFactory, modified: Primitive
) -> None:
    directory = tmp_path_factory.mktemp("field")
    data = _model_dict(modified, directory)
    for field in ("weights", "dt", "config", "widths", "names"):
        changed = dict(data, **{field: value})
        path = directory / "m.json"
        path.write_text(json.dumps(changed, allow_nan=True))
        assert _outcome(fuzz.check_primitive, path) in ("accepted", "refused")


def test_original_and_modified_seeds_are_accepted(tmp_path: Path, original: Primitive) -> None:
    """The oracles accept valid files (so the fuzz tests can fail both ways)."""
    assert fuzz.check_primitive(save(original, tmp_path / "o.json")) == "accepted"
    for name in FILE_LOADERS:
        directory = tmp_path / name
        directory.mkdir()
        path = fuzz.LOADERS[name][0](directory)
        check = CHECKS.get(name, fuzz.check_demo)
        assert check(path) == "accepted", name
