"""The 6-DOF simulator (auvsim.simulation.six_dof) and its model kernel (auvsim.vehicles.kernels6).

The kernel against the matrix form of auvsim.vehicles.model6; the two engines against each other; RK4
against a DOP853 run of the matrix form; divergence, recording, batch and bad input.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from profiles import examples
from scipy.integrate import solve_ivp

from auvsim.core.errors import ConfigError, ConfigTypeError
from auvsim.simulation.six_dof import LinearFeedback6, simulate6, simulate6_batch
from auvsim.vehicles.body6 import load_vehicle6
from auvsim.vehicles.kernels6 import WORK6, pack_model6, rhs6_kernel
from auvsim.vehicles.model6 import model6, rhs6

REMUS = load_vehicle6("remus100")
MODEL = model6(REMUS)
U0 = 1.5


def _turn_law(rate=0.05):
    """Surge, heading, depth and pitch feedback about a 1.5 m/s run turning at ``rate`` (as compare-models)."""
    K = np.zeros((6, 12))
    K[0, 6], K[5, 5], K[5, 11], K[2, 2], K[2, 8], K[4, 4], K[4, 10] = 20, 100, 40, 30, 40, 300, 60
    return LinearFeedback6(tau0=(1.62 * U0 * U0, 0, 0, 0, 0, 0), K=K, x_ref=(0,) * 6 + (U0,) + (0,) * 5,
                           x_ref_rate=(0,) * 5 + (rate,) + (0,) * 6)


def _law_numpy(law, t, x):
    e = np.asarray(law.x_ref) + np.asarray(law.x_ref_rate) * t - x
    e[5] = (e[5] + math.pi) % (2 * math.pi) - math.pi
    return np.asarray(law.tau0) + np.asarray(law.K) @ e


X0 = np.r_[np.zeros(6), U0, np.zeros(5)]


@settings(max_examples=examples(60))
@given(x=st.lists(st.floats(-1.5, 1.5), min_size=12, max_size=12), tau=st.lists(st.floats(-50, 50), min_size=6,
                                                                               max_size=6),
       current=st.lists(st.floats(-0.5, 0.5), min_size=3, max_size=3))
def test_the_kernel_is_the_matrix_form(x, tau, current):
    x, tau, current = np.array(x), np.array(tau), np.array(current)
    out = np.zeros(12)
    assert rhs6_kernel(pack_model6(MODEL), x, tau, current, out, np.zeros(WORK6)) == 0
    expected = rhs6(0.0, x, tau, MODEL, current)
    np.testing.assert_allclose(out, expected, rtol=1e-12, atol=1e-12 * (1 + np.abs(expected).max()))


def test_the_kernel_has_every_power_of_the_matrix_form():
    v = REMUS.replace(hydrodynamics={**REMUS.hydrodynamics, "X_v2": -3.0, "N_uv2r": 0.7, "K_pp": -0.13})
    model, x = model6(v), np.r_[np.zeros(3), 0.1, -0.2, 0.3, 1.2, -0.4, 0.2, -0.3, 0.1, -0.2]
    out = np.zeros(12)
    assert rhs6_kernel(pack_model6(model), x, np.ones(6), np.zeros(3), out, np.zeros(WORK6)) == 0
    np.testing.assert_allclose(out, rhs6(0.0, x, np.ones(6), model), rtol=1e-12, atol=1e-13)


def test_the_kernel_refuses_a_singular_pitch_without_writing():
    out = np.full(12, 7.0)
    x = np.r_[0, 0, 0, 0, math.radians(89.5), 0, np.zeros(6)]
    assert rhs6_kernel(pack_model6(MODEL), x, np.zeros(6), np.zeros(3), out, np.zeros(WORK6)) == 1
    assert np.all(out == 7.0)


def test_the_two_engines_agree_and_rk4_converges_to_dop853():
    law = _turn_law()
    compiled = simulate6(MODEL, X0, 30.0, 0.01, law, current=(0.1, 0.2, 0.0), record_every=100)
    reference = simulate6(MODEL, X0, 30.0, 0.01, law, current=(0.1, 0.2, 0.0), record_every=100, path="reference")
    assert compiled.success and reference.success and compiled.t.size == 31
    np.testing.assert_allclose(compiled.x, reference.x, rtol=1e-9, atol=1e-9)
    sol = solve_ivp(lambda t, x: rhs6(t, x, _law_numpy(law, t, x), MODEL, (0.1, 0.2, 0.0)), (0, compiled.t[-1]), X0,
                    method="DOP853", rtol=1e-11, atol=1e-11, t_eval=compiled.t)
    np.testing.assert_allclose(compiled.x, sol.y.T, atol=2e-6)  # RK4's own error at dt = 0.01 s
    coarse = simulate6(MODEL, X0, 30.0, 0.02, law, current=(0.1, 0.2, 0.0), record_every=50)
    ratio = np.abs(coarse.x[-1] - sol.y[:, -1]).max() / np.abs(compiled.x[-1] - sol.y[:, -1]).max()
    assert 8 < ratio < 24  # fourth order: halving the step cuts the error about 16 times
    assert np.abs(compiled.x[-1, 11] - 0.05) < 1e-3  # the turn turns
    np.testing.assert_allclose(compiled.tau[-1], _law_numpy(law, 30.0, compiled.x[-1]), rtol=1e-12, atol=1e-9)


def test_the_same_run_twice_is_the_same():
    a = simulate6(MODEL, X0, 10.0, 0.01, _turn_law(), record_every=7)
    b = simulate6(MODEL, X0, 10.0, 0.01, _turn_law(), record_every=7)
    assert np.array_equal(a.x, b.x) and np.array_equal(a.t, b.t)
    assert a.t.size == 1000 // 7 + 2 and a.t[1] == pytest.approx(0.07) and a.t[-1] == 10.0  # the last step kept
    assert a.t[-2] == pytest.approx(9.94)


def test_the_last_step_is_always_recorded_and_a_huge_record_every_keeps_the_ends():
    r = simulate6(MODEL, X0, 1.0, 0.01, _turn_law(), record_every=30)
    np.testing.assert_allclose(r.t, [0.0, 0.3, 0.6, 0.9, 1.0])
    np.testing.assert_array_equal(r.x[-1], simulate6(MODEL, X0, 1.0, 0.01, _turn_law(), record_every=1).x[-1])
    ends = simulate6(MODEL, X0, 1.0, 0.01, _turn_law(), record_every=2**70)
    np.testing.assert_array_equal(ends.t, [0.0, 1.0])


def test_a_step_too_large_is_named_as_such_not_as_gimbal_lock():
    r = simulate6(MODEL, X0, 20.0, 1.0, _turn_law())
    assert r.status == 3 and "reduce dt" in r.message and np.abs(r.x[:, 4]).max() < 1.0


def test_the_open_loop_cruise_leaves_the_straight_run_and_a_singular_pitch_stops_the_run():
    """REMUS 100 is open-loop unstable at cruise (auvsim check): with thrust only it leaves the straight
    run (the quadratic damping bounds the motion it falls into); past 89 deg of pitch the run stops."""
    r = simulate6(MODEL, X0, 120.0, 0.01, LinearFeedback6(tau0=(1.62 * U0 * U0, 0, 0, 0, 0, 0)), record_every=10)
    assert r.success and np.abs(r.x[:, 4]).max() > 0.3
    held = simulate6(MODEL, X0, 120.0, 0.01, _turn_law(rate=0.0), record_every=10)
    assert np.abs(held.x[:, 4]).max() < 0.01
    over = simulate6(MODEL, np.r_[0, 0, 0, 0, math.radians(88.9), 0, U0, 0, 0, 0, 2.0, 0], 10.0, 0.01)
    assert not over.success and over.status == 1 and "pitch beyond" in over.message and over.t[-1] < 0.01
    level = model6(REMUS.replace(B=REMUS.W, r_g=(0.0, 0.0, 0.0)))  # thrust excites surge only
    fast = simulate6(level, X0, 100.0, 0.01, LinearFeedback6(tau0=(1e7, 0, 0, 0, 0, 0)))  # steady u 2500 m/s
    assert fast.status == 2 and "divergence envelope" in fast.message and np.all(np.abs(fast.x[:, 6]) <= 1000)


def test_a_batch_is_its_runs_and_a_failure_is_one_row():
    x0s = [X0, X0 + np.r_[np.zeros(11), 0.1], np.r_[0, 0, 0, 0, math.radians(88.9), 0, U0, 0, 0, 0, 2.0, 0]]
    runs = simulate6_batch(MODEL, x0s, 5.0, 0.01, _turn_law(), record_every=50)
    assert [r.success for r in runs] == [True, True, False]
    for x0, r in zip(x0s[:2], runs):
        assert np.array_equal(r.x, simulate6(MODEL, x0, 5.0, 0.01, _turn_law(), record_every=50).x)


@pytest.mark.parametrize("kwargs, field, error", [
    ({"dt": 0.0}, "dt", ConfigError), ({"dt": 1e-12}, "dt", ConfigError), ({"record_every": 0}, "record_every", ConfigError),
    ({"record_every": 1.5}, "record_every", ConfigError), ({"path": "gpu"}, "path", ConfigError),
    ({"law": "pid"}, "law", ConfigTypeError), ({"x0": np.zeros(8)}, "x0", ConfigError),
    ({"current": (1, 2)}, "current", ConfigError), ({"duration": 1e6, "record_every": 1}, "record_every", ConfigError),
    ({"duration": 1e10, "dt": 1e-320}, "dt", ConfigError), ({"current": (2000.0, 0.0, 0.0)}, "current", ConfigError),
])
def test_bad_arguments_are_named(kwargs, field, error):
    args = {"x0": X0, "duration": 10.0, **kwargs}
    with pytest.raises(error) as info:
        simulate6(MODEL, **args)
    assert info.value.field == field
    with pytest.raises(ConfigTypeError):
        simulate6(REMUS, X0, 1.0)
    with pytest.raises(ConfigError) as info:
        LinearFeedback6(K=np.zeros((6, 6)))
    assert info.value.field == "K"


def test_a_batch_is_bounded_before_anything_runs():
    with pytest.raises(ConfigError) as info:
        simulate6_batch(MODEL, [X0] * 11, 10000.0, 0.01, record_every=1)  # 11 x 1e6 recorded samples
    assert info.value.field == "record_every"
    with pytest.raises(ConfigTypeError) as info:
        simulate6_batch(MODEL, "x0", 1.0)
    assert info.value.field == "x0s"
    with pytest.raises(ConfigError) as info:
        simulate6_batch(MODEL, [X0], 1.0, workers=0)
    assert info.value.field == "workers"
    assert len(simulate6_batch(MODEL, np.array([X0, X0]), 0.1)) == 2  # an array of states is a batch too


def test_the_compiled_engine_is_cached_with_a_stamp_of_every_module_it_compiles():
    """Numba's disk cache sees edits of engine6.py only: the stamp compiled into the cache must cover the
    kernels' modules, and a stale one means recompilation (the check runs on import)."""
    from auvsim.core.kernels import source_stamp
    from auvsim.simulation import engine6, integrate6
    from auvsim.vehicles import body6, kernels6, model6 as model6_module

    import auvsim.actuators.body as actuators_body

    import sys

    from auvsim.core.kernels import kernel_closure

    assert set(engine6.DEPENDENCY_MODULES6) >= {integrate6, kernels6, model6_module, body6, actuators_body}
    # every module holding a kernel the engine compiles (the generated dispatches are stamped by their source)
    compiled_modules = {sys.modules[f.__module__] for f in kernel_closure([integrate6.integrate6])
                        if f.__module__ in sys.modules}
    assert compiled_modules <= set(engine6.DEPENDENCY_MODULES6)
    assert engine6._compiled_stamp6() == engine6.DEPENDENCY_STAMP6 == source_stamp(
        (*engine6.DEPENDENCY_MODULES6, *engine6.DISPATCH_SOURCES6))
    assert source_stamp(engine6.DEPENDENCY_MODULES6[1:]) != engine6.DEPENDENCY_STAMP6
    assert all(not isinstance(f._cache, type(None)) and type(f._cache).__name__ != "NullCache"
               for f in engine6.CACHED_FUNCTIONS6)


def test_a_run_that_stops_records_its_last_accepted_state():
    x0 = np.r_[0, 0, 0, 0, math.radians(80.0), 0, U0, 0, 0, 0, 1.0, 0]
    r = simulate6(MODEL, x0, 10.0, 0.01, record_every=50)
    assert r.status == 1 and r.t[-1] % 0.5 != 0.0  # between two regular samples
    assert abs(r.x[-1, 4]) <= math.radians(89.0)
