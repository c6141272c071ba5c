"""Online execution: push the movement mid-way and move the goal; it still converges.

Run: ``python examples/online_stepper.py``.
"""

from __future__ import annotations

import numpy as np

import dmpjoin

t = np.linspace(0.0, 1.5, 301)
y = np.c_[40 * t - 10 * np.sin(2 * np.pi * t / 1.5), 15 * np.sin(np.pi * t / 1.5)]
primitive = dmpjoin.fit(dmpjoin.Demonstration(t, y), dmpjoin.ModifiedDMP(n_kernels=30))

stepper = dmpjoin.Stepper(primitive, dt=0.002)
new_goal = primitive.goal + np.array([5.0, -8.0])
while stepper.t < primitive.duration + 1.0:
    if abs(stepper.t - 0.5) < stepper.dt / 2:
        stepper.y = stepper.y + np.array([0.0, 3.0])  # a 3 mm push
    if abs(stepper.t - 0.8) < stepper.dt / 2:
        stepper.set_goal(new_goal)  # the target moves
    stepper.step()
distance = np.linalg.norm(stepper.y - new_goal)
print(f"status {stepper.status}, distance to the new goal {distance:.2e} mm")
