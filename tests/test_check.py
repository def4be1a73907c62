"""check_vehicle: the properties of Eq. (12)-(21), measured for the presets and for made-up vehicles."""

import json

import numpy as np
import pytest

from auvsim import CheckReport, ConfigError, Finding, check_vehicle, load_vehicle

CODES = [
    "M_symmetric", "M_positive_definite", "M22_invertible", "M22_positive_definite",
    "M_bar_invertible", "M_bar_positive_definite", "D_positive", "D_d11", "D_d22", "D_d33", "D_d66",
    "C_skew_symmetric", "open_loop_rest", "open_loop_surge",
]


def by_code(report):
    return {f.code: f for f in report.findings}


@pytest.fixture(scope="module")
def vu2023_report():
    return check_vehicle(load_vehicle("vu2023"))


@pytest.fixture(scope="module")
def consistent_report():
    return check_vehicle(load_vehicle("vu2023-consistent"))


def test_every_property_is_reported_in_order(vu2023_report):
    assert [f.code for f in vu2023_report.findings] == CODES
    assert vu2023_report.vehicle == "vu2023"
    assert vu2023_report.actuated == ("u", "v")
    assert dict(vu2023_report.envelope) == {"u": 2.0, "v": 1.0, "w": 1.0, "r": 1.0}


def test_vu2023_mass_matrix_is_asymmetric_at_m26_m62(vu2023_report):
    f = by_code(vu2023_report)["M_symmetric"]
    assert f.severity == "warning"
    assert f.values["worst_pair"] == ("m26", "m62")
    # m26 = Y_rdot + m xg = -1.03 + 2.775, m62 = m xg + N_vdot = 2.775 + 0.32 (NOTES.md)
    assert f.values["worst_values"] == pytest.approx((1.745, 3.095), abs=1e-12)
    assert ("m13", "m31") in [p["pair"] for p in f.values["asymmetric_pairs"]]
    assert "m26 = 1.745 vs m62 = 3.095" in f.message


def test_vu2023_mass_matrix_is_indefinite(vu2023_report):
    f = by_code(vu2023_report)["M_positive_definite"]
    assert f.severity == "warning"
    assert f.values["min_real_eigenvalue"] == pytest.approx(-1.255, abs=1e-3)  # NOTES.md
    assert f.values["min_eigenvalue_symmetric_part"] < f.values["min_real_eigenvalue"]
    assert f.values["nonpositive_diagonal"] == pytest.approx({"m66": 1.57 - 2.15})
    assert "-1.255" in f.message and "m66" in f.message


def test_vu2023_split_blocks(vu2023_report):
    f = by_code(vu2023_report)
    # M22 = diag(m + Z_wdot, Iz + N_rdot) for the (u, v) split: invertible, indefinite.
    assert f["M22_invertible"].severity == "ok"
    assert f["M22_invertible"].values["determinant"] == pytest.approx((18.5 - 0.32e-6) * (1.57 - 2.15))
    assert f["M22_positive_definite"].severity == "warning"
    assert f["M22_positive_definite"].values["min_eigenvalue_symmetric_part"] == pytest.approx(-0.58)
    # M_bar happens to be positive definite (measured: symmetric-part eigenvalues 17.54 and 41.20).
    assert f["M_bar_invertible"].severity == "ok"
    assert f["M_bar_positive_definite"].severity == "ok"
    assert f["M_bar_positive_definite"].values["min_eigenvalue_symmetric_part"] == pytest.approx(17.543, abs=1e-3)


def test_vu2023_negative_damping_terms(vu2023_report):
    f = by_code(vu2023_report)
    d22 = f["D_d22"]
    assert d22.severity == "warning"
    assert d22.values["sign_change_at"] == pytest.approx(0.08 / 0.62)
    assert d22.values["nonpositive_for"] == pytest.approx((0.08 / 0.62, 1.0))
    assert d22.values["min"] == pytest.approx(0.08 - 0.62)
    assert "d22 = Y_v + Y_vv|v| < 0 for |v| > 0.129" in d22.message
    d66 = f["D_d66"]
    assert d66.severity == "warning"
    assert d66.values["nonpositive_for"] == (0.0, 1.0)
    assert d66.values["min"] == pytest.approx(-12.32)
    assert "d66" in d66.message and "N_r = -12.32" in d66.message
    # d11 = 6.53 - 0.58|u| stays positive up to 11.26 m/s, beyond the 2 m/s envelope.
    assert f["D_d11"].severity == "ok"
    assert f["D_d11"].values["sign_change_at"] == pytest.approx(6.53 / 0.58)
    assert f["D_d33"].severity == "ok"
    assert f["D_positive"].severity == "warning"
    assert f["D_positive"].values["min_eigenvalue_symmetric_part"] == pytest.approx(-12.32)


def test_coriolis_is_skew_symmetric_for_both_presets(vu2023_report, consistent_report):
    for report in (vu2023_report, consistent_report):
        f = by_code(report)["C_skew_symmetric"]
        assert f.severity == "ok"
        assert f.values["max_abs_C_plus_CT"] == 0.0
        assert f.values["max_abs_C"] > 10.0  # the samples do exercise C


def test_vu2023_open_loop(vu2023_report):
    f = by_code(vu2023_report)
    rest = f["open_loop_rest"]
    assert rest.severity == "ok"
    assert max(re for re, _ in rest.values["velocity_eigenvalues"]) < 0
    surge = f["open_loop_surge"]
    assert surge.severity == "info"  # a fact about the dynamics, not a broken claim
    (lam,) = surge.values["unstable_eigenvalues"]
    assert lam[0] == pytest.approx(0.06, abs=0.005) and lam[1] == 0.0  # NOTES.md: about +0.06 1/s
    assert surge.values["trim_force"]["X"] == pytest.approx(6.53 - 0.58)
    assert len(surge.values["eigenvalues"]) == 8


def test_consistent_preset_satisfies_every_claimed_property(consistent_report):
    f = by_code(consistent_report)
    assert [c for c in CODES if f[c].severity == "warning"] == []
    assert consistent_report.ok
    assert [c for c in CODES if f[c].severity == "info"] == ["open_loop_surge"]
    assert f["M_positive_definite"].values["min_eigenvalue_symmetric_part"] > 2.0
    assert f["D_positive"].values["min_eigenvalue_symmetric_part"] == pytest.approx(0.08)


def test_consistent_preset_is_directionally_unstable_above_a_quarter_metre_per_second(consistent_report):
    """Measured: the sway-yaw mode turns unstable at about 0.258 m/s, also for the consistent numbers."""
    (lam,) = by_code(consistent_report)["open_loop_surge"].values["unstable_eigenvalues"]
    assert lam[0] == pytest.approx(0.0598, abs=1e-3)
    surge = {u0: by_code(check_vehicle("vu2023-consistent", surge_speed=u0))["open_loop_surge"]
             for u0 in (0.25, 0.27)}
    assert surge[0.25].severity == "ok" and surge[0.27].severity == "info"


def test_consistent_preset_has_no_warning_below_the_critical_speed():
    report = check_vehicle("vu2023-consistent", surge_speed=0.2)
    assert report.ok and report.warnings == ()


def test_off_diagonal_damping_can_break_positivity():
    """Z_0 |u| couples surge into heave: positive diagonals, indefinite symmetric part."""
    v = load_vehicle("vu2023-consistent").replace(Z_0=30.0)
    f = by_code(check_vehicle(v))
    a, c, b = 6.53 + 0.58 * 2, 4.57 + 1.15e-6, 30.0 * 2 / 2  # at |u| = 2, |w| = 1
    expected = (a + c) / 2 - np.hypot((a - c) / 2, b)
    assert all(f[k].severity == "ok" for k in ("D_d11", "D_d22", "D_d33", "D_d66"))
    assert f["D_positive"].severity == "warning"
    assert f["D_positive"].values["min_eigenvalue_symmetric_part"] == pytest.approx(expected)
    assert f["D_positive"].values["at"]["u"] == 2.0


def test_damping_negative_near_rest_only():
    v = load_vehicle("vu2023-consistent").replace(Y_v=-0.1, Y_vv=0.5)
    f = by_code(check_vehicle(v))["D_d22"]
    assert f.severity == "warning"
    assert f.values["nonpositive_for"] == pytest.approx((0.0, 0.2))
    assert "< 0 for |v| < 0.2" in f.message


def test_envelope_changes_the_verdict():
    report = check_vehicle("vu2023", envelope={"v": 0.1})
    assert by_code(report)["D_d22"].severity == "ok"
    assert dict(report.envelope) == {"u": 2.0, "v": 0.1, "w": 1.0, "r": 1.0}
    report = check_vehicle("vu2023", envelope=[20.0, 0.1, 1.0, 1.0])
    assert by_code(report)["D_d11"].severity == "warning"
    assert by_code(report)["D_d11"].values["nonpositive_for"] == pytest.approx((6.53 / 0.58, 20.0))


def test_singular_M22_is_reported_not_raised():
    v = load_vehicle("vu2023-consistent").replace(Z_wdot=-18.5)  # m + Z_wdot = 0
    f = by_code(check_vehicle(v))
    assert f["M22_invertible"].severity == "warning"
    assert "singular" in f["M22_invertible"].message
    assert f["M_bar_invertible"].severity == "warning" and "not computed" in f["M_bar_invertible"].message
    json.dumps(check_vehicle(v).to_dict(), allow_nan=False)  # an infinite condition number becomes null


def test_damping_zero_at_rest_is_only_semi_definite():
    v = load_vehicle("vu2023-consistent").replace(Y_v=0.0)
    f = by_code(check_vehicle(v))
    assert f["D_d22"].severity == "warning" and "semi-definite" in f["D_d22"].message
    assert f["D_positive"].severity == "warning"
    assert f["D_positive"].values["min_eigenvalue_symmetric_part"] == 0.0


def test_other_split_checks_its_own_blocks():
    f = by_code(check_vehicle("vu2023", actuated=("u", "v", "w")))
    # M22 is the 1x1 block m66 = Iz + N_rdot.
    assert f["M22_positive_definite"].severity == "warning"
    assert f["M22_positive_definite"].values["eigenvalues"][0] == pytest.approx((1.57 - 2.15, 0.0))


def test_report_api(vu2023_report, consistent_report):
    assert not vu2023_report.ok and len(vu2023_report.warnings) == 6
    assert all(w.severity == "warning" for w in vu2023_report.warnings)
    data = json.loads(json.dumps(vu2023_report.to_dict(), allow_nan=False))
    assert data["n_warnings"] == 6 and data["ok"] is False
    assert [d["code"] for d in data["findings"]] == CODES
    assert data["findings"][0]["values"]["worst_pair"] == ["m26", "m62"]
    text = vu2023_report.format()
    assert all(code in text for code in CODES)
    assert text.count("WARNING") == 6
    assert text.splitlines()[-1] == "6 warnings, 1 info, 7 ok"
    assert consistent_report.format().splitlines()[-1] == "0 warnings, 1 info, 13 ok"


def test_report_is_immutable(vu2023_report):
    f = vu2023_report.findings[0]
    with pytest.raises(TypeError):
        f.values["worst_pair"] = ("m11", "m11")
    assert isinstance(vu2023_report.findings, tuple)
    assert isinstance(vu2023_report, CheckReport)


def test_finding_validates_severity():
    with pytest.raises(ConfigError, match="severity"):
        Finding("x", "error", "bad")


@pytest.mark.parametrize(
    "kwargs, field",
    [
        ({"actuated": ("u", "x")}, "actuated"),
        ({"actuated": "u,v,w,r"}, "actuated"),
        ({"envelope": {"q": 1.0}}, "envelope.q"),
        ({"envelope": {"v": -1.0}}, "envelope.v"),
        ({"envelope": [1.0, 2.0, 3.0]}, "envelope"),
        ({"envelope": "wide"}, "envelope"),
        ({"surge_speed": float("nan")}, "surge_speed"),
        ({"surge_speed": "fast"}, "surge_speed"),
    ],
)
def test_bad_arguments_name_the_field(kwargs, field):
    with pytest.raises(ConfigError, match=field):
        check_vehicle("vu2023", **kwargs)


def test_unknown_vehicle():
    with pytest.raises(ConfigError, match="unknown vehicle 'nosuch'"):
        check_vehicle("nosuch")
