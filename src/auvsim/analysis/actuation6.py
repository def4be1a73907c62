"""How hard a 6-DOF run drove its actuators: saturation and rate limiting, per actuator.

:func:`actuator_metrics` reads a :class:`~auvsim.simulation.six_dof.Run6` made with actuators.  At
each recorded sample an actuator is *saturated* when its allocated command lies beyond its limit
(a fin's angle, a shaft speed), or, for a thruster, when the allocation holds it at a limit
(least squares within the limits never asks for more); and a fin is *rate limited* when its lag would move it faster than
its rate limit, so that the limit sets its motion.  The fractions are over the recorded samples, so
they depend on ``record_every``.
"""

from __future__ import annotations

import numpy as np

from auvsim.actuators.body import Fin
from auvsim.core.errors import ConfigError

__all__ = ["actuator_metrics"]


def actuator_metrics(run, actuators) -> dict[str, dict[str, float]]:
    """``{name: {"saturation_fraction", "rate_limited_fraction", "max_abs_state"}}`` of each actuator.

    ``rate_limited_fraction`` is 0 for a propeller (its shaft has no rate limit).

    Raises
    ------
    ConfigError
        When ``run`` was made without these actuators.
    """
    names = tuple(a.name for a in actuators)
    if run.actuator_states is None or run.actuators != names:
        raise ConfigError(f"the run's actuators are {list(run.actuators)}, not {list(names)}", field="actuators")
    out = {}
    for j, a in enumerate(actuators):
        state, command = run.actuator_states[:, j], run.commands[:, j]
        saturated = a.saturated(command)
        if isinstance(a, Fin):
            target = np.clip(command, -a.max_angle, a.max_angle)
            rate_limited = np.abs((target - state) / a.time_constant) > a.max_rate
        else:
            rate_limited = np.zeros(state.size, dtype=bool)
        out[a.name] = {"saturation_fraction": float(saturated.mean()),
                       "rate_limited_fraction": float(rate_limited.mean()),
                       "max_abs_state": float(np.abs(state).max())}
    return out
