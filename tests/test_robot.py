"""Tests of the simulated writing arm (dmpjoin.robot).

Tolerances come from the maths: inverse kinematics stops once the planar tip error is
below ``tol_m``, so an independent forward kinematics of its answer must agree to that
tolerance; the tracking targets (mean 0.5 mm, max 2 mm while the pen is down) are the
specification of the simulated writer.
"""

from __future__ import annotations

import json
import math
import os
import sys

# MuJoCo picks its OpenGL back end when first imported.
os.environ.setdefault("MUJOCO_GL", "egl")

import numpy as np
import pytest

mujoco = pytest.importorskip("mujoco")

from dmpjoin.errors import (  # noqa: E402
    InvalidParameterError,
    MissingDependencyError,
    NonIncreasingTimeError,
    ShapeMismatchError,
)
from dmpjoin.robot import (  # noqa: E402
    JOINT_NAMES,
    RobotRun,
    UnreachableError,
    arm_workspace,
    check_reachable,
    cursive_loops,
    load_model,
    place_path,
    simulate_writing,
    solve_ik,
    tip_positions,
    write_robot_outputs,
)
from dmpjoin.robot.model import ARM_JOINTS, TIP_SITE  # noqa: E402
from dmpjoin.robot.simulate import TARGET_MAX_ERROR_MM, TARGET_MEAN_ERROR_MM  # noqa: E402


@pytest.fixture(scope="module")
def model() -> object:
    return load_model()


@pytest.fixture(scope="module")
def short_run() -> RobotRun:
    """Two words of two loops each, ~50 mm/s, one pen lift: about 2.4 s simulated."""
    t, xy, pen = cursive_loops(n_words=2, loops_per_word=2, word_width_mm=15.0)
    return simulate_writing(t, xy, pen, progress=False)


def random_workspace_points(n: int, seed: int) -> np.ndarray:
    space = arm_workspace()
    rng = np.random.default_rng(seed)
    radius = rng.uniform(space.r_min_m, space.r_max_m, n)
    bearing = np.radians(rng.uniform(-space.max_bearing_deg, space.max_bearing_deg, n))
    return np.column_stack([-radius * np.sin(bearing), radius * np.cos(bearing)])


def planar_fk(q: np.ndarray, lengths: tuple[float, ...]) -> np.ndarray:
    """Tip of a planar chain pointing along +y at q = 0 (independent of MuJoCo)."""
    angles = np.cumsum(q, axis=1)
    x = -sum(length * np.sin(angles[:, i]) for i, length in enumerate(lengths))
    y = sum(length * np.cos(angles[:, i]) for i, length in enumerate(lengths))
    return np.column_stack([x, y])


# ----------------------------------------------------------------------------- kinematics


def test_site_jacobian_matches_finite_differences(model: object) -> None:
    data = mujoco.MjData(model)
    q0 = np.array([0.4, -1.1, 0.7])
    data.qpos[:3] = q0
    mujoco.mj_kinematics(model, data)
    mujoco.mj_comPos(model, data)
    jac = np.zeros((3, model.nv))  # type: ignore[attr-defined]
    site = model.site(TIP_SITE).id  # type: ignore[attr-defined]
    mujoco.mj_jacSite(model, data, jac, None, site)
    h = 1e-7
    numeric = np.zeros((3, 3))
    for k in range(3):
        for sign in (1.0, -1.0):
            data.qpos[:3] = q0
            data.qpos[k] += sign * h
            mujoco.mj_kinematics(model, data)
            numeric[:, k] += sign * data.site_xpos[site] / (2 * h)
    # Central differences: error O(h²·|p'''|) plus rounding O(eps/h) ~ 1e-9.
    np.testing.assert_allclose(jac[:, :3], numeric, atol=1e-7)


def test_ik_reaches_random_workspace_points_within_its_stopping_tolerance(model: object) -> None:
    points = random_workspace_points(200, seed=1)
    space = arm_workspace()
    tol = 1e-7
    for point in points:
        solution = solve_ik(model, point, tol_m=tol)
        assert solution.residual_m[0] < tol
        independent = planar_fk(solution.q, space.link_lengths_m)[0]
        # Same kinematics, different arithmetic: agreement to the tolerance plus rounding.
        assert np.linalg.norm(independent - point) <= tol + 1e-12


def test_ik_along_a_path_is_warm_started_continuous_and_within_limits(model: object) -> None:
    s = np.linspace(0.0, 2 * np.pi, 3000)
    path = np.column_stack([0.04 * np.cos(s), 0.28 + 0.02 * np.sin(2 * s)])
    solution = solve_ik(model, path, tol_m=1e-6)
    assert solution.q.shape == (3000, 3)
    assert np.all(solution.residual_m < solution.tol_m)
    reached = tip_positions(model, solution.q)[:, :2]
    assert np.max(np.linalg.norm(reached - path, axis=1)) < 1e-6
    # Neighbouring targets are 0.1 mm apart, so neighbouring solutions are close
    # (|Δq| ≲ |Δx| / smallest singular value of J, a few milliradians here).
    assert np.max(np.abs(np.diff(solution.q, axis=0))) < 0.01
    # Warm starts converge in very few iterations.
    assert np.median(solution.iterations[1:]) <= 2
    ranges = np.array([model.joint(name).range for name in ARM_JOINTS])  # type: ignore[attr-defined]
    assert np.all(solution.q >= ranges[:, 0]) and np.all(solution.q <= ranges[:, 1])
    # The redundancy is used to keep the last link pointing away from the base.
    assert np.max(np.abs(solution.q.sum(axis=1))) < 0.3


def test_ik_follows_random_polylines_across_the_workspace(model: object) -> None:
    """Every continuous path inside the checked workspace is solved with warm starts."""
    space = arm_workspace()
    solved = 0
    for k in range(40):
        corners = random_workspace_points(3, seed=500 + k)
        s = np.linspace(0.0, 1.0, 300)[:, None]
        path = np.concatenate(
            [corners[0] + s * (corners[1] - corners[0]), corners[1] + s * (corners[2] - corners[1])]
        )
        if not space.contains(path).all():  # a chord can cut the inner circle
            continue
        solution = solve_ik(model, path)
        assert np.all(solution.residual_m < solution.tol_m)
        solved += 1
    assert solved >= 25


def test_ik_unreachable_target_raises(model: object) -> None:
    with pytest.raises(UnreachableError, match=r"did not reach point 1 at \(0\.0000, 0\.6000\)"):
        solve_ik(model, [[0.0, 0.3], [0.0, 0.6]])


def test_check_reachable_accepts_workspace_points() -> None:
    check_reachable(random_workspace_points(500, seed=2))


@pytest.mark.parametrize(
    ("points", "index"),
    [
        ([[0.0, 1.0]], 0),  # beyond the stretched arm
        ([[0.0, 0.25], [0.0, 0.02]], 1),  # inside the folded arm
        ([[0.0, 0.25], [0.01, 0.25], [0.0, -0.25]], 2),  # behind the base
    ],
)
def test_check_reachable_names_first_unreachable_point(points: list, index: int) -> None:
    space = arm_workspace()
    with pytest.raises(
        UnreachableError,
        match=rf"point {index} at .* workspace radius is {space.r_min_m:.3f}–{space.r_max_m:.3f} m",
    ):
        check_reachable(points)


def test_check_reachable_rejects_bad_shape() -> None:
    with pytest.raises(ShapeMismatchError, match=r"shape \(n_points, 2\)"):
        check_reachable(np.zeros((3, 3)))


def test_workspace_radius_follows_link_lengths() -> None:
    space = arm_workspace(margin_m=0.0)
    assert space.r_max_m == pytest.approx(sum(space.link_lengths_m))
    assert space.link_lengths_m == pytest.approx((0.2, 0.15, 0.05))


# ----------------------------------------------------------------------------- placement


def test_placement_keeps_size_and_centres_on_origin() -> None:
    xy = np.array([[0.0, 0.0], [40.0, 10.0]])
    placement = place_path(xy, origin=(10.0, 250.0))
    assert placement.scale == 1.0 and not placement.fitted
    np.testing.assert_allclose(placement.to_world_mm(xy).mean(axis=0), [10.0, 250.0])
    np.testing.assert_allclose(placement.to_world_mm(xy) - xy, [[-10.0, 245.0]] * 2)


def test_placement_scales_to_size() -> None:
    placement = place_path(np.array([[0.0, 0.0], [40.0, 10.0]]), size_mm=100.0)
    assert placement.scale == pytest.approx(2.5)


def test_placement_shrinks_a_path_too_large_to_fit() -> None:
    xy = np.array([[0.0, 0.0], [1000.0, 0.0]])
    with pytest.warns(UserWarning, match="scaled by"):
        placement = place_path(xy)
    assert placement.fitted and 0 < placement.scale < 1
    check_reachable(placement.to_world_mm(xy) / 1000.0)


def test_unreachable_origin_raises() -> None:
    with pytest.raises(UnreachableError, match="origin cannot be reached"):
        place_path(np.array([[0.0, 0.0], [1000.0, 0.0]]), origin=(0.0, -300.0))


def test_explicit_size_that_does_not_fit_raises_before_simulating() -> None:
    t = np.linspace(0.0, 1.0, 50)
    xy = np.column_stack([t * 10.0, np.zeros(50)])
    with pytest.raises(UnreachableError, match=r"point \d+ at .*choose a smaller size_mm"):
        simulate_writing(t, xy, np.ones(50), size_mm=900.0)
    with pytest.raises(UnreachableError, match="outside the workspace"):
        simulate_writing(t, xy * 100.0, np.ones(50), fit=False)


# ----------------------------------------------------------------------------- validation


def test_simulation_rejects_bad_input() -> None:
    t = np.linspace(0.0, 1.0, 20)
    xy = np.zeros((20, 2))
    xy[:, 0] = t
    pen = np.ones(20)
    with pytest.raises(InvalidParameterError, match="at least 500"):
        simulate_writing(t, xy, pen, control_rate_hz=200.0)
    with pytest.raises(ShapeMismatchError, match="xy_mm must have shape"):
        simulate_writing(t, xy[:5], pen)
    with pytest.raises(NonIncreasingTimeError, match="increase strictly"):
        simulate_writing(t[::-1], xy, pen)
    with pytest.raises(InvalidParameterError, match="only 0"):
        simulate_writing(t, xy, np.full(20, 0.5))
    with pytest.raises(InvalidParameterError, match="lift_mm"):
        simulate_writing(t, xy, pen, lift_mm=50.0)


# ----------------------------------------------------------------------------- simulation


def test_short_simulation_ink_matches_commanded_path(short_run: RobotRun) -> None:
    run = short_run
    summary = run.tracking_summary()
    assert summary["meets_targets"]
    assert run.mean_error_mm <= TARGET_MEAN_ERROR_MM
    assert run.max_error_mm <= TARGET_MAX_ERROR_MM
    # The pen is fully down for every commanded pen-down sample, so all of them draw.
    assert run.ink_coverage == 1.0
    # Each commanded stroke gives exactly one ink stroke...
    strokes = run.ink_strokes_mm()
    assert len(strokes) == len(run.pen_down_times) == 2
    # ...which lies on the commanded pen-down path (distance to its nearest point).
    commanded = run.tip_ref_mm[run.pen_ref]
    for stroke in strokes:
        gaps = np.min(np.linalg.norm(stroke[:, None, :] - commanded[None, ::5, :], axis=2), axis=1)
        # Sub-sampling the commanded path by 5 adds at most 5 samples · 65 mm/s · 1 ms / 2.
        assert np.max(gaps) <= TARGET_MAX_ERROR_MM + 0.17
    # Lifting drags the pen at most a fraction of a millimetre.
    assert run.stray_ink_mm < 0.5
    # In the middle of the pen-up travel the pen is well clear of the paper.
    gap_middle = 0.5 * (run.pen_up_times[0] + run.pen_down_times[1])
    k = int(np.searchsorted(run.t, gap_middle))
    assert run.tip_mm[k, 2] > 0.5 * run.settings.lift_mm


@pytest.mark.parametrize("gap_samples", [1, 4, 30])
def test_every_pen_up_gap_breaks_the_ink(gap_samples: int) -> None:
    t = np.linspace(0.0, 1.0, 201)
    xy = np.column_stack([20.0 * t, 5.0 * np.sin(6.0 * t)])
    pen = np.ones(201)
    pen[100 : 100 + gap_samples] = 0.0
    run = simulate_writing(t, xy, pen, progress=False)
    assert len(run.ink_strokes_mm()) == len(run.pen_down_times) == 2
    assert run.mean_error_mm <= TARGET_MEAN_ERROR_MM


def test_run_arrays_are_time_first_and_read_only(short_run: RobotRun) -> None:
    n = short_run.n_samples
    assert short_run.q.shape == short_run.qd.shape == short_run.q_ref.shape == (n, 4)
    assert short_run.tip_mm.shape == (n, 3) and short_run.tip_ref_mm.shape == (n, 2)
    assert short_run.joint_names == JOINT_NAMES
    assert np.allclose(np.diff(short_run.t), 1.0 / short_run.settings.control_rate_hz)
    assert short_run.settings.control_rate_hz >= 500
    with pytest.raises(ValueError, match="read-only"):
        short_run.q[0, 0] = 1.0


def test_velocity_feedforward_is_the_derivative_of_the_joint_reference(
    short_run: RobotRun,
) -> None:
    dt = float(short_run.t[1] - short_run.t[0])
    derivative = np.gradient(short_run.q_ref[:, :3], dt, axis=0)
    np.testing.assert_allclose(short_run.qd_ref[:, :3], derivative, atol=1e-12)
    # The servos follow it: joint velocities track within a small fraction of their range.
    span = np.ptp(short_run.qd_ref[:, :3], axis=0)
    assert np.all(
        np.max(np.abs(short_run.qd[:, :3] - short_run.qd_ref[:, :3]), axis=0) < 0.1 * span
    )


def test_acceleration_feedforward_reduces_tracking_error(short_run: RobotRun) -> None:
    t, xy, pen = cursive_loops(n_words=2, loops_per_word=2, word_width_mm=15.0)
    better = simulate_writing(t, xy, pen, acceleration_feedforward=True, progress=False)
    assert better.mean_error_mm < short_run.mean_error_mm


# ----------------------------------------------------------------------------- outputs


def test_outputs_without_pictures(short_run: RobotRun, tmp_path: object) -> None:
    out = tmp_path / "robot"  # type: ignore[operator]
    paths = write_robot_outputs(short_run, out, frames=False, gif=False, junction_times=[0.5, 1.0])
    assert set(paths) == {"joints", "tracking", "joint_velocities"}
    table = np.loadtxt(paths["joints"], delimiter=",", skiprows=1)
    assert table.shape == (short_run.n_samples, 1 + 2 * len(JOINT_NAMES))
    header = paths["joints"].read_text().splitlines()[0]
    assert header.startswith("t,q_shoulder,") and header.endswith(",qd_pen_lift")
    report = json.loads(paths["tracking"].read_text())
    assert report["mean_error_mm"] == pytest.approx(short_run.mean_error_mm)
    assert report["max_error_mm"] == pytest.approx(short_run.max_error_mm)
    assert report["settings"]["control_rate_hz"] >= 500
    assert paths["joint_velocities"].read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert not any(p.name.startswith(".") for p in out.iterdir())  # no temporary files left


def test_missing_gl_backend_is_reported(
    short_run: RobotRun, tmp_path: object, monkeypatch: pytest.MonkeyPatch
) -> None:
    def broken(*args: object, **kwargs: object) -> None:
        raise mujoco.FatalError("gladLoadGL error")

    monkeypatch.setattr(mujoco, "Renderer", broken)
    out = tmp_path / "nothing"  # type: ignore[operator]
    with pytest.raises(MissingDependencyError, match=r"MUJOCO_GL=.*(libegl1|libosmesa6)"):
        write_robot_outputs(short_run, out)
    assert not out.exists()


def test_missing_mujoco_is_reported(monkeypatch: pytest.MonkeyPatch) -> None:
    from dmpjoin.robot._mujoco import import_mujoco

    monkeypatch.setitem(sys.modules, "mujoco", None)
    with pytest.raises(MissingDependencyError, match=r"pip install 'dmpjoin\[robot\]'"):
        import_mujoco()


@pytest.fixture(scope="module")
def gl_available(short_run: RobotRun) -> None:
    from dmpjoin.robot.render import FrameRenderer

    try:
        FrameRenderer(short_run, width=32, height=32).close()
    except MissingDependencyError as error:
        reason = f"no working OpenGL back end for headless rendering: {error}"
        print(reason)
        pytest.skip(reason)


def test_headless_rendering_writes_frames_gif_and_plot(
    short_run: RobotRun, tmp_path: object, gl_available: None
) -> None:
    import imageio.v3 as iio

    out = tmp_path / "robot"  # type: ignore[operator]
    paths = write_robot_outputs(
        short_run, out, width=160, height=120, fps=5.0, png_every_s=1.0, progress=False
    )
    assert set(paths) == {"joints", "tracking", "joint_velocities", "frames", "gif"}
    stills = sorted(paths["frames"].glob("frame_*.png"))
    # One still per simulated second, plus the last frame.
    assert len(stills) == math.floor(short_run.duration_s) + 1
    first, last = iio.imread(stills[0]), iio.imread(stills[-1])
    assert first.shape == last.shape == (120, 160, 3)

    def ink_pixels(image: np.ndarray) -> int:
        # The ink is a saturated blue (blue over 2.5 × green); the arm's blues are not.
        r, g, b = (image[..., i].astype(int) for i in range(3))
        return int(np.count_nonzero((b > 120) & (b > 2.5 * g) & (b > 2.5 * r)))

    # Nothing is written at the start; the finished frame shows the ink.
    assert ink_pixels(first) == 0
    assert ink_pixels(last) > 50
    gif = iio.imread(paths["gif"], index=None)
    assert gif.ndim == 4 and gif.shape[0] > 3


_ONE_JOINT = (
    "<mujoco><worldbody><body name='b'><joint name='j' type='hinge'/>"
    "<geom size='0.1'/></body></worldbody></mujoco>"
)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"timestep": 0.0}, "timestep must be a positive number, got 0.0"),
        ({"timestep": float("nan")}, "timestep must be a positive number"),
        ({"joints": ("j", "k")}, "robot model has no joint named 'k'"),
        ({"joints": ("j",), "actuators": ("j_p",)}, "robot model has no actuator named 'j_p'"),
        ({"sites": ("tip",)}, "robot model has no site named 'tip'"),
    ],
)
def test_compile_model_names_what_the_model_lacks(kwargs: dict, message: str) -> None:
    from dmpjoin.robot._mujoco import compile_model

    timestep = kwargs.pop("timestep", None)
    with pytest.raises(InvalidParameterError, match=message.replace("(", r"\(")):
        compile_model(_ONE_JOINT, timestep, **kwargs)


def test_both_arms_refuse_a_model_without_their_joints() -> None:
    from dmpjoin.robot.panda import load_panda

    with pytest.raises(InvalidParameterError, match="robot model has no joint named"):
        load_model(_ONE_JOINT)
    with pytest.raises(InvalidParameterError, match="robot model has no joint named"):
        load_panda(_ONE_JOINT)
    with pytest.raises(InvalidParameterError, match="timestep must be a positive number"):
        load_panda(timestep=-1.0)


def test_control_grid_c2_follows_the_path_with_its_own_acceleration() -> None:
    from dmpjoin.robot.references import control_grid

    t = np.linspace(0.0, 1.0, 201)
    xy = np.c_[np.sin(2 * np.pi * t), np.cos(2 * np.pi * t)] * 10.0
    pen = np.ones(201, dtype=bool)
    grids = {
        kind: control_grid(
            t, xy, pen, rate_hz=1000.0, lead_in_s=0.1, lead_out_s=0.1, interpolation=kind
        )
        for kind in ("pchip", "c2")
    }
    for tc, ref, down in grids.values():
        assert np.diff(tc).max() <= 1e-3 + 1e-12 and tc[0] == -0.1 and tc[-1] == 1.1
        inside = (tc >= 0) & (tc <= 1)
        assert np.array_equal(down, inside | np.isclose(tc, 0) | np.isclose(tc, 1))
        assert np.allclose(ref[np.searchsorted(tc, 0.5)], xy[100], atol=1e-6)
    # the circle's acceleration is (2 pi)^2 * 10 mm/s^2; PCHIP's second difference jumps
    # at every sample, the C2 spline's does not
    peak = {}
    for kind, (tc, ref, _) in grids.items():
        inside = (tc > 0.05) & (tc < 0.95)
        second = np.diff(ref, 2, axis=0)[inside[1:-1]] / np.diff(tc).mean() ** 2
        peak[kind] = float(np.linalg.norm(second, axis=1).max())
    exact = (2 * np.pi) ** 2 * 10.0
    assert abs(peak["c2"] - exact) < 0.01 * exact < peak["pchip"] - exact


def test_run_options_are_checked_once_for_both_arms() -> None:
    from dmpjoin.robot.references import check_run_options

    good = dict(
        control_rate_hz=1000.0, min_rate_hz=500.0, physics_substeps=2, ink_threshold_mm=0.2,
        lift_mm=8.0, press_mm=0.2, lift_time_s=0.06, lead_in_s=0.3, lead_out_s=0.3,
        max_press_mm=4.0,
    )  # fmt: skip
    assert check_run_options(**good).lift_mm == 8.0
    for change, match in (
        ({"control_rate_hz": 100.0}, "at least 500"),
        ({"physics_substeps": 0}, "physics_substeps"),
        ({"lift_mm": 0.1}, "lift_mm"),
        ({"press_mm": 5.0}, "at most 4"),
        ({"lead_in_s": -1.0}, "lead_in_s"),
    ):
        with pytest.raises(InvalidParameterError, match=match):
            check_run_options(**{**good, **change})
