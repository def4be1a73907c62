"""Bad input is named, refused or warned about, never accepted silently (issue 14, items 14-16):
clear messages for numbers out of range, a controller switch that keeps stale gains and a
callable returning nothing; no numpy warnings on stderr; a warning for a split that cannot
follow the path; and auvsim's own error types, naming the argument, from every public
function given a wrong type or shape."""

from __future__ import annotations

import inspect
import json
import warnings

import numpy as np
import pytest

import auvsim
from auvsim import load_scenario, load_vehicle, simulate
from auvsim.cli import EXIT_DIVERGED, EXIT_OK, EXIT_USAGE, main
from auvsim.control import CONTROLLERS
from auvsim.control.base import MAX_GAIN
from auvsim.core.errors import ConfigError, ConfigTypeError, EngineFallbackWarning
from auvsim.guidance.trajectories import LineTrajectory
from auvsim.vehicles.parameters import MAX_PARAMETER, vehicle_from_dict


def _one_line_error(err: str) -> str:
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("auvsim: error: "), err
    return lines[0]


@pytest.fixture(scope="module")
def vu2023():
    return load_vehicle("vu2023")


@pytest.fixture(scope="module")
def circle():
    return load_scenario("paper-circle-2d")


# -- item 14: out-of-range numbers name their field ----------------------------------------------
def test_a_huge_vehicle_parameter_is_named(vu2023):
    with pytest.raises(ConfigError, match=r"m must be at most 1e\+15 in magnitude, got 1e\+308") as info:
        vu2023.replace(m=1e308)
    assert info.value.field == "m"
    assert vu2023.replace(m=MAX_PARAMETER).m == MAX_PARAMETER


def test_cli_check_of_a_huge_mass_names_the_field(tmp_path, capsys):
    text = auvsim.vehicle_to_toml(load_vehicle("vu2023")).replace("\nm = 18.5\n", "\nm = 1e308\n")
    assert "m = 1e308" in text
    path = tmp_path / "big.toml"
    path.write_text(text)
    assert main(["check", str(path)]) == EXIT_USAGE
    assert "rigid_body.m must be at most 1e+15 in magnitude" in _one_line_error(capsys.readouterr().err)


@pytest.mark.parametrize("argv, fragment", [
    (["simulate", "paper-circle-2d", "--set", "vehicle.m=1e308"], "rigid_body.m must be at most 1e+15"),
    (["simulate", "paper-circle-2d", "--set", "controller.kp=1e308"], "controller.kp must be at most 1e+15"),
    (["simulate", "paper-circle-2d", "--set", "model_scale.m=1e300"], "model_scale: m must be at most 1e+15"),
    (["analyze", "paper-circle-2d", "--set", "controller.kp=1e308"], "controller.kp must be at most 1e+15"),
    (["check", "vu2023", "--surge-speed", "1e308"], "--surge-speed = 1e+308 m/s is outside the simulator's envelope"),
])
def test_cli_out_of_range_numbers_are_one_line_errors(argv, fragment, tmp_path, capsys):
    extra = ["--out", str(tmp_path / "o")] if argv[0] == "simulate" else []
    assert main(argv + extra) == EXIT_USAGE
    assert fragment in _one_line_error(capsys.readouterr().err)
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize("name", sorted(CONTROLLERS))
def test_every_gain_of_every_controller_is_bounded(name):
    cls = CONTROLLERS[name]
    for gain in [f for f in cls.__dataclass_fields__ if not f.startswith("_") and f != "name"]:
        with pytest.raises(ConfigError, match=rf"controller\.{gain} must be at most 1e\+15") as info:
            cls(**{gain: 1e308})
        assert info.value.field == f"controller.{gain}"
        assert getattr(cls(**{gain: MAX_GAIN}), gain) == MAX_GAIN


def test_an_lqr_design_without_solution_names_the_weights(circle):
    s = load_scenario("lqr-circle").replace(controller={"name": "lqr", "r_force": 1e-300}, duration=1.0)
    with pytest.raises(ConfigError, match=r"controller: the LQR design has no solution for these weights "
                                          r"\(q_position = 1, .* r_force = 1e-300") as info:
        simulate(s)
    assert info.value.field == "controller"


@pytest.mark.parametrize("envelope, field", [({"u": 1e308}, "envelope.u"), ([1, 1, 1, 2e3], "envelope.r")])
def test_check_envelope_is_inside_the_simulator_envelope(envelope, field):
    with pytest.raises(ConfigError, match="outside the simulator's envelope") as info:
        auvsim.check_vehicle("vu2023", envelope=envelope)
    assert info.value.field == field


def test_switching_controller_by_name_explains_the_stale_gains(capsys):
    assert main(["show", "paper-circle-2d", "--set", "controller.name=lqr"]) == EXIT_USAGE
    line = _one_line_error(capsys.readouterr().err)
    assert ("controller.name=lqr keeps the gains of the current controller computed-torque (kp, kd), which lqr "
            "does not have; switch with --set controller=lqr") in line
    # the way it suggests works, and so does naming the new gains
    assert main(["show", "paper-circle-2d", "--set", "controller=lqr"]) == EXIT_OK
    s = load_scenario("paper-circle-2d").with_settings(["controller=lqr", "controller.q_position=3"])
    assert s.controller.name == "lqr" and s.controller.q_position == 3.0


@pytest.mark.parametrize("returned, fragment", [
    (None, "controller returned None (NoneType) at t = 0 s; it must return the force on the actuated DOF: 2 real"),
    ("push", "controller returned 'push' (str)"),
    ([1j, 0.0], "controller returned [1j, 0.0] (list)"),
    ({"u": 1.0}, "(dict)"),
])
def test_a_callable_controller_that_returns_no_force_says_so(circle, returned, fragment):
    s = circle.replace(controller=lambda t, eta, nu, ref: returned, duration=1.0)
    with pytest.raises(ConfigTypeError, match="controller returned") as info:
        simulate(s)
    assert fragment in str(info.value) and info.value.field == "controller"


@pytest.mark.parametrize("changes", [
    dict(controller={"name": "computed-torque", "kp": 1e12}),
    dict(controller={"name": "computed-torque", "kp": 1e12}, path="reference"),
    dict(controller={"name": "computed-torque", "kp": 1e12}, integrator="lsoda"),
    dict(controller=lambda t, eta, nu, ref: np.array([np.inf, 0.0])),
], ids=["compiled", "reference", "lsoda", "infinite-force"])
def test_a_diverging_run_raises_no_numpy_warning(circle, changes):
    before = np.geterr()
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        warnings.simplefilter("ignore", EngineFallbackWarning)  # a callable's engine, said on purpose
        r = simulate(circle.replace(**changes))
    assert not r.success and r.message.startswith("diverged at t = ")
    assert np.geterr() == before  # silenced inside the run only


def test_cli_diverging_run_prints_only_its_own_line(tmp_path, capsys):
    code = main(["simulate", "paper-circle-2d", "--set", "controller.kp=1e12", "--set", "path=reference",
                 "--no-figures", "--quiet", "--out", str(tmp_path / "o")])
    err = capsys.readouterr().err
    assert code == EXIT_DIVERGED
    assert err.count("\n") == 1 and err.startswith("auvsim: run diverged: diverged at t = ")


# -- item 13: --set values and keys that used to raise from deep inside -------------------------------
@pytest.mark.parametrize("setting, key", [
    ("x0=" + "[" * 5000 + "]" * 5000, "x0"),
    ("trajectory=" + "{a = " * 3000 + "1" + "}" * 3000, "trajectory"),
], ids=["arrays", "inline-tables"])
def test_a_set_value_nested_thousands_deep_is_one_line(setting, key, capsys):
    # tomllib recurses once per level: a RecursionError, not a string value or a traceback
    assert main(["show", "paper-circle-2d", "--set", setting]) == EXIT_USAGE
    assert _one_line_error(capsys.readouterr().err) == (
        f"auvsim: error: --set {key}: invalid TOML value: arrays or inline tables nested too deeply")


@pytest.mark.parametrize("key, table", [
    ("trajectory.radius.x", "trajectory.radius"),
    ("controller.kp.gain.x", "controller.kp"),
    ("trajectory.center.x", "trajectory.center"),
    ("x0.u.x", "x0"),
])
def test_a_dotted_key_into_a_number_is_one_line(key, table, capsys):
    assert main(["show", "paper-circle-2d", "--set", f"{key}=5"]) == EXIT_USAGE
    assert _one_line_error(capsys.readouterr().err) == (
        f"auvsim: error: '{table}' is not a table; cannot set '{key}'")
    with pytest.raises(ConfigError) as info:
        load_scenario("paper-circle-2d").with_settings({key: 5})
    assert info.value.field == key


# -- item 15: refused or warned, never accepted silently ------------------------------------------
NO_XY = "neither surge (u) nor sway (v) is actuated"


@pytest.mark.parametrize("actuated, tracked", [(("r",), "heading"), (("w", "r"), "depth and heading")])
def test_a_split_without_surge_and_sway_on_a_moving_path_is_warned(circle, actuated, tracked):
    (warning,) = circle.replace(actuated=actuated).warnings()
    assert warning.startswith(NO_XY) and warning.endswith(f"the controller tracks only {tracked}")


def test_no_warning_when_the_horizontal_reference_stands_still_at_the_start(circle):
    line = LineTrajectory(start=(2.0, 3.0, 0.0), speed=0.0, dive_rate=0.1)
    s = circle.replace(actuated=("w",), trajectory=line, x0=(2.0, 3.0, 0, 0, 0, 0, 0, 0))
    assert not any(w.startswith(NO_XY) for w in s.warnings())
    assert s.replace(x0=(5.0, 3.0, 0, 0, 0, 0, 0, 0)).warnings()[-1].startswith(NO_XY)  # it starts elsewhere
    assert circle.warnings() == []


def test_cli_warns_and_records_the_warning_for_a_heading_only_split(tmp_path, capsys):
    out = tmp_path / "r"
    code = main(["simulate", "paper-circle-2d", "--set", 'actuated=["r"]', "--set", "duration=5",
                 "--no-figures", "--quiet", "--out", str(out)])
    assert code == EXIT_OK
    assert capsys.readouterr().err.startswith(f"auvsim: warning: {NO_XY}")
    assert json.loads((out / "summary.json").read_text())["warnings"][0].startswith(NO_XY)


@pytest.mark.parametrize("key", ["name", "description"])
def test_a_vehicle_name_must_be_a_string(key):
    data = load_vehicle("vu2023").to_dict()
    data[key] = 5
    with pytest.raises(ConfigTypeError, match=f"{key} must be a string, got 5") as info:
        vehicle_from_dict(data, source="v.toml")
    assert info.value.field == key


def test_a_vehicle_file_with_a_numeric_name_is_one_line_exit_2(tmp_path, capsys):
    path = tmp_path / "v.toml"
    path.write_text(auvsim.vehicle_to_toml(load_vehicle("vu2023")).replace('name = "vu2023"', "name = 5"))
    assert main(["check", str(path)]) == EXIT_USAGE
    assert "name must be a string, got 5" in _one_line_error(capsys.readouterr().err)


# -- item 16: the public API raises auvsim's errors, naming the argument --------------------------
V = load_vehicle("vu2023")
S = load_scenario("paper-circle-2d").replace(duration=1.0)
X8, NU4, TAU4 = np.zeros(8), np.zeros(4), np.zeros(4)

#: public callable -> cases (arguments, expected field, expected type).  Each case gives the
#: call one wrong argument; the others are valid.
REMUS6 = auvsim.model6(auvsim.load_vehicle6("remus100"))
API_CASES = {
    "mass_matrix": [((None,), {}, "v", ConfigTypeError), (("vu2023",), {}, "v", ConfigTypeError)],
    "coriolis_matrix": [((V, [1, 2, 3]), {}, "nu", ConfigError), ((None, NU4), {}, "v", ConfigTypeError)],
    "damping_matrix": [((V, "fast"), {}, "nu", ConfigTypeError), ((5, NU4), {}, "v", ConfigTypeError)],
    "coriolis_damping_forces": [((V, None), {}, "nu", ConfigTypeError)],
    "nu_dot": [((V, NU4, np.zeros(3)), {}, "tau", ConfigError), ((V, [1j, 0, 0, 0], TAU4), {}, "nu",
                                                                    ConfigTypeError)],
    "rhs": [((0.0, np.zeros(3), TAU4, V), {}, "x", ConfigError), ((0.0, X8, TAU4, None), {}, "v", ConfigTypeError),
            ((0.0, X8, [1, 2], V), {}, "tau", ConfigError), ((0.0, X8, TAU4, V), {"Vc": 5}, "Vc", ConfigError),
            (("now", X8, TAU4, V), {}, "t", ConfigTypeError)],
    "rotation_matrix": [(([1, 2],), {}, "psi", ConfigError), (("north",), {}, "psi", ConfigTypeError)],
    "Plant": [((None,), {}, "vehicle", ConfigTypeError)],
    "Partition": [((None, ("u", "v")), {}, "vehicle", ConfigTypeError)],
    "partition": [((None,), {}, "v", ConfigTypeError), ((V, None), {}, "actuated", ConfigTypeError),
                  (("vu2023x",), {}, "vehicle", ConfigError)],
    "simulate": [((S,), {"progress": "x"}, "progress", ConfigTypeError), ((None,), {}, "scenario", ConfigTypeError)],
    "simulate_batch": [((None,), {}, "scenarios", ConfigTypeError), (([S, None],), {}, "scenarios[1]",
                                                                      ConfigTypeError),
                       (("paper-circle-2d",), {}, "scenarios", ConfigTypeError),
                       (([S],), {"workers": "2"}, "workers", ConfigTypeError)],
    "load_scenario": [((None,), {}, "scenario", ConfigTypeError)],
    "scenario_to_toml": [((None,), {}, "s", ConfigTypeError)],
    "load_vehicle": [((3.5,), {}, "vehicle", ConfigTypeError)],
    "load_vehicle6": [((3.5,), {}, "vehicle", ConfigTypeError), (("remus10",), {}, "vehicle", ConfigError)],
    "Vehicle6": [((), {"m": "heavy", "r_g": (0, 0, 0), "inertia": ((1, 0, 0), (0, 1, 0), (0, 0, 1)), "W": 0, "B": 0},
                  "m", ConfigTypeError)],
    "model6": [((None,), {}, "vehicle", ConfigTypeError)],
    "simulate6": [((REMUS6, np.zeros(12), 1.0), {"dt": -1.0}, "dt", ConfigError),
                  ((None, np.zeros(12), 1.0), {}, "model", ConfigTypeError)],
    "simulate6_batch": [((REMUS6, [np.zeros(12)], 1.0), {"workers": 0}, "workers", ConfigError)],
    "LinearFeedback6": [((), {"tau0": (1, 2)}, "tau0", ConfigError)],
    "rhs6": [((0.0, np.zeros(8), np.zeros(6), REMUS6), {}, "x", ConfigError),
             ((0.0, np.zeros(12), [1, 2], REMUS6), {}, "tau", ConfigError),
             ((0.0, np.zeros(12), np.zeros(6), None), {}, "model", ConfigTypeError),
             ((0.0, np.zeros(12), np.zeros(6), REMUS6), {"current": "east"}, "current", ConfigTypeError)],
    "vehicle_to_toml": [((None,), {}, "vehicle", ConfigTypeError), ((V,), {"convention": 1}, "convention",
                                                                     ConfigTypeError)],
    "Vehicle": [((), {**V.parameters(), "m": "heavy"}, "m", ConfigTypeError)],
    "Scenario": [((), {"vehicle": V, "trajectory": {"kind": "circle"}, "integrator": ["rk4"]}, "integrator",
                  ConfigTypeError),
                 ((), {"vehicle": V, "trajectory": {"kind": "circle"}, "control": np.zeros(3)}, "control",
                  ConfigTypeError),
                 ((), {"vehicle": None, "trajectory": {"kind": "circle"}}, "vehicle", ConfigTypeError)],
    "check_vehicle": [((None,), {}, "vehicle", ConfigTypeError), ((V,), {"envelope": "x"}, "envelope",
                                                                  ConfigTypeError),
                      ((V,), {"surge_speed": "fast"}, "surge_speed", ConfigTypeError)],
    "Finding": [(("c", np.zeros(3), "m"), {}, "severity", ConfigError)],
    "jacobians": [((None, X8), {}, "v", ConfigTypeError), ((V, np.zeros(3)), {}, "x", ConfigError)],
    "linearize": [((None, ("u", "v"), X8), {}, "vehicle", ConfigTypeError), ((V, ("u", "v"), [1, 2]), {}, "x0",
                                                                             ConfigError)],
    "trim": [((None, NU4), {}, "v", ConfigTypeError), ((V, np.zeros(3)), {}, "nu0", ConfigError)],
    "steady_surge_trim": [((None, 1.0), {}, "v", ConfigTypeError), ((V, "fast"), {}, "u0", ConfigTypeError)],
    "to_control": [((None,), {}, "vehicle", ConfigTypeError), ((V,), {"actuated": 5}, "actuated", ConfigTypeError)],
    "paper_plant": [((None,), {}, "u1", ConfigTypeError)],
    "trajectory_from_dict": [((None,), {}, "trajectory", ConfigTypeError), (("circle",), {}, "trajectory",
                                                                            ConfigTypeError)],
    "CircleTrajectory": [((), {"radius": "big"}, "trajectory.radius", ConfigTypeError)],
    "HelixTrajectory": [((), {"dive_rate": None}, "trajectory.dive_rate", ConfigTypeError)],
    "FigureEightTrajectory": [((), {"center": 5}, "trajectory.center", ConfigTypeError)],
    "LineTrajectory": [((), {"start": [1, 2]}, "trajectory.start", ConfigError)],
    "WaypointTrajectory": [((), {"points": None}, "trajectory.points", ConfigTypeError)],
}

#: Public names that take no user input to check: error types, constants, result containers
#: (built by auvsim, not by users), the abstract base class, and the 6-DOF rigid-body
#: functions of auvsim.vehicles.rigid_body (outside this change; listed in the report as left undone).
NOT_CHECKED = {
    "ConfigError", "ConfigTypeError", "SingularMatrixError", "KernelBuildError", "EngineFallbackWarning",
    "CONTROLLERS", "TRAJECTORIES", "DOF", "STATE_NAMES",
    "Reference", "SimulationResult", "PaperPlantOutput", "RollPitchCoefficients", "Run6", "CheckReport", "Linearization",
    "Trajectory", "scenario_presets", "vehicle_presets", "vehicle6_presets",
    "rigid_body_forces", "roll_pitch_coefficients", "roll_pitch_rates",
}


def test_every_public_callable_is_covered():
    public = {name for name in auvsim.__all__ if callable(getattr(auvsim, name))}
    assert public - NOT_CHECKED == set(API_CASES)


@pytest.mark.parametrize("name, args, kwargs, field, error", [
    (name, *case) for name, cases in API_CASES.items() for case in cases
], ids=lambda v: v if isinstance(v, str) else "")
def test_a_wrong_argument_raises_auvsims_error_naming_it(name, args, kwargs, field, error):
    with pytest.raises(error) as info:
        getattr(auvsim, name)(*args, **kwargs)
    assert isinstance(info.value, ConfigError)
    assert info.value.field == field, str(info.value)
    assert field.split("[")[0].split(".")[-1] in str(info.value)


def test_partition_accepts_a_preset_name_like_load_vehicle():
    a, b = auvsim.partition("vu2023", "u,v"), auvsim.partition(V, ("u", "v"))
    np.testing.assert_array_equal(a.M_bar, b.M_bar)
    assert a.vehicle == b.vehicle


def test_model_functions_let_non_finite_values_through(vu2023):
    # pure arithmetic: a diverging state gives non-finite numbers, not an error
    D = auvsim.damping_matrix(vu2023, [np.nan, 0.0, 0.0, 0.0])
    assert np.isnan(D[0, 0]) and D[1, 1] == vu2023.Y_v
    assert inspect.signature(auvsim.rhs).parameters["v"].default is inspect.Parameter.empty


def test_a_singular_mass_matrix_is_auvsims_error_not_numpys(vu2023, circle):
    # m + X_udot = 0 with X_wdot = yg = 0: the surge row of M is zero
    w = vu2023.replace(X_udot=-vu2023.m, X_wdot=0.0, yg=0.0)
    assert not auvsim.mass_matrix(w)[0].any()
    for call in (lambda: auvsim.Plant(w), lambda: auvsim.nu_dot(w, NU4, TAU4), lambda: auvsim.rhs(0.0, X8, TAU4, w),
                 lambda: simulate(circle.replace(vehicle=w, controller_vehicle="vu2023", duration=1.0))):
        with pytest.raises(auvsim.SingularMatrixError, match="the mass matrix M of vehicle 'vu2023' is singular"):
            call()
