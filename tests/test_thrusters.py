"""Thrusters and their joint allocation, the open-water propeller, lift-built fins, actuators in vehicle files.

Allocation is checked against an independent answer, :func:`scipy.optimize.lsq_linear`, on the
same weighted, bounded least-squares problem.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.optimize import lsq_linear

import auvsim
from auvsim.actuators import Fin, Propeller, Thruster, actuators_from_tables, actuators_to_toml
from auvsim.actuators.allocation import REGULARISATION, SCRATCH, allocate_thrusters
from auvsim.actuators.body import propeller_allocate, propeller_forces
from auvsim.actuators.thruster import thruster_forces, thruster_rate
from auvsim.core.errors import ConfigError
from auvsim.simulation.integrate6 import ACTUATOR_KINDS6
from auvsim.simulation.six_dof import LinearFeedback6, _pack_actuators
from auvsim.vehicles.body6 import load_vehicle6, vehicle6_from_dict, vehicle_to_toml6
from auvsim.vehicles.model6 import model6
from auvsim.simulation.integrate6 import SCRATCH6

THRUSTER = ACTUATOR_KINDS6.index(Thruster)


def _allocate(thrusters, demand):
    """Thrusts the allocation kernel gives for ``demand``, and the force they make."""
    pa, ia, _ = _pack_actuators(tuple(thrusters))
    c = np.zeros(len(thrusters))
    allocate_thrusters(pa, ia, np.asarray(demand, float), c, np.zeros(SCRATCH["size"]), THRUSTER)
    B = np.column_stack([t.column for t in thrusters])
    return c, B @ c


def _reference(thrusters, demand):
    """The same problem by scipy's bounded least squares (rows no thruster touches dropped)."""
    B = np.column_stack([t.column for t in thrusters])
    rows = np.abs(B).max(axis=1) > 0
    # the Tikhonov term, relative to the largest squared column (auvsim.actuators.allocation.REGULARISATION)
    eps = math.sqrt(REGULARISATION * max(1.0, float((B[rows] ** 2).sum(axis=0).max())))
    A = np.vstack([B[rows], eps * np.eye(B.shape[1])])
    b = np.r_[np.asarray(demand, float)[rows], np.zeros(B.shape[1])]
    sol = lsq_linear(A, b, bounds=([t.min_thrust for t in thrusters], [t.max_thrust for t in thrusters]),
                     method="bvls", tol=1e-15)
    return sol.x, B @ sol.x


def _thruster(name, direction, position, lo=-50.0, hi=50.0, T=0.2):
    return Thruster(name, direction=direction, position=position, min_thrust=lo, max_thrust=hi, time_constant=T)


#: A four-thruster set for surge, sway and yaw (redundant in sway and yaw), as on a survey AUV.
SET4 = (_thruster("port", (1, 0, 0), (-0.5, -0.2, 0), lo=-20, hi=40), _thruster("starboard", (1, 0, 0), (-0.5, 0.2, 0), lo=-20, hi=40),
        _thruster("bow", (0, 1, 0), (0.6, 0, 0), lo=-15, hi=15), _thruster("stern", (0, 1, 0), (-0.6, 0, 0), lo=-15, hi=15))


def test_a_thruster_makes_its_column_times_its_thrust_and_lags_within_its_limits():
    t = _thruster("bow", (0, 2, 0), (0.6, 0, 0.1), lo=-10, hi=30)
    assert t.direction == (0.0, 1.0, 0.0)
    np.testing.assert_allclose(t.column, [0, 1, 0, -0.1, 0, 0.6], atol=1e-15)
    tau = np.zeros(6)
    thruster_forces(t.pack(), 0, 5.0, 1.0, tau)
    np.testing.assert_allclose(tau, 5.0 * t.column, rtol=1e-15)
    assert thruster_rate(t.pack(), 0, 0.0, 100.0) == pytest.approx(30.0 / 0.2)
    assert thruster_rate(t.pack(), 0, 0.0, -100.0) == pytest.approx(-10.0 / 0.2)


def test_inside_the_limits_the_thrusters_make_the_demand_and_share_it_with_least_norm():
    demand = [30.0, 8.0, 0.0, 0.0, 0.0, 2.0]
    c, force = _allocate(SET4, demand)
    np.testing.assert_allclose(force[[0, 1, 5]], [30.0, 8.0, 2.0], atol=1e-8)
    B = np.column_stack([t.column for t in SET4])[[0, 1, 5]]
    np.testing.assert_allclose(c, np.linalg.lstsq(B, np.array(demand)[[0, 1, 5]], rcond=None)[0], atol=1e-10)
    assert c[0] - c[1] == pytest.approx(1.0, abs=1e-9)  # part of the yaw moment comes from differential surge
    np.testing.assert_allclose(c, _reference(SET4, demand)[0], atol=1e-6)


@settings(max_examples=60, deadline=None)
@given(demand=st.lists(st.floats(-120, 120), min_size=6, max_size=6),
       scale=st.floats(0.1, 3.0))
def test_allocation_is_the_bounded_least_squares_solution_inside_and_outside_the_limits(demand, scale):
    """For any demand, achievable or not: the force made is scipy's bounded least-squares force."""
    demand = np.array(demand) * scale
    _, force = _allocate(SET4, demand)
    _, expected = _reference(SET4, demand)
    np.testing.assert_allclose(force, expected, atol=1e-6 * (1 + np.abs(expected).max()))


def test_nearly_parallel_thrusters_near_a_limit_get_the_exact_bounded_least_squares_split():
    """Three thrusters within 0.02 rad of each other, one of them small: coordinate descent alone stalls
    far from the optimum here; the active-set finish reaches it."""
    a = 0.02
    thrusters = (_thruster("a", (1, 0, 0), (0, 0, 0), lo=-10, hi=10),
                 _thruster("b", (math.cos(a), math.sin(a), 0), (0, 0, 0), lo=-100, hi=100),
                 _thruster("c", (math.cos(a), -math.sin(a), 0), (0, 0, 0), lo=-100, hi=100))
    demand = [150.0, 1.0, 0, 0, 0, 0]
    c, force = _allocate(thrusters, demand)
    u, expected = _reference(thrusters, demand)
    np.testing.assert_allclose(c, u, atol=1e-5)
    np.testing.assert_allclose(force, expected, atol=1e-8)
    assert c[0] == 10.0  # the small one at its limit


def test_beyond_the_limits_the_thrusters_stop_at_them_and_the_run_records_the_shortfall():
    c, force = _allocate(SET4, [200.0, 0, 0, 0, 0, 0])
    np.testing.assert_allclose(c[:2], [40.0, 40.0], rtol=1e-12)
    assert force[0] == pytest.approx(80.0)
    assert all(SET4[0].saturated(np.array([c[0]]))) and not any(SET4[2].saturated(np.array([c[2]])))


def test_a_thruster_run_is_the_same_on_both_engines_and_holds_a_sway_offset():
    """A neutral REMUS-like body with the four thrusters holds y = 2 m by sway thrust alone."""
    v = load_vehicle6("remus100").replace(B=299.0, W=299.0, r_g=(0.0, 0.0, 0.02), actuators=SET4)
    K = np.zeros((6, 12))
    K[1, 1], K[1, 7], K[5, 5], K[5, 11], K[0, 6] = 20.0, 40.0, 40.0, 20.0, 30.0
    law = LinearFeedback6(K=K, x_ref=(0, 2.0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0))
    runs = [auvsim.simulate6(model6(v), np.zeros(12), 10.0, 0.01, law, actuators=v.actuators, record_every=100,
                             path=path) for path in ("reference", "compiled")]
    for r in runs:
        assert r.success, r.message
    np.testing.assert_allclose(runs[0].x, runs[1].x, rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(runs[0].actuator_states, runs[1].actuator_states, rtol=1e-9, atol=1e-9)
    r = auvsim.simulate6(model6(v), np.zeros(12), 60.0, 0.01, law, actuators=v.actuators, record_every=100)
    assert r.x[-1, 1] == pytest.approx(2.0, abs=1e-3)
    B = np.column_stack([t.column for t in SET4])
    np.testing.assert_allclose(r.tau, r.actuator_states @ B.T, atol=1e-12)  # the force is what the thrusts make
    for k in (0, 5, -1):  # and the commands are the allocation of the recorded demand
        np.testing.assert_allclose(r.commands[k], _allocate(SET4, r.tau_demand[k])[0], atol=1e-12)


def _steady_force(actuators, demand, u=1.5, commands="allocated"):
    """Commands for ``demand`` at surge speed u, and the force once every actuator has settled at them."""
    from auvsim.simulation.integrate6 import _evaluate

    pa, ia, _ = _pack_actuators(tuple(actuators), commands)
    q = np.zeros(102)
    q[:6] = demand  # a law of only feed-forward: the demand itself
    X = np.zeros(28)
    X[6] = u
    tau, c = np.zeros(6), np.zeros(8)
    _evaluate(q, pa, ia, np.zeros(3), 0.0, X, tau, np.zeros(6), c, np.zeros(SCRATCH6), np.zeros(8))
    n = len(actuators)
    X[12:12 + n] = [np.clip(c[j], *a.bounds) for j, a in enumerate(actuators)]
    _evaluate(q, pa, ia, np.zeros(3), 0.0, X, tau, np.zeros(6), c, np.zeros(SCRATCH6), np.zeros(8))
    return c[:n].copy(), tau.copy()


def test_thrusters_make_what_a_rudder_leaves_its_side_force_and_its_shortfall():
    """Rudder on N with bow and stern tunnel thrusters on Y and N: settled, the force is the demand on both
    rows. The rudder takes N; the thrusters take Y less the rudder's side force; and when the rudder
    saturates they make up the rest of N."""
    rudder = load_vehicle6("remus100").actuators[1]
    tunnels = SET4[2:]
    c, tau = _steady_force((rudder, *tunnels), [0, 5.0, 0, 0, 0, 2.0])
    np.testing.assert_allclose(tau[[1, 5]], [5.0, 2.0], atol=1e-9)
    assert c[0] == pytest.approx(2.0 / (-6.15 * 2.25))  # the rudder alone makes N
    c, tau = _steady_force((rudder, *tunnels), [0, 0.0, 0, 0, 0, -8.0])  # the rudder saturates at -3.6 N m
    np.testing.assert_allclose(tau[[1, 5]], [0.0, -8.0], atol=1e-9)
    assert abs(c[0]) > rudder.max_angle


def test_a_law_may_command_the_actuators_directly():
    """commands = "direct": output j is actuator j's command; no allocation."""
    propeller, rudder = load_vehicle6("remus100").actuators[:2]
    c, tau = _steady_force((propeller, rudder), [150.0, 0.1, 0, 0, 0, 0], commands="direct")
    np.testing.assert_allclose(c, [150.0, 0.1])
    assert tau[0] == pytest.approx(propeller.k_T * 150.0**2) and tau[5] == pytest.approx(-6.15 * 2.25 * 0.1)
    with pytest.raises(ConfigError) as info:
        _pack_actuators((propeller,), "manual")
    assert info.value.field == "commands"
    with pytest.raises(ConfigError):
        _pack_actuators(tuple(_thruster(f"t{i}", (0, 1, 0), (i, 0, 0)) for i in range(7)), "direct")


@pytest.mark.parametrize("name", ["bow thruster", "a.b", "u", "tau_X", "fin_command", "", "9th"])
def test_an_actuator_name_must_be_a_plain_word_that_is_no_column_already(name):
    with pytest.raises((ConfigError, TypeError)):
        _thruster(name, (0, 1, 0), (0.6, 0, 0))


def test_a_thruster_direction_reads_back_equal():
    t = _thruster("bow", (1.0, 1.0, 0.0), (0.6, 0, 0))
    assert t.direction == pytest.approx((math.sqrt(0.5), math.sqrt(0.5), 0.0))
    again = Thruster(t.name, direction=t.direction, position=t.position, min_thrust=t.min_thrust,
                     max_thrust=t.max_thrust, time_constant=t.time_constant)
    assert again == t


@pytest.mark.parametrize("u_r", [0.0, 1.5, -0.5])
@pytest.mark.parametrize("thrust", [4.0, 0.3, -2.0])
def test_an_open_water_propeller_is_inverted_exactly_at_its_advance_speed(u_r, thrust):
    """K_T(J) = 0.4 - 0.3 J, D = 0.15 m: the allocated shaft speed makes exactly the demanded thrust."""
    prop = Propeller.open_water("prop", diameter=0.15, K_T=(0.4, -0.3), K_Q=(0.05, -0.04), wake_fraction=0.1,
                                max_speed=300.0, time_constant=0.3)
    n = propeller_allocate(prop.pack(), 0, np.array([thrust, 0, 0, 0, 0, 0]), u_r)
    tau = np.zeros(6)
    propeller_forces(prop.pack(), 0, n, u_r, tau)
    assert tau[0] == pytest.approx(thrust, rel=1e-12)
    # the map itself, at this shaft speed: rho D^4 K_T(J) n_s |n_s| with J = (1 - w) u_r / (n_s D)
    n_s = n / (2 * math.pi)
    J = 0.9 * u_r / (n_s * 0.15)
    assert tau[0] == pytest.approx(1025 * 0.15**4 * (0.4 - 0.3 * J) * n_s * abs(n_s), rel=1e-12)
    assert tau[3] == pytest.approx(1025 * 0.15**5 * (0.05 - 0.04 * J) * n_s * abs(n_s), rel=1e-12)


def test_a_fin_from_its_lift_has_the_sname_signs_of_remus_100():
    """Lift 9.64 N per (m/s)^2 rad at 0.638 m aft gives Prestero's N_uudr and M_uuds (-6.15)."""
    c = 9.64
    area = 2 * c / (1025 * 3.0)
    rudder = Fin.from_lift("rudder", plane="vertical", area=area, lift_slope=3.0, position=(-0.638, 0, 0),
                           max_angle=0.26, max_rate=0.5, time_constant=0.1)
    planes = Fin.from_lift("planes", plane="horizontal", area=area, lift_slope=3.0, position=(-0.638, 0, 0),
                           max_angle=0.26, max_rate=0.5, time_constant=0.1)
    assert dict(rudder.forces) == pytest.approx({"Y": 9.64, "N": -6.15}, abs=0.01)
    assert dict(planes.forces) == pytest.approx({"Z": -9.64, "M": -6.15}, abs=0.01)
    with pytest.raises(ConfigError) as info:
        Fin.from_lift("x", plane="diagonal", area=1, lift_slope=1, position=(0, 0, 0), max_angle=0.2, max_rate=1,
                      time_constant=0.1)
    assert info.value.field == "actuators.x.plane"


def test_remus_100_ships_its_actuators_and_a_vehicle_file_round_trips_them():
    v = load_vehicle6("remus100")
    assert [a.name for a in v.actuators] == ["propeller", "rudder", "stern_planes"]
    assert v.actuators[1].max_angle == math.radians(15.0) and dict(v.actuators[2].forces) == {"Z": -9.64, "M": -6.15}
    w = v.replace(actuators=(*v.actuators, SET4[2]))
    again = vehicle6_from_dict(_toml(vehicle_to_toml6(w)))
    assert again == w
    assert actuators_from_tables(_toml(actuators_to_toml(SET4))["actuators"]) == SET4


def _toml(text):
    import tomllib

    return tomllib.loads(text)


@pytest.mark.parametrize("tables, field", [
    ({"rud": {"kind": "wing"}}, "actuators.rud"),
    ({"rud": {"forces": {"N": 1.0}}}, "actuators.rud.kind"),
    ({"rud": {"kind": "fin", "forces": {"N": 1.0}, "max_angle": 0.2, "max_rate": 1, "time_constant": 0.1,
            "lag": 1}}, "actuators.rud"),
    ({"tun": {"kind": "thruster", "direction": [0, 0, 0], "position": [0, 0, 0], "min_thrust": -1, "max_thrust": 1,
            "time_constant": 0.1}}, "actuators.tun.direction"),
    ({"tun": {"kind": "thruster", "direction": [0, 1, 0], "position": [0, 0, 0], "min_thrust": 2, "max_thrust": 1,
            "time_constant": 0.1}}, "actuators.tun.min_thrust"),
    ({"tun": 3}, "actuators.tun"),
    ({f"tun{i}": {} for i in range(9)}, "actuators"),
])
def test_bad_actuator_tables_are_named(tables, field):
    with pytest.raises((ConfigError, TypeError)) as info:
        actuators_from_tables(tables)
    assert getattr(info.value, "field", None) is not None and info.value.field.startswith(field)


@settings(max_examples=200, deadline=None)
@given(st.integers(1, 8), st.integers(0, 2**32 - 1))
def test_the_in_kernel_cholesky_solve_is_numpys_solve(n, seed):
    """The allocation's kernels allocate nothing (so the compiled engine runs without Numba's runtime): each face's
    normal equations are solved in place, as numpy.linalg.solve solves them."""
    from auvsim.actuators.allocation import SCRATCH, cholesky_solve

    rng = np.random.default_rng(seed)
    M = rng.normal(size=(n, n))
    H = M @ M.T + 0.1 * np.eye(n)  # symmetric positive definite, as a face's normal matrix with eps is
    g = rng.normal(size=n)
    s = np.zeros(SCRATCH["size"])
    s[SCRATCH["H"]:SCRATCH["H"] + n * n] = H.ravel()
    s[SCRATCH["g"]:SCRATCH["g"] + n] = g
    assert cholesky_solve(s, SCRATCH["H"], SCRATCH["g"], SCRATCH["u"], n) == 0
    x = s[SCRATCH["u"]:SCRATCH["u"] + n]
    np.testing.assert_allclose(x, np.linalg.solve(H, g), rtol=1e-9, atol=1e-9 * np.abs(x).max())
    assert cholesky_solve(np.r_[-1.0, np.zeros(SCRATCH["size"])], 0, 1, 2, 1) == 1  # not positive definite


def test_the_compiled_6dof_engine_runs_without_numbas_runtime():
    from auvsim.simulation import engine6

    assert engine6.advance6.targetoptions.get("_nrt") is False


def test_parallel_thrusters_far_from_the_origin_are_allocated_as_bvls_allocates_them():
    """Two identical thrusters 1.4 km from the origin make each face's normal matrix singular to rounding unless
    the regularisation scales with the columns (it was absolute: the solve failed and wrong thrusts came back)."""
    far = (_thruster("a", (1, 0, 0), (0, 1000, 1000), lo=-10, hi=10), _thruster("b", (1, 0, 0), (0, 1000, 1000), lo=-10,
                                                                                hi=10),
           _thruster("sway", (0, 1, 0), (0, 0, 0), lo=-10, hi=10))
    rng = np.random.default_rng(7)
    for demand in rng.normal(scale=30.0, size=(200, 6)):
        c, made = _allocate(far, demand)
        ref, made_ref = _reference(far, demand)
        rows = np.abs(np.column_stack([t.column for t in far])).max(axis=1) > 0
        excess = np.sum((made - demand)[rows] ** 2) - np.sum((made_ref - demand)[rows] ** 2)
        assert excess <= 1e-9 * (1.0 + np.sum(demand[rows] ** 2))
        assert np.all(c >= -10.0 - 1e-12) and np.all(c <= 10.0 + 1e-12)
