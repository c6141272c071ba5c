"""Seams between letters and connectors (issue 18): the minimum-jerk connector meets the
letters' positions, velocities and accelerations, its timing keeps it near its chord,
the letters' end accelerations are read back from their primitives, and on real
letters recorded one at a time the seams stay smooth."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from dmpjoin import Demonstration, fit
from dmpjoin.handwriting import connectors
from dmpjoin.handwriting.connectors import connector_timing, quintic
from dmpjoin.handwriting.legibility import check, stray
from dmpjoin.handwriting.plan import end_accelerations
from dmpjoin.handwriting.userset import learn_letters
from dmpjoin.primitive import ModifiedDMP

UJI = Path(__file__).parent / "data" / "ujipenchars2" / "W01"


def _plain_quintic(p0, v0, a0, p1, v1, a1, T, t):
    """The quintic through its six boundary conditions, solved as a linear system
    (the plain reference of the closed form in connectors.quintic)."""
    rows = []
    for tt, order in ((0.0, 0), (0.0, 1), (0.0, 2), (T, 0), (T, 1), (T, 2)):
        row = []
        for k in range(6):
            if k < order:
                row.append(0.0)
            else:
                c = float(np.prod(np.arange(k, k - order, -1))) if order else 1.0
                row.append(c * tt ** (k - order))
        rows.append(row)
    rhs = np.array([p0, v0, a0, p1, v1, a1], dtype=float)
    coefficients = np.linalg.solve(np.array(rows), rhs)
    return np.stack([t**k for k in range(6)], axis=1) @ coefficients


def test_quintic_meets_both_ends_and_the_plain_reference() -> None:
    p0, v0, a0 = np.array([1.0, 2.0]), np.array([30.0, -5.0]), np.array([-400.0, 900.0])
    p1, v1, a1 = np.array([6.0, 3.0]), np.array([-10.0, 40.0]), np.array([250.0, -300.0])
    T = 0.23
    t, y, ydd = quintic(p0, v0, a0, p1, v1, a1, T, 2001)
    assert y == pytest.approx(_plain_quintic(p0, v0, a0, p1, v1, a1, T, t), abs=1e-9)
    assert t[-1] == pytest.approx(T)
    assert y[0] == pytest.approx(p0) and y[-1] == pytest.approx(p1)
    yd = np.gradient(y, t, axis=0, edge_order=2)
    assert yd[0] == pytest.approx(v0, abs=1e-3) and yd[-1] == pytest.approx(v1, abs=1e-3)
    assert ydd[0] == pytest.approx(a0) and ydd[-1] == pytest.approx(a1)
    # the returned acceleration is the second derivative of the returned positions
    inner = np.gradient(yd, t, axis=0)[5:-5]
    assert inner == pytest.approx(ydd[5:-5], abs=0.5)


def test_connector_timing_keeps_the_connector_near_its_chord() -> None:
    p0, p1 = np.zeros(2), np.array([4.0, 1.0])
    v0, v1 = np.array([20.0, 10.0]), np.array([20.0, -10.0])
    small = np.array([50.0, -80.0])
    duration, share = connector_timing(p0, v0, small, p1, v1, small, 0.2)
    assert share == 1.0  # mild accelerations: met in full
    chord = np.linalg.norm(p1 - p0)
    for a in (small, np.array([-1e5, 4e5])):  # the second would swing it far out
        duration, share = connector_timing(p0, v0, a, p1, v1, a, 0.2)
        assert 0.2 * connectors.DURATION_FACTORS[0] <= duration + 1e-12
        assert duration <= 0.2 * connectors.DURATION_FACTORS[-1] + 1e-12
        _, y, _ = quintic(p0, v0, share * a, p1, v1, share * a, duration, 400)
        u = np.clip((y - p0) @ (p1 - p0) / chord**2, 0, 1)
        offset = np.linalg.norm(y - (p0 + u[:, None] * (p1 - p0)), axis=1).max()
        assert offset <= connectors.MAX_OFFSET * chord + 1e-9
    assert share < 1.0


@pytest.mark.parametrize("dt", [0.005, 0.012])
def test_end_accelerations_read_the_demonstration_back(dt: float) -> None:
    rng = np.random.default_rng(3)
    errors, last_sample = [], []
    for _ in range(8):
        w1, w2, phase = rng.uniform(2, 8), rng.uniform(2, 8), rng.uniform(0, 3)
        t = np.arange(0.0, 1.0 + 1e-9, dt)
        y = np.column_stack([20 * np.sin(w1 * t + phase), 30 * t + 5 * np.cos(w2 * t)])
        v = np.column_stack([20 * w1 * np.cos(w1 * t + phase), 30 - 5 * w2 * np.sin(w2 * t)])
        a = np.column_stack([-20 * w1**2 * np.sin(w1 * t + phase), -5 * w2**2 * np.cos(w2 * t)])
        p = fit(Demonstration(t, y, v[0], v[-1]), ModifiedDMP(n_kernels=30))
        first, last = end_accelerations(p)
        scale = float(np.linalg.norm(a, axis=1).mean())
        errors += [np.linalg.norm(first - a[0]) / scale, np.linalg.norm(last - a[-1]) / scale]
        alone = p.rollout(dt=0.005)
        last_sample.append(np.linalg.norm(alone.ydd[-1] - a[-1]) / scale)
    assert np.median(errors) < 0.1 and max(errors) < 0.2
    # the rollout's own last sample is not the demonstration's acceleration (the gate)
    assert np.median(last_sample) > 0.5


@pytest.fixture(scope="module")
def uji():
    return learn_letters(UJI, extend=False)


def test_seams_on_letters_recorded_one_at_a_time(uji) -> None:
    """UJIpenchars2 W01: letters that start with their body, at their top and end in a
    descender; before the acceleration-matching connectors the largest seam ratio of
    the default words was 4.48 (connector into p in "happy"), then 1.83 (into q and a,
    which turn back), with cusps and bend-timed ends 0.91."""
    report = check(uji)
    assert report.seam_ratio <= 1.2
    # 0.30 out of y while connectors braked on where a letter ends slowing down
    assert report.junction_ratio >= 0.5
    assert report.median_seam_ratio <= 0.6
    assert report.connector_stray <= 1.0
    assert report.shape_kept >= 0.95
    assert len(report.strays) == sum(j.between.startswith("connector") for j in report.seams)


def test_stray_is_the_distance_outside_the_letters_box() -> None:
    left = np.array([[0.0, 0.0], [5.0, 10.0]])
    right = np.array([[8.0, 0.0], [12.0, 10.0]])
    inside = np.array([[5.0, 5.0], [8.0, 2.0]])
    assert stray(inside, left, right, 10.0) == 0.0
    out = np.array([[6.0, 5.0], [6.0, 13.0], [-4.0, -3.0]])
    assert stray(out, left, right, 10.0) == pytest.approx(0.5)


def test_builtin_seams_are_smooth() -> None:
    """The built-in set: with the junction speed blended in over an x-height, the peak
    acceleration near every seam stays within 1.2 of the 99th percentile inside the
    letters (it was 2.4 with a 0.3 x-height blend at 0.5 A)."""
    from dmpjoin.handwriting.builtin import builtin_letters

    report = check(builtin_letters())
    assert report.seam_ratio <= 1.2
    assert report.junction_ratio >= 0.5


def test_a_letter_drawn_again_reuses_its_end_accelerations() -> None:
    """plan.kept_end_accelerations: a set's own primitive is read once and kept, with the
    values end_accelerations gives; a drawn instance (variation) is read afresh."""
    from dmpjoin.handwriting import plan
    from dmpjoin.handwriting.builtin import builtin_letters

    p = builtin_letters()["a"].primitive("medial", "modified")
    plan.END_ACCELERATIONS.clear()
    first = plan.kept_end_accelerations(p, 0.0)
    again = plan.kept_end_accelerations(p, 0.0)
    assert again[0] is first[0] and again[1] is first[1]
    assert plan.END_ACCELERATIONS.info().hits == 1
    fresh = end_accelerations(p)
    np.testing.assert_array_equal(first[0], fresh[0])
    np.testing.assert_array_equal(first[1], fresh[1])
    assert not first[0].flags.writeable
    plan.kept_end_accelerations(p, 0.5)
    assert len(plan.END_ACCELERATIONS) == 1  # a drawn instance is not kept


STUDIO = Path(__file__).parent / "data" / "studio-recorded" / "letters"


def test_turns_is_the_angle_between_chords() -> None:
    """geometry.turns: 0 on a line, 90 at a right angle, 180 at a hairpin; the cusp rule
    of the legibility measure and of the re-timed ends (one equation)."""
    from dmpjoin.handwriting.geometry import turns

    x = np.linspace(0.0, 1.0, 101)
    line = np.column_stack([x, 2 * x])
    assert np.allclose(turns(line, 0.1), 0.0, atol=1e-4)
    corner = np.concatenate([np.column_stack([x, 0 * x]), np.column_stack([1 + 0 * x, x])[1:]])
    angle = turns(corner, 0.1)
    assert angle[100] == pytest.approx(90.0, abs=1e-6)
    assert angle[50] == pytest.approx(0.0, abs=1e-6)
    hairpin = np.concatenate([np.column_stack([x, 0 * x]), np.column_stack([1 - x, 0 * x + 1e-3])])
    assert turns(hairpin, 0.1)[100] > 170.0


def _bent_stroke(n: int = 241, radius: float = 0.05) -> Demonstration:
    """A stroke recorded from rest to rest whose end turns a tight corner (``radius``;
    0: none) at about the speed of its middle: a stem that turns into its exit."""
    t = np.linspace(0.0, 1.2, n)
    s = 0.5 - 0.5 * np.cos(np.pi * t / 1.2)  # 0 -> 1, at rest at both ends
    arc = 3.0 * s
    y = np.empty((n, 2))
    straight = arc <= 2.5
    y[straight] = np.column_stack([0 * arc[straight], -arc[straight]])
    if radius == 0:
        y[~straight] = np.column_stack([0 * arc[~straight], -arc[~straight]])
        return Demonstration(t, y)
    angle = np.minimum((arc[~straight] - 2.5) / radius, 0.8 * np.pi)  # along the circle
    y[~straight] = np.column_stack([radius - radius * np.cos(angle), -2.5 - radius * np.sin(angle)])
    return Demonstration(t, y)


def test_a_re_timed_end_slows_in_its_bend_and_keeps_the_ink() -> None:
    """forms.moving_ends: a lead-out run at the exit's speed would turn the corner with
    v**2 / r many times the stroke's own acceleration; bend-timed, the pen slows there
    (never below MIN_CUSP_SPEED of the median) and meets the recorded part at its speed;
    the path is the same ink."""
    from dmpjoin.handwriting import forms, recording

    demo = _bent_stroke()
    exit_ = int(np.searchsorted(recording.arc_length(demo.y), 2.2))
    moved = forms.moving_ends(demo, None, exit_, x_height=1.0)
    speed = np.linalg.norm(np.gradient(moved.y, moved.t, axis=0), axis=1)
    v_out = float(recording.speed(demo)[exit_])
    bend = moved.y[:, 1] < -2.5  # the corner and after
    assert speed[bend].min() < 0.5 * v_out  # it slows down in the corner
    median = float(np.median(recording.speed(demo)[exit_ // 4 : exit_]))
    assert speed[bend].min() >= 0.8 * forms.MIN_CUSP_SPEED * median
    # the pen leaves the recorded part at its speed there
    at = int(np.argmin(np.abs(moved.y[:, 1] + 2.2)))
    assert speed[at] == pytest.approx(v_out, rel=0.1)
    # the same ink: every re-timed point lies on the recorded path
    distance = np.min(np.linalg.norm(moved.y[:, None] - demo.y[None], axis=2), axis=1)
    assert distance.max() < 0.01
    # without the corner the lead-out keeps the exit's speed to its end, as before
    line = _bent_stroke(radius=0.0)
    ran = forms.moving_ends(line, None, exit_, x_height=1.0)
    ran_speed = np.linalg.norm(np.gradient(ran.y, ran.t, axis=0), axis=1)
    assert ran_speed[ran.y[:, 1] < -2.5][:-1] == pytest.approx(v_out, rel=0.05)


def test_a_connector_that_turns_back_makes_a_cusp() -> None:
    """connectors.cusp_connector: entering a letter whose first direction turns back from
    the chord by more than CUSP_TURN, the connector stops (at rest, no acceleration)
    CUSP_RUN x-heights behind the entry and runs into the letter; it meets the entry's
    velocity and acceleration. A connector that does not turn back has no stop."""
    from dmpjoin.handwriting.timing import TimingModel

    x_height, gain = 10.0, 40.0
    p0, v0, a0 = np.zeros(2), np.array([30.0, 30.0]), np.array([0.0, -50.0])
    p1 = np.array([10.0, 10.0])
    v1, a1 = np.array([-40.0, 0.0]), np.array([0.0, -300.0])  # into the top of a bowl
    (back,) = connectors.connector_paths([(p0, v0, p1, v1, a0, a1)], TimingModel(), gain, x_height)
    y, t = np.asarray(back.demo.y), np.asarray(back.demo.t)
    speed = np.linalg.norm(np.gradient(y, t, axis=0), axis=1)
    stop = int(np.argmin(speed[1:-1])) + 1
    assert speed[stop] < 0.02 * np.linalg.norm(v1)
    cusp = p1 - connectors.CUSP_RUN * x_height * v1 / np.linalg.norm(v1)
    assert np.linalg.norm(y[stop] - cusp) < 0.05
    assert y[0] == pytest.approx(p0) and y[-1] == pytest.approx(p1)
    assert np.asarray(back.demo.velocity[-1]) == pytest.approx(v1)
    # the run into the letter is a quintic in time: one through its last 6 samples
    last = np.polynomial.polynomial.polyfit(t[-6:] - t[-1], y[-6:], 5)
    assert 2 * last[2] == pytest.approx(a1, abs=1e-3 * np.linalg.norm(a1))
    # entering in the chord's own direction: no stop
    ahead = np.array([40.0, 10.0])
    (on,) = connectors.connector_paths([(p0, v0, p1, ahead, a0, a0)], TimingModel(), gain, x_height)
    on_speed = np.linalg.norm(np.gradient(on.demo.y, on.demo.t, axis=0), axis=1)
    assert on_speed.min() > 0.1 * np.linalg.norm(ahead)  # slower, but never at rest


def test_studio_recorded_seams_and_junctions() -> None:
    """tests/data/studio-recorded: every seam within 1.2 of the letters' 99th percentile
    and no junction away from a cusp below half the median (before the bend-timed ends
    and the cusp connectors: 4.65, the exit of d; junction 0.53)."""
    report = check(learn_letters(STUDIO, extend=False))
    assert report.seam_ratio <= 1.2
    assert report.junction_ratio >= 0.5
    assert report.connector_stray <= 0.5
    assert report.shape_kept >= 0.95


def test_a_connector_lasting_a_half_sample_is_rounded_the_same_way() -> None:
    """connectors._samples: a duration on a half sample (2.5 x a power-law timing of 35
    samples) and the same duration off by the last bit give the same number of samples
    (Python's round gave 88 and 87, and a reloaded set wrote another connector)."""
    dt = 0.005
    assert round(0.4375 / dt) != round(0.43749999999999994 / dt)
    assert connectors._samples(0.4375, dt) == connectors._samples(0.43749999999999994, dt) == 88
    assert connectors._samples(0.437, dt) == 87 and connectors._samples(0.438, dt) == 88


LASA = Path(__file__).parent / "data" / "lasa-letters"


def test_a_re_timed_end_moves_as_its_own_positions_do() -> None:
    """forms.moving_ends: the velocity given at a moving end is the velocity of the
    re-timed positions there. Taken along the monotone cubic's end tangent, it was up to
    50 degrees off them on LASA's letters (the cubic's end slope extrapolates the next
    turn); a DMP started with it swung back within its first kernels (a start
    acceleration of 373 against the recording's 42 units/s^2 on LASA's z), and the seam
    into z peaked at 2.02 times the letters' 99th percentile."""
    from dmpjoin import read_demonstration
    from dmpjoin.handwriting import forms, recording
    from dmpjoin.handwriting.geometry import angles

    worst = 0.0
    for path in sorted(LASA.glob("*.0.*.csv")):
        demo = recording.trim_rest(read_demonstration(path), strict=False)
        entry, exit_ = recording.join_points(demo)
        moved = forms.moving_ends(demo, entry, exit_, x_height=10.0)
        yd = np.gradient(moved.y, moved.t, axis=0, edge_order=2)
        for given, own in ((moved.velocity[0], yd[0]), (moved.velocity[-1], yd[-1])):
            worst = max(worst, float(angles(given, own)))
            assert np.linalg.norm(given) == pytest.approx(np.linalg.norm(own), rel=1e-6)
    assert worst < 1e-4  # degrees: the same difference, computed by numpy


def test_lasa_letters_seams() -> None:
    """LASA's human pen shapes used as letters: every seam within 1.2 of the letters'
    99th percentile (2.02 into z before the re-timed ends moved as their positions)."""
    report = check(learn_letters(LASA, extend=False))
    assert report.seam_ratio <= 1.2
    assert report.junction_ratio >= 0.5
    assert report.shape_kept >= 0.95


def test_without_braking_keeps_all_but_the_slowing_down() -> None:
    v = np.array([30.0, 40.0])
    along = v / 50.0
    across = np.array([-0.8, 0.6])
    braking = -700.0 * along + 300.0 * across
    assert connectors.without_braking(v, braking) == pytest.approx(300.0 * across)
    speeding = 200.0 * along + 300.0 * across
    assert connectors.without_braking(v, speeding) == pytest.approx(speeding)
    assert connectors.without_braking(np.zeros(2), braking) == pytest.approx(braking)


def test_a_connector_does_not_brake_on_where_a_letter_ends_slowing_down() -> None:
    """A letter that ends braking hard (900 units/s^2 at 40 units/s: it would stop within
    0.9 units) followed by 12 units to the next letter: the connector keeps the pen going
    instead of braking on, dipping and speeding up again (the quintic that meets the
    whole acceleration, over the duration connector_timing gives it, dips to 0.08 of the
    exit's speed)."""
    from dmpjoin.handwriting.timing import TimingModel

    p0, v0, a0 = np.zeros(2), np.array([40.0, 0.0]), np.array([-900.0, 200.0])
    p1, v1, a1 = np.array([12.0, 3.0]), np.array([40.0, 10.0]), np.zeros(2)
    (path,) = connectors.connector_paths([(p0, v0, p1, v1, a0, a1)], TimingModel(), 40.0, 10.0)
    speed = np.linalg.norm(np.gradient(path.demo.y, path.demo.t, axis=0), axis=1)
    assert speed.min() >= 0.9 * np.linalg.norm(v0)
    # what meeting the braking in full does
    duration, share = connector_timing(p0, v0, a0, p1, v1, a1, path.demo.duration)
    t, y, _ = quintic(p0, v0, share * a0, p1, v1, share * a1, duration, 200)
    braked = np.linalg.norm(np.gradient(y, t, axis=0), axis=1)
    assert braked.min() < 0.2 * np.linalg.norm(v0)
