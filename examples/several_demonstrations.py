"""Learn from several demonstrations: the mean primitive, its 95 % band, samples.

Six of the seven LASA demonstrations of the "Sshape" (``pip install 'dmpjoin[paper]'``)
give a distribution over primitives; it is conditioned on the seventh's start, goal and
duration and its band is drawn with that demonstration, which it did not see.

Run: ``python examples/several_demonstrations.py [output.png]`` (default
``several_demonstrations.png``; the README's figure is ``docs/band.png``).
"""

from __future__ import annotations

import sys

import numpy as np

import dmpjoin
from dmpjoin.datasets import LASA_N_DEMOS, lasa_shapes

demos = []
for k in range(LASA_N_DEMOS):
    name, t, y = next(shape for shape in lasa_shapes(k) if shape[0] == "Sshape")
    demos.append(dmpjoin.Demonstration(t, y))
train, held = demos[:6], demos[6]

config = dmpjoin.ModifiedDMP(n_kernels=50)
dist = dmpjoin.fit_distribution(train, config, shrinkage_target="banded")  # smooth samples
band = dist.band(0.95, start=held.y[0], goal=held.y[-1], duration=held.duration)
x = (held.t - held.t[0]) / held.duration
lower = np.stack([np.interp(x, band.t / band.t[-1], band.lower[:, j]) for j in range(2)], 1)
upper = np.stack([np.interp(x, band.t / band.t[-1], band.upper[:, j]) for j in range(2)], 1)
inside = np.mean(np.all((held.y >= lower) & (held.y <= upper), axis=1))
print(f"held-out demonstration inside the 95 % band at {100 * inside:.0f} % of its samples")
print(f"band width {np.mean(band.upper - band.lower):.2f} mm (mean over time and x, y)")
samples = [dist.sample(seed) for seed in range(3)]
joined = dmpjoin.join(samples)  # samples are ordinary primitives
print(f"three samples joined: {joined.n_segments} segments, {joined.duration:.2f} s")

try:
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib.figure import Figure

    figure = Figure(figsize=(9, 3.6))
    left, right = figure.subplots(1, 2)
    for demo in train:
        left.plot(demo.y[:, 0], demo.y[:, 1], color="0.6", lw=0.8)
    left.plot(held.y[:, 0], held.y[:, 1], "k", lw=1.6, label="held-out demonstration")
    left.plot(band.mean[:, 0], band.mean[:, 1], "C0", label="conditioned mean")
    for seed in range(5):
        roll = dist.condition(start=held.y[0], goal=held.y[-1]).sample(seed).rollout()
        left.plot(roll.y[:, 0], roll.y[:, 1], "C1", lw=0.6, alpha=0.7)
    left.set_aspect("equal")
    left.set_title("6 demonstrations (grey), 5 samples (orange)", fontsize=9)
    left.legend(fontsize=7)
    for j, label in enumerate("xy"):
        right.fill_between(band.t, band.lower[:, j], band.upper[:, j], alpha=0.25, color=f"C{j}")
        right.plot(band.t, band.mean[:, j], f"C{j}", label=f"{label}: mean and 95 % band")
        right.plot(held.t - held.t[0], held.y[:, j], "k", lw=1)
    right.set_xlabel("t (s)")
    right.set_ylabel("position (mm)")
    right.legend(fontsize=7)
    figure.tight_layout()
    given = [arg for arg in sys.argv[1:] if arg.endswith(".png")]
    output = given[0] if given else "several_demonstrations.png"
    figure.savefig(output, dpi=110)
    print(f"wrote {output}")
except ImportError:  # pragma: no cover
    pass
