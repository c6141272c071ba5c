"""The linear response of the dynamics to the weights: ``y(W) = y_free + G W``.

Because the forcing term depends on time only and Eqs. 1–2 are linear, a rollout's
positions are affine in the weights: ``y_free`` is the response to the goal function and
the initial state, and column ``i`` of ``G`` is the response to kernel ``i``'s forcing
``v psi_i / sum psi``. Learning from one demonstration (:func:`dmpjoin.fit`), from several
(:mod:`dmpjoin.learning_multi`) and the distribution over primitives
(:mod:`dmpjoin.distribution`) all solve or condition on this response;
:class:`Response` is what :func:`least_squares` reads, :class:`LinearResponse` the
response of one primitive on a grid.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal, Protocol

import numpy as np

from . import dynamics
from ._validation import FloatArray
from .demonstration import Demonstration
from .dynamics import discretise
from .engine import padded_steps, run_recurrence
from .primitive import Config, Primitive, derived

__all__ = ["LinearResponse", "Response", "design_matrix", "least_squares"]

#: Relative singular-value cut-off of the least-squares solve: directions of the weight
#: space the demonstration cannot resolve (kernels whose gate or phase has vanished) are
#: left at zero instead of receiving huge, fragile weights.
RCOND = 1e-10
#: Estimated condition number of G^T G below which the normal equations are solved
#: directly (they lose about cond * eps of relative accuracy: at most 1e-8 here).
NORMAL_EQUATIONS_MAX_COND = 1e8


class Response(Protocol):
    """What :func:`least_squares` reads: ``y(W) = y_free + G W``, optionally velocities.

    Attributes
    ----------
    y_free : array of shape (n_samples, n_dims)
    gain_matrix : array of shape (n_samples, n_kernels)
    yd_free : array of shape (n_samples, n_dims) or None
    velocity_matrix : array of shape (n_samples, n_kernels) or None
        Needed only when velocities are fitted too.
    """

    @property
    def y_free(self) -> FloatArray: ...

    @property
    def gain_matrix(self) -> FloatArray: ...

    @property
    def yd_free(self) -> FloatArray | None: ...

    @property
    def velocity_matrix(self) -> FloatArray | None: ...


@dataclass(frozen=True)
class ResponseArrays:
    """A :class:`Response` from its arrays (one demonstration's, positions only)."""

    y_free: FloatArray
    gain_matrix: FloatArray
    yd_free: FloatArray | None = None
    velocity_matrix: FloatArray | None = None


def template(demo: Demonstration, cfg: Config, start_velocity: str) -> Primitive:
    """The primitive with zero weights: kernels, goal function and boundary values.

    Parameters
    ----------
    demo : Demonstration
    cfg : ModifiedDMP or OriginalDMP
        Rates per second (``config.per_second``).
    start_velocity : {"data", "zero"}
        The demonstration's start velocity, or rest.

    Returns
    -------
    Primitive
        Zero weights of shape (n_kernels, n_dims), the demonstration's duration at
        ``cfg.tau``, start, goal and boundary velocities.
    """
    base_duration = demo.duration / cfg.tau
    n = cfg.n_kernels
    centres, widths = cfg.signals.template_kernels(base_duration)
    assert demo.start_velocity is not None and demo.end_velocity is not None
    velocity = demo.start_velocity if start_velocity == "data" else np.zeros(demo.n_dims)
    # everything here comes from a validated demonstration and configuration
    return derived(
        config=cfg,
        weights=np.zeros((n, demo.n_dims)),
        centres=centres,
        widths=widths,
        segment_durations=np.array([base_duration]),
        segment_starts=demo.y[:1],
        segment_goals=demo.y[-1:],
        start_velocity=velocity,
        end_velocity=demo.end_velocity,
        dt=demo.dt,
        names=demo.names,
    )


class LinearResponse:
    """``y(W) = y_free + G W`` on the demonstration's grid (exactly the rollout).

    Attributes
    ----------
    template : Primitive
        The primitive with zero weights (kernels, goal function, boundary values).
    y_free : array of shape (n_samples, n_dims)
        Response to the goal function and the initial state.
    gain_matrix : array of shape (n_samples, n_kernels)
        Column i: the position response to kernel i's forcing ``v psi_i / sum psi``.
    yd_free : array of shape (n_samples, n_dims) or None
    velocity_matrix : array of shape (n_samples, n_kernels) or None
        The same for the velocities (units/s), when asked for.
    """

    def __init__(self, template: Primitive, t: FloatArray, velocity: bool = False) -> None:
        cfg = template.config
        beta_z = cfg.effective_beta_z
        disc = discretise(cfg.alpha_z, beta_z, cfg.tau, float(t[1] - t[0]), cfg.integrator)
        n_dims = template.n_dims
        # one pass of the recurrence for the free response (first n_dims rows) and every
        # kernel's response, a row each
        k = template.n_kernels
        # the recurrence's input, written in place: the goal's share, then the basis; the
        # positions come back in the same array (the inputs are read first)
        buffer = np.empty((n_dims + k, padded_steps(t.shape[0])))
        u = buffer[:, : t.shape[0]]
        r = template.goal_function(t)
        u[:n_dims] = dynamics.system_input(r, np.zeros(1), cfg.alpha_z, beta_z).T
        template.basis_rows(t, out=u[n_dims:])
        y0 = np.concatenate([template.start, np.zeros(k)])
        z0 = np.concatenate([cfg.tau * template.start_velocity, np.zeros(k)])
        y, z = run_recurrence(disc, y0, z0, u, velocity=velocity, out=buffer)
        self.template = template
        self.y_free, self.gain_matrix = y[:n_dims].T, y[n_dims:].T
        self.yd_free: FloatArray | None = None
        self.velocity_matrix: FloatArray | None = None
        if z is not None:  # ydot = z / tau
            self.yd_free, self.velocity_matrix = z[:n_dims].T / cfg.tau, z[n_dims:].T / cfg.tau

    def positions(self, weights: FloatArray) -> FloatArray:
        """``y_free + G W``, shape (n_samples, n_dims)."""
        return np.asarray(self.y_free + self.gain_matrix @ weights)


def design_matrix(
    demo: Demonstration,
    config: Config,
    *,
    start_velocity: Literal["data", "zero"] = "data",
    velocity: bool = False,
) -> LinearResponse:
    """The response of the dynamics to the kernel basis on the demonstration's grid.

    Parameters
    ----------
    demo : Demonstration
    config : ModifiedDMP or OriginalDMP
        Rates in any unit (converted with the demonstration's sample interval).
    start_velocity : {"data", "zero"}, default="data"
    velocity : bool, default=False
        Also the velocity responses.

    Returns
    -------
    LinearResponse
        ``y(W) = y_free + G W``: what every fitting method solves or iterates on.
    """
    cfg = config.per_second(demo.dt, demo.duration / config.tau)
    zero = template(demo, cfg, start_velocity)
    return LinearResponse(zero, demo.t - demo.t[0], velocity=velocity)


def least_squares(
    system: Response,
    target: FloatArray,
    ridge: float,
    target_velocity: FloatArray | None = None,
    velocity_scale: float = 0.0,
) -> FloatArray:
    """Least squares of the positions, and optionally the velocities, through the response.

    Parameters
    ----------
    system : Response
        ``y(W) = y_free + G W`` (and the velocities, when ``target_velocity`` is given).
    target : array of shape (n_samples, n_dims)
    ridge : float
    target_velocity : array of shape (n_samples, n_dims), optional
    velocity_scale : float, default=0.0

    Returns
    -------
    array of shape (n_kernels, n_dims)
        The weights.

    Notes
    -----

    Minimises ``||G W - (target - y_free)||^2 + s^2 ||G_v W - (target_velocity - yd_free)||^2
    + ridge * mean(diag(N)) ||W||^2`` (``s = velocity_scale`` seconds turns velocity errors
    into position units; ``N`` the normal matrix). Solved by Cholesky on the normal
    equations when they are well conditioned (the modified DMP's overlapping kernels: fast
    and accurate), else by a rank-revealing QR with the relative cut-off ``RCOND``.
    """
    g = system.gain_matrix
    rhs = target - system.y_free
    if target_velocity is not None and velocity_scale > 0:
        assert system.velocity_matrix is not None and system.yd_free is not None
        g = np.concatenate([g, velocity_scale * system.velocity_matrix])
        velocity_rhs = velocity_scale * (target_velocity - system.yd_free)
        rhs = np.concatenate([rhs, velocity_rhs])
    from scipy import linalg  # only fitting needs it (import dmpjoin stays light)

    normal = g.T @ g
    if ridge > 0:
        normal[np.diag_indices_from(normal)] += ridge * float(np.mean(np.diag(normal)))
    try:
        factor = linalg.cho_factor(normal, check_finite=False)
    except linalg.LinAlgError:
        factor = None
    if factor is not None:
        diagonal = np.abs(np.diag(factor[0]))
        # (max L_ii / min L_ii)^2 bounds cond(G^T G) from below and tracks it closely
        if (
            diagonal.min() > 0
            and (diagonal.max() / diagonal.min()) ** 2 < NORMAL_EQUATIONS_MAX_COND
        ):
            return np.asarray(linalg.cho_solve(factor, g.T @ rhs, check_finite=False))
    if ridge > 0:
        return np.asarray(np.linalg.solve(normal, g.T @ rhs))
    weights, *_ = linalg.lstsq(g, rhs, cond=RCOND, lapack_driver="gelsy", check_finite=False)
    return np.asarray(weights)
