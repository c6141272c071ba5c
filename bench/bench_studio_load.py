"""The studio under load, crashes and hostile input (issue 20's targets), on this machine.

* ``load``: 1 client for 20 s (the reference: the same requests without contention),
  then 8 and 16 clients for ``--seconds`` each (default 60), every client in a loop
  of ``POST /api/write`` (200 characters) with a sample saved (``PUT``) every 5th request
  and a Learn every 20th: answers >= 500 (target 0) and the write latency p50/p99 over
  HTTP (target p99 <= 2 s at 16 clients), the server's own p50 (``Server-Timing``);
* ``page``: ``GET /api/project`` and ``GET /`` while Learns of 26 glyphs x 3 samples run
  back to back: p99 (target <= 0.5 s);
* ``crash``: kill -9 before the k-th file operation of a save, a delete (with
  renumbering), a clear, an import with replace and a Learn, cycling k over every
  operation until at least ``--kills`` (default 20) kills per change: projects that are
  not the state before or after, or hold leftovers (target 0);
* ``bombs``: zip bombs and oversized members imported in this process: peak RSS above
  idle (target <= 256 MiB), and an import + Learn of a project at the caps (time, RSS);
* ``slow``: 300 connections that never finish their headers, without the token: the
  studio's answer to a client with the token meanwhile, and after ``HEADER_TIMEOUT``;
* ``downloads``: SVG on A4 of 80 to 2,000 characters at several sizes (200, or a 422
  that names the page and the way out), SVG and G-code of 2,000 characters on a ``fit``
  page, the PNG of 2,000 characters (seconds, the write included).

Run: ``.venv/bin/python bench/bench_studio_load.py [--only load,page,...] [--json PATH]``.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import json
import os
import random
import resource
import socket
import subprocess
import sys
import tempfile
import threading
import time
import types
import urllib.error
import urllib.request
import zipfile
from collections.abc import Iterator
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tests"))

import studio_crash as crash  # noqa: E402
from recorded import make_folder  # noqa: E402
from studio_client import page_stroke, request, running  # noqa: E402

ALPHABET = "abcdefghijklmnopqrstuvwxyz"
TEXT_200 = ("the quick brown fox jumps over the lazy dog " * 5)[:200]


SERVE = """
import sys
from dmpjoin.studio.app import start
server = start(sys.argv[1])
print(server.port, server.token, flush=True)
sys.stdin.read()  # until the bench closes it
server.stop()
"""


@contextlib.contextmanager
def served(root: Path) -> Iterator[Any]:
    """The studio in its own process, as ``dmpjoin studio`` serves it: the clients'
    threads of this process do not share its interpreter lock."""
    with subprocess.Popen(
        [sys.executable, "-c", SERVE, str(root)],
        stdin=subprocess.PIPE,
        stdout=subprocess.PIPE,
        text=True,
    ) as child:
        assert child.stdout is not None and child.stdin is not None
        port, token = child.stdout.readline().split()
        try:
            yield types.SimpleNamespace(base=f"http://127.0.0.1:{port}", token=token, pid=child.pid)
        finally:
            child.stdin.close()
            child.wait(timeout=60)


def _cpu_seconds(pid: int) -> float:
    """CPU time (user + system) of a process so far, its finished children included."""
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return sum(int(v) for v in fields[11:15]) / os.sysconf("SC_CLK_TCK")


def _call(server: Any, method: str, path: str, body: Any = None) -> tuple[int, float, float]:
    """(status, seconds over HTTP, server's own ms or nan)."""
    data = None if body is None else json.dumps(body).encode()
    req = urllib.request.Request(
        server.base + path,
        data=data,
        method=method,
        headers={"X-Studio-Token": server.token, "Content-Type": "application/json"},
    )
    started = time.perf_counter()
    try:
        with urllib.request.urlopen(req, timeout=300) as response:
            response.read()
            status, timing = response.status, response.headers.get("server-timing", "")
    except urllib.error.HTTPError as error:
        error.read()
        status, timing = error.code, ""
    except OSError:
        status, timing = 599, ""  # the connection failed: counted as >= 500
    elapsed = time.perf_counter() - started
    server_ms = float(timing.split("dur=")[1]) if "dur=" in timing else float("nan")
    return status, elapsed, server_ms


def _pct(values: list[float], q: float) -> float:
    if not values:
        return float("nan")
    ordered = sorted(values)
    return ordered[min(len(ordered) - 1, int(q * len(ordered)))]


def _project(root: Path) -> None:
    make_folder(root, ALPHABET, samples=3, variation=0.03, meta={"version": 2})


def bench_load(base: Path, seconds: float) -> dict[str, float]:
    out: dict[str, float] = {}
    root = base / "load"
    _project(root)
    stroke = page_stroke("n", 0, seed=3, variation=0.03)
    with served(root) as server:
        assert _call(server, "POST", "/api/learn")[0] == 200
        out["load_average_at_start"] = os.getloadavg()[0]
        for clients in (1, 8, 16):
            statuses: list[int] = []
            writes: list[float] = []
            server_ms: list[float] = []
            lock = threading.Lock()
            span = min(seconds, 20.0) if clients == 1 else seconds  # 1: the reference
            stop = time.perf_counter() + span
            cpu = _cpu_seconds(server.pid)

            def client(
                seed: int,
                stop: float = stop,
                lock: threading.Lock = lock,
                writes: list[float] = writes,
                server_ms: list[float] = server_ms,
                statuses: list[int] = statuses,
            ) -> None:
                rng = random.Random(seed)
                n = 0
                while time.perf_counter() < stop:
                    n += 1
                    if n % 20 == 0:
                        got = _call(server, "POST", "/api/learn")
                    elif n % 5 == 0:
                        sample = rng.randrange(3)
                        body = {"strokes": [stroke]}
                        got = _call(server, "PUT", f"/api/glyphs/n/samples/{sample}", body)
                    else:
                        got = _call(server, "POST", "/api/write", {"text": TEXT_200})
                        with lock:
                            writes.append(got[1])
                            server_ms.append(got[2])
                    with lock:
                        statuses.append(got[0])

            threads = [threading.Thread(target=client, args=(k,)) for k in range(clients)]
            for thread in threads:
                thread.start()
            for thread in threads:
                thread.join()
            key = f"load_{clients}"
            out[f"{key}_server_cores"] = (_cpu_seconds(server.pid) - cpu) / span
            out[f"{key}_requests"] = len(statuses)
            out[f"{key}_answers_500_or_more"] = sum(s >= 500 for s in statuses)
            out[f"{key}_write_p50_s"] = _pct(writes, 0.5)
            out[f"{key}_write_p99_s"] = _pct(writes, 0.99)
            out[f"{key}_write_server_p50_ms"] = _pct([m for m in server_ms if m == m], 0.5)
            out[f"{key}_writes_per_s"] = len(writes) / span
    return out


def bench_page(base: Path, seconds: float) -> dict[str, float]:
    root = base / "page"
    _project(root)
    with served(root) as server:
        assert _call(server, "POST", "/api/learn")[0] == 200
        stop = time.perf_counter() + seconds
        learns = [0]

        def learner() -> None:
            k = 0
            while time.perf_counter() < stop:
                # a change, so that every Learn really learns
                k += 1
                body = {"strokes": [page_stroke("n", 0, seed=k, variation=0.03)]}
                _call(server, "PUT", "/api/glyphs/n/samples/0", body)
                assert _call(server, "POST", "/api/learn")[0] == 200
                learns[0] += 1

        thread = threading.Thread(target=learner)
        thread.start()
        loads: list[float] = []
        statuses: list[int] = []
        while thread.is_alive():
            for path in ("/api/project", "/"):
                status, elapsed, _ = _call(server, "GET", path)
                statuses.append(status)
                loads.append(elapsed)
            time.sleep(0.05)
        thread.join()
    return {
        "page_learns": learns[0],
        "page_requests": len(loads),
        "page_p50_s": _pct(loads, 0.5),
        "page_p99_s": _pct(loads, 0.99),
        "page_not_200": sum(s != 200 for s in statuses),
    }


def bench_crash(base: Path, kills: int) -> dict[str, float]:
    out: dict[str, float] = {}
    for op in ("save", "delete", "clear", "import", "learn"):
        change = crash.trial(base, op)
        points = change.mutations
        bad, done, lost = 0, 0, 0
        k = 0
        while done < max(kills, points if points <= 3 * kills else kills):
            k = k % points + 1
            result = change.kill_at(k)
            problem = change.check()
            if result is not None:
                lost += int(crash.tree(change.root) != change.after)  # it answered: kept
            else:
                done += 1
            if problem:
                bad += 1
                print(f"  {op} killed at {k}: {problem}", file=sys.stderr)
        out[f"crash_{op}_operations"] = points
        out[f"crash_{op}_kills"] = done
        out[f"crash_{op}_inconsistent"] = bad
        out[f"crash_{op}_acknowledged_lost"] = lost
    return out


def _rss_mib() -> float:
    """This process's resident memory now (MiB, /proc/self/status)."""
    for line in Path("/proc/self/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1]) / 1024.0
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


class _Peak:
    """The highest resident memory while the block runs, sampled every 2 ms, above the
    memory at its start (MiB)."""

    def __enter__(self) -> _Peak:
        self.start = self.peak = _rss_mib()
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._sample, daemon=True)
        self._thread.start()
        return self

    def _sample(self) -> None:
        while not self._stop.wait(0.002):
            self.peak = max(self.peak, _rss_mib())

    def __exit__(self, *exc: object) -> None:
        self._stop.set()
        self._thread.join()
        self.peak = max(self.peak, _rss_mib())

    @property
    def above(self) -> float:
        return self.peak - self.start


def _bomb(declared: int, inflated: int) -> bytes:
    """A zip whose stroke file inflates to ``inflated`` zero bytes but declares
    ``declared`` (patched in its local header and the central directory)."""
    buffer = io.BytesIO()
    with zipfile.ZipFile(buffer, "w", zipfile.ZIP_DEFLATED, compresslevel=9) as archive:
        archive.writestr("letters.json", json.dumps({"version": 2, "x_height": 100.0}))
        with archive.open("n.0.csv", "w") as member:
            chunk = b"\0" * 2**20
            for _ in range(inflated // len(chunk)):
                member.write(chunk)
    data = bytearray(buffer.getvalue())
    info = zipfile.ZipFile(io.BytesIO(bytes(data))).getinfo("n.0.csv")
    for offset in (info.header_offset + 22, data.rindex(b"PK\x01\x02") + 24):
        data[offset : offset + 4] = declared.to_bytes(4, "little")
    return bytes(data)


def bench_bombs(base: Path) -> dict[str, float]:
    from dmpjoin.studio.project import LIMITS, Project, ProjectError

    out: dict[str, float] = {}
    project = Project(base / "bombs")
    cases = {
        "lying_1kB_to_1GiB": _bomb(1000, 2**30),
        "letters_json_127MiB": _zip({"letters.json": b" " * (127 * 2**20)}),
        "member_over_cap": _zip({"letters.json": b"{}", "n.0.csv": b"0" * (5 * 2**20)}),
    }
    worst = 0.0
    for name, archive in cases.items():
        started = time.perf_counter()
        with _Peak() as peak:
            try:
                project.import_archive(archive)
                result = "accepted"
            except ProjectError as exc:
                result = f"{exc.status}"
        worst = max(worst, peak.above)
        out[f"bomb_{name}_answer"] = result  # type: ignore[assignment]
        out[f"bomb_{name}_s"] = time.perf_counter() - started
        out[f"bomb_{name}_zip_bytes"] = len(archive)
        out[f"bomb_{name}_rss_above_idle_mib"] = peak.above
    out["bomb_peak_rss_above_idle_mib"] = worst
    # a project at the caps: the glyph cap, the file cap, imported then learned
    source = base / "caps-source"
    glyphs = [chr(0x100 + k) for k in range(LIMITS.archive_glyphs)]
    per_glyph = LIMITS.archive_files // (LIMITS.archive_glyphs + 1)
    make_folder(source, "n", samples=per_glyph, variation=0.03, meta={"version": 2})
    files = {"letters.json": (source / "letters.json").read_bytes()}
    for char in glyphs:
        for k in range(per_glyph):
            name = f"u{ord(char):04x}.0.csv" if k == 0 else f"u{ord(char):04x}.0.{k}.csv"
            src = source / ("n.0.csv" if k == 0 else f"n.0.{k}.csv")
            files[name] = src.read_bytes()
    caps = Project(base / "caps")
    archive = _zip(files)
    with _Peak() as peak:
        started = time.perf_counter()
        caps.import_archive(archive)
        out["caps_files"] = len(files)
        out["caps_import_s"] = time.perf_counter() - started
        started = time.perf_counter()
        try:
            caps.learn()
            out["caps_learn_answer"] = "200"  # type: ignore[assignment]
        except ProjectError as exc:  # past the Learn's time or memory budget
            out["caps_learn_answer"] = f"{exc.status}: {exc}"  # type: ignore[assignment]
        out["caps_learn_s"] = time.perf_counter() - started
    out["caps_peak_rss_above_start_mib"] = peak.above
    # the Learn runs in a child process (studio.learner): its own peak
    children = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss
    out["caps_learn_process_peak_rss_mib"] = children / 1024.0
    out["caps_load_average"] = os.getloadavg()[0]
    return out


def _zip(members: dict[str, bytes]) -> bytes:
    buffer = io.BytesIO()
    with zipfile.ZipFile(buffer, "w", zipfile.ZIP_DEFLATED) as archive:
        for name, body in members.items():
            archive.writestr(name, body)
    return buffer.getvalue()


def bench_slow(base: Path) -> dict[str, float]:
    from dmpjoin.studio.guard import HEADER_TIMEOUT, MAX_CONNECTIONS

    with running(base / "slow") as server:
        sockets = []
        for _ in range(300):
            s = socket.create_connection(("127.0.0.1", server.port))
            s.sendall(b"GET /api/project HTTP/1.1\r\nHost: 127.0.0.1\r\n")  # never finished
            sockets.append(s)
        time.sleep(0.5)
        during = _call(server, "GET", "/api/project")
        time.sleep(HEADER_TIMEOUT + 1)
        after = _call(server, "GET", "/api/project")
        closed = 0
        for s in sockets:
            s.settimeout(0.5)
            try:
                closed += s.recv(1 << 16) != b"" or 1
            except OSError:
                pass
            s.close()
    return {
        "slow_connections": 300,
        "slow_max_connections": MAX_CONNECTIONS,
        "slow_status_during": during[0],
        "slow_status_after_header_timeout": after[0],
        "slow_seconds_after": after[1],
        "slow_answered_and_closed": closed,
    }


def _recorded_project(root: Path, chars: str) -> None:
    """A project recorded as the page records (page px, every stroke of each glyph)."""
    from dmpjoin.handwriting.font import font_glyphs
    from dmpjoin.studio.project import Project
    from dmpjoin.studio.records import file_name

    project = Project(root)
    for char in chars:
        strokes = []
        for stroke in range(len(font_glyphs(char)[char].paths)):
            s = page_stroke(char, stroke)
            s["t"] = [t + 3000.0 * stroke for t in s["t"]]
            strokes.append(s)
        project.save_sample(file_name(char), 0, strokes)


def bench_downloads(base: Path) -> dict[str, float]:
    import urllib.parse

    out: dict[str, float] = {}
    root = base / "downloads"
    _recorded_project(root, ALPHABET)
    text = ("the quick brown fox jumps over the lazy dog " * 50)[:2000]
    with running(root) as server:
        assert _call(server, "POST", "/api/learn")[0] == 200
        for n, size in ((80, 10), (80, 5), (200, 5), (200, 3), (2000, 3)):
            query = urllib.parse.urlencode({"text": text[:n], "page": "a4", "size": size})
            status, answer = request(server, "GET", f"/api/download/svg?{query}")
            out[f"download_svg_a4_{n}_chars_{size}mm_status"] = status
            if status != 200:
                print(f"  svg a4 {n} chars at {size} mm: {answer}", file=sys.stderr)
        for fmt in ("svg", "gcode"):
            query = urllib.parse.urlencode({"text": text[:2000], "page": "fit"})
            status, _ = request(server, "GET", f"/api/download/{fmt}?{query}")
            out[f"download_{fmt}_fit_2000_chars_status"] = status
        query = urllib.parse.urlencode({"text": text})
        status, seconds, _ = _call(server, "GET", f"/api/download/png?{query}")
        out["download_png_2000_status"] = status
        out["download_png_2000_s"] = seconds
    return out


TARGETS = {
    "load_8_answers_500_or_more": 0,
    "load_16_answers_500_or_more": 0,
    "load_16_write_p99_s": 2.0,
    "page_p99_s": 0.5,
    "bomb_peak_rss_above_idle_mib": 256,
    **{f"crash_{op}_inconsistent": 0 for op in ("save", "delete", "clear", "import", "learn")},
    **{f"crash_{op}_acknowledged_lost": 0 for op in ("save", "delete", "clear", "import", "learn")},
}


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--only", default="load,page,crash,bombs,slow,downloads")
    parser.add_argument("--seconds", type=float, default=60.0)
    parser.add_argument("--kills", type=int, default=20)
    parser.add_argument("--json", type=Path, default=None)
    args = parser.parse_args()
    results: dict[str, Any] = {}
    chosen = args.only.split(",")
    with tempfile.TemporaryDirectory() as folder:
        base = Path(folder)
        for name in chosen:
            started = time.perf_counter()
            if name == "load":
                results.update(bench_load(base, args.seconds))
            elif name == "page":
                results.update(bench_page(base, min(args.seconds, 30.0)))
            elif name == "crash":
                results.update(bench_crash(base, args.kills))
            elif name == "bombs":
                results.update(bench_bombs(base))
            elif name == "slow":
                results.update(bench_slow(base))
            elif name == "downloads":
                results.update(bench_downloads(base))
            print(f"# {name}: {time.perf_counter() - started:.0f} s", file=sys.stderr, flush=True)
    for key, value in results.items():
        target = TARGETS.get(key)
        mark = ""
        if target is not None and isinstance(value, int | float):
            mark = "  ok" if value <= target else f"  MISSED (target {target:g})"
        shown = f"{value:10.3f}" if isinstance(value, float) else f"{value!s:>10}"
        print(f"{key:42s} {shown}{mark}")
    if args.json:
        args.json.write_text(json.dumps(results, indent=1) + "\n", encoding="utf-8")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
