"""Actuators (auvsim.actuators): commands to forces, one definition for both engines.

The generalized kind is the paper's actuation: the force on each actuated DOF is
its command where the command is within the limit, and the nearest feasible
force (the limit with the command's sign) outside it.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from auvsim import ConfigError, load_scenario, simulate
from auvsim.actuators import ACTUATORS, GeneralizedActuators, generalized_forces
from auvsim.core.kernels import compiled
from auvsim.simulation.closed_loop import ClosedLoop
from auvsim.simulation.compiled.actuation import ACTUATOR_KINDS

_limit = st.one_of(st.just(math.inf), st.floats(1e-3, 1e6))
_command = st.floats(-1e9, 1e9, allow_nan=False)


@settings(max_examples=80, deadline=None)
@given(limits=st.lists(_limit, min_size=1, max_size=3), data=st.data())
def test_a_command_within_its_limit_is_the_force_and_outside_it_the_nearest_feasible_one(limits, data):
    commands = data.draw(st.lists(_command, min_size=len(limits), max_size=len(limits)))
    act = GeneralizedActuators(tuple(limits))
    forces = act.forces(commands)
    for f, c, hi in zip(forces, commands, limits):
        assert abs(f) <= hi
        assert f == (c if abs(c) <= hi else math.copysign(hi, c))
    p, q = act.kernel_inputs()
    twin = np.array(commands + [0.0] * (4 - len(commands)))
    compiled(generalized_forces)(np.array(p), np.array(q, dtype=np.int64), twin, twin)  # in place, as the engine
    assert twin[:len(limits)].tolist() == forces


@pytest.mark.parametrize("limits, match", [((), "1 to 3 actuated DOF"), ((1.0,) * 4, "1 to 3 actuated DOF"),
                                           ((0.0,), "must be > 0"), ((-1.0, 2.0), "must be > 0"),
                                           ((math.nan,), "must be > 0"), (("x",), "must be numbers")])
def test_bad_limits_are_refused_naming_tau_max(limits, match):
    with pytest.raises(ConfigError, match=match) as err:
        GeneralizedActuators(limits)
    assert err.value.field == "tau_max"


def test_the_registry_is_what_the_compiled_engine_composes():
    assert ACTUATORS == {"generalized": GeneralizedActuators}
    assert ACTUATOR_KINDS == tuple(ACTUATORS.values())


def test_the_closed_loop_drives_its_plant_through_the_actuators():
    s = load_scenario("paper-circle-2d").replace(vehicle="vu2023-consistent", tau_max=(3.0, 2.0, math.inf, math.inf),
                                                 duration=20.0)
    loop = ClosedLoop.from_scenario(s)
    assert loop.actuators == GeneralizedActuators((3.0, 2.0)) and loop.saturates
    reference, fast = simulate(s.replace(path="reference")), simulate(s.replace(path="compiled"))
    for r in (reference, fast):
        assert np.all(np.abs(r.tau[:, 0]) <= 3.0) and np.all(np.abs(r.tau[:, 1]) <= 2.0)
        assert np.any(np.abs(r.tau[:, 0]) == 3.0)  # the limit binds
    assert np.max(np.abs(fast.eta - reference.eta)) <= 1e-9 * max(1.0, np.max(np.abs(reference.eta)))
