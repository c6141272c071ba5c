"""The studio: record, learn and write your own handwriting in the browser.

``dmpjoin studio [--project DIR] [--port N] [--no-browser]`` (or :func:`serve`) starts a
local web app on 127.0.0.1 and prints its URL with a random token. The page records
glyphs with Pointer Events (every coalesced sample, with time, position and pressure;
pen, touch or mouse) into the project folder, which is a user letter-set folder
(:mod:`dmpjoin.studio.project`), learns the set with
:func:`dmpjoin.handwriting.userset.learn_letters`, and writes text with it.

Needs the ``studio`` extra (Starlette and uvicorn).
"""

from __future__ import annotations

from .project import Project, ProjectError

__all__ = ["Project", "ProjectError", "serve"]


def serve(*args: object, **kwargs: object) -> int:
    """Run the studio (see :func:`dmpjoin.studio.app.serve`)."""
    from .app import serve as run

    return run(*args, **kwargs)  # type: ignore[arg-type]
