"""The compiled path against the NumPy reference path, and the batch API.

The reference path (``path="reference"``) is the independent answer here: both
paths must give the same run for every preset, controller, control mode,
trajectory kind, disturbance, current, saturation and decimation, on short runs
so that the reference path stays cheap.  "The same" is to a tolerance fitted to
each quantity (``tests/agreement.py``): NumPy's SIMD float64 functions, chosen at
run time per CPU, differ from the scalar libm the kernel calls by an ulp now and
then.  What stays bit for bit is what holds by construction: the compiled path
against itself (progress chunks, ``simulate_batch`` against single runs).
"""

from __future__ import annotations

import dataclasses
import re
import sys
import tracemalloc
import warnings

import numpy as np
import pytest
from numba.core.caching import NullCache
from numba.core.registry import CPUDispatcher

from agreement import SIGNALS, assert_runs_agree
from auvsim import load_scenario, scenario_presets, simulate
from auvsim.control import CONTROLLERS
from auvsim.environment.currents import CURRENTS
from auvsim.environment.disturbances import DISTURBANCES
from auvsim.core.errors import ConfigError, EngineFallbackWarning, KernelBuildError
from auvsim.simulation.compiled import COMPLETED_MESSAGE, simulate_compiled, supports
from auvsim.simulation.simulator import simulate_batch
from auvsim.control.autopilot import heading_autopilot_law
from auvsim.control.pid import pid_law
from auvsim.control.tracking import tracking_errors
from auvsim.core.kernels import source_stamp
from auvsim.guidance.trajectories.base import tangent_heading
from auvsim.guidance.trajectories.orbits import circle_path
from auvsim.guidance.trajectories.sine import sine_path
from auvsim.actuators import generalized_forces
from auvsim.simulation.compiled import actuation as compiled_actuation
from auvsim.simulation.compiled import control as compiled_control
from auvsim.simulation.compiled import paths as compiled_paths
from auvsim.simulation.compiled import integrate
from auvsim.simulation.compiled.control import LAW_KERNELS
from auvsim.vehicles.model import coriolis_damping_terms, current_terms
from auvsim.guidance.trajectories import TRAJECTORIES, CircleTrajectory


def both(s):
    """The same scenario on the compiled and on the reference path."""
    return simulate(s.replace(path="compiled")), simulate(s.replace(path="reference"))


def assert_agree(s):
    fast, ref = both(s)
    assert fast.path == "compiled" and ref.path == "reference"
    assert_runs_agree(fast, ref)
    return fast, ref


def base(**changes):
    return load_scenario("paper-circle-2d").replace(**{"duration": 20.0, **changes})


# -- agreement -----------------------------------------------------------------------------
COMPILED_CONTROLLERS = [cls.name for cls in LAW_KERNELS]


def _steering(s):
    """A scenario for a law that steers with yaw: the torpedo's split (u, r, and w when the preset dives),
    on the consistent vehicle (vu2023 as printed, with its indefinite M, runs away under any of them)."""
    return s.replace(actuated=("u", "w", "r") if "w" in s.actuated else ("u", "r"), vehicle="vu2023-consistent")


@pytest.mark.parametrize("control", ["continuous", "sampled"])
@pytest.mark.parametrize("controller", COMPILED_CONTROLLERS)
@pytest.mark.parametrize("preset", scenario_presets())
def test_every_preset_and_controller_agree(preset, controller, control):
    s = load_scenario(preset).replace(duration=10.0, controller=controller, control=control,
                                      control_period=0.05 if control == "sampled" else None)
    if controller == "heading-autopilot":
        s = _steering(s)
    fast, ref = assert_agree(s)
    assert fast.success and fast.message == COMPLETED_MESSAGE
    assert ref.message == "completed on the reference (NumPy) path"


WAYPOINTS = {"kind": "waypoints", "points": [[11, 0, 0], [15, 5, 1], [10, 10, 2], [5, 5, 0]], "speed": 0.8}
TRAJECTORY_CASES = {
    "circle, heading": dict(trajectory={"kind": "circle", "radius": 8.0, "omega": -0.1, "phase": 0.3},
                            actuated=("u", "v", "r"), x0=(9, 2, 0, 3.0, 0, 0, 0, 0)),
    "helix, depth": dict(trajectory={"kind": "helix", "dive_rate": 0.05}, actuated=("u", "v", "w")),
    "helix, depth and heading only": dict(trajectory={"kind": "helix", "dive_rate": 0.05}, actuated=("w", "r")),
    "figure-eight, heading": dict(trajectory={"kind": "figure-eight", "a": 12.0, "b": 6.0, "omega": 0.08},
                                  actuated=("u", "v", "r"), controller="sliding-mode"),
    "line, depth": dict(trajectory={"kind": "line", "start": [10, 1, 0], "heading": 0.7, "speed": 0.4,
                                    "dive_rate": 0.1}, actuated=("u", "v", "w"), controller="pid"),
    "sine, x-y and heading": dict(trajectory={"kind": "sine", "start": [11, 0, 0], "heading": 0.3, "speed": 0.6,
                                              "amplitude": 3.0, "wavelength": 40.0}, actuated=("u", "v", "r")),
    "sine, heading autopilot": dict(trajectory={"kind": "sine", "heading": 0.3, "speed": 0.6, "amplitude": 3.0,
                                                "wavelength": 40.0, "dive_rate": 0.02},
                                    actuated=("u", "w", "r"), controller="heading-autopilot",
                                    vehicle="vu2023-consistent", x0=(0, 0, 0, 0.3, 0.6, 0, 0, 0)),
    "line, heading": dict(trajectory={"kind": "line", "start": [10, 1, 0], "heading": -2.5, "speed": 0.4},
                          actuated=("u", "v", "r")),
    "waypoints, heading, past the end": dict(trajectory=WAYPOINTS, actuated=("u", "v", "r"), duration=30.0),
    "waypoints, depth, pid": dict(trajectory=WAYPOINTS, actuated=("u", "v", "w"), controller="pid",
                                  vehicle="vu2023-consistent", duration=30.0),
}


@pytest.mark.parametrize("case", TRAJECTORY_CASES)
def test_every_trajectory_kind_agrees(case):
    s = base(**TRAJECTORY_CASES[case])
    fast, _ = assert_agree(s)
    assert fast.success


ENVIRONMENTS = {
    "constant force": dict(disturbance={"kind": "constant", "force": [1.0, -2.0, 0.5, 0.3]}),
    "sinusoid": dict(disturbance={"kind": "sinusoid", "amplitude": [2, 1, 0.5, 0.2], "frequency": [0.3, 0.5, 1, 2],
                                  "phase": [0, 1, 2, 3]}),
    "random force": dict(disturbance={"kind": "random", "std": 1.5, "components": 16}, seed=3),
    "constant current": dict(current={"kind": "constant", "speed": 0.3, "direction": 2.0}),
    "zero current": dict(current={"kind": "constant", "speed": 0.0}),
    "gauss-markov current": dict(current={"kind": "gauss-markov", "step": 0.7}, seed=11),
    "everything, sampled sliding mode": dict(
        disturbance={"kind": "random"}, current={"kind": "gauss-markov"}, seed=5, controller="sliding-mode",
        control="sampled", control_period=0.03, model_scale={"m": 0.9, "N_r": 1.2}),
}


@pytest.mark.parametrize("case", ENVIRONMENTS)
def test_every_disturbance_and_current_agrees(case):
    fast, _ = assert_agree(base(**ENVIRONMENTS[case]))
    assert fast.success


# -- lqr: the law packed from the built design ---------------------------------------------------
_MODEL_ERROR = {k: 0.8 for k in ("m", "X_u", "X_uu", "Y_v", "Y_vv", "Z_w", "Z_ww", "N_r", "N_rr")}
LQR_CASES = {
    "lqr-line": ("lqr-line", {}),
    "lqr-circle": ("lqr-circle", {}),
    "lqr-circle, current and model error": ("lqr-circle", dict(
        current={"kind": "constant", "speed": 0.2, "direction": 0.785398163397448}, model_scale=_MODEL_ERROR)),
    "lqr-line, perturbed start, random force": ("lqr-line", dict(
        x0=(1.0, 3.0, 0.0, -0.4, 0.2, -0.1, 0.0, 0.03), disturbance={"kind": "random", "std": 2.0}, seed=8)),
    "uvr circle, heading": ("lqr-circle", dict(actuated=("u", "v", "r"), x0=(11, 0.5, 0, 1.0, 0, 0, 0, 0))),
    "uvw helix, depth": ("lqr-circle", dict(actuated=("u", "v", "w"), x0=(11, 0.5, -1, 0.3, 0, 0, 0, 0),
                                            trajectory={"kind": "helix", "omega": -0.05, "dive_rate": 0.02})),
    "wr line, sampled and saturated": ("lqr-line", dict(actuated=("w", "r"), x0=(1, -2, 1.5, 0, 0, 0, 0, 0),
                                                        control="sampled", control_period=0.05,
                                                        tau_max={"w": 5.0, "r": 0.5})),
}


@pytest.mark.parametrize("case", LQR_CASES)
def test_lqr_agrees(case):
    preset, changes = LQR_CASES[case]
    s = load_scenario(preset).replace(**{"duration": 20.0, **changes})
    assert supports(s) is None
    fast, _ = assert_agree(s)
    assert fast.success


def test_lqr_presets_track_to_round_off_on_the_compiled_path():
    r = simulate(load_scenario("lqr-circle").replace(duration=60.0))
    assert r.path == "compiled"
    e = np.linalg.norm(r.eta[:, :2] - r.reference[:, :2], axis=1)
    assert e[0] > 0.9 and e[-1] < 1e-6


def test_saturation_agrees_and_is_active():
    fast, _ = assert_agree(base(tau_max={"u": 5.0, "v": 4.0}))
    assert np.max(np.abs(fast.tau[:, 0])) == 5.0 and np.max(np.abs(fast.tau[:, 1])) == 4.0


@pytest.mark.parametrize("control", ["continuous", "sampled"])
def test_pid_anti_windup_agrees(control):
    s = base(controller="pid", vehicle="vu2023-consistent", tau_max={"u": 8.0, "v": 8.0, "w": 3.0},
             actuated=("u", "v", "w"), trajectory={"kind": "helix"}, x0=(16, 0, 1, 0, 0, 0, 0, 0),
             control=control, control_period=0.07 if control == "sampled" else None)
    fast, _ = assert_agree(s)
    assert np.max(np.abs(fast.tau[:, 0])) == 8.0


def test_decimated_history_and_other_step_agree():
    fast, _ = assert_agree(base(record_every=7, dt=0.02, duration=20.06))
    assert fast.t.size == len(range(0, 1003, 7)) + 1 and fast.t[-1] == pytest.approx(20.06)


def test_divergence_is_reported_at_the_same_step():
    # vu2023 as printed runs away under a 200 N push that a 0.01 N actuator cannot resist
    s = base(tau_max={"u": 0.01, "v": 0.01}, disturbance={"kind": "constant", "force": [200.0, 0, 0, 0]},
             duration=100.0)
    fast, ref = assert_agree(s)  # the same step and state, the value to the signal tolerance
    assert not fast.success and fast.status == "diverged" and ref.status == "diverged"
    assert re.match(r"diverged at t = [0-9.]+ s: \|v\| = [0-9.e+]+ m/s exceeds 1e\+03", fast.message)
    assert fast.t[-1] < 100.0


# -- path selection ------------------------------------------------------------------------
def test_presets_run_compiled_by_default():
    r = simulate(load_scenario("paper-circle-2d").replace(duration=1.0))
    assert r.path == "compiled" and r.message == COMPLETED_MESSAGE


def test_callable_controller_falls_back_with_a_note():
    s = base(controller=lambda t, eta, nu, ref: np.zeros(2), duration=1.0)
    assert supports(s) == "the controller is a Python callable"
    with pytest.warns(EngineFallbackWarning, match="fell back from the compiled path: the controller is a Python "
                      "callable; it runs on the reference"):
        r = simulate(s)
    assert r.path == "reference"
    assert r.message.endswith("fell back from the compiled path: the controller is a Python callable")
    with pytest.raises(ConfigError, match="path = 'compiled'.*Python callable") as info:
        simulate(s.replace(path="compiled"))
    assert info.value.field == "path"
    with pytest.raises(ConfigError, match="compiled path cannot run"):
        simulate_compiled(s)


def test_an_adaptive_integrator_is_the_reference_engines_job_without_a_warning():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        r = simulate(base(integrator="rk45", duration=1.0))
    assert r.path == "reference"
    assert r.message.endswith("fell back from the compiled path: integrator 'rk45' is adaptive")


def test_a_compiled_engine_that_cannot_be_built_is_an_error_naming_it(monkeypatch):
    """Never a silent fallback to a path 350 times slower: simulate and simulate_batch raise
    KernelBuildError (not a ConfigError: it is not the user's input); path = 'reference' still runs."""
    s = base(duration=1.0)
    expected = simulate(s.replace(path="reference"))
    monkeypatch.setitem(sys.modules, "auvsim.simulation.compiled", None)  # as when the kernel cannot load
    for run in (lambda: simulate(s), lambda: simulate_batch([s, s])):
        with pytest.raises(KernelBuildError, match=r"compiled engine \(auvsim\.simulation\.compiled\) could not "
                           r"be built: ModuleNotFoundError.*path = 'reference'") as info:
            run()
        assert info.value.component == "auvsim.simulation.compiled" and not isinstance(info.value, ValueError)
    again = simulate(s.replace(path="reference"))
    np.testing.assert_array_equal(again.x, expected.x)


def test_runs_that_never_use_the_kernel_do_not_need_it(monkeypatch):
    """An adaptive integrator or a Python callable is the reference engine's: with path = 'auto'
    they run, with their note, even when the compiled engine cannot be built."""
    monkeypatch.setitem(sys.modules, "auvsim.simulation.compiled", None)
    adaptive = simulate(base(integrator="rk45", duration=1.0))
    assert adaptive.success
    assert adaptive.message.endswith("fell back from the compiled path: integrator 'rk45' is adaptive")
    with pytest.warns(EngineFallbackWarning):
        [held] = simulate_batch([base(controller=lambda t, eta, nu, ref: np.zeros(2), duration=1.0)])
    assert held.success and held.path == "reference"


def test_a_sweep_chunk_fails_loudly_when_the_kernel_cannot_be_built(monkeypatch):
    """No sample's fault: not a row of errors stored as data, but the chunk's failure."""
    from auvsim.sweep.sampling import _simulate_all

    monkeypatch.setitem(sys.modules, "auvsim.simulation.compiled", None)
    with pytest.raises(KernelBuildError):
        _simulate_all([base(duration=1.0)])


@dataclasses.dataclass(frozen=True)
class _MyCircle(CircleTrajectory):
    """A user-defined trajectory: the kernel does not know its code."""


def test_what_the_kernel_cannot_run_is_named():
    assert supports(base(integrator="dop853")) == "integrator 'dop853' is adaptive"
    s = base(trajectory=_MyCircle(), duration=1.0)
    assert supports(s) == "the trajectory _MyCircle has no compiled implementation"
    assert simulate(s).path == "reference"


def test_every_registered_part_is_compiled_or_named():
    assert set(COMPILED_CONTROLLERS) >= {"computed-torque", "sliding-mode", "pid"}
    for name, cls in CONTROLLERS.items():
        s = base(controller=name)
        reason = supports(_steering(s) if name == "heading-autopilot" else s)
        assert reason is None if name in COMPILED_CONTROLLERS else (
            reason == f"the controller {cls.__name__} has no compiled implementation")
    for cls in TRAJECTORIES.values():
        tr = cls(points=WAYPOINTS["points"]) if cls.kind == "waypoints" else cls()
        assert supports(base(trajectory=tr)) is None
    for cls in DISTURBANCES.values():
        assert supports(base(disturbance=cls())) is None
    for cls in CURRENTS.values():
        assert supports(base(current=cls())) is None


def test_kernel_cache_tracks_the_shared_model_source():
    """The cached kernel carries the hash of the model functions and of the component modules it
    compiled (Numba's cache sees edits of integrate.py only); every one counts."""
    assert set(integrate.SHARED_FUNCTIONS) == {coriolis_damping_terms, current_terms}
    assert {m.__name__ for m in integrate.KERNEL_MODULES} == {
        f"auvsim.simulation.compiled.{name}" for name in ("layout", "paths", "control", "actuation", "plant")}
    laws, paths = compiled_control.LAW_KERNEL_FUNCTIONS, compiled_paths.PATH_KERNEL_FUNCTIONS
    assert {pid_law, heading_autopilot_law, tracking_errors} <= set(laws)
    assert {tangent_heading, circle_path, sine_path} <= set(paths)
    actuators = compiled_actuation.ACTUATOR_KERNEL_FUNCTIONS
    assert generalized_forces in actuators
    sources = (*integrate.SHARED_FUNCTIONS, *integrate.KERNEL_MODULES, *laws, compiled_control.LAW_DISPATCH_SOURCE,
               *paths, compiled_paths.PATH_DISPATCH_SOURCE, *actuators, compiled_actuation.ACTUATOR_DISPATCH_SOURCE)
    assert integrate._compiled_stamp() == integrate.DEPENDENCY_STAMP == source_stamp(sources)
    for fewer in (sources[:1], sources[:-1], sources[1:], [s for s in sources if s is not pid_law]):
        assert source_stamp(fewer) != integrate.DEPENDENCY_STAMP


def test_every_cached_kernel_is_recompiled_on_a_stale_stamp():
    """A disk-cached function left out of CACHED_FUNCTIONS would keep a stale copy of the model."""
    cached = {name for module in (integrate, *integrate.KERNEL_MODULES) for name, obj in vars(module).items()
              if isinstance(obj, CPUDispatcher) and not isinstance(obj._cache, NullCache)}
    assert cached == {"_compiled_stamp", "advance", "advance_held"}
    assert {f.__name__ for f in integrate.CACHED_FUNCTIONS} == cached


# -- floors of the paper's scenarios on the compiled path -----------------------------------
def test_paper_floors_on_the_compiled_path():
    c2 = simulate_compiled("paper-circle-2d")
    assert c2.success and c2.metrics["final_position_error"] < 1e-6
    c3 = simulate_compiled("paper-circle-3d")
    assert np.linalg.norm(c3.eta[-1, :3] - c3.reference[-1, :3]) < 1e-6
    disturbed = load_scenario("paper-circle-2d-disturbed")
    smc = simulate_compiled(disturbed.replace(controller="sliding-mode")).metrics["steady_rmse_position"]
    ct = simulate_compiled(disturbed.replace(controller="computed-torque")).metrics["steady_rmse_position"]
    assert smc < 0.02 and ct >= 5 * smc


# -- progress, chunks and memory -----------------------------------------------------------
def test_progress_chunks_do_not_change_the_run():
    # 100 000 steps in blocks of 50 000: the block boundary falls inside a hold period of 3 steps
    s = base(controller="pid", control="sampled", control_period=0.03, duration=1000.0, record_every=50)
    seen = []
    chunked = simulate_compiled(s, progress=seen.append)
    whole = simulate_compiled(s)
    for name in ("t",) + SIGNALS:
        np.testing.assert_array_equal(getattr(chunked, name), getattr(whole, name))
    assert seen == sorted(seen) and seen[-1] == 1.0 and len(seen) >= 3


def test_a_million_steps_store_only_the_decimated_history():
    s = base(duration=10_000.0, record_every=1000)
    assert s.n_steps == 1_000_000
    simulate_compiled(s.replace(duration=10.0))  # warm
    tracemalloc.start()
    r = simulate_compiled(s)
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    assert r.success and r.t.size == 1001 and r.t[-1] == 10_000.0
    # a step-by-step history would hold 10^6 x 16 floats (128 MB); the run needs well under 1 MB
    assert peak < 1_000_000


# -- batch ---------------------------------------------------------------------------------
def _batch_scenarios():
    s = base(duration=10.0)
    return [
        s,
        s.replace(vehicle="vu2023-consistent", controller="pid", seed=4, disturbance={"kind": "random"}),
        s.replace(x0=(12, -1, 0, 0.5, 0.1, 0, 0, 0.01), current={"kind": "gauss-markov"}, seed=9),
        load_scenario("paper-circle-3d").replace(duration=10.0, control="sampled", control_period=0.1),
        load_scenario("paper-circle-2d-disturbed").replace(duration=10.0),
        s.replace(controller=lambda t, eta, nu, ref: np.array([1.0, 0.0])),  # falls back
        s.replace(path="reference"),
    ]


@pytest.mark.parametrize("workers", [1, 2, 3])
def test_batch_equals_single_runs_bit_for_bit(workers):
    scenarios = _batch_scenarios()
    batch = simulate_batch(scenarios, workers=workers)
    assert [r.path for r in batch] == ["compiled"] * 5 + ["reference"] * 2
    for s, r in zip(scenarios, batch):
        single = simulate_compiled(s) if r.path == "compiled" else simulate(s)
        assert r.scenario is s and r.message == single.message
        for name in ("t",) + SIGNALS:
            np.testing.assert_array_equal(getattr(r, name), getattr(single, name))
        assert r.metrics == single.metrics


def test_batch_accepts_preset_names_and_checks_its_input():
    (r,) = simulate_batch(["paper-circle-2d"])
    assert r.path == "compiled" and r.t[-1] == 400.0
    assert simulate_batch([]) == []
    bad = base(controller=lambda t, eta, nu, ref: np.zeros(2), path="compiled")
    with pytest.raises(ConfigError, match=r"scenarios\[1\] has path = 'compiled'"):
        simulate_batch([base(), bad])
    with pytest.raises(ConfigError, match="workers"):
        simulate_batch([base()], workers=0)
    with pytest.raises(TypeError, match="workers"):
        simulate_batch([base()], workers=1.5)

