"""A studio served in a thread for the tests, and a plain HTTP client (urllib)."""

from __future__ import annotations

import json
import os
import urllib.error
import urllib.request
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import numpy as np

from recorded import BASELINE, record

#: Page px per tablet unit of tests/recorded.py (x-height 4 units = 100 px).
PX = 25.0
#: y of the baseline guide on the page (px, down).
BASELINE_PX = 330.0
#: Debian's Chromium, which Playwright drives (it cannot download its own browser here).
CHROMIUM = os.environ.get("DMPJOIN_CHROMIUM", "/usr/bin/chromium")
#: Its flags: headless in a container, no background traffic.
CHROMIUM_ARGS = [
    "--no-sandbox",
    "--disable-gpu",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--no-first-run",
]


@contextmanager
def running(project: Path) -> Iterator[Any]:
    from dmpjoin.studio.app import start

    server = start(project)
    try:
        yield server
    finally:
        server.stop()


def request(
    server: Any,
    method: str,
    path: str,
    body: Any = None,
    *,
    raw: bytes | None = None,
    headers: dict[str, str] | None = None,
    token: bool = True,
) -> tuple[int, Any]:
    """(status, decoded JSON or bytes) of one request."""
    sent = {"X-Studio-Token": server.token} if token else {}
    sent.update(headers or {})
    data = raw if raw is not None else (None if body is None else json.dumps(body).encode())
    if data is not None and raw is None:
        sent.setdefault("Content-Type", "application/json")
    req = urllib.request.Request(server.base + path, data=data, method=method, headers=sent)
    try:
        with urllib.request.urlopen(req, timeout=60) as response:
            status, payload, kind = (
                response.status,
                response.read(),
                response.headers.get("content-type", ""),
            )
    except urllib.error.HTTPError as error:
        status, payload, kind = error.code, error.read(), error.headers.get("content-type", "")
    if "json" in kind:
        return status, json.loads(payload)
    return status, payload


def page_stroke(char: str, index: int = 0, seed: int = 0, **kwargs: Any) -> dict[str, list]:
    """A recorded stroke as the page sends it: t in ms, x and y in page px (y down)."""
    table = record(char, index, seed=seed, **kwargs)
    return {
        "t": (table[:, 0] * 1000.0).tolist(),
        "x": (table[:, 1] * PX + 40.0).tolist(),
        "y": (BASELINE_PX - (table[:, 2] - BASELINE) * PX).tolist(),
        "pressure": np.full(len(table), 0.5).tolist(),
        "pointer": "pen",
    }
