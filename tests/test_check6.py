"""``auvsim check`` for a 6-DOF vehicle (auvsim.analysis.check6), against closed forms and hand-made faults."""

from __future__ import annotations

import math

import numpy as np
import pytest

from auvsim.analysis.check6 import check_vehicle6
from auvsim.cli import main
from auvsim.core.errors import ConfigError
from auvsim.vehicles.body6 import is_vehicle6, load_vehicle6, vehicle6_from_dict, vehicle_to_toml6
from auvsim.vehicles.model6 import model6

REMUS = load_vehicle6("remus100")


def _findings(v, **kw):
    return {f.code: f for f in check_vehicle6(v, **kw).findings}


def test_remus100_passes_every_property_and_is_unstable_only_at_cruise():
    f = _findings(REMUS)
    assert all(x.severity == "ok" for code, x in f.items() if code != "open_loop_cruise")
    # at rest, trimmed neutral: the undamped roll and pitch of the linearisation, omega^2 = z_g W [M^-1]
    # (the closed form; with 9 N of net buoyancy the force that holds it down couples in through sway)
    neutral = REMUS.replace(B=REMUS.W)
    M_inv = model6(neutral).M_inv
    roll, pitch = (math.sqrt(0.0196 * REMUS.W * M_inv[k, k]) for k in (3, 4))
    rest = sorted(abs(complex(*z).imag) for z in _findings(neutral)["open_loop_rest"].values["eigenvalues"])
    assert rest[-1] == pytest.approx(roll, rel=1e-6) and rest[-3] == pytest.approx(pitch, rel=1e-6)
    cruise = f["open_loop_cruise"]
    assert cruise.severity == "info" and len(cruise.values["unstable_eigenvalues"]) == 3
    assert f["net_buoyancy"].values["net_buoyancy"] == pytest.approx(9.0)


def test_the_yaw_instability_at_cruise_is_the_classic_criterion():
    """With Prestero's numbers the sway-yaw subsystem fails Y_v (N_r) - N_v (Y_r - m u0) > 0 (the straight-line
    stability criterion): its determinant is negative, so one real eigenvalue is positive."""
    u0 = 1.5
    Yv, Yr = REMUS.hydrodynamics["Y_uv"] * u0, (REMUS.hydrodynamics["Y_ur"] + REMUS.added_mass["X_udot"]) * u0
    Nv = (REMUS.hydrodynamics["N_uv"] - (REMUS.added_mass["X_udot"] - REMUS.added_mass["Y_vdot"])) * u0
    Nr = (REMUS.hydrodynamics["N_ur"] + REMUS.added_mass["Y_rdot"]) * u0
    assert Yv * Nr - Nv * (Yr - REMUS.m * u0) < 0
    lam = [complex(*z) for z in _findings(REMUS)["open_loop_cruise"].values["unstable_eigenvalues"]]
    assert any(z.imag == 0 and z.real > 0.5 for z in lam)


@pytest.mark.parametrize("change, code, severity", [
    ({"r_g": (0.0, 0.0, -0.01)}, "static_stability", "warning"),
    ({"r_g": (0.0, 0.0, 0.0)}, "static_stability", "warning"),
    ({"r_g": (0.0, 0.0, 0.1), "r_b": (0.0, 0.0, 0.099), "W": 100.0, "B": 110.0}, "static_stability", "warning"),
    ({"B": 400.0}, "net_buoyancy", "info"),
    ({"r_g": (0.05, 0.0, 0.0196)}, "trim", "info"),
    ({"hydrodynamics": {**REMUS.hydrodynamics, "N_rr": 9.4}}, "D_terms_dissipative", "warning"),
    ({"hydrodynamics": {**REMUS.hydrodynamics, "N_uv": 80.0}}, "D_power", "info"),
    ({"added_mass": {**REMUS.added_mass, "Y_rdot": 5.0}}, "M_symmetric", "warning"),
    ({"added_mass": {**REMUS.added_mass, "K_pdot": 1.0}}, "M_positive_definite", "warning"),
])
def test_each_fault_is_reported_by_its_finding(change, code, severity):
    f = _findings(REMUS.replace(**change))
    assert f[code].severity == severity, f[code].message


def test_power_finding_names_where_energy_goes_in():
    f = _findings(REMUS.replace(hydrodynamics={**REMUS.hydrodynamics, "N_uv": 80.0}))["D_power"]
    u, v, w, p, q, r = f.values["at"]
    assert u > 0 and v * r > 0 and f.values["max_power"] > 0 and 0 < f.values["share_positive"] < 1


def test_bad_options_are_named():
    with pytest.raises(ConfigError) as info:
        check_vehicle6(REMUS, envelope={"s": 1.0})
    assert info.value.field == "envelope.s"
    with pytest.raises(ConfigError) as info:
        check_vehicle6(REMUS, surge_speed=float("nan"))
    assert info.value.field == "surge_speed"


def test_the_cli_checks_a_6dof_preset_and_file(tmp_path, capsys):
    assert main(["check", "remus100"]) == 0
    out = capsys.readouterr().out
    assert out.startswith("vehicle remus100: 6-DOF;") and "0 warnings, 1 info, 8 ok" in out
    path = tmp_path / "mine.toml"
    path.write_text(vehicle_to_toml6(REMUS.replace(r_g=(0.0, 0.0, -0.01), name="mine")))
    assert is_vehicle6(path) and not is_vehicle6("vu2023") and not is_vehicle6(tmp_path / "none.toml")
    assert main(["check", str(path), "--strict"]) == 1
    assert "WARNING  static_stability" in capsys.readouterr().out
    assert main(["check", "remus10"]) == 2
    assert capsys.readouterr().err == ("auvsim: error: unknown vehicle 'remus10' (did you mean 'remus100'?); "
                                       "presets: vu2023, vu2023-consistent; 6-DOF: remus100\n")


def test_a_written_6dof_file_loads_back_equal(tmp_path):
    path = tmp_path / "remus.toml"
    path.write_text(vehicle_to_toml6(REMUS))
    assert load_vehicle6(path) == REMUS
    import tomllib

    assert vehicle6_from_dict(tomllib.loads(vehicle_to_toml6(REMUS))) == REMUS
