"""Path following of the 6-DOF torpedo: LOS, ILOS and ALOS guidance with the autopilots (issue 13).

Against independent answers: the LOS offset from the kinematics (docs/guidance.md), the crab angle
from the run's own velocities, the leg geometry against a rotation matrix, and the compiled engine
against the reference engine; the autopilots' anti-windup on their kernels.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from auvsim.analysis.guidance6 import crab_angle, path_metrics
from auvsim.cli import main
from auvsim.control.path_following6 import PATH_GAINS, PATH_STATES, PathFollowing6, path_law, path_rates
from auvsim.core.errors import ConfigError
from auvsim.guidance.los import GUIDANCE_LAWS, WaypointPath, leg_errors, los_offset, next_leg
from auvsim.simulation.scenario6 import load_scenario6, scenario6_from_dict, scenario6_to_toml

U_R, V_C, DELTA = 1.5, 0.3, 10.0


@pytest.fixture(scope="module")
def lines():
    """The three line presets, run once on the compiled engine."""
    return {law: (s := load_scenario6(f"remus-line-{law}"), s.run()) for law in GUIDANCE_LAWS}


def test_proportional_los_settles_at_the_offset_the_kinematics_give(lines):
    scenario, run = lines["los"]
    m = path_metrics(run, scenario.guidance)
    expected = los_offset(DELTA, V_C, U_R)  # Delta V_c / sqrt(U_r^2 - V_c^2) = 2.0412 m
    assert expected == pytest.approx(DELTA * V_C / math.sqrt(U_R**2 - V_C**2))
    assert m["cross_track_steady"] == pytest.approx(expected, rel=1e-3)
    # the heading that holds the leg: turned into the current by asin(V_c / U_r)
    assert run.x[-1, 5] == pytest.approx(-math.asin(V_C / U_R), abs=1e-4)
    assert run.success and m["waypoints_reached"] == 0.0 and math.isnan(m["mission_time"])


@pytest.mark.parametrize("law", ["ilos", "alos"])
def test_integral_and_adaptive_los_remove_the_offset(lines, law):
    scenario, run = lines[law]
    m = path_metrics(run, scenario.guidance)
    assert m["cross_track_steady"] < 1e-4  # the issue's floor is 0.05 m
    assert m["cross_track_max"] < 2.5 and abs(run.signal("vertical_track_error")).max() < 0.05
    crab = math.asin(V_C / U_R)  # the vehicle moves through the water along its heading: no sideslip left
    assert m["crab_angle_steady"] == pytest.approx(crab, abs=1e-4)
    if law == "alos":  # the estimate converges to the true crab angle
        assert m["crab_angle_estimate"] == pytest.approx(m["crab_angle_steady"], abs=1e-4)
    else:  # the ILOS integral holds psi_d = -atan(kappa s / Delta) = -crab
        s = run.signal("ilos_integral")[-1]
        assert scenario.guidance.kappa * s == pytest.approx(DELTA * math.tan(crab), rel=1e-4)


def test_the_sliding_mode_heading_autopilot_follows_the_line_too():
    s = load_scenario6("remus-line-alos", settings=["guidance.heading=\"smc\"", "duration=400"])
    run = s.run()
    assert run.success and path_metrics(run, s.guidance)["cross_track_steady"] < 0.05


@pytest.mark.parametrize("name, depth_error", [("remus-waypoints", 0.05), ("remus-waypoints-3d", 2.0)])
def test_the_simremus100_mission_reaches_every_waypoint(name, depth_error):
    s = load_scenario6(name)
    run = s.run()
    m = path_metrics(run, s.guidance)
    assert run.status == 4 and run.success and "last waypoint" in run.message
    assert m["waypoints_reached"] == m["waypoints"] == 6 and m["mission_time"] < s.duration
    end = s.guidance.path.waypoints[-1]
    # the run ends within the acceptance radius of the last waypoint, measured along the leg
    x_e, y_e = run.signal("along_track_error")[-1], run.signal("cross_track_error")[-1]
    assert np.hypot(*(s.guidance.path.waypoints[-1, :2] - s.guidance.path.waypoints[-2, :2])) - x_e <= 5.0 + 0.02
    assert abs(y_e) < 5.0 and np.hypot(*(run.x[-1, :2] - end[:2])) < 8.0
    assert m["vertical_track_max"] < depth_error
    legs = run.signal("leg")
    assert np.all(np.diff(legs) >= 0) and set(np.unique(legs)) == set(range(6))  # each leg in turn


def test_the_engines_agree_through_a_leg_switch():
    """A short path whose first leg ends 12 m ahead: the switch falls inside a 20 s run on both engines."""
    s = load_scenario6("remus-line-alos", settings=["duration=20", "guidance.path.north=[0.0, 12.0, 100.0]",
                                                    "guidance.path.east=[0.0, 0.0, 40.0]",
                                                    "guidance.path.down=[10.0, 10.0, 12.0]"])
    fast, slow = s.run(), s.run(path="reference")
    assert fast.success and slow.success and fast.signal("leg")[-1] == 1.0
    # the leg index is discrete: it can be compared exactly because the switching step clears the rule by
    # 3 mm on one side and 12 mm on the other (L - x_e - R at steps 466 and 467), far beyond any CPU's rounding
    np.testing.assert_array_equal(fast.signal("leg"), slow.signal("leg"))
    np.testing.assert_allclose(fast.x, slow.x, rtol=0, atol=1e-9)
    np.testing.assert_allclose(fast.law_signals, slow.law_signals, rtol=0, atol=1e-8)


@settings(max_examples=200, deadline=None)
@given(st.lists(st.floats(-1e3, 1e3), min_size=6, max_size=6), st.floats(-2e3, 2e3), st.floats(-2e3, 2e3),
       st.floats(0, 200))
def test_leg_errors_are_the_position_in_the_legs_rotated_frame(coords, x, y, z):
    n0, e0, d0, n1, e1, d1 = coords
    if math.hypot(n1 - n0, e1 - e0) < 1.0:
        return
    path = WaypointPath(north=(n0, n1), east=(e0, e1), down=(d0, d1))
    x_e, y_e, z_e, pi_h, pi_v, length, z_path = leg_errors(path.pack(), 0, 0, x, y, z)
    R = np.array([[math.cos(pi_h), -math.sin(pi_h)], [math.sin(pi_h), math.cos(pi_h)]])
    np.testing.assert_allclose(np.array([n0, e0]) + R @ [x_e, y_e], [x, y], atol=1e-9 * (1 + abs(x) + abs(y)))
    assert length == pytest.approx(math.hypot(n1 - n0, e1 - e0))
    f = min(max(x_e / length, 0.0), 1.0)
    assert z_path == pytest.approx(d0 + f * (d1 - d0), abs=1e-9)
    level = not 0.0 <= x_e / length <= 1.0  # before or past the leg the depth is held, the path level
    assert pi_v == (0.0 if level else math.atan2(d0 - d1, length))
    assert z_e == pytest.approx((z - z_path) * math.cos(pi_v), abs=1e-9)


def test_legs_switch_by_the_along_track_rule():
    q = WaypointPath(north=(0.0, 100.0, 100.0), east=(0.0, 0.0, 50.0), acceptance_radius=5.0).pack()
    assert next_leg(q, 0, 0, 94.9, 30.0) == 0  # 5.1 m to go along the leg, however far off it
    assert next_leg(q, 0, 0, 95.0, 30.0) == 1
    assert next_leg(q, 0, 1, 100.0, 45.0) == -1  # the last waypoint: finished
    endless = WaypointPath(north=(0.0, 100.0), east=(0.0, 0.0), finish=False).pack()
    assert next_leg(endless, 0, 0, 200.0, 0.0) == 0


def _rates(short, z_e=1.0, e_psi=0.2, e_u=0.1, pitch_limit=0.0):
    """The law's state rates with the outputs and shortfall given (LOS, PID)."""
    law = PathFollowing6(WaypointPath(north=(0.0, 100.0), east=(0.0, 0.0)))
    from auvsim.vehicles.body6 import load_vehicle6

    q = law.pack(load_vehicle6("remus100"))
    X = np.zeros(28)
    X[6] = law.speed - e_u
    X[12 + PATH_STATES.index("psi_ref")] = e_psi
    g = np.zeros(12)
    path_law(q, np.zeros(3), 0.0, X, 12, np.zeros(6), np.zeros(12), g)  # the errors it hands to path_rates
    g[2] = z_e
    g[len(PathFollowing6.outputs)] = pitch_limit  # +1: the pitch reference is held at +max_pitch
    d = np.full(6, 1.0)
    out = np.zeros(28)
    path_rates(q, np.zeros(3), 0.0, X, 12, d, np.asarray(short, dtype=float), g, out)
    return {name: out[12 + i] for i, name in enumerate(PATH_STATES)}


def test_an_integral_is_held_while_its_row_falls_short_the_way_it_pushes():
    free = _rates(np.zeros(6))
    assert free["heading_integral"] == pytest.approx(0.2) and free["surge_integral"] == pytest.approx(0.1)
    assert free["depth_integral"] == 1.0
    held = _rates([0.5, 0, 0, 0, 0.5, 0.5])  # X, M and N all short in the direction the errors push
    assert held["heading_integral"] == held["surge_integral"] == held["depth_integral"] == 0.0
    back = _rates([-0.5, 0, 0, 0, -0.5, -0.5])  # short the other way: integrating unwinds it
    assert back["heading_integral"] == pytest.approx(0.2) and back["depth_integral"] == 1.0
    assert back["surge_integral"] == pytest.approx(0.1)
    # deep (z_e > 0) asks for nose up: held while the pitch reference is at +max_pitch, not at -max_pitch
    assert _rates(np.zeros(6), pitch_limit=1.0)["depth_integral"] == 0.0
    assert _rates(np.zeros(6), pitch_limit=-1.0)["depth_integral"] == 1.0
    assert _rates(np.zeros(6), z_e=-1.0, pitch_limit=-1.0)["depth_integral"] == 0.0


def test_los_offset_needs_a_current_slower_than_the_vehicle():
    assert los_offset(20.0, -0.3, 1.5) == pytest.approx(-los_offset(20.0, 0.3, 1.5))
    with pytest.raises(ConfigError) as info:
        los_offset(10.0, 1.5, 1.5)
    assert info.value.field == "current_across"
    with pytest.raises(ConfigError) as info:
        los_offset(10.0, 0.3, float("nan"))
    assert info.value.field == "speed_through_water"


@pytest.mark.parametrize("kwargs, field", [
    ({"north": (0.0,), "east": (0.0,)}, "guidance.path.north"),
    ({"north": (0.0, 1.0), "east": (0.0, 1.0, 2.0)}, "guidance.path"),
    ({"north": (0.0, 0.0), "east": (5.0, 5.0), "down": (0.0, 10.0)}, "guidance.path"),  # a vertical leg
    ({"north": (0.0, 1.0), "east": (0.0, 0.0), "acceptance_radius": 0.0}, "guidance.path.acceptance_radius"),
    ({"north": (0.0, float("nan")), "east": (0.0, 0.0)}, "guidance.path.north[1]"),
    ({"north": "0, 1", "east": (0.0, 0.0)}, "guidance.path.north"),
    ({"north": (0.0, 1.0), "east": (0.0, 0.0), "finish": "yes"}, "guidance.path.finish"),
    ({"north": tuple(range(129)), "east": (0.0,) * 129}, "guidance.path.north"),
])
def test_a_bad_path_is_named(kwargs, field):
    with pytest.raises(ConfigError) as info:
        WaypointPath(**kwargs)
    assert info.value.field == field


@pytest.mark.parametrize("setting, field", [("guidance.path.north=[0.0]", "guidance.path.north"),
                                            ("guidance.path.acceptance_radius=0", "guidance.path.acceptance_radius"),
                                            ("guidance.path.finish=1", "guidance.path.finish"),
                                            ("guidance.path.east=[0.0, 1.0, 2.0]", "guidance.path")])
def test_a_bad_path_in_a_scenario_names_the_scenarios_key(setting, field):
    with pytest.raises(ConfigError) as info:  # not "path", the engine's key
        load_scenario6("remus-line-los", settings=[setting])
    assert info.value.field == field


@pytest.mark.parametrize("settings, field", [
    (["guidance.law=\"pure-pursuit\""], "guidance.law"), (["guidance.heading=\"bang\""], "guidance.heading"),
    (["guidance.lookahead=0"], "guidance.lookahead"), (["guidance.gains.k_x=1"], "guidance.gains.k_x"),
    (["guidance.gains.max_pitch=2"], "guidance.gains.max_pitch"), (["guidance.path.up=[1]"], "guidance.path.up"),
    (["autopilot.speed=1.5"], "guidance"), (["guidance.wind=1"], "guidance.wind"),
])
def test_bad_guidance_settings_are_named(settings, field):
    with pytest.raises(ConfigError) as info:
        load_scenario6("remus-line-los", settings=settings)
    assert info.value.field == field


def test_a_guidance_table_needs_its_path():
    with pytest.raises(ConfigError) as info:
        scenario6_from_dict({"dof": 6, "guidance": {"law": "los"}})
    assert info.value.field == "guidance.path"


def test_a_path_following_scenario_round_trips():
    import tomllib

    s = load_scenario6("remus-waypoints-3d", settings=["guidance.heading=\"smc\"", "guidance.gains.k_zi=0.001"])
    assert scenario6_from_dict(tomllib.loads(scenario6_to_toml(s))) == s
    assert s.guidance.gains["k_zi"] == 0.001 and s.guidance.gains["k_u"] == PATH_GAINS["k_u"]


def test_simulate_writes_the_errors_metrics_and_path_figures(tmp_path, capsys):
    out = tmp_path / "line"
    assert main(["simulate", "remus-line-alos", "--out", str(out), "--set", "duration=120"]) == 0
    text = capsys.readouterr().out
    assert "cross-track" in text and "ALOS" in text
    summary = json.loads((out / "summary.json").read_text())
    assert set(summary["figures"]) == {"trajectory_2d.png", "states.png", "inputs.png", "path.png",
                                       "cross_track.png"}
    assert all(v == "written" for v in summary["figures"].values())
    header = (out / "timeseries.csv").read_text().splitlines()[0].split(",")
    for column in ("cross_track_error", "along_track_error", "crab_angle_estimate", "psi_d", "leg"):
        assert column in header
    metrics = summary["path_following"]
    assert metrics["cross_track_max"] >= metrics["cross_track_steady"] >= 0.0 and metrics["mission_time"] is None
    data = np.loadtxt(out / "timeseries.csv", delimiter=",", skiprows=1)
    crab = crab_angle(data[:, 1:13])
    assert crab[-1] == pytest.approx(data[-1, header.index("crab_angle_estimate")], abs=0.01)  # converging at 120 s


def test_compare_runs_each_variant_into_one_table(tmp_path, capsys):
    out = tmp_path / "cmp"
    args = ["compare", "remus-line-los", "--with", "duration=60", "--set", "guidance=los",
            "--set", "guidance=ilos; guidance.kappa=0.5", "--out", str(out), "--no-figures"]
    assert main(args) == 0
    text = capsys.readouterr().out
    assert "guidance=ilos; guidance.kappa=0.5" in text and "cross_track_steady" in text
    import csv

    rows = list(csv.DictReader((out / "variants.csv").open()))
    assert [r["variant"] for r in rows] == ["guidance=los", "guidance=ilos; guidance.kappa=0.5"]
    direct = load_scenario6("remus-line-los", settings=["duration=60", "guidance.law=ilos", "guidance.kappa=0.5"])
    m = path_metrics(direct.run(), direct.guidance)
    assert float(rows[1]["cross_track_rmse"]) == m["cross_track_rmse"]  # the same run, written as repr
    assert rows[0]["success"] == "true" and not (out / "variants.png").exists()


@pytest.mark.parametrize("args, fragment", [
    (["compare", "paper-circle-2d", "--set", "duration=1"], "6-DOF"),
    (["compare", "remus-line-los", "--set", "guidance.law=pursuit"], "guidance.law"),
    (["compare", "remus-line-los", "--set", " ; "], "at least one"),
])
def test_compare_refuses_bad_variants_before_running(args, fragment, capsys, tmp_path):
    assert main([*args, "--out", str(tmp_path / "c")]) == 2
    err = capsys.readouterr().err
    assert fragment in err and "Traceback" not in err and not (tmp_path / "c").exists()


def test_a_sweep_over_the_current_lands_each_los_sample_on_its_offset(tmp_path):
    """Only the current across the leg moves proportional LOS off it: Delta V_c sin(dir) / sqrt(U_r^2 - ...)."""
    import pandas as pd

    from auvsim.sweep import load_study, run_sweep

    study, _ = load_study("remus-line-los", settings=["duration=200"], samples=6, seed=3,
                          vary=["current.speed=uniform:0.1:0.5", "current.direction=uniform:0:3.1416"])
    assert study.six_dof and study.nominal("current.speed") == pytest.approx(V_C)
    outcome = run_sweep(study, tmp_path / "sweep", workers=1, figures=False)
    samples = pd.read_parquet(tmp_path / "sweep" / "samples.parquet")
    assert outcome.computed == 6 and outcome.summary["status"]["ok"] == 6
    assert list(samples["status"]) == ["ok"] * 6
    for _, row in samples.iterrows():
        across = row["current.speed"] * math.sin(row["current.direction"])
        assert row["cross_track_steady"] == pytest.approx(abs(los_offset(DELTA, across, U_R)), rel=1e-3)
    # a sample is the scenario with the drawn current: the same run, made directly
    s = study.sample_scenario(2)
    assert s.current[0] == pytest.approx(samples["current.speed"][2] * math.cos(samples["current.direction"][2]))
    assert path_metrics(s.run(), s.guidance)["cross_track_rmse"] == samples["cross_track_rmse"][2]


def test_a_6dof_sweep_names_what_it_cannot_vary():
    from auvsim.sweep import load_study

    with pytest.raises(ConfigError) as info:
        load_study("remus-line-los", samples=2, vary=["current.spead=uniform:0:1"])
    assert info.value.field == "vary.current.spead" and "current.speed" in str(info.value)
    with pytest.raises(ConfigError) as info:
        load_study("remus-line-los", samples=2)  # a 6-DOF run draws nothing: every sample would be the same
    assert info.value.field == "vary"


def test_compare_checks_its_folder_and_size_before_running(tmp_path, capsys):
    out = tmp_path / "cmp"
    out.mkdir()
    (out / "notes.txt").write_text("mine")
    assert main(["compare", "remus-line-los", "--set", "guidance=los", "--out", str(out)]) == 2
    assert "notes.txt" in capsys.readouterr().err and sorted(p.name for p in out.iterdir()) == ["notes.txt"]
    huge = ["compare", "remus-line-los", "--with", "record_every=1", "--with", "duration=90000"]
    assert main([*huge, *sum((["--set", "guidance=los"] for _ in range(2)), []), "--out", str(tmp_path / "b")]) == 2
    assert "samples in all" in capsys.readouterr().err and not (tmp_path / "b").exists()
    fresh = tmp_path / "c"
    assert main(["compare", "remus-line-los", "--with", "duration=20", "--set", "guidance=los", "--out", str(fresh)]) == 0
    assert (fresh / "variants.png").exists()
    assert main(["compare", "remus-line-los", "--with", "duration=20", "--set", "guidance=alos", "--out", str(fresh),
                 "--no-figures"]) == 0
    assert not (fresh / "variants.png").exists()  # the old figure is not left beside the new table


# -- a circle as a path -----------------------------------------------------------------------------------
@settings(max_examples=200, deadline=None)
@given(st.floats(-500, 500), st.floats(-500, 500), st.floats(1, 300), st.sampled_from(["clockwise",
                                                                                        "counterclockwise"]),
       st.floats(-800, 800), st.floats(-800, 800))
def test_circle_errors_are_the_distance_to_the_circle_right_of_travel(cn, ce, radius, direction, x, y):
    from auvsim.guidance.los import CirclePath

    if math.hypot(x - cn, y - ce) < 1e-3:
        return
    d = 1.0 if direction == "clockwise" else -1.0
    x_e, y_e, z_e, pi_h, pi_v, length, z_path = leg_errors(
        CirclePath(center=(cn, ce), radius=radius, depth=5.0, direction=direction).pack(), 0, 0, x, y, 7.0)
    theta = pi_h - d * math.pi / 2  # the position angle, from north toward east
    rho = radius - d * y_e
    np.testing.assert_allclose([cn + rho * math.cos(theta), ce + rho * math.sin(theta)], [x, y], atol=1e-8 * (1 + rho))
    # the tangent points along the travel: clockwise is north -> east, so at the north point it is due east
    ahead = np.array([math.cos(pi_h), math.sin(pi_h)])
    radial = np.array([math.cos(theta), math.sin(theta)])
    assert radial[0] * ahead[1] - radial[1] * ahead[0] == pytest.approx(d)  # the turn's sense, radial x ahead
    assert (z_e, pi_v, z_path) == (2.0, 0.0, 5.0) and length > 1e100


CIRCLE = ["guidance.path={kind = \"circle\", center = [0.0, 0.0], radius = 60.0, depth = 10.0}", "current.velocity=[0.0, 0.0, 0.0]"]


@pytest.mark.parametrize("law", ["ilos", "alos"])
def test_integral_and_adaptive_los_hold_a_circle_in_still_water(law):
    s = load_scenario6("remus-circle", settings=[*CIRCLE, f"guidance.law={law}", "duration=600"])
    assert path_metrics(s.run(), s.guidance)["cross_track_steady"] < 1e-3


def test_proportional_los_on_a_circle_is_off_by_its_crab_angle_and_the_filters_lag():
    """In a steady turn at yaw rate r the 2nd-order reference filter lags its input by 2 zeta_f r / omega_f, and
    the vehicle's course leads its heading by the sideslip: LOS settles where atan(y_e / Delta) takes up both."""
    s = load_scenario6("remus-circle", settings=[*CIRCLE, "guidance.law=los", "duration=600"])
    run = s.run()
    m = path_metrics(run, s.guidance)
    tail = run.t > 480.0
    r = np.mean(run.x[tail, 11])
    lag = 2.0 * s.guidance.gains["zeta_f"] * r / s.guidance.gains["omega_f"]
    expected = s.guidance.lookahead * math.tan(abs(m["crab_angle_steady"] - lag))
    assert m["cross_track_steady"] == pytest.approx(expected, rel=0.02)
    assert r == pytest.approx(1.5 / 60.0, rel=0.03)


def test_the_circle_preset_in_a_current_is_flown_by_every_law():
    """In a current the crab angle changes all the way round: no law removes the error, the integral ones halve it."""
    steady = {}
    for law in ("los", "ilos", "alos"):
        s = load_scenario6("remus-circle", settings=[f"guidance.law={law}"])
        run = s.run()
        assert run.success and run.signal("leg").max() == 0.0
        steady[law] = path_metrics(run, s.guidance)["cross_track_steady"]
    assert steady["ilos"] < steady["alos"] < 0.5 * steady["los"] and steady["los"] < 2.5


@pytest.mark.parametrize("path, field", [
    ("{kind = \"circle\", radius = 0.0}", "guidance.path.radius"),
    ("{kind = \"circle\", direction = \"widdershins\"}", "guidance.path.direction"),
    ("{kind = \"circle\", center = [1.0]}", "guidance.path.center"),
    ("{kind = \"circle\", north = [0.0, 1.0]}", "guidance.path.north"),
    ("{kind = \"spiral\"}", "guidance.path.kind"),
])
def test_a_bad_circle_is_named(path, field):
    with pytest.raises(ConfigError) as info:
        load_scenario6("remus-circle", settings=[f"guidance.path={path}"])
    assert info.value.field == field


def test_a_6dof_sweep_sets_the_vehicles_weight_and_refuses_what_it_cannot_draw():
    from auvsim.sweep import load_study

    study, _ = load_study("remus-line-los", samples=2, vary=["W=uniform:290:300", "ballast=uniform:0:5"])
    s = study.sample_scenario(1)
    assert s.vehicle.W == study.draws(1)["W"] and s.ballast == study.draws(1)["ballast"]
    assert s.vehicle.B == study.scenario.vehicle.B  # the others kept
    with pytest.raises(ConfigError) as info:  # the polar draw would override the component's
        load_study("remus-line-los", samples=2, vary=["current.speed=uniform:0:1", "current.velocity[1]=uniform:0:1"])
    assert info.value.field == "vary"
    study, _ = load_study("remus-line-los", samples=2, vary=["current.speed=uniform:-1:-0.5"])
    with pytest.raises(ConfigError) as info:  # an error row of the sweep, not a reversed current
        study.sample_scenario(0)
    assert info.value.field == "current.speed"


def test_a_circle_direction_that_is_not_a_word_is_named():
    with pytest.raises(ConfigError) as info:
        load_scenario6("remus-circle", settings=['guidance.path.direction=["cw"]'])
    assert info.value.field == "guidance.path.direction"


EIGHT = '{kind = "figure-eight", center = [0.0, 0.0], a = 150.0, b = 75.0, omega = 0.005, depth = 10.0}'


def test_a_smooth_curve_of_the_4dof_scenarios_is_sampled_into_legs_and_flown():
    from auvsim.guidance.los import trajectory_path
    from auvsim.guidance.trajectories.registry import trajectory_from_dict
    import tomllib

    table = tomllib.loads(f"t = {EIGHT}")["t"]
    path = trajectory_path(table, duration=2 * math.pi / 0.005, points=96, acceptance_radius=3.0)
    times = np.linspace(0.0, 2 * math.pi / 0.005, 96)
    on_curve = trajectory_from_dict(table).evaluate(times)[0][:, :3]
    np.testing.assert_allclose(path.waypoints, on_curve[:-1] if path.legs == 94 else on_curve, atol=1e-9)
    s = load_scenario6("remus-line-alos", settings=[
        f"guidance.path={{kind = \"trajectory\", trajectory = {EIGHT}, duration = 1256.6, points = 96, "
        "acceptance_radius = 3.0}", "x0.psi=0.7853981633974483", "duration=2000", "current.velocity=[0.0, 0.2, 0.0]"])
    run = s.run()
    m = path_metrics(run, s.guidance)
    assert run.status == 4 and m["waypoints_reached"] == m["waypoints"] == 95
    assert m["cross_track_max"] < 1.5  # ALOS, through 95 legs of a figure eight in a 0.2 m/s current


@pytest.mark.parametrize("path, field", [
    (f"{{kind = \"trajectory\", trajectory = {EIGHT}, duration = 100.0, points = 1}}", "guidance.path.points"),
    ("{kind = \"trajectory\", trajectory = {kind = \"spiral\"}, duration = 100.0}", "guidance.path.trajectory"),
    (f"{{kind = \"trajectory\", trajectory = {EIGHT}}}", "guidance.path.duration"),
])
def test_a_bad_sampled_curve_is_named(path, field):
    with pytest.raises(ConfigError) as info:
        load_scenario6("remus-line-alos", settings=[f"guidance.path={path}"])
    assert info.value.field == field


# -- 4-DOF: the heading autopilot steering by line of sight --------------------------------------------------
def test_the_4dof_heading_autopilot_with_a_lookahead_follows_a_line_by_los():
    """The torpedo split (u, r) of the 4-DOF model: LOS to the reference's line settles where
    atan(y_e / Delta) is the crab angle the cross current asks for (as in 6-DOF, docs/guidance.md)."""
    import auvsim

    pi_h, delta = 0.5, 5.0
    s = auvsim.load_scenario("lqr-line").with_settings({
        "controller": "heading-autopilot", "controller.lookahead": delta, "actuated": ["u", "r"],
        "x0": [0.0, 0.0, 0.0, pi_h, 0.5, 0.0, 0.0, 0.0], "duration": 600.0,
        "current": "constant", "current.speed": 0.1, "current.direction": pi_h + math.pi / 2})
    r = auvsim.simulate(s)
    assert r.success
    y_e = -r.eta[:, 0] * math.sin(pi_h) + r.eta[:, 1] * math.cos(pi_h)
    tail = r.t > 480.0
    crab = math.atan2(r.nu[-1, 1], r.nu[-1, 0])  # course less heading, from the run's own velocities
    assert abs(y_e[-1]) == pytest.approx(delta * math.tan(crab), rel=0.01)
    assert np.ptp(y_e[tail]) < 0.1 and np.all(y_e[tail] > 0.0)  # on one side, still creeping in slowly
    with pytest.raises(ConfigError) as info:
        s.with_settings({"controller.lookahead": -1.0})
    assert info.value.field == "controller.lookahead"
