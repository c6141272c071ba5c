"""dmpjoin: learn movements as modified dynamic movement primitives and join them smoothly.

Implements Kulvicius, Ning, Tamosiunaite and Wörgötter, "Modified dynamic movement
primitives for joining movement sequences" (ICRA 2011): the modified DMP (piecewise-linear
goal, sigmoidal gate, time-indexed kernels), learning, joining by overlapping kernels,
and handwriting as its showcase.

Notation (paper symbol ↔ name here)
------------------------------------
========================  ======================================================
paper                     dmpjoin
========================  ======================================================
y, ẏ, ÿ                   ``Trajectory.y``, ``.yd``, ``.ydd``
z                         scaled velocity ``tau * yd`` (internal state)
τ                         ``tau``
α_z, β_z                  ``alpha_z``, ``beta_z``
s, g                      ``start``, ``goal``
T (T')                    ``duration`` (of a joined primitive: sum of segments)
r (Eqs. 3, 7, 20)         ``Primitive.goal_function``
v (Eqs. 4, 8)             ``Primitive.gate``
α_v^s                     ``ModifiedDMP.gate_steepness``
α_v^e, α_g                ``OriginalDMP.alpha_v``, ``OriginalDMP.alpha_g``
ψ_i, c_i, σ_i, h_i        ``Primitive.kernel_matrix`` (``kernels.normalised_kernels``),
                          ``centres``, ``widths``
w_i                       ``Primitive.weights``
α_w                       ``ModifiedDMP.alpha_w``
n, m                      ``n_kernels``, ``Primitive.n_segments``
μ, L                      ``learning_rate``, ``n_iter``
γ                         the demonstration (target)
d_pos, d_vel (12–14)      ``junction_deviation``
========================  ======================================================

``dmpjoin.__all__`` is what a user calls: the values, learning, joining, files, and the
errors worth catching (their subclasses are in :mod:`dmpjoin.errors`). The applications
are packages of their own: ``dmpjoin.handwriting``, ``dmpjoin.render``, ``dmpjoin.robot``,
``dmpjoin.studio``, ``dmpjoin.paper``.

docs/concepts.md indexes every equation to the one function that writes it; the
recurrence of Eqs. 1–2 runs in ``dmpjoin.engine.run_recurrence``.
"""

from __future__ import annotations

from .demonstration import Demonstration, read_demonstration
from .distribution import PrimitiveDistribution
from .errors import (
    DivergenceWarning,
    DmpjoinError,
    FileFormatError,
    InvalidDemonstrationError,
    InvalidParameterError,
    ResourceLimitError,
)
from .io import load, save
from .joining import join, join_simple
from .learning import fit
from .learning_distribution import fit_distribution
from .metrics import junction_deviation
from .primitive import ModifiedDMP, OriginalDMP, Primitive
from .stepper import Stepper
from .trajectory import Trajectory

__version__ = "0.1.0"

__all__ = [
    "Demonstration",
    "DivergenceWarning",
    "DmpjoinError",
    "FileFormatError",
    "InvalidDemonstrationError",
    "InvalidParameterError",
    "ModifiedDMP",
    "OriginalDMP",
    "Primitive",
    "PrimitiveDistribution",
    "ResourceLimitError",
    "Stepper",
    "Trajectory",
    "fit",
    "fit_distribution",
    "join",
    "join_simple",
    "junction_deviation",
    "load",
    "read_demonstration",
    "save",
]
