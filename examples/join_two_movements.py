"""Learn two movements cut from one, join them, and compare with simple joining.

Run: ``python examples/join_two_movements.py`` (writes ``join_two_movements.png``).
"""

from __future__ import annotations

import numpy as np

import dmpjoin

t = np.linspace(0.0, 2.0, 401)
y = np.c_[30 * np.sin(np.pi * t) + 10 * t, 20 * np.cos(np.pi * t)]
demo = dmpjoin.Demonstration(t, y)
first, second = demo.split(200)

config = dmpjoin.ModifiedDMP(n_kernels=50)
joined = dmpjoin.join([dmpjoin.fit(first, config), dmpjoin.fit(second, config)])
overlap = joined.rollout()

# the baseline: original DMPs (decay and goal rates per second), run one after the other
original = dmpjoin.OriginalDMP(alpha_v=2.0, alpha_g=2.0, rate_unit="second")
simple = dmpjoin.join_simple([dmpjoin.fit(first, original), dmpjoin.fit(second, original)])

for name, trajectory in (("overlap", overlap), ("simple", simple)):
    deviation = dmpjoin.junction_deviation(demo, trajectory, trajectory.junction_times)
    print(
        f"{name:8s} junction: d_pos {deviation.d_pos[0]:.3e} mm, speed error "
        f"{deviation.d_vel[0]:.3e} mm/s (demonstration {deviation.target_speed[0]:.4g} mm/s)"
    )

try:
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib.figure import Figure

    figure = Figure(figsize=(9, 3.5))
    left, right = figure.subplots(1, 2)
    left.plot(y[:, 0], y[:, 1], "k", lw=3, alpha=0.3, label="demonstration")
    left.plot(overlap.y[:, 0], overlap.y[:, 1], label="join (overlap)")
    left.plot(simple.y[:, 0], simple.y[:, 1], "--", label="simple joining")
    left.set_aspect("equal")
    left.set_xlabel("x (mm)")
    left.set_ylabel("y (mm)")
    left.legend(fontsize=8)
    speed = np.linalg.norm(demo.velocity, axis=1)
    right.plot(t - t[0], speed, "k", lw=3, alpha=0.3, label="demonstration")
    right.plot(overlap.t, overlap.speed, label="join (overlap)")
    right.plot(simple.t, simple.speed, "--", label="simple joining")
    right.axvline(overlap.junction_times[0], color="grey", lw=0.8, label="junction")
    right.legend(fontsize=8)
    right.set_xlabel("t (s)")
    right.set_ylabel("speed (mm/s)")
    figure.tight_layout()
    figure.savefig("join_two_movements.png", dpi=120)
    print("wrote join_two_movements.png")
except ImportError:  # pragma: no cover
    pass
