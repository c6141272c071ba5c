"""Tests of the 7-joint arm (dmpjoin.robot: Panda model, mink IK, torque control, surfaces).

Targets are issue 19's: tracking while the pen is down mean <= 0.2 mm and max <= 1 mm,
pen orientation within 1 degree of its primitive, joint velocities and torques within
Franka's published limits; IK within 0.05 mm and 1 degree of a reachable pose.
"""

from __future__ import annotations

import functools
import json
import os
import sys
from dataclasses import replace

os.environ.setdefault("MUJOCO_GL", "egl")

import numpy as np
import pytest

mujoco = pytest.importorskip("mujoco")
pytest.importorskip("mink")

from dmpjoin.errors import MissingDependencyError  # noqa: E402
from dmpjoin.robot import cursive_loops, write_robot_outputs  # noqa: E402
from dmpjoin.robot.errors import LimitsExceededError, UnreachableError  # noqa: E402
from dmpjoin.robot.panda import (  # noqa: E402
    JOINT_RANGES,
    TIP_SITE,
    TORQUE_LIMITS,
    VELOCITY_LIMITS,
    load_panda,
    panda_xml,
)
from dmpjoin.robot.panda_sim import simulate_panda  # noqa: E402
from dmpjoin.robot.pen_hold import (  # noqa: E402
    PenHold,
    default_hold,
    nominal_orientation,
    pen_orientations,
    quaternion_angle,
)
from dmpjoin.robot.pen_ik import PenIK  # noqa: E402
from dmpjoin.robot.run import PANDA_CONTACT_FORCE_BAND_N, RobotRun  # noqa: E402
from dmpjoin.robot.surfaces import make_surface  # noqa: E402


def test_model_carries_the_published_limits() -> None:
    model = load_panda()
    names = [f"joint{i}" for i in range(1, 8)]
    ranges = np.array([model.joint(name).range for name in names])
    np.testing.assert_allclose(ranges, JOINT_RANGES)
    ctrl = np.array([model.actuator(name).ctrlrange[1] for name in names])
    np.testing.assert_allclose(ctrl, TORQUE_LIMITS)
    np.testing.assert_allclose(VELOCITY_LIMITS, [2.175] * 4 + [2.61] * 3)
    # Franka's DH chain at q = 0: flange 0.088 m forward, 0.333 + 0.316 + 0.384 - 0.107 high.
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    flange = data.body("pen").xpos
    np.testing.assert_allclose(flange, [0.088, 0.0, 0.333 + 0.316 + 0.384 - 0.107], atol=1e-9)


def _site_pose(model: object, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    data = mujoco.MjData(model)
    data.qpos[:7] = q
    mujoco.mj_forward(model, data)
    quat = np.zeros(4)
    mujoco.mju_mat2Quat(quat, data.site(TIP_SITE).xmat)
    return data.site(TIP_SITE).xpos.copy(), quat


@pytest.mark.parametrize("kind", ["table", "whiteboard"])
def test_ik_reaches_random_reachable_pen_poses(kind: str) -> None:
    surface = make_surface(kind)
    model = load_panda(panda_xml(surface))
    from dmpjoin.robot.panda import HOME_Q, HOME_Q_WHITEBOARD

    ik = PenIK(model, posture=HOME_Q_WHITEBOARD if kind == "whiteboard" else HOME_Q)
    rng = np.random.default_rng(7)
    for _ in range(6):
        uv = rng.uniform([-80.0, -60.0], [80.0, 60.0])
        hold = PenHold(tilt_deg=rng.uniform(25.0, 35.0), lean_deg=rng.uniform(10.0, 40.0))
        target = surface.to_world_m(uv[None, :], rng.uniform(1.0, 10.0))[0]
        quat = nominal_orientation(surface.frame, hold)
        q = ik.solve(target, quat)
        assert np.all(q >= JOINT_RANGES[:, 0] - 1e-9) and np.all(q <= JOINT_RANGES[:, 1] + 1e-9)
        position, reached = _site_pose(model, q)  # independent forward kinematics
        assert np.linalg.norm(position - target) <= 0.05e-3
        assert np.degrees(quaternion_angle(reached, quat)) <= 1.0


def test_ik_unreachable_pose_raises() -> None:
    model = load_panda()
    ik = PenIK(model)
    quat = nominal_orientation(make_surface("table").frame)
    with pytest.raises(UnreachableError, match="cannot reach the pose"):
        ik.solve(np.array([1.5, 0.0, 0.0]), quat, max_iter=100)


def test_surface_outside_the_workspace_is_refused_before_simulating() -> None:
    t, xy, pen = cursive_loops(n_words=1, loops_per_word=1, word_width_mm=8.0)
    far = make_surface("table", centre_mm=(1500.0, 0.0, 0.0))
    with pytest.raises(UnreachableError, match=r"outside the arm's workspace.*--surface-at"):
        simulate_panda(t, xy, pen, surface=far)


def test_text_too_large_is_refused() -> None:
    t, xy, pen = cursive_loops(n_words=1, loops_per_word=1, word_width_mm=8.0)
    with pytest.raises(UnreachableError, match="does not fit within reach"):
        simulate_panda(t, xy, pen, size_mm=1000.0)


def test_writing_too_fast_for_the_published_limits_is_refused_before_simulating() -> None:
    t, xy, pen = cursive_loops(
        n_words=1, loops_per_word=4, word_width_mm=60.0, loop_height_mm=20.0, speed_mm_s=900.0
    )
    with pytest.raises(UnreachableError, match=r"write slower \(--speed\)") as caught:
        simulate_panda(t, xy, pen)
    # the refusal says, per joint, what the reference would need
    error = caught.value
    assert isinstance(error, LimitsExceededError)
    assert len(error.velocity_fraction) == len(error.torque_fraction) == 7
    assert max(max(error.velocity_fraction), max(error.torque_fraction)) > 1.0
    # and what makes up the peak torque: its parts add up to it
    from dmpjoin.robot.torque_budget import SUMMED

    parts = error.torque_parts
    assert abs(parts["total"]) == pytest.approx(max(error.torque_fraction), rel=1e-9)
    assert sum(parts[name] for name in SUMMED) == pytest.approx(parts["total"], abs=1e-9)
    assert 1 <= parts["joint"] <= 7


@functools.cache
def _short_run(kind: str, speed: float) -> RobotRun:
    """Two one-loop words with a pen lift between: about 2 s simulated."""
    t, xy, pen = cursive_loops(
        n_words=2, loops_per_word=1, word_width_mm=8.0, speed_mm_s=50.0 * speed, gap_s=0.25
    )
    return simulate_panda(t, xy, pen, surface=kind)


@pytest.fixture(
    scope="module",
    params=[("table", 1.0), ("whiteboard", 1.0), ("table", 2.0), ("whiteboard", 2.0)],
    ids=lambda p: f"{p[0]}-{p[1]:g}x",
)
def panda_run(request: pytest.FixtureRequest) -> RobotRun:
    return _short_run(*request.param)


@pytest.fixture(scope="module")
def table_run() -> RobotRun:
    return _short_run("table", 1.0)


def test_short_simulation_meets_the_targets_and_the_limits(panda_run: RobotRun) -> None:
    run = panda_run
    assert run.arm == "panda" and run.q.shape[1] == 7
    assert run.settings.control_rate_hz >= 1000
    summary = run.tracking_summary()
    assert summary["mean_error_mm"] <= 0.2
    assert summary["max_error_mm"] <= 1.0
    assert run.ink_coverage >= 0.99
    assert len(run.ink_strokes_mm()) >= len(run.pen_down_times)
    # The sprung pen (1.5 N preload, pressed 0.3 mm) keeps the force in a band while writing.
    _assert_within_limits_and_force_band(run)


def _assert_within_limits_and_force_band(run: RobotRun) -> None:
    """Franka's velocity and torque limits, the pen within 1° of its primitive, and the
    contact force in its band while writing."""
    limits = run.limits_summary()
    assert limits["peak_velocity_fraction"] <= 1.0
    assert limits["peak_torque_fraction"] <= 1.0
    assert limits["orientation_error_deg"]["max"] <= 1.0
    force = limits["contact_force_n"]
    low, high = PANDA_CONTACT_FORCE_BAND_N
    assert force["in_band"] and low <= force["min"] and force["max"] <= high


def test_the_pen_never_hops_while_writing_a_word() -> None:
    # At 0.2 mm of press the pen let go of the table for a millisecond twice on "dmp" (the
    # contact force fell to 0 N mid-stroke); pressed 0.3 mm it stays in the band.
    from dmpjoin.handwriting import write

    hw = write("dmp", None, "overlap")
    t, xy, pen = hw.timed_path()
    junctions = np.concatenate([s.junction_times for s in hw.strokes])
    run = simulate_panda(t, xy, pen, surface="table", segment_times=junctions)
    force = run.limits_summary()["contact_force_n"]
    low, high = PANDA_CONTACT_FORCE_BAND_N
    assert force["in_band"] and low <= force["min"] and force["max"] <= high
    assert run.tracking_summary()["meets_targets"]


def test_pen_orientation_is_smooth_through_junctions_and_lifts(panda_run: RobotRun) -> None:
    # The reference the arm follows is the joined primitive; its angular rate has no jumps.
    # With the pen at a fixed angle (no pivot) its rate changes by at most 2 % of its median
    # per sample.
    from dmpjoin.robot.pen_pose import orientation_reference

    run = panda_run
    hold = replace(default_hold(run.surface.kind), pivot_mm=None)
    q, _ = orientation_reference(run.t, run.tip_ref_mm, run.pen_ref, run.surface.frame, hold, None)
    rate = quaternion_angle(q[1:], q[:-1]) / np.diff(run.t)
    jumps = np.abs(np.diff(rate))
    assert np.max(jumps) <= 0.02 * max(float(np.median(rate)), 1e-3) + 1e-3


def test_pivoting_pen_turns_without_jumps(panda_run: RobotRun) -> None:
    # The default hold turns the pen about its pivot with every loop, so its angular
    # velocity changes from sample to sample by its angular acceleration; a jump (at a
    # junction or a pen lift) would stand out from the change at the samples either side.
    from scipy.spatial.transform import Rotation

    from dmpjoin.robot.pen_pose import orientation_reference

    run = panda_run
    hold = default_hold(run.surface.kind)
    q, _ = orientation_reference(run.t, run.tip_ref_mm, run.pen_ref, run.surface.frame, hold, None)
    turns = Rotation.from_quat(q[:, [1, 2, 3, 0]])
    omega = (turns[1:] * turns[:-1].inv()).as_rotvec() / np.diff(run.t)[:, None]
    steps = np.diff(omega, axis=0)
    bumps = np.linalg.norm(steps[1:-1] - 0.5 * (steps[:-2] + steps[2:]), axis=1)
    median = float(np.median(np.linalg.norm(omega, axis=1)))
    assert np.max(bumps) <= 0.02 * max(median, 1e-3) + 1e-3
    # and the pivot does turn it: more than the fixed hold's rule alone
    fixed, _ = orientation_reference(
        run.t, run.tip_ref_mm, run.pen_ref, run.surface.frame, replace(hold, pivot_mm=None), None
    )
    assert np.degrees(quaternion_angle(q, fixed)).max() > 0.1


def test_tracking_json_has_the_arm_fields(table_run: RobotRun, tmp_path: object) -> None:
    out = tmp_path / "robot"  # type: ignore[operator]
    paths = write_robot_outputs(table_run, out, frames=False, gif=False, mp4=False)
    report = json.loads(paths["tracking"].read_text())
    assert report["arm"] == "panda" and report["n_joints"] == 7
    assert report["surface"]["kind"] == table_run.surface.kind
    for key in ("peak_velocity_fraction", "peak_torque_fraction"):
        assert 0.0 < report[key] <= 1.0
    assert set(report["contact_force_n"]) == {"mean", "min", "max", "band", "in_band"}
    assert report["orientation_error_deg"]["max"] <= 1.0


def test_missing_mink_is_reported(monkeypatch: pytest.MonkeyPatch) -> None:
    from dmpjoin.robot.pen_ik import import_mink

    monkeypatch.setitem(sys.modules, "mink", None)
    with pytest.raises(MissingDependencyError, match=r"pip install 'dmpjoin\[robot\]'"):
        import_mink()


def test_headless_rendering_of_the_arm(table_run: RobotRun, tmp_path: object) -> None:
    from dmpjoin.robot.render import FrameRenderer

    try:
        renderer = FrameRenderer(table_run, width=160, height=120)
    except MissingDependencyError as error:
        pytest.skip(f"no working OpenGL back end for headless rendering: {error}")
    with renderer:
        last = renderer.render(table_run.n_samples - 1)
    assert last.shape == (120, 160, 3)
    r, g, b = (last[..., i].astype(int) for i in range(3))
    assert int(np.count_nonzero((b > 120) & (b > 2.5 * g) & (b > 2.5 * r))) > 30


def test_arm_outputs_with_pictures_mp4_and_the_joining_figure(
    table_run: RobotRun, tmp_path: object
) -> None:
    import imageio.v3 as iio

    from dmpjoin.robot.media import save_joining_figure
    from dmpjoin.robot.render import FrameRenderer

    try:
        FrameRenderer(table_run, width=32, height=32).close()
    except MissingDependencyError as error:
        pytest.skip(f"no working OpenGL back end for headless rendering: {error}")
    out = tmp_path / "arm"  # type: ignore[operator]
    paths = write_robot_outputs(
        table_run, out, width=160, height=120, fps=4.0, png_every_s=1.0, progress=False
    )
    assert {"gif", "mp4", "frames", "overview", "ink_top"} <= set(paths)
    assert paths["mp4"].read_bytes()[4:8] == b"ftyp"  # an MP4 container
    overview = iio.imread(paths["overview"])
    top = iio.imread(paths["ink_top"])
    assert overview.shape == top.shape == (120, 160, 3)
    assert not np.array_equal(overview, top)  # two different views
    figure = save_joining_figure(
        [("overlap", table_run, [0.5]), ("simple", table_run, [0.5])], out / "joining.png"
    )
    assert figure.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.parametrize("kind", ["table", "whiteboard"])
def test_twice_the_built_in_speed_fits_the_published_limits(kind: str) -> None:
    # "dmp" at 300 mm/s: the pen pivots, the wrist need not hold it still, and the arm
    # follows within Franka's velocity and torque limits (2.2 and 1.4 times them with the
    # pen at a fixed angle, docs/robot.md).
    from dmpjoin.handwriting import write

    hw = write("dmp", None, "overlap", speed=300.0)
    t, xy, pen = hw.timed_path()
    junctions = np.concatenate([s.junction_times for s in hw.strokes])
    run = simulate_panda(t, xy, pen, surface=kind, segment_times=junctions)
    assert run.tracking_summary()["meets_targets"]
    # and the pen stays on the surface in the force band: with the friction directions of
    # the tip's contact relaxing at the normal's 10.5 ms, the normal force grew with the
    # sliding speed until the pen let go (0.00 N on both surfaces, up to 5.45 N on the
    # table).
    _assert_within_limits_and_force_band(run)


def test_pen_contact_relaxes_its_friction_slower_than_its_normal() -> None:
    # The tip's contact pair relaxes its friction directions slower than its normal one
    # (docs/robot.md: the pen then no longer lets go of the surface at speed), with the
    # felt tip's friction coefficient 0.1.
    from dmpjoin.robot.panda import PEN_FRICTION_TIMECONST_S

    model = load_panda(panda_xml(make_surface("table")))
    pair = model.pair("pen_on_surface").id
    assert model.pair_solreffriction[pair, 0] == PEN_FRICTION_TIMECONST_S
    assert PEN_FRICTION_TIMECONST_S > model.pair_solref[pair, 0]
    assert model.pair_friction[pair, 0] == pytest.approx(0.1)
    # the tip's own geom does not collide: the pair is its only contact
    assert model.geom("tip").contype[0] == 0 and model.geom("tip").conaffinity[0] == 0


def test_torque_parts_add_up_to_the_inverse_dynamics() -> None:
    from dmpjoin.robot.torque_budget import torque_parts

    model = load_panda(panda_xml(make_surface("whiteboard")))
    data = mujoco.MjData(model)
    rng = np.random.default_rng(7)
    t = np.arange(40) * 1e-3
    centre = np.array([0.0, -0.5, 0.0, -2.3, 0.0, 2.0, 0.8])
    phase = rng.uniform(0.0, 2.0 * np.pi, 7)
    q = centre + 0.2 * np.sin(30.0 * t[:, None] + phase)
    qd = 6.0 * np.cos(30.0 * t[:, None] + phase)
    qdd = -180.0 * np.sin(30.0 * t[:, None] + phase)
    parts = torque_parts(model, t, q, qd, qdd)
    dofs = [int(model.joint(f"joint{i}").dofadr[0]) for i in range(1, 8)]
    qadr = [int(model.joint(f"joint{i}").qposadr[0]) for i in range(1, 8)]
    for k in range(len(t)):
        data.qpos[:] = model.qpos0
        data.qpos[qadr], data.qvel[:], data.qacc[:] = q[k], 0.0, 0.0
        data.qvel[dofs], data.qacc[dofs] = qd[k], qdd[k]
        mujoco.mj_inverse(model, data)
        np.testing.assert_allclose(parts.total[k], data.qfrc_inverse[dofs], atol=1e-9)
    np.testing.assert_allclose(parts.parts["armature"], model.dof_armature[dofs] * qdd)
    assert np.abs(parts.parts["gravity"]).max() > 1.0 and np.abs(parts.parts["tip"]).max() > 1.0


def test_pen_share_at_rest_is_the_weight_of_the_pen() -> None:
    from dmpjoin.robot.torque_budget import torque_parts

    model = load_panda()
    data = mujoco.MjData(model)
    q = np.tile([0.1, -0.4, 0.2, -2.2, 0.3, 2.0, 0.7], (3, 1))
    parts = torque_parts(model, np.arange(3) * 1e-3, q, np.zeros_like(q), np.zeros_like(q))
    dofs = [int(model.joint(f"joint{i}").dofadr[0]) for i in range(1, 8)]
    data.qpos[[int(model.joint(f"joint{i}").qposadr[0]) for i in range(1, 8)]] = q[0]
    mujoco.mj_forward(model, data)
    expected = np.zeros(7)
    jac = np.zeros((3, model.nv))
    for name in ("pen", "refill"):
        body = int(model.body(name).id)
        mujoco.mj_jacBodyCom(model, data, jac, None, body)
        expected -= jac[:, dofs].T @ (model.body_mass[body] * model.opt.gravity)
    np.testing.assert_allclose(parts.parts["pen"][0], expected, atol=1e-9)


def test_the_pen_pivots_by_its_offset_over_the_pivot_distance() -> None:
    # A tip wiggling across a steady line by A mm (fast against the hand's glide) turns the
    # pen by about atan(A / pivot_mm) against the fixed hold.
    rate = 1000.0
    t = np.arange(0.0, 3.0, 1.0 / rate)
    amplitude = 3.0
    uv = np.stack([20.0 * t, amplitude * np.sin(2.0 * np.pi * 8.0 * t)], axis=1)
    frame = make_surface("table").frame
    hold = PenHold()
    assert hold.pivot_mm is not None
    pivoted = pen_orientations(t, uv, frame, hold)
    fixed = pen_orientations(t, uv, frame, replace(hold, pivot_mm=None))
    middle = slice(len(t) // 3, 2 * len(t) // 3)
    turn = np.degrees(quaternion_angle(pivoted, fixed))[middle].max()
    assert turn == pytest.approx(np.degrees(np.arctan(amplitude / hold.pivot_mm)), rel=0.05)
