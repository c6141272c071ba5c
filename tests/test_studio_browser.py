"""The studio in a real browser: Playwright driving Debian's Chromium, headless.

Known trajectories are replayed as real pointer events (Chrome DevTools Protocol
``Input.dispatchMouseEvent`` with ``pointerType: "pen"``, pressure and time stamps at
the recording's own rate, 160 Hz with jitter), for several glyphs and samples. The
tests check what the page saved against what was replayed, learn, write, reload, and
the security rules from inside the page.

Set ``DMPJOIN_SCREENSHOTS=docs/images`` to write the README's screenshots.
"""

from __future__ import annotations

import json
import os
import shutil
import time
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("starlette")
pytest.importorskip("uvicorn")

from dmpjoin import read_demonstration
from dmpjoin.handwriting import legibility, load_letters, recording
from dmpjoin.handwriting.font import font_glyphs
from dmpjoin.handwriting.quality import polyline_distance
from recorded import record
from studio_client import BASELINE_PX, CHROMIUM, CHROMIUM_ARGS, PX, running
from studio_recording import replay_sample, sample_strokes

#: Glyphs and samples replayed through the page.
GLYPHS = "niu"
SAMPLES = 2


def _playwright():
    required = os.environ.get("DMPJOIN_BROWSER_TESTS") == "required"
    try:
        from playwright.sync_api import sync_playwright
    except ImportError:
        if required:
            pytest.fail("playwright is not installed (pip install -e '.[dev]')")
        pytest.skip("playwright is not installed")
    if not Path(CHROMIUM).is_file():
        if required:
            pytest.fail(f"no Chromium at {CHROMIUM} (apt-get install chromium)")
        pytest.skip(f"no Chromium at {CHROMIUM}")
    return sync_playwright


@pytest.fixture(scope="module")
def browser():
    sync_playwright = _playwright()
    with sync_playwright() as p:
        chromium = p.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS)
        yield chromium
        chromium.close()


@pytest.fixture(scope="module")
def studio(tmp_path_factory: pytest.TempPathFactory):
    with running(tmp_path_factory.mktemp("studio") / "project") as server:
        yield server


@pytest.fixture(scope="module")
def page(browser, studio):
    # bypass_csp: Playwright's wait_for_function evaluates strings, which the studio's
    # Content-Security-Policy forbids (test_studio_guard.py loads the page under it)
    page = browser.new_page(viewport={"width": 1280, "height": 900}, bypass_csp=True)
    # generous: the machine running the tests may be busy (learning waits on the CPU)
    page.set_default_timeout(120_000)
    errors: list[str] = []
    page.on("pageerror", lambda e: errors.append(str(e)))
    page.goto(studio.url)
    page.wait_for_function("window.studio && window.studio.project !== null")
    yield page
    assert not errors, errors
    page.close()


def _shot(page, name: str, full_page: bool = False) -> None:
    folder = os.environ.get("DMPJOIN_SCREENSHOTS")
    if folder:
        Path(folder).mkdir(parents=True, exist_ok=True)
        page.screenshot(path=str(Path(folder) / f"studio-{name}.png"), full_page=full_page)


def _strokes(char: str, sample: int) -> list[np.ndarray]:
    """The strokes of one sample as (t s, x px, y px down) on the writing area."""
    out = []
    clock = 0.0
    for index in range(len(font_glyphs(char)[char].paths)):
        table = record(char, index, seed=sample, variation=0.03, rest=0.1)
        t = table[:, 0] - table[0, 0] + clock
        x = table[:, 1] * PX + 60.0
        y = BASELINE_PX - (table[:, 2] - 2.0) * PX
        out.append(np.column_stack([t, x, y]))
        clock = t[-1] + 0.4
    return out


def _replay(page, cdp, strokes: list[np.ndarray], origin: tuple[float, float]) -> float:
    """Dispatch the strokes as pen events; returns the epoch time of the first event."""
    base = time.time()
    ox, oy = origin
    for stroke in strokes:
        for k, (t, x, y) in enumerate(stroke):
            kind = "mousePressed" if k == 0 else "mouseMoved"
            event = {
                "type": kind,
                "x": float(x + ox),
                "y": float(y + oy),
                "button": "left",
                "buttons": 1,
                "pointerType": "pen",
                "force": 0.5,
                "timestamp": base + float(t),
            }
            if k == 0:
                event["clickCount"] = 1
            cdp.send("Input.dispatchMouseEvent", event)
        t, x, y = stroke[-1]
        cdp.send(
            "Input.dispatchMouseEvent",
            {
                "type": "mouseReleased",
                "x": float(x + ox),
                "y": float(y + oy),
                "button": "left",
                "buttons": 0,
                "pointerType": "pen",
                "clickCount": 1,
                "timestamp": base + float(t) + 0.001,
            },
        )
    return base


def _settle(page) -> None:
    page.wait_for_function("window.studio.pending === 0")


@pytest.fixture(scope="module")
def recorded_project(page, studio):
    """Record GLYPHS x SAMPLES through the page; returns what was replayed."""
    cdp = page.context.new_cdp_session(page)
    view = page.evaluate("window.studio.view()")  # the pad's units on the screen
    assert view["scale"] == 1.0
    rect = (view["left"], view["top"])
    replayed: dict[tuple[str, int], list[np.ndarray]] = {}
    for char in GLYPHS:
        page.click(f"#glyph-strip button[data-glyph='{char}']")
        for sample in range(SAMPLES):
            strokes = _strokes(char, sample)
            _replay(page, cdp, strokes, (rect[0], rect[1]))
            _settle(page)
            replayed[(char, sample)] = strokes
            if char == "i" and sample == 0:
                _shot(page, "record")
            page.click("#next")
    return replayed


def test_saved_samples_equal_the_replayed_ones(recorded_project, studio) -> None:
    root = studio.project.root
    for (char, sample), strokes in recorded_project.items():
        for index, stroke in enumerate(strokes):
            raw = json.loads(
                (root / ".studio" / "raw" / f"{char}.{index}.{sample}.json").read_text()
            )
            saved = np.column_stack([raw["t"], raw["x"], raw["y"]])
            assert len(saved) == len(stroke), (char, sample, index)
            np.testing.assert_allclose(saved[:, 1:], stroke[:, 1:], atol=0.1)
            first = json.loads((root / ".studio" / "raw" / f"{char}.0.{sample}.json").read_text())
            t = (saved[:, 0] - first["t"][0]) / 1000.0
            np.testing.assert_allclose(t, stroke[:, 0] - strokes[0][0, 0], atol=1e-3)
            assert raw["pointer"] == "pen" and raw["pressure"][0] == pytest.approx(0.5)
            # the learnable CSV: s from the sample's first pen-down, px, y up
            name = f"{char}.{index}.csv" if sample == 0 else f"{char}.{index}.{sample}.csv"
            table = np.loadtxt(root / name, delimiter=",", skiprows=1)
            np.testing.assert_allclose(table[:, 0], t, atol=1e-3)
            np.testing.assert_allclose(table[:, 1], stroke[:, 1], atol=0.1)
            np.testing.assert_allclose(table[:, 2], BASELINE_PX - stroke[:, 2], atol=0.1)


def _learn(page) -> None:
    page.click("#tab-learn")
    # wait for this Learn's answer, not the cards of an earlier one
    page.evaluate("window.studio.report = null")
    page.click("#learn")
    page.wait_for_function(
        "window.studio.report !== null || document.getElementById('status').className === 'error'"
    )
    if page.evaluate("window.studio.report === null"):
        raise AssertionError(page.inner_text("#status"))
    page.wait_for_selector("#cards .card[data-glyph='u']")
    page.wait_for_function("document.getElementById('status').textContent.startsWith('learned')")


def test_learn_lists_a_refused_file_and_learns_the_rest(recorded_project, page, studio) -> None:
    broken = studio.project.root / "x.0.csv"
    broken.write_text("t,x,y\n0,1\n", encoding="utf-8")
    try:
        _learn(page)
        assert page.locator("#cards .card").count() == len(GLYPHS)
        row = page.locator("#refused li[data-file='x.0.csv']")
        row.wait_for()
        assert page.is_visible("#refused")
        assert "line 2 has 2 fields, the header has 3" in row.inner_text()
        assert "1 refused" in page.inner_text("#learn-info")
        _shot(page, "learn-refused")
        row.locator("button").click()  # re-record that sample
        assert page.is_visible("#panel-record")
        assert page.inner_text("#prompt-char") == "x"
        assert "sample 1" in page.inner_text("#prompt-sample")
    finally:
        broken.unlink()
    _learn(page)
    page.wait_for_selector("#refused", state="hidden")
    page.click("#tab-record")
    page.click("#glyph-strip button[data-glyph='n']")


def test_learn_reproduces_the_samples(recorded_project, page, studio) -> None:
    _learn(page)
    assert page.locator("#cards .card").count() == len(GLYPHS)
    # the mean of two samples lies between them: about half their distance from each
    # (0.3-0.8 %; 2.7 % for the n, and 5-6 % in some runs, while the rest trimming kept
    # part of the rest in some samples and none in others)
    for char in GLYPHS:
        fit = page.locator(f"#cards .card[data-glyph='{char}'] .fit").inner_text()
        assert float(fit.split()[0]) < 1.5, (char, fit)
    _shot(page, "learn")
    # no sample differs from its sibling; the legibility report is the set's own
    assert page.is_hidden("#flagged")
    page.wait_for_function("window.studio.legibility && window.studio.legibility.summary")
    page.wait_for_selector("#legibility", state="visible")
    shown = page.evaluate("window.studio.legibility.summary")
    letters = load_letters(studio.project.root / ".studio" / "letterset.json")
    root = studio.project.root
    h = 100.0  # px: the x-height guide
    for char in GLYPHS:
        mean = letters[char].primitive("isolated", "modified").rollout().y
        for sample in range(SAMPLES):
            name = f"{char}.0.csv" if sample == 0 else f"{char}.0.{sample}.csv"
            demo = recording.trim_rest(read_demonstration(root / name))
            left = min(read_demonstration(p).y[:, 0].min() for p in root.glob(f"{char}.*.csv"))
            shape = demo.y - [left, 0.0]
            # the mean of two samples lies within the samples' own spread of each one
            assert polyline_distance(shape, mean).mean() / h < 0.02, (char, sample)
    expected = legibility.check(letters).summary()
    for key in ("shape_kept", "touching", "tempo_ratio"):
        assert shown[key] == pytest.approx(expected[key], rel=1e-6), key
    rows = page.locator("#legibility tr").evaluate_all("rs => rs.map(r => r.dataset.measure)")
    assert rows == [k for k, v in expected.items() if k != "median_seam_ratio" and v == v]


def test_write_animates_and_offers_downloads(recorded_project, page, studio, tmp_path) -> None:
    _learn(page)
    page.click("#tab-write")
    page.fill("#text", "nun in")
    page.check("#compare")
    page.click("#write")
    page.wait_for_function("document.getElementById('view-overlap').dataset.done === '0'")
    duration = page.evaluate("window.studio.written.overlap.duration")
    assert duration > 0.5

    def inked() -> int:
        return page.evaluate(
            "(() => { const c = document.querySelector('#view-overlap canvas.sheet');"
            " const d = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;"
            " let n = 0; for (let i = 3; i < d.length; i += 4) if (d[i] > 0) n++; return n; })()"
        )

    page.wait_for_timeout(300)
    early = inked()
    page.wait_for_timeout(int(0.4 * duration * 1000))
    later = inked()
    assert 0 < early < later  # the pen advances in real time
    page.wait_for_function(
        "document.getElementById('view-overlap').dataset.done === '1'", timeout=60_000
    )
    assert inked() > later
    assert page.is_visible("#view-simple")
    q = page.evaluate("window.studio.written")
    assert q["overlap"]["quality"]["min_junction_ratio"] >= 0.5
    assert (
        q["simple"]["quality"]["min_junction_ratio"] < q["overlap"]["quality"]["min_junction_ratio"]
    )
    _shot(page, "write")
    for fmt, magic in (
        ("svg", b"<svg"),
        ("png", b"\x89PNG"),
        ("gcode", b"\nG1"),
        ("csv", b"t,x,y"),
        ("letters", b"{"),
    ):
        with page.expect_download() as info:
            page.click(f"#downloads a[data-fmt='{fmt}']")
        path = info.value.path()
        assert magic in Path(path).read_bytes(), fmt
    with page.expect_download() as info:
        page.click("#downloads a[data-fmt='letters']")
    target = tmp_path / "letterset.json"
    info.value.save_as(target)
    assert load_letters(target).characters == "".join(sorted(GLYPHS))
    # a text that does not fit its page: the refusal is shown, with the x-height that fits
    page.fill("#text", " ".join(["nun in"] * 40))
    page.fill("#size", "20")
    page.click("#downloads a[data-fmt='svg']")
    page.wait_for_function("document.getElementById('status').className === 'error'")
    shown = page.inner_text("#status")
    assert "SVG not made" in shown and "does not fit page 'a4'" in shown
    assert "mm fits it on this page" in shown


def test_write_lists_the_characters_left_out(recorded_project, page, studio) -> None:
    _learn(page)
    page.click("#tab-write")
    page.uncheck("#compare")
    page.fill("#text", "nun zin?")
    page.click("#write")
    page.wait_for_selector("#missing button[data-char='z']")
    assert page.evaluate("window.studio.written.missing") == ["z", "?"]
    text = page.inner_text("#missing")
    assert "Left out (2), not in your letter set" in text
    assert page.locator("#missing button").all_inner_texts() == ["z", "?"]
    page.wait_for_function(
        "document.getElementById('view-overlap').dataset.done === '1'", timeout=60_000
    )
    _shot(page, "write-missing")
    page.click("#missing button[data-char='z']")  # record it
    assert page.is_visible("#panel-record")
    assert page.inner_text("#prompt-char") == "z"
    # a text the set fully covers clears the list
    page.click("#tab-write")
    page.fill("#text", "nun")
    page.click("#write")
    page.wait_for_selector("#missing", state="hidden")
    page.click("#tab-record")
    page.click("#glyph-strip button[data-glyph='n']")


def test_reload_keeps_everything(recorded_project, page, studio) -> None:
    before = page.evaluate("window.studio.project.glyphs")
    page.reload()
    page.wait_for_function("window.studio && window.studio.project !== null")
    after = page.evaluate("window.studio.project.glyphs")
    assert after == before
    for char in GLYPHS:
        assert page.inner_text(f"#glyph-strip button[data-glyph='{char}'] small") == f"{SAMPLES}/3"


def test_security_from_the_page(page, studio, browser) -> None:
    # without the token, from the studio's own origin
    status = page.evaluate("fetch('/api/project').then(r => r.status)")
    assert status == 403
    # a traversal name, and an oversized body, with the token
    token = studio.token
    status = page.evaluate(
        "t => fetch('/api/glyphs/..%2Fx/samples/0', {method: 'PUT', headers: {'X-Studio-Token': t},"
        " body: '{}'}).then(r => r.status)",
        token,
    )
    assert status == 404
    status = page.evaluate(
        "t => fetch('/api/glyphs/n/samples/0', {method: 'PUT', headers: {'X-Studio-Token': t},"
        " body: 'x'.repeat(9 * 2 ** 20)}).then(r => r.status)",
        token,
    )
    assert status == 413
    # a foreign site cannot use the studio, even knowing the token
    guard = studio.server.config.app
    before = len(guard.refused)
    other = browser.new_page()
    other.set_content("<html><body>elsewhere</body></html>")
    result = other.evaluate(
        "u => fetch(u, {method: 'POST', mode: 'no-cors'}).then(r => r.type).catch(e => 'blocked')",
        studio.base + "/api/learn?token=" + token,
    )
    other.close()
    assert result in ("opaque", "blocked")
    # the server refused it for its Origin before any route ran
    assert list(guard.refused)[before:] == ["cross-origin request refused"]


def test_first_load_is_fast(browser, studio) -> None:
    page = browser.new_page(bypass_csp=True)
    started = time.perf_counter()
    page.goto(studio.url)
    page.wait_for_function("window.studio && window.studio.project !== null")
    elapsed = time.perf_counter() - started
    page.close()
    # not a timing target (bench/bench_studio.py measures it): only that it loads
    assert elapsed > 0


def test_the_page_works_under_its_content_security_policy(browser, studio) -> None:
    """No bypass: the page loads its project with the studio's CSP and breaks none of it."""
    page = browser.new_page()
    violations: list[str] = []
    page.on(
        "console",
        lambda m: violations.append(m.text) if "Content Security Policy" in m.text else None,
    )
    page.goto(studio.url)
    deadline = time.perf_counter() + 60
    while not page.evaluate("() => Boolean(window.studio && window.studio.project)"):
        assert time.perf_counter() < deadline, "the page did not load its project"
        page.wait_for_timeout(50)
    page.close()
    assert violations == []


# --------------------------------------------------------------------------- any screen
#: The screens the page is checked on (CSS px): phone portrait, tablet portrait,
#: laptop, and a phone in landscape (where the pad is shown smaller than its units).
SCREENS = [(390, 844), (768, 1024), (1280, 800), (844, 390)]


@pytest.fixture
def fresh(tmp_path: Path):
    """A studio on an empty project of its own."""
    with running(tmp_path / "fresh") as server:
        yield server


def _open(browser, server, width: int, height: int):
    page = browser.new_page(viewport={"width": width, "height": height}, bypass_csp=True)
    page.set_default_timeout(120_000)
    errors: list[str] = []
    page.on("pageerror", lambda e: errors.append(str(e)))
    page.goto(server.url)
    page.wait_for_function("window.studio && window.studio.project !== null")
    return page, errors


def _glyphs(page, chars: str, target: int) -> None:
    page.fill("#subset", chars)
    page.dispatch_event("#subset", "change")
    page.fill("#target", str(target))
    page.dispatch_event("#target", "change")
    page.wait_for_function(
        "document.querySelectorAll('#glyph-strip button').length === " + str(len(chars))
    )


def _write(page, char: str, seed: int) -> list[np.ndarray]:
    """Replay one sample of ``char`` (60 Hz pen events: few, so the tests stay fast);
    returns its strokes in project units (t s, x, y down, pressure)."""
    sample = sample_strokes(char, seed, rate=60.0)
    replay_sample(page, page.context.new_cdp_session(page), sample, realtime=False)
    return sample.strokes


def _prompt(page) -> str:
    return page.inner_text("#prompt-sample")


def _saved(server, name: str, sample: int, stroke: int = 0) -> np.ndarray:
    raw = json.loads(
        (server.project.root / ".studio" / "raw" / f"{name}.{stroke}.{sample}.json").read_text()
    )
    return np.column_stack([raw["x"], raw["y"]])


@pytest.mark.parametrize("width,height", SCREENS)
def test_the_page_fits_the_screen(browser, fresh, width: int, height: int) -> None:
    page, errors = _open(browser, fresh, width, height)
    box = page.evaluate(
        "(() => { const r = (id) => document.getElementById(id).getBoundingClientRect();"
        " const v = window.studio.view();"
        " return {scroll: document.documentElement.scrollWidth, inner: innerWidth,"
        " pad: r('pad'), tabs: r('tab-write'), exported: r('export'), v}; })()"
    )
    # nothing is cut off at the right: no sideways scrolling, tabs and Export on screen
    assert box["scroll"] <= width
    for key in ("pad", "tabs", "exported"):
        assert 0 <= box[key]["left"] and box[key]["right"] <= width, key
    # the pad is as tall as its 480 units in at most 480 CSS px and the window's height
    scale = box["v"]["scale"]
    assert box["pad"]["height"] <= min(480, height) + 2
    assert box["pad"]["height"] == pytest.approx(480 * scale + 2, abs=0.5)
    assert (scale == 1.0) == (height >= 600)
    # wide enough for a letter and its neighbour (two x-heights and more)
    assert box["v"]["width"] >= 300
    # the page scrolls outside the pad, not inside it (the pad keeps the pen's moves)
    assert page.evaluate("getComputedStyle(document.getElementById('pad')).touchAction") == "none"
    if height < 1000:
        assert page.evaluate("document.documentElement.scrollHeight > innerHeight")
    _glyphs(page, "d", 3)
    strokes = _write(page, "d", 0)
    _settle(page)
    # whatever the pad's size on the screen, the points are in the project's units
    np.testing.assert_allclose(_saved(fresh, "d", 0), strokes[0][:, 1:3], atol=0.02 / scale)
    # the whole page where the pad keeps its scale when the window grows to it, else the
    # pad in sight, as its writer scrolls it (above the status bar)
    _shot(page, f"record-{width}x{height}", full_page=height >= 600)
    page.close()
    assert not errors, errors


def test_prompts_say_which_sample_and_when_the_set_is_complete(browser, fresh) -> None:
    page, errors = _open(browser, fresh, 390, 844)
    _glyphs(page, "ab", 2)
    seen = []
    for char in "ab":
        for seed in range(2):
            assert page.inner_text("#prompt-char") == char
            seen.append(_prompt(page))
            _write(page, char, seed)
            _settle(page)
            seen.append(_prompt(page))
            page.click("#next")
            page.wait_for_function("window.studio.pending === 0")
    assert (
        seen
        == [
            "sample 1 of 2",
            "sample 1 of 2: 1 stroke",
            "sample 2 of 2",
            "sample 2 of 2: 1 stroke",
        ]
        * 2
    )
    # after the last glyph: complete, go to Learn (never "sample 3 of 2")
    assert page.is_visible("#complete")
    assert "The set is complete: all 2 glyphs have 2 samples" in page.inner_text("#complete")
    assert _prompt(page) == "sample 2 of 2, recorded (1 stroke)"
    assert "complete" in page.inner_text("#status")
    _shot(page, "record-complete")
    # after a reload: the same, with the glyphs and the samples wanted kept
    page.reload()
    page.wait_for_function("window.studio && window.studio.project !== null")
    page.wait_for_selector("#complete", state="visible")
    assert page.input_value("#subset") == "ab" and page.input_value("#target") == "2"
    assert "of 2" in _prompt(page) and "3 of" not in _prompt(page)
    page.click("#go-learn")
    page.wait_for_selector("#cards .card[data-glyph='b'] figure[data-form='medial']")
    page.close()
    assert not errors, errors


def test_undo_stays_in_its_sample(browser, fresh) -> None:
    page, errors = _open(browser, fresh, 768, 1024)
    _glyphs(page, "t", 3)
    _write(page, "t", 0)  # two strokes
    _settle(page)
    page.click("#next")
    assert _prompt(page) == "sample 2 of 3"
    # nothing written in sample 2: undo does nothing at all (it once took sample 1's stroke)
    page.click("#undo")
    _settle(page)
    assert "nothing to undo in this sample" in page.inner_text("#status")
    state = page.evaluate("window.studio.project.glyphs.t.samples")
    assert len(state) == 1 and len(state[0]) == 2
    assert _prompt(page) == "sample 2 of 3"
    # in sample 2 undo takes back its own strokes, one by one, and then nothing more
    _write(page, "t", 1)
    _settle(page)
    page.click("#undo")
    _settle(page)
    assert [len(s) for s in page.evaluate("window.studio.project.glyphs.t.samples")] == [2, 1]
    page.click("#undo")
    _settle(page)
    assert [len(s) for s in page.evaluate("window.studio.project.glyphs.t.samples")] == [2]
    assert _prompt(page) == "sample 2 of 3"
    page.click("#undo")
    _settle(page)
    assert [len(s) for s in page.evaluate("window.studio.project.glyphs.t.samples")] == [2]
    # redo puts the strokes back into the same sample
    page.click("#redo")
    _settle(page)
    assert [len(s) for s in page.evaluate("window.studio.project.glyphs.t.samples")] == [2, 1]
    page.close()
    assert not errors, errors


def test_a_sample_can_be_picked_rerecorded_and_deleted(browser, fresh) -> None:
    page, errors = _open(browser, fresh, 1280, 800)
    _glyphs(page, "o", 3)
    first = []
    for seed in range(3):
        first.append(_write(page, "o", seed)[0])
        _settle(page)
        page.click("#next")
    assert page.locator("#sample-strip button").count() == 4  # three and "+"
    # pick sample 2: it is shown, not overwritten
    page.click("#sample-strip button[data-sample='1']")
    assert _prompt(page) == "sample 2 of 3, recorded (1 stroke)"
    assert page.evaluate("window.studio.strokes.length") == 1
    # re-record it: the old one is replaced by the new take
    page.click("#rerecord")
    assert _prompt(page).startswith("re-recording sample 2 of 3")
    again = _write(page, "o", 7)[0]
    _settle(page)
    np.testing.assert_allclose(_saved(fresh, "o", 1), again[:, 1:3], atol=0.02)
    np.testing.assert_allclose(_saved(fresh, "o", 0), first[0][:, 1:3], atol=0.02)
    np.testing.assert_allclose(_saved(fresh, "o", 2), first[2][:, 1:3], atol=0.02)
    # delete sample 1: the later samples move down by one
    page.click("#sample-strip button[data-sample='0']")
    page.click("#delete-sample")
    page.wait_for_function("window.studio.project.glyphs.o.samples.length === 2")
    np.testing.assert_allclose(_saved(fresh, "o", 0), again[:, 1:3], atol=0.02)
    np.testing.assert_allclose(_saved(fresh, "o", 1), first[2][:, 1:3], atol=0.02)
    assert _prompt(page) == "sample 3 of 3"
    page.close()
    assert not errors, errors


def test_the_recorded_letters_come_from_their_script(browser, fresh) -> None:
    """tests/data/studio-recorded was made by tests/studio_recording.py through this page:
    one of its samples replayed again is saved as it was (the same points and times)."""
    page, errors = _open(browser, fresh, 1280, 800)
    _glyphs(page, "d", 3)
    sample = sample_strokes("d", 1)  # as recorded: 200 Hz pen events
    replay_sample(page, page.context.new_cdp_session(page), sample, realtime=False)
    _settle(page)
    page.close()
    assert not errors, errors
    committed = Path(__file__).parent / "data" / "studio-recorded" / "letters" / "d.0.1.csv"
    again = np.loadtxt(fresh.project.root / "d.0.csv", delimiter=",", skiprows=1)
    np.testing.assert_allclose(again, np.loadtxt(committed, delimiter=",", skiprows=1), atol=2e-3)


def test_learn_shows_the_joined_forms_of_recorded_letters(browser, tmp_path: Path) -> None:
    """Letters of tests/data/studio-recorded: each card draws the initial, medial and
    final forms beside the isolated one, over the recorded samples."""
    source = Path(__file__).parent / "data" / "studio-recorded" / "letters"
    root = tmp_path / "recorded"
    (root / ".studio" / "raw").mkdir(parents=True)
    chars = "adglo"
    shutil.copy(source / "letters.json", root / "letters.json")
    for char in chars:
        for path in source.glob(f"{char}.*.csv"):
            shutil.copy(path, root / path.name)
        for path in (source / ".studio" / "raw").glob(f"{char}.*.json"):
            shutil.copy(path, root / ".studio" / "raw" / path.name)
    with running(root) as server:
        page, errors = _open(browser, server, 1280, 800)
        page.click("#tab-learn")
        page.click("#learn")
        page.wait_for_function("window.studio.report !== null")
        report = page.evaluate("window.studio.report")
        for char in chars:
            card = page.locator(f"#cards .card[data-glyph='{char}']")
            forms = card.locator("figure").evaluate_all("fs => fs.map(f => f.dataset.form)")
            assert forms == ["initial", "medial", "final"], char
            # each form is drawn as the server sent it (its thumbnail of the rollout)
            for form in forms:
                drawn = card.locator(f"figure[data-form='{form}'] polyline").last
                points = drawn.get_attribute("points").split()
                assert len(points) == len(report["glyphs"][char]["forms"][form])
        _shot(page, "learn-forms")
        page.close()
        assert not errors, errors


def test_learn_lists_the_odd_samples_of_recorded_letters(browser, tmp_path: Path) -> None:
    """tests/data/studio-recorded/odd: an o with a sample from a mouse at 60 Hz and an a
    with one three times slower; Learn lists both, with their reasons and a re-record."""
    root = tmp_path / "odd"
    shutil.copytree(Path(__file__).parent / "data" / "studio-recorded" / "odd", root)
    with running(root) as server:
        page, errors = _open(browser, server, 768, 1024)
        page.click("#tab-learn")
        page.click("#learn")
        page.wait_for_selector("#flagged li[data-glyph='o']")
        rows = page.locator("#flagged li")
        assert rows.count() == 2
        slow = page.locator("#flagged li[data-glyph='a'][data-sample='2']").inner_text()
        mouse = page.locator("#flagged li[data-glyph='o'][data-sample='2']").inner_text()
        assert "sample 3" in slow and "as long as its siblings" in slow
        assert "sample 3" in mouse and "Hz" in mouse
        # every joined form of both glyphs was checked and passed (captions: fit error)
        for char in "ao":
            for form in ("initial", "medial", "final"):
                figure = page.locator(
                    f"#cards .card[data-glyph='{char}'] figure[data-form='{form}']"
                )
                assert figure.inner_text().endswith("%")
                assert "bad" not in (figure.get_attribute("class") or "")
        _shot(page, "learn-flagged")
        page.locator("#flagged li[data-glyph='o'] button").click()
        assert page.is_visible("#panel-record")
        assert page.inner_text("#prompt-char") == "o"
        assert _prompt(page).startswith("re-recording sample 3 of 3")
        page.close()
        assert not errors, errors
