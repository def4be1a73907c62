"""One test per misprint or false claim of the paper (docs/model.md, errata table)."""

import re
from pathlib import Path

import numpy as np
import pytest

from auvsim import (
    coriolis_matrix,
    damping_matrix,
    load_vehicle,
    mass_matrix,
    partition,
    rigid_body_forces,
    roll_pitch_coefficients,
    roll_pitch_rates,
)

BASE = load_vehicle("vu2023")


def body(m, xg, yg, zg, Ixx=1.0, Iyy=1.0, Izz=1.0):
    return BASE.replace(m=m, xg=xg, yg=yg, zg=zg, Ixx=Ixx, Iyy=Iyy, Iz=Izz)


# ------------------------------------------------------------------ Eq. (2)


def test_erratum_eq2_y_row():
    # Only z_g, p, q, r, p_dot nonzero: Y = m z_g (q r - p_dot); printed m z_g (p r - p_dot).
    v = body(2.0, 0.0, 0.0, 0.5)
    Y = rigid_body_forces(v, [0, 0, 0, 1.0, 2.0, 3.0], [0, 0, 0, 0.25, 0, 0])[1]
    assert Y == pytest.approx(2.0 * 0.5 * (2.0 * 3.0 - 0.25))  # 5.75
    assert Y != pytest.approx(2.0 * 0.5 * (1.0 * 3.0 - 0.25))  # printed: 2.75


def test_erratum_eq2_z_row():
    # Only x_g, p, q, r, q_dot nonzero: Z = m x_g (r p - q_dot); printed m x_g (r p - q).
    v = body(2.0, 0.5, 0.0, 0.0)
    Z = rigid_body_forces(v, [0, 0, 0, 1.0, 2.0, 3.0], [0, 0, 0, 0, 0.25, 0])[2]
    assert Z == pytest.approx(2.0 * 0.5 * (3.0 * 1.0 - 0.25))  # 2.75
    assert Z != pytest.approx(2.0 * 0.5 * (3.0 * 1.0 - 2.0))  # printed: 1.0


def test_erratum_eq2_n_row():
    # Only x_g, w, p, q nonzero, equal inertias: N = m x_g (v_dot - w p + u r); printed "- w q".
    v = body(2.0, 0.5, 0.0, 0.0)
    N = rigid_body_forces(v, [0, 0, 1.0, 2.0, 3.0, 0], np.zeros(6))[5]
    assert N == pytest.approx(2.0 * 0.5 * (-1.0 * 2.0))  # -2
    assert N != pytest.approx(2.0 * 0.5 * (-1.0 * 3.0))  # printed: -3


# ------------------------------------------------------------------ Eq. (8)

GENERAL = body(2.0, 0.1, 0.2, 0.3, Ixx=1.0, Iyy=2.0, Izz=3.0)
NU4, NU4_DOT = [1.0, 2.0, 3.0, 4.0], [0.5, 0.25, 0.125, 9.0]


def _K_M(p, q):
    u, v, w, r = NU4
    return rigid_body_forces(GENERAL, [u, v, w, p, q, r], [*NU4_DOT[:3], 0, 0, NU4_DOT[3]])[3:5]


def test_erratum_eq8_p_denominator():
    t1, h1, i1, t2, h2, i2 = roll_pitch_coefficients(GENERAL, NU4, NU4_DOT)
    p, q = roll_pitch_rates(GENERAL, NU4, NU4_DOT)
    np.testing.assert_allclose(_K_M(p, q), 0.0, atol=1e-12)
    printed = np.linalg.det([[t1, i1], [t2, i2]]) / np.linalg.det([[i1, h1], [t2, h2]])
    assert p == pytest.approx((t1 * i2 - i1 * t2) / (t1 * h2 - h1 * t2), rel=1e-12)
    assert abs(printed - p) > 0.1 * abs(p)
    assert np.abs(_K_M(printed, q)).max() > 1e-3


def test_erratum_eq8_q_numerator():
    # Eq. (8) prints the q numerator as |i1 h1; t2 h2| (Eq. 7 has Delta_q = |i1 h1; i2 h2|).
    t1, h1, i1, t2, h2, i2 = roll_pitch_coefficients(GENERAL, NU4, NU4_DOT)
    p, q = roll_pitch_rates(GENERAL, NU4, NU4_DOT)
    delta = t1 * h2 - h1 * t2
    assert q == pytest.approx(np.linalg.det([[i1, h1], [i2, h2]]) / delta, rel=1e-12)
    printed = np.linalg.det([[i1, h1], [t2, h2]]) / delta
    assert abs(printed - q) > 0.1 * abs(q)
    assert np.abs(_K_M(p, printed)).max() > 1e-3


# ------------------------------------------------------------------ Eq. (9)


def test_erratum_eq9_origin_not_at_cg():
    """Eq. (9) says the origin is at the CG, yet keeps x_g, y_g terms, and the table has
    x_g = y_g = 0.15 m. auvsim keeps the offset: M couples surge/sway with yaw through it."""
    v = load_vehicle("vu2023")
    assert (v.xg, v.yg) == (0.15, 0.15)
    M = mass_matrix(v)
    assert M[0, 3] == M[3, 0] == pytest.approx(-18.5 * 0.15)
    assert M[1, 3] - v.Y_rdot == pytest.approx(18.5 * 0.15)
    M_at_cg = mass_matrix(v.replace(xg=0.0, yg=0.0))
    assert M_at_cg[0, 3] == 0.0 and abs(M[0, 3]) > 2.7


def test_erratum_eq9_carries_eq2_misprints():
    """Corrected Eq. (9) is Eq. (2) at p = k2, q = k1: the Y row has z_g k1 r (printed
    z_g k2 r), the Z row x_g r k2 (printed x_g (r k2 - k1)), the N row x_g (v_dot - w k2 + u r)
    (printed - w k1)."""
    p, q = roll_pitch_rates(GENERAL, NU4, NU4_DOT)
    k1, k2 = q, p
    u, vv, w, r = NU4
    du, dv, dw, dr = NU4_DOT
    m, xg, yg, zg = GENERAL.m, GENERAL.xg, GENERAL.yg, GENERAL.zg
    X, Y, Z, _, _, N = rigid_body_forces(GENERAL, [u, vv, w, p, q, r], [du, dv, dw, 0, 0, dr])
    Y_fixed = m * (dv - w * k2 + u * r - yg * (r**2 + k2**2) + zg * k1 * r + xg * (k1 * k2 + dr))
    Z_fixed = m * (dw - u * k1 + vv * k2 - zg * (k1**2 + k2**2) + xg * r * k2 + yg * r * k1)
    N_fixed = GENERAL.Iz * dr + (GENERAL.Iyy - GENERAL.Ixx) * k1 * k2 + m * (
        xg * (dv - w * k2 + u * r) - yg * (du - vv * r + w * k1))
    assert (Y, Z, N) == pytest.approx((Y_fixed, Z_fixed, N_fixed), rel=1e-12)
    assert Y != pytest.approx(Y_fixed - m * zg * k1 * r + m * zg * k2 * r)
    assert Z != pytest.approx(Z_fixed - m * xg * k1)
    assert N != pytest.approx(N_fixed + m * xg * w * (k2 - k1))


# ------------------------------------------------------------------ Eq. (13)-(14)


def test_erratum_eq13_c_skew_not_symmetric():
    C = coriolis_matrix(load_vehicle("vu2023"), [1.0, -0.5, 0.2, 0.3])
    np.testing.assert_array_equal(C + C.T, np.zeros((4, 4)))
    assert np.abs(C - C.T).max() > 10.0  # C = C^T, as the text says, would make this 0


def test_erratum_eq14_fourth_diagonal_is_yaw():
    v = load_vehicle("vu2023")
    d44 = [damping_matrix(v, [u, vv, w, r])[3, 3] for u, vv, w, r in
           [(0, 0, 0, 2.0), (1.0, -1.0, 0.5, 2.0), (0, 0, 0, -2.0)]]
    assert d44 == pytest.approx([-12.32 + 0.5e-6 * 2.0] * 3, rel=1e-15)
    assert damping_matrix(v, np.zeros(4))[3, 3] == -12.32


def test_erratum_n_rr_listing_value():
    v = load_vehicle("vu2023")
    assert v.N_rr == 0.5e-6  # the listing's Nrr, not the table's other 0.5e-3
    assert damping_matrix(v, [0, 0, 0, 1.0])[3, 3] == pytest.approx(-12.32 + 0.5e-6, rel=1e-15)


def test_erratum_undefined_yr_is_table_y_r():
    v = load_vehicle("vu2023")
    assert v.Y_rdot == -1.03
    assert mass_matrix(v)[1, 3] == pytest.approx(-1.03 + 18.5 * 0.15)  # m26 = Yr + m xg
    # a2 = Y_vdot v + Y_rdot r enters C(0, 3) = -m xg r - a2.
    assert coriolis_matrix(v, [0, 0, 0, 1.0])[0, 3] == pytest.approx(-18.5 * 0.15 + 1.03)


# ------------------------------------------------------------------ claimed properties


def test_erratum_m_symmetric_pd_claim_false():
    M = mass_matrix(load_vehicle("vu2023"))
    assert not np.allclose(M, M.T)
    e_r = np.array([0.0, 0.0, 0.0, 1.0])
    assert e_r @ M @ e_r < 0  # m66 = Iz + N_rdot = -0.58
    assert np.linalg.eigvals(M).real.min() < -1.0


def test_erratum_d_positive_claim_false():
    v = load_vehicle("vu2023")
    e_r = np.array([0.0, 0.0, 0.0, 1.0])
    assert e_r @ damping_matrix(v, e_r) @ e_r < 0  # d66 = -12.32
    nu = np.array([0.0, 0.5, 0.0, 0.0])
    assert nu @ damping_matrix(v, nu) @ nu < 0  # d22 = 0.08 - 0.62 * 0.5


def test_erratum_m22_positive_claim_false():
    M22 = partition(load_vehicle("vu2023"), ("u", "v")).M22
    np.testing.assert_allclose(M22, np.diag([18.5 - 0.32e-6, 1.57 - 2.15]), rtol=1e-15)
    assert np.linalg.eigvalsh(M22).min() == pytest.approx(-0.58)


def test_errata_table_and_tests_agree():
    """Every test_erratum_* here is cited in docs/model.md, and every cited test exists."""
    root = Path(__file__).parents[1]
    cited = set(re.findall(r"`(tests/test_\w+\.py)::(test_\w+)`", (root / "docs" / "model.md").read_text()))
    here = {name for name in globals() if name.startswith("test_erratum_")}
    assert here <= {name for path, name in cited if path == "tests/test_errata.py"}
    for path, name in cited:
        assert re.search(rf"^def {name}\(", (root / path).read_text(), re.M), f"{path}::{name}"
