"""Scalar kernels (auvsim.core.kernels): one definition run by both engines.

The compiled twin of a kernel must compute what the Python function computes
(the same operations; the only freedom is the C library's elementary
functions, so a tolerance of a few ulps), the composition must follow the
registry, and the helpers must refuse what they cannot do.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from auvsim.control import CONTROLLERS, ComputedTorque, ControlContext, HeadingAutopilot, PID, SlidingMode
from auvsim.control.base import W_COS, W_SIN, WORK_SIZE
from auvsim.control.autopilot import heading_autopilot_law
from auvsim.control.pid import pid_law
from auvsim.control.tracking import tracking_errors
from auvsim.core.kernels import block_layout, compiled, dispatcher, is_kernel, kernel, kernel_closure
from auvsim.guidance.trajectories import (
    SPEED_EPS, CircleTrajectory, FigureEightTrajectory, HelixTrajectory, LineTrajectory, SineTrajectory,
)
from auvsim.guidance.trajectories.base import tangent_heading
from auvsim.simulation.compiled.control import LAW_DISPATCH_SOURCE, LAW_KERNELS
from auvsim.simulation.compiled.paths import PATH_KERNELS
from auvsim import load_vehicle, partition


def test_block_layout_offsets_follow_the_declared_sizes():
    assert block_layout(gains=7, tau_max=4) == {"gains": 0, "tau_max": 7, "size": 11}
    assert block_layout() == {"size": 0}


@pytest.mark.parametrize("sizes, match", [({"a": -1}, "size of a"), ({"a": 1.5}, "size of a"),
                                          ({"size": 2}, "'size' is the total")])
def test_block_layout_refuses_bad_sizes(sizes, match):
    with pytest.raises(ValueError, match=match):
        block_layout(**sizes)


def test_kernel_marks_functions_only():
    @kernel
    def f(x):
        return x

    assert is_kernel(f) and not is_kernel(len) and not is_kernel(lambda: 0)
    with pytest.raises(TypeError, match="is not a Python function"):
        kernel(len)
    with pytest.raises(TypeError, match="is not marked as a kernel"):
        compiled(lambda: 0)


def test_closure_lists_callees_before_callers_once():
    order = kernel_closure([pid_law, heading_autopilot_law, pid_law])
    assert order.index(tracking_errors) < order.index(pid_law)
    assert order.count(pid_law) == 1 and heading_autopilot_law in order


def test_dispatcher_calls_the_kernel_of_its_kind():
    calls = []
    branches = tuple((lambda i: (lambda a, b: calls.append((i, a, b))))(i) for i in range(3))
    dispatch, source = dispatcher(branches, "a, b")
    for kind in (2, 0, 1, 7):
        dispatch(kind, "x", kind)
    assert calls == [(2, "x", 2), (0, "x", 0), (1, "x", 1)]  # an unknown kind calls nothing
    assert source.count("kind ==") == 3
    with pytest.raises(ValueError, match="list of names"):
        dispatcher(branches, "a); import os; (")


def test_the_compiled_dispatch_is_generated_from_the_controller_registry():
    with_kernel = [cls for cls in CONTROLLERS.values() if cls.kernel is not None]
    assert list(LAW_KERNELS) == with_kernel and {PID, HeadingAutopilot} <= set(with_kernel)
    assert LAW_DISPATCH_SOURCE.count("kind ==") == len(with_kernel)


def _inputs(cfg, actuated, tau_max):
    v = load_vehicle("vu2023-consistent")
    ctx = ControlContext(vehicle=v, partition=partition(v, actuated), tau_max=np.array(tau_max), dt=0.01)
    return cfg.kernel_inputs(ctx)


_finite = st.floats(-50.0, 50.0, allow_nan=False)


@settings(max_examples=40, deadline=None)
@given(x=st.lists(_finite, min_size=12, max_size=12), ref=st.lists(_finite, min_size=14, max_size=14),
       which=st.sampled_from([(PID(), ("u", "v")), (PID(), ("u", "v", "r")), (PID(), ("w", "r")),
                              (HeadingAutopilot(), ("u", "r")), (HeadingAutopilot(), ("u", "w", "r")),
                              (ComputedTorque(), ("u", "v")), (ComputedTorque(), ("u", "v", "r")),
                              (SlidingMode(), ("u", "v", "w")), (SlidingMode(), ("w", "r"))]),
       limit=st.sampled_from([math.inf, 5.0]))
def test_compiled_twin_computes_what_the_python_kernel_computes(x, ref, which, limit):
    cfg, actuated = which
    p, q, n_states = _inputs(cfg, actuated, [limit] * len(actuated))
    law = type(cfg).kernel
    outputs = []
    for f, array in ((law, list), (compiled(law), np.array)):
        tau, z_dot, w = array([0.0] * 4), array([0.0] * 4), array([0.0] * WORK_SIZE)
        w[W_COS], w[W_SIN] = math.cos(x[3]), math.sin(x[3])  # what both engines hand a law
        f(array(p), array(q) if array is list else np.array(q, dtype=np.int64), 1.0, array(x), array(ref),
          tau, z_dot, w)
        outputs.append(np.concatenate([np.asarray(tau)[:len(actuated)], np.asarray(z_dot)[:n_states]]))
    python, numba = outputs
    assert np.all(np.isfinite(python))
    np.testing.assert_allclose(numba, python, rtol=1e-13, atol=1e-13 * max(1.0, np.max(np.abs(python))))


_PATHS = [
    CircleTrajectory(center=(3, -2), radius=7.5, omega=0.08, phase=0.4, depth=2.0),
    HelixTrajectory(radius=5, omega=-0.1, dive_rate=0.03),
    FigureEightTrajectory(a=12, b=4, omega=0.04),
    LineTrajectory(start=(1, 2, 3), heading=2.0, speed=0.7, dive_rate=0.01),
    LineTrajectory(heading=-1.0, speed=0.0, dive_rate=0.05),  # standing still: the heading of the field
    SineTrajectory(heading=2.5, speed=0.8, amplitude=4.0, wavelength=30.0),
]


@settings(max_examples=30, deadline=None)
@given(t=st.floats(-500.0, 500.0), which=st.sampled_from(range(len(_PATHS))))
def test_a_path_kernel_on_a_time_grid_equals_its_compiled_twin_at_one_time(t, which):
    """Trajectory.evaluate runs the kernel on NumPy arrays (one call for a whole grid); the compiled
    engine runs its twin on scalars.  Both give the same row, to the ulps of NumPy's SIMD sin and cos."""
    tr = _PATHS[which]
    assert type(tr) in PATH_KERNELS
    eta, eta_dot, eta_ddot = tr.evaluate(np.array([t - 1.0, t]))
    p, q = tr.kernel_inputs()
    row = np.zeros(14)
    heading = compiled(type(tr).kernel)(np.array(p), np.array(q, dtype=np.int64), t, row)
    compiled(tangent_heading)(row, heading, SPEED_EPS**2)
    np.testing.assert_allclose(np.concatenate([eta[1], eta_dot[1], eta_ddot[1]]), row[:12], rtol=1e-13,
                               atol=1e-13 * max(1.0, np.max(np.abs(row))))
