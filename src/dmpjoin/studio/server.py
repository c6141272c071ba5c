"""The studio's web server: a Starlette app on uvicorn, for one user on this machine.

Security and limits are :mod:`dmpjoin.studio.guard`'s (bound to 127.0.0.1 by default;
token, Host, Origin, body size and time, connection count, header time, security
headers). JSON bodies are parsed strictly (``NaN`` and ``Infinity`` refused), glyph
names and indices validated (:mod:`~dmpjoin.studio.records`).

Every answer is JSON (downloads aside) and every failure has a documented status:

* 4xx: a bad request, with a message; nothing is written for it;
* 409: the project refuses (``letters.json`` corrupt or newer, nothing learned yet);
* 507 (no space left, quota) or 503 (read-only, permission, any other ``OSError``):
  the disk refused a change; ``{"error": ..., "cause": "ENOSPC"}`` names the cause,
  and the change left nothing behind (:class:`~dmpjoin.studio.journal.Change`);
* 500: a fault of the studio, ``{"error": ..., "id": ...}``; the id is logged with the
  traceback (logger ``dmpjoin.studio``).

BLAS is limited to one thread once for the whole server process
(:func:`dmpjoin._threads.limit_blas_threads`), not per request.
"""

from __future__ import annotations

import errno
import json
import logging
import secrets
import time
from collections.abc import Awaitable, Callable
from pathlib import Path
from typing import Any

import numpy as np

from .._strict import check_json_bounds
from .._threads import limit_blas_threads
from ..errors import DmpjoinError, FileFormatError
from ..handwriting import legibility, write
from ..handwriting.letterformat import letters_to_dict
from ..handwriting.writer import default_speed
from ..penpath import Handwriting
from .downloads import DOWNLOADS, download_options, render_download
from .guard import BodyRefused, Guard
from .project import LIMITS, Project, ProjectError
from .records import LEARNED
from .workers import Warming, start_warm, write_json
from .workers import start as start_writers

logger = logging.getLogger("dmpjoin.studio")
#: Largest ``variation`` of a write (standard deviations of the learned spread).
MAX_VARIATION = 5.0
#: errno values answered 507 Insufficient Storage; every other OSError is 503.
NO_SPACE = {errno.ENOSPC, getattr(errno, "EDQUOT", errno.ENOSPC)}
STATIC = Path(__file__).with_name("static")


def error_answer(exc: BaseException, where: str) -> tuple[int, dict[str, Any]]:
    """The status and JSON body for an exception a handler raised (module doc)."""
    if isinstance(exc, ProjectError):
        return exc.status, {"error": str(exc)}
    if isinstance(exc, DmpjoinError | ValueError | TypeError):
        return 422, {"error": str(exc) or type(exc).__name__}
    if isinstance(exc, OSError):
        cause = errno.errorcode.get(exc.errno or 0, type(exc).__name__)
        status = 507 if exc.errno in NO_SPACE else 503
        reason = exc.strerror or str(exc) or type(exc).__name__
        logger.warning("%s: %s (%s)", where, reason, cause)
        return status, {
            "error": f"the project folder could not be changed: {reason}; nothing was changed",
            "cause": cause,
        }
    ident = secrets.token_hex(6)
    logger.error("%s failed (error id %s)", where, ident, exc_info=exc)
    return 500, {"error": f"internal error {ident} (logged by the studio)", "id": ident}


def _strict_json(body: bytes) -> Any:
    def refuse(name: str) -> Any:
        raise ProjectError(f"{name} is not a number JSON allows", 400)

    try:
        check_json_bounds(body, "request body")
    except FileFormatError as exc:
        raise ProjectError(str(exc), 400) from None
    try:
        return json.loads(body.decode("utf-8"), parse_constant=refuse)
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise ProjectError(f"malformed JSON ({exc})", 400) from None


def create_app(project: Project, token: str, port: int) -> Any:
    """The studio as an ASGI app (Starlette inside :class:`Guard`).

    Parameters
    ----------
    project : Project
    token : str
        Required on every request.
    port : int
        The port it is served on (for the Host and Origin checks).
    """
    from starlette.applications import Starlette
    from starlette.concurrency import run_in_threadpool
    from starlette.requests import Request
    from starlette.responses import FileResponse, HTMLResponse, JSONResponse, Response
    from starlette.routing import Route

    # learning and joining are many small products: one BLAS thread, for the process
    limit_blas_threads()

    def answer(
        handler: Callable[[Request, bytes], Any],
    ) -> Callable[[Request], Awaitable[Response]]:
        """Run a handler (request, body) in a worker thread; errors become JSON answers
        (:func:`error_answer`)."""

        async def wrapped(request: Request) -> Response:
            try:
                raw = await request.body()
                started = time.perf_counter()
                result = await run_in_threadpool(handler, request, raw)
                response = result if isinstance(result, Response) else JSONResponse(result)
                # the server's own time for the request (W3C Server-Timing), as measured
                # by bench/bench_studio.py beside the round trip
                elapsed = 1000.0 * (time.perf_counter() - started)
                response.headers["server-timing"] = f"app;dur={elapsed:.1f}"
                return response
            except BodyRefused as exc:
                return JSONResponse({"error": str(exc)}, status_code=exc.status)
            except Exception as exc:
                status, body = error_answer(exc, f"{request.method} {request.url.path}")
                return JSONResponse(body, status_code=status)

        return wrapped

    def letters_of() -> Any:
        """The last learned set, stale or not (the answers say which)."""
        letters = project.learned
        if letters is None:
            raise ProjectError("learn the letter set first", 409)
        return letters

    def write_options(data: Any) -> dict[str, Any]:
        if not isinstance(data, dict):
            raise ProjectError("expected a JSON object", 400)
        text = data.get("text")
        if not isinstance(text, str) or not text.strip():
            raise ProjectError("text must be a non-empty string")
        if len(text) > LIMITS.text:
            raise ProjectError(f"text longer than {LIMITS.text} characters", 413)
        method = data.get("method", "overlap")
        if method not in ("overlap", "simple"):
            raise ProjectError("method must be 'overlap' or 'simple'")
        variation = data.get("variation", 0.0)
        seed = data.get("seed")
        if isinstance(variation, bool) or not isinstance(variation, int | float):
            raise ProjectError("variation must be a number")
        if variation > MAX_VARIATION:  # the library refuses what is negative or not finite
            raise ProjectError(f"variation must be at most {MAX_VARIATION:g} (standard deviations)")
        if seed is not None and (isinstance(seed, bool) or not isinstance(seed, int)):
            raise ProjectError("seed must be an integer or null")
        letters = letters_of()
        x_height = 10.0
        # the person's own tempo: as many x-heights per second as recorded
        speed = default_speed(letters, x_height)
        return {
            "text": text,
            "letters": letters,
            "method": method,
            "kind": "modified" if method == "overlap" else "original",
            "x_height": x_height,
            "speed": speed,
            "variation": float(variation),
            "seed": seed,
            "skip_unknown": bool(data.get("skip_unknown", True)),
        }

    def written(options: dict[str, Any]) -> Handwriting:
        import warnings

        with warnings.catch_warnings():
            warnings.simplefilter("ignore", UserWarning)
            return write(**options)

    async def index(request: Request) -> Response:
        page = (STATIC / "index.html").read_text(encoding="utf-8")
        return HTMLResponse(page.replace("{{TOKEN}}", token), headers=_NO_STORE)

    async def static(request: Request) -> Response:
        name = request.path_params["name"]
        if name not in ("app.js", "style.css"):
            return JSONResponse({"error": "not found"}, status_code=404)
        return FileResponse(STATIC / name, headers=_NO_STORE)

    @answer
    def get_project(request: Request, raw: bytes) -> Any:
        return project.state()

    @answer
    def put_sample(request: Request, raw: bytes) -> Any:
        data = _strict_json(raw)
        if not isinstance(data, dict) or set(data) != {"strokes"}:
            raise ProjectError('expected {"strokes": [...]}', 400)
        index = _int(request.path_params["index"])
        return project.save_sample(request.path_params["name"], index, data["strokes"])

    @answer
    def delete_sample(request: Request, raw: bytes) -> Any:
        return project.delete_sample(
            request.path_params["name"], _int(request.path_params["index"])
        )

    @answer
    def delete_glyph(request: Request, raw: bytes) -> Any:
        return project.clear(request.path_params["name"])

    @answer
    def put_points(request: Request, raw: bytes) -> Any:
        return project.set_points(request.path_params["name"], _strict_json(raw))

    @answer
    def learn(request: Request, raw: bytes) -> Any:
        warming: list[Warming] = []

        def saved(path: Path) -> None:  # the writers read it while the child reviews it
            warming.append(start_warm(project.root / LEARNED, source=path))

        start_writers()  # they start while the child learns
        _, report = project.learn(saved=saved)
        # the writers have read the new set before Learn answers (studio.workers.warm)
        (warming[0] if warming else start_warm(project.root / LEARNED)).wait()
        return report

    @answer
    def check(request: Request, raw: bytes) -> Any:
        # the learned set's legibility (dmpjoin letters check) for the Learn page; a
        # measure with nothing to measure (NaN: one word, no seam) is null
        return _finite(legibility.check(letters_of()).to_dict())

    @answer
    def post_write(request: Request, raw: bytes) -> Any:
        data = _strict_json(raw)
        options = write_options(data)
        # written with the last learned set, in a worker process (studio.workers); the
        # characters the set has no glyph for are left out and listed in "missing"
        stale = project.stale
        del options["letters"], options["speed"]  # the worker's, from the saved set
        out = write_json(project.root / LEARNED, options, bool(data.get("compare")))
        # stale: the project changed since the set was learned (Learn again)
        out["stale"] = stale
        return out

    @answer
    def download(request: Request, raw: bytes) -> Any:
        fmt = request.path_params["fmt"]
        if fmt == "letters":
            letters = letters_of()
            text = json.dumps(letters_to_dict(letters), separators=(",", ":"), allow_nan=False)
            return Response(
                text,
                media_type="application/json",
                headers={"content-disposition": 'attachment; filename="letterset.json"'},
            )
        if fmt not in DOWNLOADS:
            raise ProjectError(f"unknown download {fmt!r}", 404)
        params = dict(request.query_params)
        params.pop("token", None)
        data = {
            "text": params.get("text", ""),
            "method": params.get("method", "overlap"),
            "variation": _float(params.get("variation", "0")),
            "seed": _int(params["seed"]) if params.get("seed") not in (None, "") else None,
        }
        page = download_options(params)
        options = write_options(data)
        options["x_height"] = page["x_height"]
        options["speed"] *= page["x_height"] / 10.0  # the same tempo in x-heights/s
        if page["width"] is not None:
            options["width"] = page["width"]

        def rewrite(size: float) -> Handwriting:
            speed = options["speed"] * size / page["x_height"]  # the same tempo
            return written({**options, "x_height": size, "speed": speed, "width": width(size)})

        def width(size: float) -> float:
            return float(download_options({**params, "size": str(size)})["width"])

        payload = render_download(written(options), fmt, page, rewrite)
        name, media = DOWNLOADS[fmt]
        return Response(
            payload,
            media_type=media,
            headers={"content-disposition": f'attachment; filename="{name}"'},
        )

    @answer
    def export(request: Request, raw: bytes) -> Any:
        return Response(
            project.export(),
            media_type="application/zip",
            headers={"content-disposition": 'attachment; filename="studio-project.zip"'},
        )

    @answer
    def import_(request: Request, raw: bytes) -> Any:
        replace = request.query_params.get("replace") in ("1", "true")
        return project.import_archive(raw, replace=replace)

    routes = [
        Route("/", index),
        Route("/static/{name}", static),
        Route("/api/project", get_project),
        Route("/api/glyphs/{name}/samples/{index}", put_sample, methods=["PUT"]),
        Route("/api/glyphs/{name}/samples/{index}", delete_sample, methods=["DELETE"]),
        Route("/api/glyphs/{name}", delete_glyph, methods=["DELETE"]),
        Route("/api/glyphs/{name}/points", put_points, methods=["PUT"]),
        Route("/api/learn", learn, methods=["POST"]),
        Route("/api/check", check, methods=["POST"]),
        Route("/api/write", post_write, methods=["POST"]),
        Route("/api/download/{fmt}", download),
        Route("/api/export", export),
        Route("/api/import", import_, methods=["POST"]),
    ]

    async def not_found(request: Request, exc: Exception) -> Response:
        return JSONResponse({"error": f"not found: {request.url.path}"}, status_code=404)

    async def not_allowed(request: Request, exc: Exception) -> Response:
        return JSONResponse({"error": f"{request.method} not allowed here"}, status_code=405)

    async def failed(request: Request, exc: Exception) -> Response:
        status, body = error_answer(exc, f"{request.method} {request.url.path}")
        return JSONResponse(body, status_code=status)

    app = Starlette(
        routes=routes,
        exception_handlers={404: not_found, 405: not_allowed, Exception: failed},
    )
    return Guard(app, token, port)


_NO_STORE = {"cache-control": "no-store"}


def _finite(value: Any) -> Any:
    """``value`` with every float that is not finite replaced by None (JSON has no NaN)."""
    if isinstance(value, float):
        return value if np.isfinite(value) else None
    if isinstance(value, dict):
        return {k: _finite(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_finite(v) for v in value]
    return value


def _int(text: Any) -> int:
    try:
        return int(str(text))
    except ValueError:
        raise ProjectError(f"not an integer: {text!r}", 400) from None


def _float(text: Any) -> float:
    try:
        value = float(str(text))
    except ValueError:
        raise ProjectError(f"not a number: {text!r}", 400) from None
    if not np.isfinite(value):
        raise ProjectError(f"not a finite number: {text!r}", 400)
    return value
