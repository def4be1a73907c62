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
    assert scenario6_presets() == ["remus-depth-change", "remus-turn"]
    turn = load_scenario6("remus-turn").run()
    assert turn.success and turn.x[-1, 11] == pytest.approx(0.05, abs=1e-3)
    assert abs(turn.x[-1, 2]) < 0.01  # the net buoyancy is fed forward: no depth offset
    depth = load_scenario6("remus-depth-change").run()
    assert depth.success and depth.x[-1, 2] == pytest.approx(10.0, abs=1e-3)


def test_the_autopilot_is_the_linear_feedback_it_says():
    law = Autopilot6(speed=1.5, heading=0.2, heading_rate=0.05, depth=3.0).law(REMUS)
    K = np.asarray(law.K)
    assert K[0, 6] == AUTOPILOT_GAINS["k_u"] and K[5, 5] == AUTOPILOT_GAINS["k_psi"]
    assert K[4, 4] == AUTOPILOT_GAINS["k_theta"] and np.count_nonzero(K) == 7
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
    assert sorted(p.name for p in out.iterdir()) == ["states.png", "summary.json", "timeseries.csv",
                                                     "trajectory_2d.png"]
    summary = json.loads((out / "summary.json").read_text())
    assert summary["success"] and summary["dof"] == 6 and summary["samples"] == 101
    assert summary["figures"] == {"trajectory_2d.png": "written", "states.png": "written"}
    rows = (out / "timeseries.csv").read_text().splitlines()
    assert rows[0].split(",")[:4] == ["t", "x", "y", "z"] and len(rows) == 102
    (tmp_path / "again.toml").write_text(summary["scenario_toml"])
    assert load_scenario6(tmp_path / "again.toml") == load_scenario6("remus-turn", settings=["duration=10"])
    assert main(["simulate", "remus-turn", "--out", str(out), "--quiet", "--no-figures", "--set", "duration=2"]) == 0
    assert sorted(p.name for p in out.iterdir()) == ["summary.json", "timeseries.csv"]  # old figures gone
    assert main(["simulate", "remus-turn", "--out", str(out), "--quiet", "--set", "dt=1.0"]) == 3
    assert "run diverged" in capsys.readouterr().err and not json.loads((out / "summary.json").read_text())["success"]
    assert is_scenario6(tmp_path / "again.toml") and not is_scenario6("paper-circle-2d")
