"""Steppers of orientation and pose primitives, and coupling terms (obstacle avoidance)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import reference
from dmpjoin import Demonstration, ModifiedDMP, _native, fit, join
from dmpjoin.errors import InvalidParameterError, ShapeMismatchError
from dmpjoin.pose import (
    ObstacleAvoidance,
    OrientationStepper,
    PoseDemonstration,
    PoseStepper,
    coupled_pose_rollout,
    coupled_rollout,
    fit_orientation,
    fit_pose,
)
from dmpjoin.pose import quaternion as quat
from test_pose import orientation_demo

PROPERTY = settings(max_examples=15, deadline=None, derandomize=True)
#: How far each engine's rollout may round from the Stepper's step-by-step loop (orientation
#: rad, ω rad/s, ω̇ rad/s²), 10x what was measured over tau 0.5-2 and both integrators.
#: The compiled engine runs the same sequential recurrence as the Stepper: 3e-16 rad,
#: 1e-15 rad/s, 9e-14 rad/s². The numpy engine regroups it (blocks of steps advanced by
#: powers of the step matrix, a scan across blocks): 1.3e-12 rad, 2.2e-11 rad/s,
#: 4.6e-9 rad/s² over 100-400 steps, so its bound cannot go back to 1e-12 rad.
ROUNDING = {"compiled": (1e-14, 1e-14, 1e-12), "numpy": (1e-11, 2e-10, 5e-8)}


@pytest.fixture(scope="module")
def orientation():
    return fit_orientation(orientation_demo(1.0, 2), ModifiedDMP(n_kernels=20))


def line_demo(n_dims: int = 2, duration: float = 1.0) -> Demonstration:
    """A straight movement from 0 to 1 along x with a slight bend (mm)."""
    t = np.linspace(0, duration, round(duration / 0.005) + 1)
    s = t / duration
    y = np.zeros((t.shape[0], n_dims))
    y[:, 0] = s
    y[:, 1] = 0.05 * np.sin(np.pi * s)
    return Demonstration(t, y)


# ---------------------------------------------------------------------------- steppers
@PROPERTY
@given(st.floats(0.5, 2.0), st.sampled_from(["exact", "euler"]))
def test_orientation_stepper_agrees_with_rollout(tau, integrator):
    p = fit_orientation(orientation_demo(0.8, 1), ModifiedDMP(n_kernels=12))
    trajectory = p.rollout(dt=0.004, tau=tau, integrator=integrator)
    stepper = OrientationStepper(p, float(trajectory.t[1]), tau=tau, integrator=integrator)
    q, omega, omegad = [], [], []
    for _ in range(trajectory.n_steps):
        q.append(stepper.q)
        omega.append(stepper.omega)
        omegad.append(stepper.omegad)
        stepper.step()
    angle, rate, accel = ROUNDING[_native.resolve(None)]
    assert quat.angle_between(np.array(q), trajectory.q).max() < angle
    assert np.allclose(omega, trajectory.omega, rtol=0.0, atol=rate)
    assert np.allclose(omegad, trajectory.omegad, rtol=0.0, atol=accel)


def test_orientation_stepper_perturbation_and_new_goal(orientation):
    stepper = OrientationStepper(orientation)
    for _ in range(50):
        stepper.step()
    pushed = quat.multiply(quat.exp(np.array([0.1, 0.0, 0.0])), stepper.q)
    omega = stepper.omega
    stepper.q = pushed
    assert quat.angle_between(stepper.q, pushed) < 1e-14
    assert np.allclose(stepper.omega, omega, atol=1e-12)
    stepper.omega = [0.0, 1.0, 0.0]
    assert np.allclose(stepper.omega, [0.0, 1.0, 0.0], atol=1e-12)
    goal = quat.multiply(quat.exp(np.array([0.0, 0.0, 0.4])), orientation.goal)
    stepper.set_goal(goal)
    assert quat.angle_between(stepper.goal, goal) < 1e-12
    while stepper.t < orientation.duration + 1.5:
        assert stepper.step() is None
    assert stepper.status == "finished"
    assert quat.angle_between(stepper.q, goal) < 1e-6


def test_pose_stepper_agrees_with_rollout():
    demo = orientation_demo(1.0, 4)
    t = demo.t
    pose = fit_pose(PoseDemonstration(t, np.c_[t, t**2, np.sin(t)], demo.q), ModifiedDMP())
    trajectory = pose.rollout()
    stepper = PoseStepper(pose)
    for k in range(trajectory.n_steps):
        assert np.allclose(stepper.y, trajectory.y[k], atol=1e-12)
        assert quat.angle_between(stepper.q, trajectory.q[k]) < ROUNDING[_native.resolve(None)][0]
        stepper.step()
    goal = (np.array([2.0, 1.0, 0.0]), pose.goal[1])
    stepper.set_goal(goal)
    assert np.allclose(stepper.position.goal, goal[0])


# ---------------------------------------------------------------------------- coupling
def test_zero_coupling_is_the_rollout():
    p = fit(line_demo())
    coupled = coupled_rollout(p, lambda t, y, yd: np.zeros(2), extra_time=0.2)
    plain = p.rollout(extra_time=0.2)
    assert np.array_equal(coupled.t, plain.t)
    assert np.allclose(coupled.y, plain.y, atol=1e-12)
    assert np.allclose(coupled.ydd, plain.ydd, atol=1e-8)


def test_constant_coupling_is_a_shifted_goal():
    # a constant C adds C / (alpha_z beta_z) to the goal function, so y - shift follows the
    # uncoupled system from start - shift: it converges to goal + shift, exactly (held input)
    p = fit(line_demo())
    c = np.array([30.0, -12.0])
    shift = c / (p.config.alpha_z * p.config.effective_beta_z)
    coupled = coupled_rollout(p, lambda t, y, yd: c, extra_time=2.0)
    assert np.allclose(coupled.y[-1], p.goal + shift, atol=1e-9)


@PROPERTY
@given(st.integers(0, 2**31 - 1), st.floats(0.5, 2.0), st.sampled_from(["exact", "euler"]))
def test_coupled_rollout_matches_the_reference(seed, tau, integrator):
    rng = np.random.default_rng(seed)
    p = fit(line_demo(3), ModifiedDMP(n_kernels=10, integrator=integrator))
    obstacle = ObstacleAvoidance(rng.uniform([0.2, -0.1, -0.1], [0.8, 0.1, 0.1]))
    drift = rng.normal(size=3)

    def coupling(t, y, yd):
        return obstacle(t, y, yd) + drift * math.sin(3 * t) - 5.0 * y

    trajectory = coupled_rollout(p, coupling, dt=0.004, tau=tau)
    z0 = p.initial_velocity(None, tau)
    y, yd = reference.coupled_rollout(p, trajectory.t, tau, z0, coupling, integrator)
    assert np.allclose(trajectory.y, y, atol=1e-10)
    assert np.allclose(trajectory.yd, yd, atol=1e-8)


def test_user_coupling_sees_time_and_state():
    p = fit(line_demo())
    seen = []

    def spring(t, y, yd):
        seen.append((t, y.copy(), yd.copy()))
        return -50.0 * yd

    trajectory = coupled_rollout(p, spring)
    # at each sample ydd reads the term, then step() adds it: both at the sample's time
    times = [entry[0] for entry in seen]
    assert times[:6] == pytest.approx(list(np.repeat(trajectory.t[:3], 2)))
    assert np.allclose(seen[0][1], p.start) and np.allclose(seen[2][1], trajectory.y[1])
    damped, free = (np.linalg.norm(tr.yd, axis=1).max() for tr in (trajectory, p.rollout()))
    assert damped < free


def hoffmann_reference(y, yd, obstacle, gamma, beta):
    """The steering-angle term written out for one obstacle in 3-D (plain)."""
    d = obstacle - y
    r = np.cross(d, yd)
    if np.linalg.norm(r) == 0 or np.linalg.norm(yd) == 0:
        return np.zeros(3)
    axis = r / np.linalg.norm(r)
    # Rodrigues: rotate yd by 90 deg about axis
    rotated = yd * math.cos(math.pi / 2) + np.cross(axis, yd) * math.sin(math.pi / 2)
    rotated += axis * np.dot(axis, yd) * (1 - math.cos(math.pi / 2))
    phi = math.acos(np.dot(d, yd) / (np.linalg.norm(d) * np.linalg.norm(yd)))
    return gamma * rotated * phi * math.exp(-beta * phi)


def test_obstacle_term_matches_the_written_out_form():
    rng = np.random.default_rng(5)
    term = ObstacleAvoidance(np.array([[0.5, 0.1, 0.0], [0.2, -0.3, 0.4]]), gamma=700.0)
    for _ in range(20):
        y, yd = rng.normal(size=3), rng.normal(size=3)
        expected = sum(hoffmann_reference(y, yd, o, 700.0, term.beta) for o in term.obstacles)
        assert np.allclose(term(0.0, y, yd), expected, atol=1e-12)
    planar = ObstacleAvoidance([0.5, 0.1])
    y, yd = np.array([0.0, 0.0]), np.array([1.0, 0.05])
    flat = hoffmann_reference(
        np.r_[y, 0], np.r_[yd, 0], np.array([0.5, 0.1, 0.0]), 1000.0, planar.beta
    )
    assert np.allclose(planar(0.0, y, yd), flat[:2])
    assert np.allclose(planar(0.0, y, np.zeros(2)), 0.0)


@pytest.mark.parametrize("n_dims", [2, 3])
def test_obstacle_avoidance_steers_around_and_reaches_the_goal(n_dims):
    p = fit(line_demo(n_dims))
    obstacle = np.zeros(n_dims)
    obstacle[0], obstacle[1] = 0.5, 0.03  # on the path (its bend peaks at 0.05)
    plain = p.rollout(extra_time=1.5)
    avoided = coupled_rollout(p, ObstacleAvoidance(obstacle), extra_time=1.5)
    clearance = lambda tr: np.linalg.norm(tr.y - obstacle, axis=1).min()  # noqa: E731
    assert clearance(plain) < 0.03
    assert clearance(avoided) > 2 * clearance(plain)
    assert np.allclose(avoided.y[-1], p.goal, atol=1e-3)


def test_joined_primitives_take_coupling():
    demo = line_demo(2, 2.0)
    first, second = (fit(half, ModifiedDMP(n_kernels=15)) for half in demo.split(200))
    joined = join([first, second])
    obstacle = ObstacleAvoidance([1.0, 0.04])
    trajectory = coupled_rollout(joined, obstacle, dt=0.001)
    assert np.allclose(trajectory.junction_times, joined.junction_times)
    k = int(np.searchsorted(trajectory.t, joined.junction_times[0]))
    steps = np.linalg.norm(np.diff(trajectory.yd, axis=0), axis=1)
    assert steps[k - 1 : k + 1].max() < 2 * np.median(steps[k - 20 : k + 20]) + 1e-9
    assert np.linalg.norm(trajectory.y - [1.0, 0.04], axis=1).min() > 0.02


@PROPERTY
@given(st.integers(0, 2**31 - 1), st.floats(0.5, 2.0), st.sampled_from(["exact", "euler"]))
def test_joined_coupled_rollout_matches_the_reference(seed, tau, integrator):
    # Joining and coupling together: the joined primitive's piecewise goal and forcing
    # (Eqs. 15-20) with the coupling term held over each step, as the reference writes it.
    rng = np.random.default_rng(seed)
    demo = line_demo(2, 2.0)
    config = ModifiedDMP(n_kernels=12, integrator=integrator)
    joined = join([fit(half, config) for half in demo.split(200)])
    obstacle = ObstacleAvoidance(rng.uniform([0.6, -0.02], [1.4, 0.06]))
    trajectory = coupled_rollout(joined, obstacle, dt=0.004, tau=tau)
    z0 = joined.initial_velocity(None, tau)
    y, yd = reference.coupled_rollout(joined, trajectory.t, tau, z0, obstacle, integrator)
    assert np.allclose(trajectory.y, y, atol=1e-10)
    assert np.allclose(trajectory.yd, yd, atol=1e-8)
    assert np.allclose(trajectory.junction_times, joined.junction_times * tau / config.tau)


def test_coupled_pose_rollout():
    demo = orientation_demo(1.0, 4)
    t = demo.t
    pose = fit_pose(PoseDemonstration(t, np.c_[t, 0.1 * np.sin(3 * t), 0 * t], demo.q))
    plain = pose.rollout(extra_time=0.3)
    same = coupled_pose_rollout(pose, lambda t, y, yd: np.zeros(3), extra_time=0.3)
    assert np.array_equal(same.t, plain.t) and np.array_equal(same.q, plain.q)
    assert np.allclose(same.y, plain.y, atol=1e-12)
    obstacle = ObstacleAvoidance(plain.y[100])
    avoided = coupled_pose_rollout(pose, obstacle, extra_time=0.3)
    assert np.allclose(avoided.y, coupled_rollout(pose.position, obstacle, extra_time=0.3).y)
    assert np.array_equal(avoided.q, plain.q)  # the orientation runs open loop
    assert np.linalg.norm(avoided.y - plain.y[100], axis=1).min() > 1e-3
    with pytest.raises(TypeError, match="PosePrimitive"):
        coupled_pose_rollout(pose.position, obstacle)  # type: ignore[arg-type]


def test_coupling_errors():
    with pytest.raises(ShapeMismatchError, match="n_obstacles"):
        ObstacleAvoidance(np.zeros((2, 4)))
    with pytest.raises(ShapeMismatchError, match="3-D"):
        ObstacleAvoidance(np.zeros(3))(0.0, np.zeros(2), np.zeros(2))
    p = fit(line_demo())
    with pytest.raises(InvalidParameterError, match="diverged"):
        coupled_rollout(p, lambda t, y, yd: np.full(2, np.inf))
    with pytest.raises(TypeError, match="Primitive"):
        coupled_rollout("p", lambda t, y, yd: 0.0)  # type: ignore[arg-type]
