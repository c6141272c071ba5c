"""The studio under crashes, disk errors, concurrent requests and hostile archives."""

from __future__ import annotations

import errno
import io
import json
import logging
import os
import subprocess
import threading
import time
import zipfile
from pathlib import Path

import pytest

pytest.importorskip("starlette")
pytest.importorskip("uvicorn")

import studio_crash as crash
from dmpjoin.studio import journal
from dmpjoin.studio.project import LIMITS, Project, ProjectError
from studio_client import page_stroke, request, running


def _sample(char: str = "n", seed: int = 0) -> dict:
    return {"strokes": [page_stroke(char, seed=seed, variation=0.03)]}


# ----------------------------------------------------------------------- crashes
@pytest.mark.parametrize(("op", "every"), [("save", 1), ("delete", 3)])
def test_a_killed_change_leaves_the_project_before_or_after_it(
    tmp_path: Path, op: str, every: int
) -> None:
    """kill -9 before each file operation of a change (every ``every``-th for delete):
    reopened, the project is the state before the change or after it, with nothing
    left over; a change that finished is there."""
    change = crash.trial(tmp_path, op)
    assert change.after != change.before
    kills = 0
    for k in range(1, change.mutations + 1, every):
        assert change.kill_at(k) is None  # killed
        kills += 1
        assert change.check() is None, f"killed at operation {k}"
    assert kills >= 8


def test_recovery_finishes_a_committed_change_and_drops_an_uncommitted_one(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    root = tmp_path / "p"
    root.mkdir()
    (root / "a.txt").write_text("old a")
    (root / "b.txt").write_text("old b")
    change = journal.Change(root)
    change.put("a.txt", b"new a")
    change.put("c.txt", b"new c")
    change.remove("b.txt")
    real = os.replace
    calls = []

    def crash_after_journal(src: object, dst: object) -> None:
        calls.append(dst)
        if len(calls) == 3:  # staged files and journal in place, the first put done
            raise KeyboardInterrupt  # stands for the kill: no rollback for it either
        real(src, dst)

    monkeypatch.setattr(os, "replace", crash_after_journal)
    with pytest.raises(KeyboardInterrupt):
        change.commit()
    monkeypatch.setattr(os, "replace", real)
    # the in-process rollback ran (BaseException): the project is as before
    assert (root / "a.txt").read_text() == "old a" and (root / "b.txt").exists()
    assert not (root / "c.txt").exists()
    # a staged change with its journal, as a kill leaves it, is finished at startup
    stage = root / journal.STAGING / "x"
    stage.mkdir(parents=True)
    (stage / "p0").write_bytes(b"new a")
    (stage / journal.JOURNAL).write_text(
        json.dumps(
            {"state": "commit", "puts": [["p0", "a.txt"]], "removes": ["b.txt"], "backups": []}
        )
    )
    # one without a journal (killed before the commit point) is dropped
    (root / journal.STAGING / "y").mkdir()
    (root / journal.STAGING / "y" / "p0").write_bytes(b"never")
    done = journal.recover(root)
    assert (root / "a.txt").read_text() == "new a" and not (root / "b.txt").exists()
    assert not any((root / journal.STAGING).iterdir())
    assert any("finished" in line for line in done) and any("uncommitted" in line for line in done)


# ----------------------------------------------------------------------- disk errors
@pytest.mark.parametrize(
    ("code", "status"), [(errno.ENOSPC, 507), (errno.EROFS, 503), (errno.EACCES, 503)]
)
def test_a_disk_error_is_a_json_answer_and_changes_nothing(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, code: int, status: int
) -> None:
    """An OSError at any file operation of a save: the answer names the cause, the
    project's files are as before and nothing is left over."""
    root = tmp_path / "p"
    crash.prepare(root)
    before = crash.tree(root)
    for fail_at in (1, 2, 4, 6):
        real = {name: getattr(os, name) for name in ("replace", "link", "open")}

        def failing(name: str, real=real, count=[0], fail_at=fail_at):  # noqa: B006
            def call(*args, **kwargs):
                count[0] += 1
                if count[0] == fail_at:
                    raise OSError(code, os.strerror(code))
                return real[name](*args, **kwargs)

            return call

        with running(root) as server:
            for name in real:
                monkeypatch.setattr(os, name, failing(name))
            got, out = request(server, "PUT", "/api/glyphs/n/samples/1", _sample(seed=9))
            for name in real:
                monkeypatch.setattr(os, name, real[name])
            assert got == status, out
            assert out["cause"] == errno.errorcode[code] and "nothing was changed" in out["error"]
        assert crash.tree(root) == before, f"fail at {fail_at}"
        assert crash.leftovers(root) == []


def _mount(*args: str) -> bool:
    return subprocess.run(["mount", *args], capture_output=True).returncode == 0


@pytest.fixture
def small_disk(tmp_path: Path):
    where = tmp_path / "disk"
    where.mkdir()
    if os.geteuid() != 0 or not _mount("-t", "tmpfs", "-o", "size=1m", "tmpfs", str(where)):
        pytest.skip("mounting a small tmpfs needs root")
    yield where
    subprocess.run(["umount", str(where)], check=False)


def test_a_full_disk_answers_507_and_changes_nothing(small_disk: Path) -> None:
    root = small_disk / "p"
    project = Project(root)
    project.save_sample("n", 0, _sample()["strokes"])
    before = crash.tree(root)
    filler = small_disk / "filler"
    with open(filler, "wb", buffering=0) as handle:
        try:
            while True:
                handle.write(b"\0" * 4096)
        except OSError as exc:
            assert exc.errno == errno.ENOSPC
    with running(root) as server:
        for method, path, body in (
            ("PUT", "/api/glyphs/n/samples/1", _sample(seed=3)),
            ("PUT", "/api/glyphs/n/samples/0", _sample(seed=4)),
            ("PUT", "/api/glyphs/n/points", {"entry": [1, 2]}),
        ):
            got, out = request(server, method, path, body)
            assert got == 507 and out["cause"] == "ENOSPC", (path, got, out)
        assert crash.tree(root) == before and crash.leftovers(root) == []
        filler.unlink()
        assert request(server, "PUT", "/api/glyphs/n/samples/1", _sample(seed=3))[0] == 200


def test_a_read_only_folder_answers_503_and_changes_nothing(tmp_path: Path) -> None:
    source, root = tmp_path / "source", tmp_path / "ro"
    source.mkdir()
    root.mkdir()
    project = Project(source / "p")
    for k in range(2):
        project.save_sample("n", k, _sample(seed=k)["strokes"])
    archive = project.export()
    if os.geteuid() != 0 or not _mount("--bind", str(source), str(root)):
        pytest.skip("a read-only bind mount needs root")
    try:
        assert _mount("-o", "remount,bind,ro", str(root))
        before = crash.tree(root / "p")
        with running(root / "p") as server:
            for method, path, body, raw in (
                ("PUT", "/api/glyphs/n/samples/2", _sample(seed=3), None),
                ("DELETE", "/api/glyphs/n/samples/0", None, None),
                ("DELETE", "/api/glyphs/n", None, None),
                ("PUT", "/api/glyphs/n/points", {"entry": [1, 2]}, None),
                ("POST", "/api/learn", None, None),
                ("POST", "/api/import?replace=1", None, archive),
            ):
                got, out = request(server, method, path, body, raw=raw)
                assert got == 503 and out["cause"] == "EROFS", (path, got, out)
            assert request(server, "GET", "/api/project")[0] == 200
        assert crash.tree(root / "p") == before
    finally:
        subprocess.run(["umount", str(root)], check=False)


def test_an_unexpected_error_is_a_json_500_with_an_id_in_the_log(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, caplog: pytest.LogCaptureFixture
) -> None:
    with running(tmp_path / "p") as server:

        def broken() -> None:
            raise ZeroDivisionError("a bug")

        monkeypatch.setattr(server.project, "state", broken)
        with caplog.at_level(logging.ERROR, logger="dmpjoin.studio"):
            got, out = request(server, "GET", "/api/project")
        assert got == 500 and out["id"] in out["error"]
        assert out["id"] in caplog.text and "ZeroDivisionError: a bug" in caplog.text


# ----------------------------------------------------------------------- concurrency
def test_saves_keep_the_learned_set_usable_and_a_burst_is_learned_once(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    from dmpjoin.studio import learner

    with running(tmp_path / "p") as server:
        for char in "nu":
            got, out = request(server, "PUT", f"/api/glyphs/{char}/samples/0", _sample(char))
            assert got == 200, out
        assert request(server, "POST", "/api/learn")[0] == 200
        got, out = request(server, "PUT", "/api/glyphs/n/samples/1", _sample(seed=2))
        assert got == 200
        got, out = request(server, "POST", "/api/write", {"text": "nun"})
        assert got == 200 and out["stale"] is True  # the last set, not a 409
        assert request(server, "GET", "/api/project")[1]["stale"] is True
        calls = []
        real = learner.run

        def counted(*args, **kwargs):
            calls.append(1)
            return real(*args, **kwargs)

        monkeypatch.setattr(learner, "run", counted)
        answers: list[int] = []
        threads = [
            threading.Thread(
                target=lambda: answers.append(request(server, "POST", "/api/learn")[0])
            )
            for _ in range(6)
        ]
        for thread in threads:
            thread.start()
        for thread in threads:
            thread.join()
        assert answers == [200] * 6
        assert len(calls) == 1  # six requests, one Learn of the unchanged folder
        got, out = request(server, "POST", "/api/write", {"text": "nun"})
        assert got == 200 and out["stale"] is False


def test_deleting_the_last_sample_removes_the_glyphs_points(tmp_path: Path) -> None:
    project = Project(tmp_path / "p")
    project.save_sample("n", 0, _sample()["strokes"])
    project.set_points("n", {"entry": [1.0, 2.0]})
    project.delete_sample("n", 0)
    assert "n" not in project.meta().get("glyphs", {})


# ----------------------------------------------------------------------- archives
def _zip(members: dict[str, bytes], method: int = zipfile.ZIP_DEFLATED) -> bytes:
    buffer = io.BytesIO()
    with zipfile.ZipFile(buffer, "w", method) as archive:
        for name, body in members.items():
            archive.writestr(name, body)
    return buffer.getvalue()


META = json.dumps({"version": 2, "x_height": 100.0, "units": "px"}).encode()


def _lying_zip(declared: int, actual: bytes) -> bytes:
    """letters.json and a stroke file whose header declares ``declared`` bytes."""
    data = bytearray(_zip({"letters.json": META, "n.0.csv": actual}))
    info = zipfile.ZipFile(io.BytesIO(bytes(data))).getinfo("n.0.csv")
    # patch the uncompressed size in the local header and the central directory
    for offset in (info.header_offset + 22, data.rindex(b"PK\x01\x02") + 24):
        data[offset : offset + 4] = declared.to_bytes(4, "little")
    return bytes(data)


@pytest.mark.parametrize(
    ("archive", "status", "message"),
    [
        (_lying_zip(1000, b"0" * (64 * 2**20)), 422, "cannot be read"),
        (_zip({"letters.json": b" " * (LIMITS.metadata + 1)}), 413, "larger than"),
        (
            _zip({"letters.json": META, "n.0.csv": b"0" * (LIMITS.archive_member + 1)}),
            413,
            "larger than",
        ),
        (_zip({"letters.json": META, "n.0.csv": b"0" * (2 * 2**20)}), 413, "expands more"),
        (
            _zip(
                {
                    "letters.json": META,
                    **{
                        f"u{0x100 + k:04x}.0.csv": b"t,x,y\n"
                        for k in range(LIMITS.archive_glyphs + 1)
                    },
                }
            ),
            413,
            "glyphs",
        ),
        (_zip({"letters.json": META, "../x.0.csv": b""}), 422, "unexpected file"),
    ],
)
def test_hostile_archives_are_refused(
    tmp_path: Path, archive: bytes, status: int, message: str
) -> None:
    project = Project(tmp_path / "p")
    before = crash.tree(project.root)
    with pytest.raises(ProjectError, match=message) as caught:
        project.import_archive(archive)
    assert caught.value.status == status
    assert crash.tree(project.root) == before and crash.leftovers(project.root) == []


def test_an_encrypted_member_is_refused_not_a_crash(tmp_path: Path) -> None:
    data = bytearray(_zip({"letters.json": META}, zipfile.ZIP_STORED))
    info = zipfile.ZipFile(io.BytesIO(bytes(data))).getinfo("letters.json")
    for offset in (info.header_offset + 6, data.rindex(b"PK\x01\x02") + 8):
        data[offset] |= 0x1  # the "encrypted" flag
    with pytest.raises(ProjectError, match="cannot be read"):
        Project(tmp_path / "p").import_archive(bytes(data))


# ----------------------------------------------------------------------- the guard
def test_security_headers_on_every_answer(tmp_path: Path) -> None:
    import urllib.error
    import urllib.request

    with running(tmp_path / "p") as server:
        for token in (True, False):
            headers = {"X-Studio-Token": server.token} if token else {}
            req = urllib.request.Request(server.base + "/api/project", headers=headers)
            try:
                response = urllib.request.urlopen(req, timeout=30)
            except urllib.error.HTTPError as error:
                response = error
            assert response.headers["x-frame-options"] == "DENY"
            assert response.headers["referrer-policy"] == "no-referrer"
            assert "frame-ancestors 'none'" in response.headers["content-security-policy"]
            assert response.headers["content-type"] == "application/json"


@pytest.fixture
def tight_server(tmp_path: Path):
    """A studio whose protocol allows 3 connections and 0.5 s for the headers."""
    import secrets
    import socket
    import time

    import uvicorn

    from dmpjoin.studio.guard import protocol
    from dmpjoin.studio.server import create_app

    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        port = probe.getsockname()[1]
    token = secrets.token_urlsafe(8)
    config = uvicorn.Config(
        create_app(Project(tmp_path / "p"), token, port),
        host="127.0.0.1",
        port=port,
        log_level="warning",
        lifespan="off",
        http=protocol(max_connections=3, header_timeout=0.5),
    )
    server = uvicorn.Server(config)
    thread = threading.Thread(target=server.run, daemon=True)
    thread.start()
    while not server.started:
        time.sleep(0.02)
    yield port, token
    server.should_exit = True
    thread.join(timeout=10)


def _raw_request(port: int, head: bytes, wait: float = 5.0) -> bytes:
    import socket

    with socket.create_connection(("127.0.0.1", port), timeout=wait) as s:
        s.sendall(head)
        chunks = []
        while chunk := s.recv(65536):
            chunks.append(chunk)
        return b"".join(chunks)


def test_slow_headers_and_too_many_connections_are_refused(tight_server) -> None:
    import socket
    import time

    port, token = tight_server
    # headers never finished: 408 after the header timeout, connection closed
    started = time.perf_counter()
    answer = _raw_request(port, b"GET /api/project HTTP/1.1\r\nHost: 127.0.0.1\r\n")
    assert answer.startswith(b"HTTP/1.1 408") and b"within 0.5 s" in answer
    assert time.perf_counter() - started < 4.0
    # three idle connections held open: a fourth is answered 503 and closed, token or not
    held = [socket.create_connection(("127.0.0.1", port)) for _ in range(3)]
    time.sleep(0.1)
    good = f"GET /api/project HTTP/1.1\r\nHost: 127.0.0.1:{port}\r\nX-Studio-Token: {token}\r\n\r\n"
    answer = _raw_request(port, good.encode())
    assert answer.startswith(b"HTTP/1.1 503") and b"too many connections" in answer
    for s in held:
        s.close()
    time.sleep(0.2)
    # once they are gone, the same request is answered
    answer = _raw_request(port, (good[:-2] + "Connection: close\r\n\r\n").encode())
    assert answer.startswith(b"HTTP/1.1 200"), answer[:200]
    assert b"frame-ancestors 'none'" in answer


def test_a_body_that_does_not_arrive_is_a_408(
    tight_server, monkeypatch: pytest.MonkeyPatch
) -> None:
    from dmpjoin.studio import guard

    monkeypatch.setattr(guard, "BODY_TIMEOUT", 0.5)
    port, token = tight_server
    head = (
        f"PUT /api/glyphs/n/samples/0 HTTP/1.1\r\nHost: 127.0.0.1:{port}\r\n"
        f"X-Studio-Token: {token}\r\nContent-Length: 100\r\n\r\n{{"
    )
    answer = _raw_request(port, head.encode())
    assert b" 408 " in answer.split(b"\r\n")[0] and b"not received within 0.5 s" in answer


def test_downloads_take_a_page_and_a_size(tmp_path: Path) -> None:
    import urllib.parse

    with running(tmp_path / "p") as server:
        for char in "nu":
            assert request(server, "PUT", f"/api/glyphs/{char}/samples/0", _sample(char))[0] == 200
        assert request(server, "POST", "/api/learn")[0] == 200
        text = " ".join(["nun un"] * 60)

        def get(fmt: str, **params: object) -> tuple[int, object]:
            query = urllib.parse.urlencode({"text": text, **params})
            return request(server, "GET", f"/api/download/{fmt}?{query}")

        status, out = get("svg", page="a4", size=10)
        assert status == 422 and "does not fit page 'a4'" in out["error"]
        assert "page 'fit' takes any text" in out["error"]
        # the x-height it names was written and fits: that download is made
        size = float(out["error"].split("x-height ")[-1].split(" mm fits it")[0])
        assert 1.0 <= size < 10.0
        assert get("svg", page="a4", size=size)[0] == 200
        for fmt, magic in (("svg", b"<svg"), ("gcode", b"G1")):
            status, payload = get(fmt, page="fit")
            assert status == 200 and magic in payload
        status, small = get("svg", page="a4", size=2)
        assert status == 200 and b'width="210mm"' in small
        assert get("svg", size="abc")[0] == 400
        status, out = get("svg", size=500)
        assert status == 422 and "size must be a number in 1..100" in out["error"]
        assert get("svg", page="zz")[0] == 422
        status, png = get("png")
        assert status == 200 and png[:4] == b"\x89PNG"


def _read_response(s) -> tuple[bytes, bytes]:
    """One whole HTTP/1.1 response (head, body) from socket ``s``, by its Content-Length.

    A single ``recv`` may return the head without the body; the rest of the body would
    then be read as the start of the next response on the connection.
    """
    data = b""
    while b"\r\n\r\n" not in data:
        chunk = s.recv(65536)
        assert chunk, f"connection closed before the head ended: {data[:200]!r}"
        data += chunk
    head, body = data.split(b"\r\n\r\n", 1)
    length = int(head.lower().split(b"content-length: ")[1].split(b"\r\n")[0])
    while len(body) < length:
        chunk = s.recv(65536)
        assert chunk, "connection closed before the body ended"
        body += chunk
    assert len(body) == length, "more bytes than the response declared"
    return head, body


def test_a_request_longer_than_the_header_timeout_is_answered(tight_server) -> None:
    """The header timeout stops at the blank line: a Learn taking longer than it (a child
    process to start) is answered, and the next request on the connection too."""
    import socket

    port, token = tight_server
    sample = json.dumps(_sample("n")).encode()
    head = f"Host: 127.0.0.1:{port}\r\nX-Studio-Token: {token}\r\n"
    with socket.create_connection(("127.0.0.1", port), timeout=30) as s:
        s.sendall(
            f"PUT /api/glyphs/n/samples/0 HTTP/1.1\r\n{head}Content-Length: {len(sample)}\r\n"
            "Content-Type: application/json\r\n\r\n".encode()
            + sample
        )
        assert _read_response(s)[0].startswith(b"HTTP/1.1 200")
        started = time.perf_counter()
        s.sendall(f"POST /api/learn HTTP/1.1\r\n{head}Content-Length: 0\r\n\r\n".encode())
        top, _ = _read_response(s)
        assert top.startswith(b"HTTP/1.1 200"), top[:200]
        assert time.perf_counter() - started > 0.5  # longer than the header timeout
        s.sendall(f"GET /api/project HTTP/1.1\r\n{head}\r\n".encode())
        assert _read_response(s)[0].startswith(b"HTTP/1.1 200")


def test_a_learn_past_its_time_is_stopped_and_answered_413(tmp_path: Path) -> None:
    """studio.learner: the child is killed at its time budget; nothing learned is kept."""
    from dmpjoin.studio import learner

    project = Project(tmp_path / "p")
    project.save_sample("n", 0, _sample()["strokes"])
    out = tmp_path / "out"
    with pytest.raises(learner.LearnFailed, match=r"Learn took longer than 0\.05 s") as info:
        learner.run(project.root, out, seconds=0.05)
    assert info.value.status == 413
    assert not (out / learner.LETTERS).exists() and not (out / learner.REPORT).exists()


def test_after_a_learn_every_writer_has_read_the_set(tmp_path: Path, caplog) -> None:
    """studio.workers.warm: each worker takes one warm-up (they meet at a barrier), so all
    of them have read the set; a second warm-up finds it read; a file that cannot be read
    is logged, not raised (the write that follows answers it)."""
    from dmpjoin.handwriting.builtin import builtin_letters
    from dmpjoin.handwriting.letterformat import save_letters
    from dmpjoin.studio import workers

    path = tmp_path / "letterset.json"
    save_letters(builtin_letters(), path)
    try:
        first = workers.warm(path)
        assert len(first) == workers.WORKERS
        assert workers.warm(path) == first  # the same processes, the set already read
        out = workers.write_json(path, {"text": "nun", "x_height": 10.0}, False)
        assert out["overlap"]["strokes"]
        broken = tmp_path / "broken.json"
        broken.write_text("{", encoding="utf-8")
        with caplog.at_level(logging.WARNING, logger="dmpjoin.studio"):
            assert workers.warm(broken) == set()
        assert "warming the writers failed" in caplog.text
        assert workers.warm(path) == first  # the pool and its barrier still serve
    finally:
        workers.shutdown()


def test_a_learn_takes_the_child_started_during_the_last_one(tmp_path: Path) -> None:
    """studio.learner: each Learn starts the child of the next (SPARE), which waits for
    its job; ``saved`` is called with the set's file once the child wrote it; what
    ``saved`` raises stops the child and is raised."""
    from dmpjoin.handwriting.letterformat import load_letters
    from dmpjoin.studio import learner

    project = Project(tmp_path / "p")
    project.save_sample("n", 0, _sample()["strokes"])
    seen: list[Path] = []

    def saved(path: Path) -> None:
        assert load_letters(path).characters == "n"
        seen.append(path)

    try:
        learner.run(project.root, tmp_path / "out1", saved=saved)
        assert seen == [tmp_path / "out1" / learner.LETTERS]
        spare = learner.SPARE
        assert spare is not None and spare[0].poll() is None  # started, waiting for a job
        letters, report = learner.run(project.root, tmp_path / "out2")
        assert letters.characters == "n"
        assert spare[0].poll() == 0  # it took this job and finished it
        assert learner.SPARE is not None and learner.SPARE[0].pid != spare[0].pid
        assert "n" in report["glyphs"]

        def refuse(path: Path) -> None:
            raise OSError(errno.EIO, "the set could not be read")

        with pytest.raises(OSError, match="could not be read"):
            learner.run(project.root, tmp_path / "out3", saved=refuse)
    finally:
        learner.shutdown()
    assert learner.SPARE is None and spare[0].poll() is not None


def test_a_writer_reads_a_learned_set_before_its_rename(tmp_path: Path) -> None:
    """studio.workers._letters(path, source): a set read from the Learn's file is
    ``path``'s once renamed there (same inode, size, time): no second reading; another
    file at ``path`` is read again."""
    from dmpjoin.handwriting.builtin import builtin_letters
    from dmpjoin.handwriting.letterformat import save_letters
    from dmpjoin.studio import workers

    target, source = tmp_path / "letterset.json", tmp_path / "out" / "letterset.json"
    source.parent.mkdir()
    save_letters(builtin_letters(), source)
    read = workers._letters(str(target), str(source))
    os.replace(source, target)
    assert workers._letters(str(target)) is read
    save_letters(builtin_letters(), source)
    os.replace(source, target)  # a new file: another inode
    assert workers._letters(str(target)) is not read
    # a warm-up that comes after the rename reads the renamed file
    again = workers._letters(str(target), str(source))
    assert again is workers._letters(str(target))
    workers._SETS.pop(str(target))
