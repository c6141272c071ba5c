"""The studio's targets, measured on this machine (server side and the page's first load).

* learning 26 glyphs x 3 samples (a-z recorded from rest, synthetic, as in the tests):
  ``Project.learn`` (``learn_letters`` and the per-glyph review) <= 5 s; beside it a
  Learn after a change, whose child was started during the first;
* writing 200 characters with the learned set, ``POST /api/write`` on a running
  studio, server side (its ``Server-Timing`` header: the handler, write and packing of
  the answer): first request (connectors learned on first use) and later ones (median
  of 5) <= 200 ms; the round trip over HTTP (client's JSON decoding included) beside it;
* the page's first load from the local server in headless Chromium: navigation start
  to the page's project state loaded (``window.studio.project``) <= 1 s.

Run: ``.venv/bin/python bench/bench_studio.py [--json PATH]`` (the ``studio`` extra and
Chromium at ``/usr/bin/chromium`` or ``$DMPJOIN_CHROMIUM``).
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tests"))

from dmpjoin._threads import limit_blas_threads  # noqa: E402
from dmpjoin.studio.project import Project  # noqa: E402
from recorded import make_folder  # noqa: E402
from studio_client import CHROMIUM, CHROMIUM_ARGS, request, running  # noqa: E402

ALPHABET = "abcdefghijklmnopqrstuvwxyz"
TEXT_200 = ("the quick brown fox jumps over the lazy dog " * 5)[:200]


def bench_learn(root: Path) -> dict[str, float]:
    make_folder(root, ALPHABET, samples=3, variation=0.03, meta={"version": 2})
    # the folder is in tablet units; the studio's guides are in px: only timing matters
    project = Project(root)
    # as the server does once at its start (studio.server): one BLAS thread, so that the
    # parent's reading of the set does not spin threads on a shared machine
    limit_blas_threads()
    started = time.perf_counter()
    _, report = project.learn()
    seconds = time.perf_counter() - started
    # a Learn after a change: its child was started (and imported) during the first
    # (studio.learner.SPARE), as every Learn of a studio after its first
    stroke = root / "n.0.csv"
    stroke.write_bytes(stroke.read_bytes())
    started = time.perf_counter()
    project.learn()
    again = time.perf_counter() - started
    return {"learn_26x3_s": seconds, "learn_26x3_again_s": again, "glyphs": len(report["glyphs"])}


def bench_write(root: Path) -> dict[str, float]:
    with running(root) as server:
        assert request(server, "POST", "/api/learn")[0] == 200
        times, server_side = [], []
        for _ in range(6):
            started = time.perf_counter()
            status, out, timing = _timed_request(server, {"text": TEXT_200})
            times.append(time.perf_counter() - started)
            server_side.append(timing)
            assert status == 200, out
        return {
            "write_200_first_ms": server_side[0],
            "write_200_ms": statistics.median(server_side[1:]),
            "write_200_round_trip_first_ms": 1000 * times[0],
            "write_200_round_trip_ms": 1000 * statistics.median(times[1:]),
            "write_200_chars": len(TEXT_200),
        }


def _timed_request(server, body: dict) -> tuple[int, object, float]:
    """POST /api/write; the server's own time from its Server-Timing header (ms)."""
    import urllib.request

    req = urllib.request.Request(
        server.base + "/api/write",
        data=json.dumps(body).encode(),
        method="POST",
        headers={"X-Studio-Token": server.token, "Content-Type": "application/json"},
    )
    with urllib.request.urlopen(req, timeout=120) as response:
        payload = json.loads(response.read())
        timing = response.headers["server-timing"]
        return response.status, payload, float(timing.split("dur=")[1])


def bench_page(root: Path) -> dict[str, float]:
    from playwright.sync_api import sync_playwright

    with running(root) as server, sync_playwright() as p:
        browser = p.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS)
        loads = []
        for _ in range(3):
            page = browser.new_page(bypass_csp=True)  # wait_for_function evaluates strings
            page.goto(server.url)
            page.wait_for_function("window.studio && window.studio.project !== null")
            loads.append(page.evaluate("performance.now()") / 1000)
            page.close()
        browser.close()
    return {"first_load_s": loads[0], "load_s_median": statistics.median(loads)}


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", type=Path, default=None, help="write the results here")
    args = parser.parse_args()
    results: dict[str, float] = {}
    with tempfile.TemporaryDirectory() as folder:
        root = Path(folder) / "project"
        results.update(bench_learn(root))
        results.update(bench_write(root))
        results.update(bench_page(root))
    targets = {
        "learn_26x3_s": 5.0,
        "write_200_ms": 200.0,
        "write_200_first_ms": 200.0,
        "first_load_s": 1.0,
    }
    for key, value in results.items():
        target = targets.get(key)
        mark = (
            ""
            if target is None
            else ("  ok" if value <= target else f"  MISSED (target {target:g})")
        )
        print(f"{key:22s} {value:10.3f}{mark}")
    if args.json:
        args.json.write_text(json.dumps(results, indent=1) + "\n", encoding="utf-8")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
