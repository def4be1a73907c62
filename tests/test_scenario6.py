"""6-DOF scenarios (auvsim.simulation.scenario6) and `auvsim simulate` on them (auvsim.cli.simulate6)."""

from __future__ import annotations

import json
import tomllib

import numpy as np
import pytest

from auvsim.cli import main
from auvsim.core.errors import ConfigError
from auvsim.simulation.scenario6 import (AUTOPILOT_GAINS, Autopilot6, is_scenario6, load_scenario6,
                                         scenario6_from_dict, scenario6_presets, scenario6_to_toml)
from auvsim.simulation.six_dof import simulate6
from auvsim.vehicles.body6 import load_vehicle6
from auvsim.vehicles.model6 import model6

REMUS = load_vehicle6("remus100")


def test_the_presets_load_and_run_to_their_targets():
    assert scenario6_presets() == ["remus-circle", "remus-depth-change", "remus-line-alos", "remus-line-ilos",
                                   "remus-line-los",
                                   "remus-turn", "remus-turn-fins", "remus-waypoints", "remus-waypoints-3d"]
    turn = load_scenario6("remus-turn").run()
    assert turn.success and turn.x[-1, 11] == pytest.approx(0.05, abs=1e-3)
    assert abs(turn.x[-1, 2]) < 0.01  # the net buoyancy is fed forward: no depth offset
    depth = load_scenario6("remus-depth-change").run()
    assert depth.success and depth.x[-1, 2] == pytest.approx(10.0, abs=1e-3)


def test_the_autopilot_is_the_linear_feedback_it_says():
    law = Autopilot6(speed=1.5, heading=0.2, heading_rate=0.05, depth=3.0).law(REMUS)
    K = np.asarray(law.K)
    assert K[0, 6] == AUTOPILOT_GAINS["k_u"] and K[5, 5] == AUTOPILOT_GAINS["k_psi"]
    assert K[4, 4] == AUTOPILOT_GAINS["k_theta"] and np.count_nonzero(K) == 7  # k_z_theta is 0 by default
    pitched = np.asarray(Autopilot6(gains={"k_z_theta": 0.1}).law(REMUS).K)
    assert pitched[4, 2] == -0.1 * AUTOPILOT_GAINS["k_theta"]  # too shallow (z < depth): nose down
    assert law.tau0[0] == pytest.approx(1.62 * 1.5**2) and law.tau0[2] == pytest.approx(REMUS.B - REMUS.W)
    assert law.x_ref[2] == 3.0 and law.x_ref[5] == 0.2 and law.x_ref_rate[5] == 0.05 and law.x_ref[11] == 0.05


def test_a_scenario_is_the_simulate6_run_it_describes_and_round_trips():
    s = load_scenario6("remus-turn", settings=["duration=5"])
    direct = simulate6(model6(REMUS), s.x0, 5.0, 0.01, s.autopilot.law(REMUS), current=(0.0, 0.3, 0.0),
                       record_every=10)
    np.testing.assert_array_equal(s.run().x, direct.x)
    assert scenario6_from_dict(tomllib.loads(scenario6_to_toml(s))) == s
    assert s.run(path="reference").x[-1] == pytest.approx(direct.x[-1], rel=1e-9, abs=1e-9)


@pytest.mark.parametrize("settings, field", [(["durat=1"], "durat"), (["x0.s=1"], "x0.s"),
                                             (["autopilot.speed=fast"], "autopilot.speed"),
                                             (["autopilot.gains.k_x=1"], "autopilot.gains.k_x"),
                                             (["current.velocity=[1, 2]"], "current.velocity"),
                                             (["record_every=1.5"], "record_every"), (["dof=4"], "dof"),
                                             (["vehicle=remus10"], "vehicle"), (["path=gpu"], "path")])
def test_bad_settings_are_named(settings, field):
    with pytest.raises(ConfigError) as info:
        load_scenario6("remus-turn", settings=settings)
    assert info.value.field == field


def test_auvsim_simulate_writes_a_6dof_run_data_first_and_replaces_its_own_results(tmp_path, capsys):
    out = tmp_path / "turn"
    assert main(["simulate", "remus-turn", "--out", str(out), "--set", "duration=10"]) == 0
    assert "remus-turn: remus100, 6-DOF" in capsys.readouterr().out
    assert sorted(p.name for p in out.iterdir()) == ["inputs.png", "states.png", "summary.json", "timeseries.csv",
                                                     "trajectory_2d.png"]
    summary = json.loads((out / "summary.json").read_text())
    assert summary["success"] and summary["dof"] == 6 and summary["samples"] == 101
    assert summary["figures"] == {"trajectory_2d.png": "written", "states.png": "written", "inputs.png": "written"}
    assert summary["actuators"] == {} and summary["metrics"]["max_force_shortfall"] == 0.0
    rows = (out / "timeseries.csv").read_text().splitlines()
    assert rows[0].split(",")[:4] == ["t", "x", "y", "z"] and len(rows) == 102
    (tmp_path / "again.toml").write_text(summary["scenario_toml"])
    assert load_scenario6(tmp_path / "again.toml") == load_scenario6("remus-turn", settings=["duration=10"])
    assert main(["simulate", "remus-turn", "--out", str(out), "--quiet", "--no-figures", "--set", "duration=2"]) == 0
    assert sorted(p.name for p in out.iterdir()) == ["summary.json", "timeseries.csv"]  # old figures gone
    assert main(["simulate", "remus-turn", "--out", str(out), "--quiet", "--set", "dt=1.0"]) == 3
    assert "run diverged" in capsys.readouterr().err and not json.loads((out / "summary.json").read_text())["success"]
    assert is_scenario6(tmp_path / "again.toml") and not is_scenario6("paper-circle-2d")


def test_a_description_that_is_not_text_is_refused_before_the_run(tmp_path, capsys):
    path = tmp_path / "d.toml"
    path.write_text("dof = 6\nduration = 2.0\ndescription = 1979-05-27\n")
    with pytest.raises(ConfigError) as info:
        load_scenario6(path)
    assert info.value.field == "description"
    assert main(["simulate", str(path), "--out", str(tmp_path / "o")]) == 2 and not (tmp_path / "o").exists()


def test_a_vehicle_given_by_set_is_read_from_the_current_directory(tmp_path, monkeypatch):
    from auvsim.vehicles.body6 import vehicle_to_toml6

    monkeypatch.chdir(tmp_path)
    (tmp_path / "mine.toml").write_text(vehicle_to_toml6(REMUS.replace(name="mine", B=REMUS.W)))
    s = load_scenario6("remus-turn", settings=["vehicle=mine.toml"])
    assert s.vehicle.B == REMUS.W
    (tmp_path / "sub").mkdir()
    (tmp_path / "sub" / "v.toml").write_text(vehicle_to_toml6(REMUS.replace(name="v")))
    (tmp_path / "sub" / "s.toml").write_text('dof = 6\nvehicle = "v.toml"\nduration = 1.0\n')
    assert load_scenario6(tmp_path / "sub" / "s.toml").vehicle.name == "v"  # the file's own: beside it


def test_a_file_named_like_a_4dof_preset_does_not_shadow_it(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "lqr-line").write_text("dof = 6\nduration = 1.0\n")
    assert not is_scenario6("lqr-line") and is_scenario6(tmp_path / "lqr-line")


def test_every_surge_term_is_fed_forward():
    """The X row of every term at the held speed, not only X_u and X_uu (here a drag written as x^2)."""
    v = REMUS.replace(hydrodynamics={"X_u2": -1.62, "X_u": -0.5})
    assert Autopilot6(speed=2.0).law(v).tau0[0] == pytest.approx(1.62 * 4 + 0.5 * 2)


def test_a_figure_that_cannot_be_drawn_costs_nothing_else(tmp_path, monkeypatch, capsys):
    import auvsim.io.results6 as results6

    real = results6._figure

    def broken(run, scenario, name):
        if name == "states.png":
            raise RuntimeError("no canvas")
        return real(run, scenario, name)

    monkeypatch.setattr(results6, "_figure", broken)
    out = tmp_path / "o"
    assert main(["simulate", "remus-turn", "--out", str(out), "--quiet", "--set", "duration=2"]) == 4
    assert "figure states.png could not be drawn: RuntimeError: no canvas" in capsys.readouterr().err
    summary = json.loads((out / "summary.json").read_text())
    assert summary["figures"] == {"trajectory_2d.png": "written", "states.png": "failed: RuntimeError: no canvas",
                                  "inputs.png": "written"}
    assert (out / "timeseries.csv").stat().st_size > 0 and not (out / "states.png").exists()


def test_a_misspelt_6dof_preset_is_suggested_and_listed(capsys):
    assert main(["simulate", "remus-tun"]) == 2
    err = capsys.readouterr().err
    assert "did you mean 'remus-turn'?" in err and "6-DOF: remus-circle, remus-depth-change" in err
    assert "remus-waypoints-3d" in err


@pytest.mark.parametrize("command", [["analyze", "remus-turn"]])
def test_commands_that_take_4dof_scenarios_say_so_for_a_6dof_one(command, tmp_path, capsys):
    assert main(command) == 2  # (auvsim sweep takes 6-DOF scenarios: tests/test_guidance6.py)
    assert "'remus-turn' is a 6-DOF scenario" in capsys.readouterr().err


def test_show_prints_a_6dof_scenario_that_loads_back(tmp_path, capsys):
    assert main(["show", "remus-turn", "--set", "duration=7"]) == 0
    path = tmp_path / "s.toml"
    path.write_text(capsys.readouterr().out)
    assert load_scenario6(path) == load_scenario6("remus-turn", settings=["duration=7"])


def test_the_turn_through_the_vehicle_s_actuators_holds_its_rate_and_depth_and_reports_saturation(tmp_path):
    """remus-turn-fins: the rudder holds the turn, the stern planes the depth (through pitch); heading into
    the current the earth-fixed 1.5 m/s needs more than the propeller's 1525 rpm, and the run says so."""
    out = tmp_path / "fins"
    assert main(["simulate", "remus-turn-fins", "--out", str(out), "--quiet"]) == 0
    summary = json.loads((out / "summary.json").read_text())
    m, act = summary["metrics"], summary["actuators"]
    assert m["final_r"] == pytest.approx(0.05, abs=1e-3) and abs(m["final_z"]) < 0.05 and m["max_abs_pitch"] < 0.01
    assert act["rudder"]["saturation_fraction"] == 0.0 and act["stern_planes"]["saturation_fraction"] == 0.0
    assert 0.3 < act["propeller"]["saturation_fraction"] < 0.7
    assert act["propeller"]["max_abs_state"] == pytest.approx(1525 * 2 * np.pi / 60)
    assert m["max_force_shortfall"] > 1.0  # the thrust it could not make
    header = (out / "timeseries.csv").read_text().splitlines()[0].split(",")
    assert header[-6:] == ["propeller", "rudder", "stern_planes", "propeller_command", "rudder_command",
                           "stern_planes_command"] and "tau_X_demand" in header
    data = np.genfromtxt(out / "timeseries.csv", delimiter=",", names=True)
    assert np.all(np.abs(data["rudder"]) <= REMUS.actuators[1].max_angle * (1 + 1e-12))
    np.testing.assert_allclose(data["tau_Y"] * -6.15, data["tau_N"] * 9.64, atol=1e-12)  # Y and N: the rudder's only
    np.testing.assert_allclose(data["tau_Z"] * -6.15, data["tau_M"] * -9.64, atol=1e-12)  # Z and M: the planes' only


def test_ballast_trims_the_weight_and_the_vehicle_must_declare_actuators_to_use_them():
    s = load_scenario6("remus-turn-fins")
    v = s.trimmed_vehicle()
    assert v.W == pytest.approx(REMUS.B) and v.m == pytest.approx(REMUS.m * REMUS.B / REMUS.W)
    turn = load_scenario6("remus-turn")
    assert turn.trimmed_vehicle() is turn.vehicle
    with pytest.raises(ConfigError) as info:
        s.replace(vehicle=REMUS.replace(actuators=()))
    assert info.value.field == "actuation"
    for settings, field in ((["actuation=fins"], "actuation"), (["ballast=-299"], "ballast")):
        with pytest.raises(ConfigError) as info:
            load_scenario6("remus-turn-fins", settings=settings)
        assert info.value.field == field
    assert scenario6_from_dict(tomllib.loads(scenario6_to_toml(s))) == s
