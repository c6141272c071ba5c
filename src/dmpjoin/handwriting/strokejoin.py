"""Step 5 of :func:`~dmpjoin.handwriting.write`: a pen-down stroke's primitives retimed,
joined and rolled out, the rollout kept in a bounded memo (:data:`JOINED`) for the next
time the same stroke is met.
"""

from __future__ import annotations

import dataclasses
import hashlib

import numpy as np

from .._validation import FloatArray, as_float_array
from ..joining import join, join_simple
from ..primitive import Primitive, derived_from
from ..trajectory import Trajectory
from .cache import Memo
from .plan import Planned


def retimed(p: Primitive, tau: float) -> Primitive:
    """The primitive run ``tau`` times slower (velocities per second at the new tau).

    Only what changes is checked: the configuration (its own constructor checks ``tau``)
    and the velocities (finite); the rest is ``p``'s, checked when it was made."""
    if tau == 1.0:
        return p
    return derived_from(
        p,
        config=dataclasses.replace(p.config, tau=tau),
        start_velocity=as_float_array(p.start_velocity / tau, "start_velocity"),
        end_velocity=as_float_array(p.end_velocity / tau, "end_velocity"),
    )


def joined(item: Planned, tau: float, method: str, rate: float) -> Trajectory:
    """One pen-down stroke's primitives joined (``method``) and rolled out at ``rate`` Hz
    (set units).

    A stroke is kept in :data:`JOINED` by its content relative to its start
    (:func:`stroke_key`); a stroke met again, at any place of this text or of a later
    one, is its kept rollout moved there (the rollout is translation equivariant: only
    the first primitive is placed, :func:`~dmpjoin.joining.join` moves each next one to
    where the previous one ends), and at the same place it is the kept rollout itself.
    """
    origin = item.prims[0].start
    key = stroke_key(item, tau, method, rate)
    kept = JOINED.get(key)
    if kept is None:
        # read-only arrays (Trajectory freezes them), shared by every write that meets it
        kept = (origin, joined_rollout(item, tau, method, rate))
        JOINED.put(key, kept)
    place, traj = kept
    shift = origin - place
    if not shift.any():
        return traj
    return Trajectory(traj.t, traj.y + shift, traj.yd, traj.ydd, traj.junction_times)


#: Decimals (set units) of a stroke's relative goal function in its :data:`JOINED` key.
KEY_DECIMALS = 9
#: Joined strokes rolled out by recent writes, relative to their start (:func:`joined`).
JOINED: Memo[bytes, tuple[FloatArray, Trajectory]] = Memo(max_size=4096)


def stroke_key(item: Planned, tau: float, method: str, rate: float) -> bytes:
    """What a stroke's rollout depends on, the first primitive's place taken out: the
    primitives' gains and arrays, tau, the method and the rate (SHA-256 of their bytes).

    The first primitive's goal function relative to its start is taken to
    :data:`KEY_DECIMALS` decimals (set units): the same letter placed elsewhere differs
    there by rounding only, and a stroke so rounded is moved by less than that.
    """
    digest = hashlib.sha256(repr((method, rate, tau, item.joined)).encode())
    origin = item.prims[0].start
    for index, p in enumerate(item.prims):
        digest.update(repr(p.config).encode())
        starts, goals = p.segment_starts, p.segment_goals
        if index == 0:
            starts = np.round(starts - origin, KEY_DECIMALS)
            goals = np.round(goals - origin, KEY_DECIMALS)
        for array in (p.weights, p.centres, p.widths, p.segment_durations, starts, goals):
            digest.update(np.ascontiguousarray(array).tobytes())
        digest.update(np.ascontiguousarray(p.start_velocity).tobytes())
        digest.update(np.ascontiguousarray(p.end_velocity).tobytes())
    return digest.digest()


def joined_rollout(item: Planned, tau: float, method: str, rate: float) -> Trajectory:
    """A stroke's primitives timed, joined and rolled out (no memo)."""
    timed = [retimed(p, tau) for p in item.prims]
    dt = 1.0 / rate
    if not item.joined:
        return timed[0].rollout(dt=dt)
    if method == "overlap":
        return join(timed).rollout(dt=dt)
    return join_simple(timed, dt=dt)
