"""The 6-DOF model against its truncation under one closed loop (auvsim.analysis.compare_models)."""

from __future__ import annotations

import numpy as np
import pytest

from auvsim.analysis.compare_models import compare_models
from auvsim.cli import main
from auvsim.core.errors import ConfigError
from auvsim.vehicles.body6 import load_vehicle6

REMUS = load_vehicle6("remus100")


@pytest.mark.parametrize("manoeuvre", ["straight", "turn"])
def test_a_vehicle_with_nothing_out_of_the_plane_gives_the_same_run(manoeuvre):
    """Neutral, centre of gravity at the origin: nothing drives roll or pitch, so the 6-DOF run stays in
    the plane and equals the truncated one up to the two integrations' tolerance (their step sizes differ)."""
    c = compare_models(REMUS.replace(B=REMUS.W, r_g=(0.0, 0.0, 0.0)), manoeuvre=manoeuvre, duration=60.0)
    assert c.success and np.all(c.drift["roll"] == 0.0) and np.all(c.drift["pitch"] == 0.0)
    assert c.worst()["position"] < 1e-4 and c.worst()["heading"] < 1e-4


def test_remus100_drifts_most_in_a_depth_change():
    """The numbers of docs/reduction.md (largest drift over 120 s)."""
    worst = {m: compare_models(REMUS, manoeuvre=m, duration=120.0).worst() for m in ("straight", "turn", "depth")}
    assert worst["straight"]["position"] < 1e-9 and worst["straight"]["pitch"] == 0.0  # trimmed: nothing to differ
    assert worst["turn"]["position"] == pytest.approx(0.025, abs=0.002)
    assert worst["turn"]["roll"] == pytest.approx(0.011, abs=0.001)
    assert worst["depth"]["position"] == pytest.approx(1.47, abs=0.02)
    assert worst["depth"]["pitch"] == pytest.approx(0.142, abs=0.005)
    # the runs reach their targets: the turn turns at 0.05 rad/s, the depth change reaches 10 m
    turn = compare_models(REMUS, manoeuvre="turn", duration=120.0)
    assert turn.x6[-1, 11] == pytest.approx(0.05, abs=1e-3) and turn.x4[-1, 7] == pytest.approx(0.05, abs=1e-3)
    depth = compare_models(REMUS, manoeuvre="depth", duration=120.0)
    assert depth.x6[-1, 2] == pytest.approx(10.0, abs=0.01) and depth.x4[-1, 2] == pytest.approx(10.0, abs=0.01)
    assert depth.final()["position"] == pytest.approx(1.41, abs=0.01)


def test_a_scenario_is_compared_with_its_own_autopilot_and_current():
    c = compare_models("remus-turn")
    assert c.success and c.manoeuvre == "remus-turn" and c.t[-1] == 120.0
    assert c.worst()["roll"] > 0.05  # in the current the turn heels far more than in still water


def test_a_pitch_hold_too_weak_for_the_munk_moment_ends_the_run_with_a_message():
    c = compare_models(REMUS, manoeuvre="depth", duration=120.0, gains={"k_theta": 10.0, "k_q": 5.0})
    assert not c.success and "pitch beyond the Euler angles' limit" in c.message and c.t[-1] < 120.0
    assert np.all(np.isfinite(c.x6))


@pytest.mark.parametrize("kwargs, field", [({"manoeuvre": "loop"}, "manoeuvre"), ({"duration": 1e5}, "duration"),
                                           ({"dt_out": 1e-6}, "dt_out"), ({"dt_out": 500.0}, "dt_out"),
                                           ({"gains": {"k_x": 1.0}}, "autopilot.gains.k_x"),
                                           ({"gains": [1.0]}, "gains"), ({"speed": -1.0}, "speed")])
def test_bad_options_are_named(kwargs, field):
    with pytest.raises(ConfigError) as info:
        compare_models(REMUS, **kwargs)
    assert info.value.field == field


def test_the_cli_writes_the_data_before_the_figure_and_keeps_foreign_files(tmp_path, capsys):
    out = tmp_path / "cmp"
    assert main(["compare-models", "remus100", "--manoeuvre", "straight", "--duration", "20", "--out", str(out)]) == 0
    text = capsys.readouterr().out
    assert "straight" in text and "wrote" in text
    assert sorted(p.name for p in out.iterdir()) == ["comparison.csv", "comparison.png"]
    rows = (out / "comparison.csv").read_text().splitlines()
    assert rows[0].startswith("manoeuvre,t,position_drift [m]") and len(rows) == 1 + 41
    (out / "notes.txt").write_text("mine")
    assert main(["compare-models", "remus100", "--manoeuvre", "straight", "--duration", "20", "--out", str(out)]) == 2
    assert "holds files auvsim did not write (notes.txt)" in capsys.readouterr().err
    assert (out / "notes.txt").read_text() == "mine"
    assert main(["compare-models", "vu2023", "--out", str(tmp_path / "x")]) == 2
    assert "unknown 6-DOF vehicle 'vu2023'" in capsys.readouterr().err
    assert main(["compare-models", "remus100", "--out", ""]) == 2
    assert main(["compare-models", "remus100", "--manoeuvre", "straight", "--manoeuvre", "loop",
                 "--out", str(tmp_path / "y")]) == 2
    err = capsys.readouterr().err
    assert "--out must name a directory" in err and "unknown manoeuvre 'loop'" in err and not (tmp_path / "y").exists()
    assert main(["compare-models", "remus100", "--duration", "5000", "--out", str(tmp_path / "z")]) == 2
    assert capsys.readouterr().err.startswith("auvsim: error: --duration must be at most 3600 s")


def test_the_paper_s_rates_say_nothing_about_remus_roll_and_pitch():
    """docs/reduction.md: straight and in the turn (w = 0) Eq. (5)-(8) are singular; in the depth change they
    give p = q = 0 while the 6-DOF body pitches at up to 0.28 rad/s."""
    for manoeuvre in ("straight", "turn"):
        assert compare_models(REMUS, manoeuvre=manoeuvre, duration=60.0).paper_summary()["defined_share"] == 0.0
    depth = compare_models(REMUS, manoeuvre="depth", duration=60.0).paper_summary()
    assert depth["defined_share"] > 0.9 and depth["paper_p_max"] == 0.0 and depth["paper_q_max"] == 0.0
    assert depth["q_max"] == pytest.approx(0.28, abs=0.01)


def test_a_scenario_without_an_autopilot_is_refused():
    from auvsim.simulation.scenario6 import load_scenario6

    with pytest.raises(ConfigError) as info:
        compare_models(load_scenario6("remus-turn").replace(autopilot=None))
    assert info.value.field == "autopilot"


def test_a_run_that_stops_at_once_is_a_result_not_a_crash(tmp_path):
    from auvsim.simulation.scenario6 import load_scenario6

    s = load_scenario6("remus-turn").replace(x0=(0, 0, 0, 0, 2.0, 0, 1.5, 0, 0, 0, 0, 0))
    c = compare_models(s)
    assert not c.success and c.t.size == 1 and "pitch beyond" in c.message


def test_options_do_not_apply_to_a_scenario_and_names_are_quoted_in_the_csv(tmp_path, capsys):
    import csv

    from auvsim.io.comparison import write_comparison
    from auvsim.simulation.scenario6 import load_scenario6

    with pytest.raises(ConfigError) as info:
        compare_models("remus-turn", duration=5.0)
    assert info.value.field == "duration"
    assert main(["compare-models", "remus-turn", "--duration", "5", "--out", str(tmp_path / "x")]) == 2
    assert "--duration is an option of a vehicle's manoeuvres" in capsys.readouterr().err
    c = compare_models(load_scenario6("remus-turn", settings=["duration=1", 'name="turn, port"']))
    write_comparison([c], tmp_path / "q", figure=False)
    rows = list(csv.reader((tmp_path / "q" / "comparison.csv").open()))
    assert rows[1][0] == "turn, port" and len(rows[1]) == len(rows[0])
