"""4-DOF views of a 6-DOF vehicle (auvsim.vehicles.reduction6): the truncation is the paper's model."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from profiles import examples

import auvsim
from auvsim.core.errors import ConfigError
from auvsim.vehicles.body6 import load_vehicle6
from auvsim.vehicles.model6 import model6, rhs6
from auvsim.vehicles.reduction6 import Truncation, to_vehicle4, vehicle6_from_vehicle4

PAPER = auvsim.load_vehicle("vu2023").replace(Ixx=0.31, Iyy=1.42)
CONSISTENT = auvsim.load_vehicle("vu2023-consistent").replace(Ixx=0.31, Iyy=1.42)
REMUS = load_vehicle6("remus100")
value = st.floats(-2.0, 2.0, allow_nan=False)


@pytest.mark.parametrize("v4", [PAPER, CONSISTENT], ids=["vu2023", "vu2023-consistent"])
def test_truncating_a_6dof_description_of_the_paper_vehicle_gives_it_back_exactly(v4):
    v6 = vehicle6_from_vehicle4(v4)
    assert v6.W == v6.B == pytest.approx(v4.m * 9.80665)
    assert to_vehicle4(v6) == v4  # every parameter, bit for bit


@pytest.mark.parametrize("v4", [PAPER, CONSISTENT], ids=["vu2023", "vu2023-consistent"])
@settings(max_examples=examples(40))
@given(x=st.lists(value, min_size=8, max_size=8), tau=st.lists(value, min_size=4, max_size=4),
       current=st.lists(st.floats(-0.5, 0.5), min_size=2, max_size=2))
def test_the_truncated_6dof_model_is_the_paper_s_4dof_model(v4, x, tau, current):
    """The 6-DOF equations with p = q = phi = theta = 0, rows u, v, w, r, against Eq. (10)-(14) as
    auvsim.rhs implements them (including the printed vu2023 numbers, whose M is not symmetric)."""
    truncated = Truncation(vehicle6_from_vehicle4(v4)).rhs(0.0, x, tau, current=[*current, 0.0])
    expected = auvsim.rhs(0.0, x, tau, v4, Vc=current)
    np.testing.assert_allclose(truncated, expected, rtol=1e-10, atol=1e-10 * (1 + np.abs(expected).max()))


def test_the_truncation_is_the_6dof_model_while_roll_and_pitch_stay_zero():
    """For motion in the horizontal plane with the roll and pitch moments balanced, both models agree:
    REMUS 100 neutral, with its centre of gravity at the origin, in a pure surge-sway-yaw state."""
    v6 = REMUS.replace(B=REMUS.W, r_g=(0.0, 0.0, 0.0))
    x8 = np.array([1.0, 2.0, 0.5, 0.3, 1.2, 0.0, 0.0, 0.0])
    tau4 = np.array([3.0, 0.0, 0.0, 0.0])
    x12 = np.r_[x8[:3], 0.0, 0.0, x8[3], x8[4:7], 0.0, 0.0, x8[7]]
    full = rhs6(0.0, x12, [3.0, 0, 0, 0, 0, 0], model6(v6))
    np.testing.assert_allclose(Truncation(v6).rhs(0.0, x8, tau4), full[[0, 1, 2, 5, 6, 7, 8, 11]], atol=1e-14)
    assert np.all(full[[3, 4, 9, 10]] == 0.0)


def test_what_the_4dof_format_cannot_hold_is_named():
    with pytest.raises(ConfigError, match="has no Y_rr, N_vv, Y_uv, Z_uw, Y_ur, N_uv, N_ur;") as info:
        to_vehicle4(REMUS.replace(B=REMUS.W))
    assert info.value.field == "hydrodynamics"
    plain = REMUS.replace(hydrodynamics={k: x for k, x in REMUS.hydrodynamics.items() if k in ("X_uu", "N_rr", "K_pp")})
    with pytest.raises(ConfigError, match="not neutrally buoyant") as info:
        to_vehicle4(plain)
    assert info.value.field == "B"
    four = to_vehicle4(plain.replace(B=plain.W))
    assert (four.X_uu, four.N_rr, four.Iz, four.X_udot) == (1.62, 9.40, 3.45, 0.930)  # paper signs; K_pp dropped
    with pytest.raises(ConfigError) as info:
        vehicle6_from_vehicle4(auvsim.load_vehicle("vu2023"))
    assert info.value.field == "Ixx"
    with pytest.raises(ConfigError, match="has no X_vdot") as info:
        to_vehicle4(plain.replace(B=plain.W, added_mass={**plain.added_mass, "X_vdot": -1.0}))
    assert info.value.field == "added_mass"
    assert to_vehicle4(plain.replace(B=plain.W, added_mass={**plain.added_mass, "K_pdot": -9.0})) == four


def test_the_truncated_remus_runs_with_its_lift_terms():
    """The truncated model keeps Y_uv, N_uv...: with a yaw moment it turns, and sway builds up."""
    from scipy.integrate import solve_ivp

    trunc = Truncation(REMUS.replace(B=REMUS.W))
    sol = solve_ivp(lambda t, x: trunc.rhs(t, x, [3.86, 0.0, 0.0, 0.5]), (0, 20), np.r_[np.zeros(4), 1.54, 0, 0, 0],
                    method="DOP853", rtol=1e-10, atol=1e-10)
    assert sol.success and sol.y[3, -1] > 0.5 and abs(sol.y[5, -1]) > 0.01


def test_the_paper_s_rates_make_the_rigid_body_roll_and_pitch_moments_vanish():
    """Eq. (5)-(8) at a state where they are well posed (a vehicle with its centre of gravity off the axis):
    with those p, q and p_dot = q_dot = 0, the K and M rows of Eq. (2) are zero (rigid_body_forces)."""
    from auvsim.vehicles.reduction6 import PaperReduction
    from auvsim.vehicles.rigid_body import rigid_body_forces

    v6 = vehicle6_from_vehicle4(CONSISTENT.replace(zg=0.05))
    paper = PaperReduction(v6)
    x, tau = np.array([0, 0, 0, 0.2, 1.2, 0.1, 0.3, 0.2]), np.array([30.0, 5.0, -4.0, 2.0])
    p, q = paper.rates(0.0, x, tau)
    assert np.isfinite(p) and np.isfinite(q)
    nu_dot = paper.rhs(0.0, x, tau)[4:]
    np.testing.assert_array_equal(paper.rhs(0.0, x, tau), Truncation(v6).rhs(0.0, x, tau))
    forces = rigid_body_forces(to_vehicle4(v6), [*x[4:7], p, q, x[7]], [*nu_dot[:3], 0.0, 0.0, nu_dot[3]])
    np.testing.assert_allclose(forces[3:5], 0.0, atol=1e-12 * np.abs(forces).max())


def test_the_paper_s_rates_are_undefined_for_remus_in_a_level_turn():
    """Iyy = Izz and the centre of gravity on the vertical through the origin: with w = 0, Eq. (7)'s
    determinant -(m z_g w)^2 vanishes, and no constant rates balance the heeling moment of the turn."""
    from auvsim.vehicles.reduction6 import PaperReduction

    p, q = PaperReduction(REMUS).rates(0.0, [0, 0, 0, 0, 1.5, 0.0, 0.0, 0.05], [3.6, 0.0, 0.0, 1.0])
    assert np.isnan(p) and np.isnan(q)
    with pytest.raises(ConfigError) as info:
        PaperReduction(REMUS).rates(0.0, np.zeros(8), np.zeros(4), rcond=1e-15)
    assert info.value.field == "rcond"
