"""Tests of the reference trajectories against independent answers."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from auvsim.core.errors import ConfigError, ConfigTypeError
from auvsim.guidance.trajectories import (
    TRAJECTORIES,
    CircleTrajectory,
    FigureEightTrajectory,
    HelixTrajectory,
    LineTrajectory,
    Trajectory,
    SineTrajectory,
    WaypointTrajectory,
    trajectory_from_dict,
)
from profiles import examples

SQUARE = [[0, 0, 0], [10, 0, 1], [10, 10, 2], [0, 10, 2], [-5, 3, 0]]

#: name -> (trajectory, characteristic time [s] that sets the finite-difference step)
CASES = {
    "circle": (CircleTrajectory(center=(3, -2), radius=7.5, omega=0.08, phase=0.4, depth=2.0), 12.5),
    "circle-cw": (CircleTrajectory(radius=10, omega=-0.05, phase=2.5), 20.0),
    "helix": (HelixTrajectory(center=(1, 1), radius=5, omega=0.1, depth=10, dive_rate=-0.03), 10.0),
    "figure-eight": (FigureEightTrajectory(center=(2, 3), a=12, b=4, omega=0.04, depth=1.5), 25.0),
    "figure-eight-cw": (FigureEightTrajectory(omega=-0.07), 14.0),
    "line": (LineTrajectory(start=(1, 2, 3), heading=2.0, speed=0.7, dive_rate=0.01), 10.0),
    "line-hover": (LineTrajectory(heading=-1.0, speed=0.0, dive_rate=0.05), 10.0),
    "waypoints": (WaypointTrajectory(points=SQUARE, speed=0.6), 10.0),
    "sine": (SineTrajectory(start=(1, -2, 3), heading=2.5, speed=0.8, amplitude=4.0, wavelength=30.0,
                            dive_rate=-0.02), 10.0),
}
SETTINGS = settings(max_examples=examples(60), deadline=None)


def fd(f, t: float, h: float) -> np.ndarray:
    """Fourth-order central difference of the array-valued ``f`` at ``t``."""
    return (f(t - 2 * h) - 8 * f(t - h) + 8 * f(t + h) - f(t + 2 * h)) / (12 * h)


def time_range(traj: Trajectory) -> tuple[float, float]:
    """Times to draw from: for a waypoint path, the moving part away from the rests."""
    if isinstance(traj, WaypointTrajectory):
        return float(traj.times[0]) + 1.0, float(traj.times[-1]) - 1.0
    return -400.0, 400.0


@pytest.mark.parametrize("name", CASES)
@SETTINGS
@given(u=st.floats(0.0, 1.0))
def test_derivatives_match_finite_differences_and_heading_is_tangent(name, u):
    traj, scale = CASES[name]
    lo, hi = time_range(traj)
    t = lo + u * (hi - lo)
    h = 1e-3 * scale
    eta, eta_dot, eta_ddot = traj.evaluate(t)
    fd_dot = fd(lambda s: traj.evaluate(s)[0], t, h)
    fd_ddot = fd(lambda s: traj.evaluate(s)[1], t, h)
    np.testing.assert_allclose(eta_dot, fd_dot, rtol=1e-7, atol=1e-10)
    np.testing.assert_allclose(eta_ddot, fd_ddot, rtol=1e-6, atol=1e-10)
    speed = math.hypot(eta_dot[0], eta_dot[1])
    if speed == 0.0:  # a hovering line keeps its heading field
        assert eta[3] == traj.heading and eta_dot[3] == 0.0
    else:  # psi_d points along the horizontal velocity
        np.testing.assert_allclose(
            [math.cos(eta[3]), math.sin(eta[3])], eta_dot[:2] / speed, atol=1e-12
        )


@pytest.mark.parametrize("name", CASES)
def test_heading_is_unwrapped(name):
    traj, scale = CASES[name]
    lo, hi = time_range(traj)
    t = np.linspace(lo, hi, 20001)
    eta, eta_dot, _ = traj.evaluate(t)
    step = np.abs(np.diff(eta[:, 3]))
    bound = np.abs(eta_dot[:, 3]).max() * (t[1] - t[0])
    assert step.max() <= 1.01 * bound + 1e-12


@SETTINGS
@given(
    cx=st.floats(-50, 50),
    cy=st.floats(-50, 50),
    radius=st.floats(0.1, 100),
    omega=st.floats(1e-3, 1.0) | st.floats(-1.0, -1e-3),
    phase=st.floats(-10, 10),
    depth=st.floats(-5, 50),
    t=st.floats(-1000, 1000),
)
def test_circle_is_exact(cx, cy, radius, omega, phase, depth, t):
    traj = CircleTrajectory(center=(cx, cy), radius=radius, omega=omega, phase=phase, depth=depth)
    eta, eta_dot, eta_ddot = traj.evaluate(t)
    offset = eta[:2] - (cx, cy)
    assert math.hypot(*offset) == pytest.approx(radius, rel=1e-9)
    assert math.hypot(*eta_dot[:2]) == pytest.approx(abs(omega) * radius, rel=1e-9)
    # centripetal acceleration omega^2 R towards the centre
    np.testing.assert_allclose(eta_ddot[:2], -omega**2 * offset, rtol=1e-9, atol=1e-12 * radius)
    assert eta[2] == depth and eta_dot[2] == 0.0 and eta_ddot[2] == 0.0
    assert eta_dot[3] == pytest.approx(omega, rel=1e-9)
    assert eta_ddot[3] == pytest.approx(0.0, abs=1e-12)
    # unwrapped: the heading turns by exactly omega t
    psi0 = traj.evaluate(0.0)[0][3]
    assert eta[3] - psi0 == pytest.approx(omega * t, rel=1e-9, abs=1e-9)


def test_circle_starts_at_phase_and_heads_along_tangent():
    eta, _, _ = CircleTrajectory(center=(1, 2), radius=3, omega=-0.2, phase=math.pi / 2).evaluate(0.0)
    np.testing.assert_allclose(eta, [1, 5, 0, 0], atol=1e-12)  # at the top, clockwise -> heading +x


@SETTINGS
@given(t=st.floats(-1000, 1000), dive=st.floats(-1, 1))
def test_helix_depth_and_circle_part(t, dive):
    helix = HelixTrajectory(center=(4, -1), radius=6, omega=-0.07, phase=1.0, depth=3.0, dive_rate=dive)
    circle = CircleTrajectory(center=(4, -1), radius=6, omega=-0.07, phase=1.0, depth=3.0)
    h_eta, h_dot, h_ddot = helix.evaluate(t)
    assert h_eta[2] == pytest.approx(3.0 + dive * t, rel=1e-12, abs=1e-12)
    assert h_dot[2] == dive and h_ddot[2] == 0.0
    for h, c in zip((h_eta, h_dot, h_ddot), circle.evaluate(t)):
        np.testing.assert_array_equal(h[[0, 1, 3]], c[[0, 1, 3]])


@pytest.mark.parametrize("omega", [0.05, -0.13])
@SETTINGS
@given(t=st.floats(-500, 500))
def test_figure_eight_closes_after_one_period(omega, t):
    traj = FigureEightTrajectory(center=(2, -3), a=8, b=3, omega=omega, depth=4)
    assert traj.period == pytest.approx(2 * math.pi / abs(omega))
    for now, later in zip(traj.evaluate(t), traj.evaluate(t + traj.period)):
        np.testing.assert_allclose(later, now, rtol=1e-9, atol=1e-9)
    # half a period later: the mirror point in the other lobe, same y
    eta, half = traj.evaluate(t)[0], traj.evaluate(t + traj.period / 2)[0]
    assert half[0] - 2 == pytest.approx(-(eta[0] - 2), abs=1e-9)
    assert half[1] == pytest.approx(eta[1], abs=1e-9)


def test_figure_eight_shape():
    traj = FigureEightTrajectory(center=(2, -3), a=8, b=3, omega=0.05, depth=4)
    eta = traj.evaluate(np.linspace(0, traj.period, 40001))[0]
    assert np.abs(eta[:, 0] - 2).max() == pytest.approx(8, rel=1e-6)
    assert np.abs(eta[:, 1] + 3).max() == pytest.approx(3, rel=1e-6)
    assert np.all(eta[:, 2] == 4)
    # crosses the centre at t = 0 and t = T/2, with mirror-image headings
    start, middle = traj.evaluate(np.array([0.0, traj.period / 2]))[0]
    np.testing.assert_allclose(start[:2], [2, -3], atol=1e-12)
    np.testing.assert_allclose(middle[:2], [2, -3], atol=1e-12)
    assert start[3] == pytest.approx(math.atan2(2 * 3, 8))
    assert math.cos(middle[3]) == pytest.approx(-math.cos(start[3]))


@SETTINGS
@given(t=st.floats(-1000, 1000))
def test_line_formula(t):
    traj = LineTrajectory(start=(1, 2, 3), heading=2.0, speed=0.7, dive_rate=0.01)
    eta, eta_dot, eta_ddot = traj.evaluate(t)
    expected = [1 + 0.7 * math.cos(2.0) * t, 2 + 0.7 * math.sin(2.0) * t, 3 + 0.01 * t, 2.0]
    np.testing.assert_allclose(eta, expected, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(eta_dot, [0.7 * math.cos(2.0), 0.7 * math.sin(2.0), 0.01, 0], atol=1e-15)
    assert np.all(eta_ddot == 0)


def chord_times(points, speed):
    p = np.asarray(points, dtype=float)
    return np.concatenate(([0.0], np.cumsum(np.sqrt((np.diff(p, axis=0) ** 2).sum(axis=1))))) / speed


def test_waypoints_pass_through_points_at_chord_times():
    traj = WaypointTrajectory(points=SQUARE, speed=0.6)
    times = chord_times(SQUARE, 0.6)
    np.testing.assert_allclose(traj.times, times, rtol=1e-14)
    np.testing.assert_allclose(traj.evaluate(times)[0][:, :3], SQUARE, atol=1e-10)


def test_waypoints_start_and_end_at_rest():
    traj = WaypointTrajectory(points=SQUARE, speed=0.6)
    t0, t1 = traj.times[0], traj.times[-1]
    eta, eta_dot, eta_ddot = traj.evaluate(np.array([t0, t1]))
    np.testing.assert_allclose(eta_dot, 0, atol=1e-12)
    np.testing.assert_allclose(eta_ddot, 0, atol=1e-12)
    before = traj.evaluate(np.array([-100.0, -1.0]))
    after = traj.evaluate(np.array([t1 + 1.0, t1 + 100.0]))
    np.testing.assert_allclose(before[0][:, :3], [SQUARE[0]] * 2, atol=1e-12)
    np.testing.assert_allclose(after[0][:, :3], [SQUARE[-1]] * 2, atol=1e-12)
    for held in (before, after):
        assert np.all(held[1] == 0) and np.all(held[2] == 0)
    # the held heading is the limit of the tangent heading: psi_d is continuous
    assert before[0][0, 3] == pytest.approx(traj.evaluate(t0 + 1e-3)[0][3], abs=1e-4)
    assert after[0][0, 3] == pytest.approx(traj.evaluate(t1 - 1e-3)[0][3], abs=1e-4)


def test_waypoints_piecewise_polynomial():
    traj = WaypointTrajectory(points=SQUARE, speed=0.6)
    breaks, coeffs = traj.piecewise_polynomial()
    assert breaks.shape == (len(SQUARE),) and coeffs.shape == (len(SQUARE) - 1, 6, 3)
    np.testing.assert_array_equal(breaks, traj.times)
    for array in (breaks, coeffs):
        with pytest.raises(ValueError):
            array[0] = 1.0
    rng = np.random.default_rng(1)
    t = rng.uniform(breaks[0], breaks[-1], 50)
    i = np.searchsorted(breaks, t, side="right") - 1
    poly = np.array([[np.polyval(coeffs[k, :, j], s - breaks[k]) for j in range(3)] for k, s in zip(i, t)])
    np.testing.assert_allclose(traj.evaluate(t)[0][:, :3], poly, rtol=1e-12, atol=1e-12)


def test_waypoint_heading_unwraps_over_two_laps():
    laps = [[0, 0, 0], [10, 0, 0], [10, 10, 1], [0, 10, 1]] * 2 + [[0, 0, 2]]
    traj = WaypointTrajectory(points=laps, speed=1.0)
    t = np.linspace(traj.times[0], traj.times[-1], 40001)
    eta, eta_dot, _ = traj.evaluate(t)
    assert np.abs(np.diff(eta[:, 3])).max() <= 1.01 * np.abs(eta_dot[:, 3]).max() * (t[1] - t[0])
    # two counter-clockwise laps: the heading turns by about 4 pi
    assert eta[-1, 3] - eta[0, 3] == pytest.approx(4 * math.pi, abs=math.pi / 2)


def test_two_waypoints_make_a_straight_run():
    traj = WaypointTrajectory(points=[[1, 1, 0], [4, 5, 2]], speed=0.5)
    assert traj.times[-1] == pytest.approx(math.sqrt(29) / 0.5)
    t = np.linspace(-5, traj.times[-1] + 5, 101)
    eta, eta_dot, _ = traj.evaluate(t)
    np.testing.assert_allclose(eta[:, 3], math.atan2(4, 3), atol=1e-9)
    np.testing.assert_allclose(eta_dot[:, 3], 0, atol=1e-9)
    along = (eta[:, :3] - [1, 1, 0]) / np.array([3, 4, 2])
    np.testing.assert_allclose(along - along[:, :1], 0, atol=1e-9)  # stays on the segment


def test_vertical_waypoints_hold_zero_heading():
    traj = WaypointTrajectory(points=[[2, 3, 0], [2, 3, 5]], speed=0.25)
    eta, eta_dot, eta_ddot = traj.evaluate(np.linspace(-1, 25, 27))
    assert np.all(eta[:, 3] == 0) and np.all(eta_dot[:, 3] == 0) and np.all(eta_ddot[:, 3] == 0)
    assert eta[-1, 2] == 5.0 and traj.moves_depth


@SETTINGS
@given(t=st.floats(-1000, 1000), heading=st.floats(-4, 4), amplitude=st.floats(0, 20))
def test_sine_weaves_about_its_line(t, heading, amplitude):
    """In the line's frame: along = speed t, across = A sin(2 pi speed t / wavelength), and the heading
    swings about chi by atan of the lateral slope, never more than atan(2 pi A / wavelength)."""
    tr = SineTrajectory(start=(3, 4, 1), heading=heading, speed=0.6, amplitude=amplitude, wavelength=40.0)
    eta, eta_dot, _ = tr.evaluate(t)
    d = eta[:2] - np.array([3.0, 4.0])
    along = d[0] * math.cos(heading) + d[1] * math.sin(heading)
    across = -d[0] * math.sin(heading) + d[1] * math.cos(heading)
    k = 2 * math.pi / 40.0
    assert along == pytest.approx(0.6 * t, abs=1e-9)
    assert across == pytest.approx(amplitude * math.sin(k * 0.6 * t), abs=1e-9)
    swing = math.atan(amplitude * k * math.cos(k * 0.6 * t))
    assert eta[3] == pytest.approx(heading + swing, abs=1e-12)
    assert abs(eta[3] - heading) <= math.atan(amplitude * k) + 1e-12
    assert eta[2] == 1.0 and eta_dot[2] == 0.0


@pytest.mark.parametrize("name", CASES)
def test_vectorised_equals_scalar(name):
    traj, _ = CASES[name]
    end = traj.times[-1] if isinstance(traj, WaypointTrajectory) else 300.0
    t = np.linspace(-20.0, end + 20.0, 37)
    vector = traj.evaluate(t)
    scalar = [traj.evaluate(float(s)) for s in t]
    for k in range(3):
        assert vector[k].shape == (t.size, 4) and vector[k].dtype == np.float64
        assert scalar[0][k].shape == (4,)
        np.testing.assert_allclose(vector[k], [s[k] for s in scalar], rtol=1e-14, atol=1e-14)


@pytest.mark.parametrize(
    ("traj", "period", "horizontal", "moves_depth"),
    [
        (CircleTrajectory(omega=-0.1), 2 * math.pi / 0.1, 2 * math.pi / 0.1, False),
        (HelixTrajectory(omega=0.2), None, 2 * math.pi / 0.2, True),
        (HelixTrajectory(omega=0.2, dive_rate=0), 2 * math.pi / 0.2, 2 * math.pi / 0.2, False),
        (FigureEightTrajectory(omega=0.05), 2 * math.pi / 0.05, 2 * math.pi / 0.05, False),
        (LineTrajectory(), None, None, False),
        (LineTrajectory(dive_rate=-0.1), None, None, True),
        (WaypointTrajectory(points=[[0, 0, 1], [5, 0, 1]]), None, None, False),
        (WaypointTrajectory(points=[[0, 0, 1], [5, 0, 2]]), None, None, True),
        (SineTrajectory(), None, None, False),
        (SineTrajectory(dive_rate=0.1), None, None, True),
    ],
)
def test_period_and_depth_flags(traj, period, horizontal, moves_depth):
    assert traj.period == (None if period is None else pytest.approx(period))
    assert traj.horizontal_period == (None if horizontal is None else pytest.approx(horizontal))
    assert traj.moves_depth is moves_depth


def test_registry():
    assert set(TRAJECTORIES) == {"circle", "helix", "figure-eight", "line", "waypoints", "sine"}
    for kind, cls in TRAJECTORIES.items():
        assert cls.kind == kind and issubclass(cls, Trajectory)
    with pytest.raises(dataclasses.FrozenInstanceError):
        CircleTrajectory().radius = 3.0


def plain(value) -> bool:
    if isinstance(value, list):
        return all(plain(v) for v in value)
    return type(value) is float


@pytest.mark.parametrize("name", CASES)
def test_params_round_trip(name):
    traj, _ = CASES[name]
    params = traj.params()
    assert "kind" not in params and all(plain(v) for v in params.values())
    again = trajectory_from_dict({"kind": traj.kind, **params})
    assert again == traj and hash(again) == hash(traj)
    np.testing.assert_array_equal(again.evaluate(7.0)[2], traj.evaluate(7.0)[2])


def test_defaults_from_dict():
    assert trajectory_from_dict({"kind": "circle"}) == CircleTrajectory()
    assert CircleTrajectory().params() == {
        "center": [0.0, 0.0], "radius": 10.0, "omega": 0.05, "phase": 0.0, "depth": 0.0
    }
    assert HelixTrajectory().dive_rate == 0.02 and FigureEightTrajectory().b == 5.0
    assert LineTrajectory().params() == {
        "start": [0.0, 0.0, 0.0], "heading": 0.0, "speed": 0.5, "dive_rate": 0.0
    }
    assert WaypointTrajectory(points=[[0, 0, 0], [1, 0, 0]]).speed == 0.5


@pytest.mark.parametrize(
    ("data", "error", "match"),
    [
        ({"kind": "circle", "radius": -1}, ConfigError, r"trajectory\.radius must be > 0"),
        ({"kind": "helix", "radius": 0}, ConfigError, r"trajectory\.radius must be > 0"),
        ({"kind": "circle", "omega": 0}, ConfigError, r"trajectory\.omega must be nonzero"),
        ({"kind": "figure-eight", "omega": 0.0}, ConfigError, r"trajectory\.omega must be nonzero"),
        ({"kind": "figure-eight", "b": -2}, ConfigError, r"trajectory\.b must be > 0"),
        ({"kind": "circle", "radius": "ten"}, ConfigTypeError, r"trajectory\.radius must be a number"),
        ({"kind": "circle", "omega": True}, ConfigTypeError, r"trajectory\.omega must be a number"),
        ({"kind": "helix", "dive_rate": "x"}, ConfigTypeError, r"trajectory\.dive_rate must be a number"),
        ({"kind": "circle", "phase": math.nan}, ConfigError, r"trajectory\.phase must be finite"),
        ({"kind": "circle", "center": [1, 2, 3]}, ConfigError, r"trajectory\.center must have 2 entries"),
        ({"kind": "line", "start": [0, 0]}, ConfigError, r"trajectory\.start must have 3 entries"),
        ({"kind": "line", "speed": -0.1}, ConfigError, r"trajectory\.speed must be >= 0"),
        ({"kind": "sine", "speed": 0}, ConfigError, r"trajectory\.speed must be > 0"),
        ({"kind": "sine", "amplitude": -1}, ConfigError, r"trajectory\.amplitude must be >= 0"),
        ({"kind": "sine", "wavelength": 0}, ConfigError, r"trajectory\.wavelength must be > 0"),
        ({"kind": "sine", "heading": "north"}, ConfigTypeError, r"trajectory\.heading must be a number"),
        ({"kind": "waypoints"}, ConfigError, r"missing key 'trajectory\.points'"),
        ({"kind": "waypoints", "points": [[0, 0, 0]]}, ConfigError, r"trajectory\.points must have at least 2 "),
        ({"kind": "waypoints", "points": "abc"}, ConfigTypeError, r"trajectory\.points must be a list"),
        (
            {"kind": "waypoints", "points": [[0, 0, 0], [1, 1, 1], [1, 1, 1]]},
            ConfigError,
            r"trajectory\.points\[2\] repeats trajectory\.points\[1\]",
        ),
        (
            {"kind": "waypoints", "points": [[0, 0, 0], [1, "x", 1]]},
            ConfigTypeError,
            r"trajectory\.points\[1\]\[1\] must be a number",
        ),
        (
            {"kind": "waypoints", "points": [[0, 0, 0], [1, 1]]},
            ConfigError,
            r"trajectory\.points\[1\] must have 3 entries",
        ),
        (
            {"kind": "waypoints", "points": [[0, 0, 0], [1, 0, 0]], "speed": 0},
            ConfigError,
            r"trajectory\.speed must be > 0",
        ),
        ({"kind": "cirle"}, ConfigError, r"unknown trajectory 'cirle' \(did you mean 'circle'\?\)"),
        ({"kind": "figure_eight"}, ConfigError, r"did you mean 'figure-eight'"),
        ({"kind": "circle", "radus": 3}, ConfigError, r"'trajectory\.radus' \(did you mean 'radius'\?\)"),
        ({"kind": "circle", "dive_rate": 0.1}, ConfigError, r"unknown key 'trajectory\.dive_rate'"),
        ({"radius": 3}, ConfigError, r"missing key 'trajectory\.kind'"),
        ({"kind": 3}, ConfigTypeError, r"trajectory\.kind must be a string"),
    ],
)
def test_validation_errors(data, error, match):
    with pytest.raises(error, match=match):
        trajectory_from_dict(data)


def test_errors_carry_the_field_and_direct_construction_validates():
    with pytest.raises(ConfigError, match=r"trajectory\.radius") as info:
        CircleTrajectory(radius=-3)
    assert info.value.field == "trajectory.radius"
    with pytest.raises(ConfigError) as info:
        trajectory_from_dict({"kind": "line", "sped": 1})
    assert info.value.field == "trajectory.sped"
    with pytest.raises(ConfigTypeError, match="trajectory must be a table"):
        trajectory_from_dict([("kind", "circle")])
