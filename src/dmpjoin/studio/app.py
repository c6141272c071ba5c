"""Starting the studio: the token, the server thread, the browser."""

from __future__ import annotations

import os
import secrets
import socket
import threading
import webbrowser
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ..errors import MissingDependencyError
from . import learner, workers
from .project import Project

HOST = "127.0.0.1"


def _dependencies() -> None:
    try:
        import starlette  # noqa: F401
        import uvicorn  # noqa: F401
    except ImportError as exc:
        raise MissingDependencyError(
            f"the studio needs Starlette and uvicorn ({exc.name} is missing): "
            "pip install 'dmpjoin[studio]'"
        ) from None


def _free_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as probe:
        probe.bind((HOST, 0))
        return int(probe.getsockname()[1])


@dataclass
class Running:
    """A studio serving in a background thread (tests, benchmarks, notebooks)."""

    url: str
    token: str
    port: int
    project: Project
    server: Any
    thread: threading.Thread

    @property
    def base(self) -> str:
        return f"http://{HOST}:{self.port}"

    def stop(self) -> None:
        self.server.should_exit = True
        self.thread.join(timeout=10)


def _server(project: Project, port: int, token: str) -> Any:
    import uvicorn

    from .guard import protocol
    from .server import create_app

    config = uvicorn.Config(
        create_app(project, token, port),
        host=HOST,
        port=port,
        log_level="warning",
        access_log=False,
        lifespan="off",
        # a connection limit and a header timeout (studio.guard), on uvicorn's h11
        http=protocol(),
        timeout_keep_alive=5,
    )
    return uvicorn.Server(config)


def start(project: str | os.PathLike[str], port: int = 0, token: str | None = None) -> Running:
    """Serve the studio in a background thread and return once it answers.

    Parameters
    ----------
    project : path-like
        The project folder (created if missing).
    port : int, default=0
        0 picks a free port.
    token : str, optional
        Default a fresh random token.
    """
    _dependencies()
    chosen = port or _free_port()
    key = token or secrets.token_urlsafe(24)
    proj = Project(Path(project))
    server = _server(proj, chosen, key)
    thread = threading.Thread(target=server.run, name="dmpjoin-studio", daemon=True)
    thread.start()
    while not server.started:
        if not thread.is_alive():
            raise OSError(f"the studio could not start on {HOST}:{chosen}")
        thread.join(0.02)
    url = f"http://{HOST}:{chosen}/?token={key}"
    return Running(url, key, chosen, proj, server, thread)


def serve(
    project: str | os.PathLike[str] = "studio-project",
    port: int = 0,
    open_browser: bool = True,
) -> int:
    """Run the studio until interrupted (``dmpjoin studio``). Returns the exit status."""
    _dependencies()
    chosen = port or _free_port()
    token = secrets.token_urlsafe(24)
    proj = Project(Path(project))
    url = f"http://{HOST}:{chosen}/?token={token}"
    print(f"dmpjoin studio: project {proj.root.resolve()}")
    print(f"dmpjoin studio: open {url}", flush=True)
    if open_browser:
        threading.Timer(0.5, webbrowser.open, args=(url,)).start()
    try:
        _server(proj, chosen, token).run()
    finally:
        workers.shutdown()
        learner.shutdown()
    return 0
