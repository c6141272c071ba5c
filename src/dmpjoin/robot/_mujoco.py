"""Lazy import of MuJoCo and diagnosis of its OpenGL back end.

MuJoCo chooses its OpenGL back end once, when it is first imported, from the environment
variable ``MUJOCO_GL``.  With ``MUJOCO_GL=osmesa`` but no OSMesa library, even the import
fails, so every entry point of :mod:`dmpjoin.robot` imports MuJoCo through
:func:`import_mujoco`, which turns those failures into
:class:`~dmpjoin.errors.MissingDependencyError` with the fix in the message.
"""

from __future__ import annotations

import math
import os
import sys
from collections.abc import Iterable
from types import ModuleType
from typing import Any

from dmpjoin.errors import InvalidParameterError, MissingDependencyError

#: What fixes a missing OpenGL back end, by value of ``MUJOCO_GL``.
GL_HELP = (
    "Headless rendering needs MUJOCO_GL set before mujoco is first imported: "
    "MUJOCO_GL=egl (Debian packages: apt-get install libegl1 libopengl0 libgl1-mesa-dri) "
    "or MUJOCO_GL=osmesa (Debian package: apt-get install libosmesa6); "
    "MUJOCO_GL=glfw needs a display (DISPLAY)."
)


def gl_backend() -> str:
    """Return the OpenGL back end MuJoCo uses, as named by ``MUJOCO_GL``.

    Returns
    -------
    str
        The lower-cased value of ``MUJOCO_GL``, or ``"glfw (default)"`` when it is unset.
    """
    value = os.environ.get("MUJOCO_GL", "").strip().lower()
    return value or "glfw (default)"


def set_default_gl() -> None:
    """Choose ``MUJOCO_GL=egl`` when it is unset, there is no display and MuJoCo is not loaded.

    Without a display the default back end (GLFW) cannot render at all, and EGL is the
    back end that works headless on a stock Debian machine.  An explicit ``MUJOCO_GL``
    is never overridden, and nothing changes once MuJoCo has been imported.
    """
    if "mujoco" in sys.modules or os.environ.get("MUJOCO_GL"):
        return
    if sys.platform.startswith("linux") and not (
        os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")
    ):
        os.environ["MUJOCO_GL"] = "egl"


def missing_gl_error(cause: BaseException) -> MissingDependencyError:
    """Build the error raised when no OpenGL context can be made.

    Parameters
    ----------
    cause : BaseException
        What MuJoCo or PyOpenGL raised.

    Returns
    -------
    MissingDependencyError
        Names the back end in use and the variable or Debian package that fixes it.
    """
    return MissingDependencyError(
        f"MuJoCo could not create an OpenGL context with MUJOCO_GL={gl_backend()} "
        f"({type(cause).__name__}: {cause}). {GL_HELP}"
    )


def import_mujoco() -> ModuleType:
    """Import and return :mod:`mujoco`.

    Returns
    -------
    module
        The :mod:`mujoco` package.

    Raises
    ------
    MissingDependencyError
        If MuJoCo is not installed (the message gives the pip command), or if importing
        it failed because the OpenGL back end chosen by ``MUJOCO_GL`` is missing.
    """
    set_default_gl()
    try:
        import mujoco
    except ModuleNotFoundError as error:
        if (error.name or "").split(".")[0] != "mujoco":
            raise missing_gl_error(error) from error
        raise MissingDependencyError(
            "the simulated robot needs MuJoCo: pip install 'dmpjoin[robot]'"
        ) from error
    except (ImportError, AttributeError, OSError, RuntimeError) as error:
        raise missing_gl_error(error) from error
    return mujoco


def compile_model(
    xml: str,
    timestep: float | None,
    *,
    joints: Iterable[str] = (),
    actuators: Iterable[str] = (),
    sites: Iterable[str] = (),
) -> Any:
    """Compile MJCF text into a :class:`mujoco.MjModel`, with ``timestep`` (seconds) in
    place of the file's, and check that it has the named joints, actuators and sites.

    Raises
    ------
    MissingDependencyError
        If MuJoCo is not installed.
    InvalidParameterError
        If ``timestep`` is not positive or a named joint, actuator or site is missing.
    """
    mujoco = import_mujoco()
    model = mujoco.MjModel.from_xml_string(xml)
    if timestep is not None:
        if not (math.isfinite(timestep) and timestep > 0):
            raise InvalidParameterError(f"timestep must be a positive number, got {timestep!r}")
        model.opt.timestep = timestep
    for what, kind, names in (
        ("joint", mujoco.mjtObj.mjOBJ_JOINT, joints),
        ("actuator", mujoco.mjtObj.mjOBJ_ACTUATOR, actuators),
        ("site", mujoco.mjtObj.mjOBJ_SITE, sites),
    ):
        for name in names:
            if mujoco.mj_name2id(model, kind, name) < 0:
                raise InvalidParameterError(f"robot model has no {what} named {name!r}")
    return model


def joint_addresses(model: Any, names: Iterable[str]) -> tuple[Any, Any]:
    """Where the named joints live in a MuJoCo model's state.

    Parameters
    ----------
    model : mujoco.MjModel
    names : iterable of str
        Joint names, in the order wanted.

    Returns
    -------
    qpos, dofs : arrays of int
        Each joint's index into ``data.qpos`` and into ``data.qvel`` (its degree of
        freedom), in the order of ``names``.
    """
    import numpy as np

    chosen = [model.joint(name) for name in names]
    return (
        np.array([int(j.qposadr[0]) for j in chosen], dtype=int),
        np.array([int(j.dofadr[0]) for j in chosen], dtype=int),
    )
