"""The 6-DOF model (auvsim.vehicles.model6) and its vehicle format (auvsim.vehicles.body6).

Independent answers: the Newton-Euler rigid body of Eq. (2) (auvsim.vehicles.rigid_body, written
term by term); energy conserved over long DOP853 runs; Prestero's explicit added-mass Coriolis
coefficients; the closed-form roll period; the analytic steady speed and the drift with a current.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from profiles import examples
from scipy.integrate import solve_ivp

from auvsim.core.errors import ConfigError, ConfigTypeError
from auvsim import load_vehicle
from auvsim.vehicles.body6 import (MAX_COEFFICIENTS, Vehicle6, load_vehicle6, parse_coefficient, vehicle6_from_dict,
                                   vehicle6_presets)
from auvsim.vehicles.model6 import (MAX_PITCH, M_A, M_RB, J, coriolis, kinetic_energy, model6, potential_energy,
                                    restoring_forces, rhs6)
from auvsim.vehicles.rigid_body import rigid_body_forces

REMUS = load_vehicle6("remus100")
finite = st.floats(-3.0, 3.0, allow_nan=False)
six = st.lists(finite, min_size=6, max_size=6).map(np.array)


def _bare(v: Vehicle6, **changes) -> Vehicle6:
    """No hydrodynamic forces and no restoring forces (unless changes put them back)."""
    return v.replace(**{"hydrodynamics": {}, "W": 0.0, "B": 0.0, **changes})


def _run(model, x0, duration, tau=np.zeros(6), current=(0.0, 0.0, 0.0), **kw):
    return solve_ivp(lambda t, x: rhs6(t, x, tau, model, current), (0.0, duration), x0, method="DOP853",
                     rtol=1e-12, atol=1e-12, dense_output=True, **kw)


# -- the rigid body against Newton-Euler ---------------------------------------------------
@settings(max_examples=examples(60))
@given(nu=six, nu_dot=six)
def test_rigid_body_is_newton_euler(nu, nu_dot):
    """M_RB nu_dot + C_RB(nu) nu (Kirchhoff form of M_RB) equals Eq. (2), written term by term."""
    v4 = load_vehicle("vu2023-consistent").replace(Ixx=0.9, Iyy=1.3, zg=0.05)
    v6 = Vehicle6(m=v4.m, r_g=(v4.xg, v4.yg, v4.zg), inertia=((0.9, 0, 0), (0, 1.3, 0), (0, 0, v4.Iz)), W=0, B=0)
    M = M_RB(v6)
    expected = rigid_body_forces(v4, nu, nu_dot)
    np.testing.assert_allclose(M @ nu_dot + coriolis(M, nu) @ nu, expected, rtol=1e-12,
                               atol=1e-12 * (1 + np.abs(expected).max()))


@settings(max_examples=examples(60))
@given(nu=six, x=st.lists(finite, min_size=6, max_size=6).map(np.array))
def test_coriolis_is_skew_symmetric_and_does_no_work(nu, x):
    C = coriolis(M_RB(REMUS) + M_A(REMUS), nu)
    np.testing.assert_allclose(C, -C.T, atol=1e-12)
    assert abs(x @ C @ x) <= 1e-10 * (1 + np.abs(C).max() * (x @ x))


def test_added_mass_coriolis_is_prestero_s_explicit_terms():
    """The model builds the added-mass Coriolis forces from M_A; they must be the thesis's explicit
    cross terms and the added-mass parts of its combined terms (so that none is counted twice)."""
    MA = M_A(REMUS)
    names = "uvwpqr"

    def coefficient(row, i, j):
        f = lambda n: -(coriolis(MA, n) @ n)[row]  # noqa: E731 - the force on the right-hand side
        ei, ej = np.eye(6)[i], np.eye(6)[j]
        return f(ei) if i == j else f(ei + ej) - f(ei) - f(ej)

    found = {f"{'XYZKMN'[row]}_{names[i]}{names[j]}": coefficient(row, i, j)
             for row in range(6) for i in range(6) for j in range(i, 6) if abs(coefficient(row, i, j)) > 1e-12}
    prestero = {"X_wq": -35.5, "X_qq": -1.93, "X_vr": 35.5, "X_rr": -1.93, "Y_wp": 35.5, "Y_pq": 1.93,
                "Z_vp": -35.5, "Z_pr": 1.93, "M_vp": -1.93, "M_pr": 4.86, "N_wp": -1.93, "N_pq": -4.86,
                # added-mass parts of the combined terms: X_udot, -X_udot, the Munk moments, -Z_qdot, Y_rdot
                "Y_ur": -0.93, "Z_uq": 0.93, "M_uw": 34.57, "N_uv": -34.57, "M_uq": 1.93, "N_ur": 1.93}
    assert set(found) == set(prestero)
    for name, value in prestero.items():
        assert found[name] == pytest.approx(value, abs=0.01), name
    # the preset's combined coefficients are the thesis's totals less these parts
    thesis_totals = {"Y_ur": 5.22, "Z_uq": -5.22, "M_uw": 24.0, "N_uv": -24.0, "M_uq": -2.0, "N_ur": -2.0}
    for name, total in thesis_totals.items():
        assert REMUS.hydrodynamics[name] + found[name] == pytest.approx(total, abs=0.01), name


# -- energy -------------------------------------------------------------------------------
def test_kinetic_energy_is_conserved_without_damping_and_restoring():
    model = model6(_bare(REMUS))
    x0 = np.array([0, 0, 0, 0.1, -0.2, 0.3, 1.5, 0.2, -0.1, 0.4, 0.3, -0.5])
    sol = _run(model, x0, 40.0)
    assert sol.success
    energy = [kinetic_energy(model, x[6:]) for x in sol.y.T]
    assert max(abs(e - energy[0]) for e in energy) < 1e-9 * energy[0]
    assert np.ptp(sol.y[6]) > 0.1  # the motion is far from trivial: energy moves between the DOF


def test_kinetic_plus_potential_energy_is_conserved_with_restoring():
    v = _bare(REMUS, W=REMUS.W, B=REMUS.B)
    model = model6(v)
    x0 = np.array([0, 0, 0, 0.6, 0.3, 0.0, 1.0, 0.0, 0.0, 0.2, -0.1, 0.3])
    sol = _run(model, x0, 40.0)
    total = [kinetic_energy(model, x[6:]) + potential_energy(v, x[:6]) for x in sol.y.T]
    exchanged = np.ptp([potential_energy(v, x[:6]) for x in sol.y.T])  # 9 N of net buoyancy rising
    assert exchanged > 50 * kinetic_energy(model, x0[6:])
    # DOP853's own error (over 100 s: 9e-8 J at rtol 1e-12, 8e-9 J at 1e-13: it falls with the tolerance)
    assert max(abs(e - total[0]) for e in total) < 1e-10 * exchanged


def test_restoring_forces_are_the_gradient_of_the_potential():
    """g(eta) = J(eta)^T dV/d eta, by central differences of potential_energy."""
    eta = np.array([1.0, -2.0, 3.0, 0.4, -0.3, 0.7])
    grad = np.array([(potential_energy(REMUS, eta + h) - potential_energy(REMUS, eta - h)) / 2e-6
                     for h in np.eye(6) * 1e-6])
    Jm = J(eta)
    # dV/dt = grad . eta_dot = grad . J nu = (J^T grad) . nu, which is g . nu
    np.testing.assert_allclose(Jm.T @ grad, restoring_forces(REMUS, eta[3], eta[4]), atol=1e-7)


# -- closed forms -------------------------------------------------------------------------
def test_roll_period_at_rest_is_the_closed_form():
    """Undamped small roll of REMUS 100 trimmed neutral (B = W): omega^2 = z_g W [M^-1]_pp, where the
    inverse of M carries the added roll inertia K_pdot and the coupling with sway (m z_g) and yaw."""
    v = _bare(REMUS, W=REMUS.W, B=REMUS.W)
    model = model6(v)
    omega = math.sqrt(v.r_g[2] * v.W * model.M_inv[3, 3])
    # the same from the 2x2 sway-roll system, written out, as a check of the coupling's size
    m_v, m_p, c = model.M[1, 1], model.M[3, 3], model.M[1, 3]
    assert m_p == pytest.approx(REMUS.Ixx - REMUS.added_mass["K_pdot"]) and c == pytest.approx(-REMUS.m * 0.0196)
    period = 2 * math.pi / omega
    sol = _run(model, np.r_[0, 0, 0, 1e-4, 0, 0, np.zeros(6)], 5 * period,
               events=lambda t, x: x[9] if t > 0 else 1.0)  # p = 0: each extreme of the roll angle
    extremes = sol.t_events[0]
    assert len(extremes) >= 9
    measured = 2 * np.mean(np.diff(extremes))
    assert measured == pytest.approx(period, rel=1e-8)
    assert 2 * math.pi / math.sqrt(v.r_g[2] * v.W * m_v / (m_v * m_p - c * c)) == pytest.approx(period, rel=1e-3)
    assert 1.0 < period < 1.3  # 1.1 s: a small roll inertia over a 2 cm metacentric height


def test_steady_surge_speed_is_the_root_of_thrust_equals_drag():
    # Neutral, with the centre of gravity at the origin: thrust along x excites no other DOF (with r_g
    # below the origin it pitches the body, and the open-loop straight run of REMUS 100 is unstable).
    v = REMUS.replace(B=REMUS.W, r_g=(0.0, 0.0, 0.0))
    sol = _run(model6(v), np.zeros(12), 120.0, tau=np.array([3.86, 0, 0, 0, 0, 0]))
    assert sol.y[6, -1] == pytest.approx(math.sqrt(3.86 / 1.62), rel=1e-6)  # 1.54 m/s, the cruise speed
    np.testing.assert_allclose(sol.y[7:, -1], 0.0, atol=1e-12)


def test_a_constant_current_only_carries_the_motion_relative_to_the_water():
    """Galilean invariance: in a constant current V_c, the motion relative to the water is the motion in
    still water, and the position is carried by V_c t (an exact answer, independent of the model's terms)."""
    model, current = model6(REMUS), np.array([0.2, -0.3, 0.05])
    eta0, nu0 = np.array([0, 0, 0, 0.1, -0.05, 0.8]), np.array([1.2, 0.1, -0.05, 0.02, 0.03, -0.1])
    still = _run(model, np.r_[eta0, nu0], 15.0)
    nu_c = np.r_[J(eta0)[:3, :3].T @ current, np.zeros(3)]
    moving = _run(model, np.r_[eta0, nu0 + nu_c], 15.0, current=current)
    for t in (5.0, 10.0, 15.0):
        a, b = still.sol(t), moving.sol(t)
        np.testing.assert_allclose(b[:3] - current * t, a[:3], atol=1e-8)
        np.testing.assert_allclose(b[3:6], a[3:6], atol=1e-9)
        np.testing.assert_allclose(b[6:] - np.r_[J(b[:6])[:3, :3].T @ current, np.zeros(3)], a[6:], atol=1e-9)
    assert np.ptp(still.y[5]) > 0.05  # it turns, so the body-fixed current changes along the run


# -- the format, signs and bad input -------------------------------------------------------
def test_remus100_is_shipped_and_positively_buoyant_and_statically_stable():
    assert vehicle6_presets() == ["remus100"]
    assert REMUS.B - REMUS.W == pytest.approx(9.0) and REMUS.r_g[2] > REMUS.r_b[2]
    assert np.all(np.linalg.eigvalsh(model6(REMUS).M) > 0)


@pytest.mark.parametrize("name, row, factors", [("Y_uv", 1, ((0, 1), (1, 1))), ("N_rr", 5, ((5, 2),)),
                                                ("X_u", 0, ((0, 1),)), ("M_uuq", 4, ((0, 2), (4, 1))),
                                                ("X_v2", 0, ((1, 3),)), ("N_uv2r", 5, ((0, 1), (1, 3), (5, 1)))])
def test_coefficient_names_are_read_the_sname_way(name, row, factors):
    assert parse_coefficient(name) == (row, factors)


def test_each_power_is_its_own_function_of_the_velocity():
    """x, x|x| and x^2 differ for a negative velocity: v = -2 gives -2, -4 and +4."""
    from auvsim.vehicles.model6 import _terms, hydrodynamic_forces

    v = REMUS.replace(hydrodynamics={"Y_v": 1.0, "Z_vv": 1.0, "N_v2": 1.0})
    forces = hydrodynamic_forces(_terms(v), np.array([0.0, -2.0, 0, 0, 0, 0]))
    np.testing.assert_array_equal(forces, [0.0, -2.0, -4.0, 0.0, 0.0, 4.0])


def test_paper_signs_round_trip_for_every_coefficient():
    table = {"dof": 6, "rigid_body": {"m": REMUS.m, "r_g": list(REMUS.r_g), "inertia": [list(r) for r in REMUS.inertia],
                                      "W": REMUS.W, "B": REMUS.B},
             "added_mass": dict(REMUS.added_mass), "hydrodynamics": dict(REMUS.hydrodynamics)}
    fossen = vehicle6_from_dict(table, name="remus100")
    paper = vehicle6_from_dict({**table, "convention": "paper",
                                "added_mass": {k: -x for k, x in REMUS.added_mass.items()},
                                "hydrodynamics": {k: -x for k, x in REMUS.hydrodynamics.items()}}, name="remus100")
    assert fossen == paper and dict(fossen.hydrodynamics) == dict(REMUS.hydrodynamics)


@pytest.mark.parametrize("change, field, words", [
    ({"hydrodynamics": {"Y_vx": 1.0}}, "hydrodynamics.Y_vx", "not a coefficient name"),
    ({"hydrodynamics": {"Y_vuv": 1.0}}, "hydrodynamics.Y_vuv", "each velocity appears once"),
    ({"hydrodynamics": {"Y_v2v": 1.0}}, "hydrodynamics.Y_v2v", "each velocity appears once"),
    ({"hydrodynamics": {"Y_2v": 1.0}}, "hydrodynamics.Y_2v", "not a coefficient name"),
    ({"hydrodynamics": {"Y_uvwpqru": 1.0}}, "hydrodynamics.Y_uvwpqru", "at most 6 letters"),
    ({"hydrodynamics": {"Y_uv": "big"}}, "hydrodynamics.Y_uv", "must be a number"),
    ({"hydrodynamics": {f"{row}_{a}{b}{c}": 1.0 for row in "XYZKMN" for a in "uvwpqr" for b in "uvwpqr"
                        for c in "uvwpqr" if len({a, b, c}) == 3}},
     "hydrodynamics", f"at most {MAX_COEFFICIENTS}"),
    ({"added_mass": {"X_udott": 1.0}}, "added_mass.X_udott", "not an added-mass derivative"),
    ({"inertia": ((1, 0.1, 0), (0, 1, 0), (0, 0, 1))}, "inertia", "symmetric"),
    ({"inertia": ((1, 0, 0), (0, -1, 0), (0, 0, 1))}, "inertia", "positive diagonal"),
    ({"inertia": "big"}, "inertia", "3 rows"),
    ({"m": 0.0}, "m", "> 0"),
    ({"W": -1.0}, "W", ">= 0"),
    ({"r_g": (0, 0)}, "r_g", "3 entries"),
    ({"r_b": (0, 0, float("nan"))}, "r_b[2]", "finite"),
    ({"name": ""}, "name", "non-empty"),
])
def test_bad_vehicle_fields_are_named(change, field, words):
    with pytest.raises(ConfigError) as info:
        REMUS.replace(**change)
    assert info.value.field == field and words in str(info.value)


def test_bad_files_are_named(tmp_path):
    base = {"dof": 6, "rigid_body": {"m": 1.0, "r_g": [0, 0, 0], "inertia": [[1, 0, 0], [0, 1, 0], [0, 0, 1]],
                                     "W": 0.0, "B": 0.0}}
    for table, field in [({**base, "dof": 4}, "dof"), ({**base, "convention": "sname"}, "convention"),
                         ({**base, "colour": 1}, "vehicle.colour"),
                         ({**base, "rigid_body": {"m": 1.0}}, "rigid_body.r_g"),
                         ({**base, "rigid_body": {**base["rigid_body"], "I": 1}}, "rigid_body.I"),
                         ({**base, "hydrodynamics": [1, 2]}, "hydrodynamics")]:
        with pytest.raises(ConfigError) as info:
            vehicle6_from_dict(table)
        assert info.value.field == field
    with pytest.raises(ConfigTypeError):
        vehicle6_from_dict([1, 2])
    path = tmp_path / "mine.toml"
    path.write_text('dof = 6\n[rigid_body]\nm = 2.0\nr_g = [0, 0, 0.01]\ninertia = [[1, 0, 0], [0, 1, 0], [0, 0, 1]]\n'
                    'W = 19.6\nB = 19.6\n[hydrodynamics]\nX_uu = -1.0\n')
    assert load_vehicle6(path).hydrodynamics == {"X_uu": -1.0}
    with pytest.raises(ConfigError, match="unknown 6-DOF vehicle 'remus10'.*did you mean 'remus100'"):
        load_vehicle6("remus10")


def test_an_inertia_that_is_not_positive_definite_is_refused_with_its_eigenvalues():
    with pytest.raises(ConfigError, match="not positive definite") as info:
        model6(REMUS.replace(added_mass={**REMUS.added_mass, "Y_vdot": 100.0}))
    assert info.value.field == "added_mass"
    with pytest.raises(ConfigError, match="not symmetric"):
        model6(REMUS.replace(added_mass={**REMUS.added_mass, "Y_rdot": 5.0}))


def test_pitch_near_ninety_degrees_is_refused():
    J(np.array([0, 0, 0, 0, MAX_PITCH, 0]))  # the limit itself is allowed
    with pytest.raises(ConfigError, match="gimbal lock") as info:
        rhs6(0.0, np.r_[0, 0, 0, 0, math.radians(89.5), 0, np.zeros(6)], np.zeros(6), model6(REMUS))
    assert info.value.field == "theta"


def test_rhs_does_not_change_its_inputs():
    x, tau = np.arange(12.0) * 0.1, np.ones(6)
    x_copy, tau_copy = x.copy(), tau.copy()
    rhs6(0.0, x, tau, model6(REMUS), current=np.array([0.1, 0.2, 0.0]))
    assert np.array_equal(x, x_copy) and np.array_equal(tau, tau_copy)
