"""The registry of actuators with states on a 6-DOF body, and their tables in a vehicle file.

:data:`BODY_ACTUATORS` maps a kind to its class; the 6-DOF engines compose the kernels of its
kinds in this order.  A ``dof = 6`` vehicle file declares its actuators as tables::

    [actuators.rudder]
    kind = "fin"
    forces = { Y = 9.64, N = -6.15 }   # N/((m/s)^2 rad), N m/((m/s)^2 rad)
    max_angle = 0.2618                 # rad (15 deg)
    max_rate = 0.5236                  # rad/s
    time_constant = 0.1                # s

whose keys are the fields of the kind's class (the table's name is the actuator's name).
"""

from __future__ import annotations

import dataclasses
import json
from collections.abc import Mapping

from auvsim.actuators.body import Fin, Propeller
from auvsim.actuators.thruster import Thruster
from auvsim.core.config import build_from_table
from auvsim.core.errors import ConfigError, ConfigTypeError

__all__ = ["BODY_ACTUATORS", "actuators_from_tables", "actuators_to_toml", "MAX_BODY_ACTUATORS"]

#: Registry: kind -> class, for actuators with states on a 6-DOF body.
BODY_ACTUATORS: dict[str, type] = {cls.kind: cls for cls in (Fin, Propeller, Thruster)}
#: Most actuators one vehicle may declare.
MAX_BODY_ACTUATORS = 8


def actuators_from_tables(tables: Mapping) -> tuple:
    """The actuators of a vehicle file's ``[actuators]`` table, in the file's order."""
    if not isinstance(tables, Mapping):
        raise ConfigTypeError(f"actuators must be a table of actuator tables, got {tables!r}", field="actuators")
    if len(tables) > MAX_BODY_ACTUATORS:
        raise ConfigError(f"at most {MAX_BODY_ACTUATORS} actuators, got {len(tables)}", field="actuators")
    out = []
    for name, table in tables.items():
        if not isinstance(table, Mapping):
            raise ConfigTypeError(f"actuators.{name} must be a table with a 'kind' key", field=f"actuators.{name}")
        if "name" in table:
            raise ConfigError(f"actuators.{name}: the table's name is the actuator's name; remove 'name'",
                              field=f"actuators.{name}.name")
        out.append(build_from_table({**table, "name": name}, BODY_ACTUATORS, f"actuators.{name}"))
    return tuple(out)


def _value(x) -> str:
    if isinstance(x, Mapping):
        return "{ " + ", ".join(f"{k} = {float(v)!r}" for k, v in x.items()) + " }"
    if isinstance(x, (tuple, list)):
        return "[" + ", ".join(repr(float(v)) for v in x) + "]"
    if isinstance(x, str):
        return json.dumps(x)
    return repr(float(x))


def actuators_to_toml(actuators, table: str = "actuators") -> str:
    """The ``[actuators.<name>]`` tables of ``actuators``, read back equal by :func:`actuators_from_tables`."""
    lines = []
    for a in actuators:
        lines += [f"[{table}.{a.name}]", f"kind = {json.dumps(a.kind)}"]
        lines += [f"{f.name} = {_value(getattr(a, f.name))}" for f in dataclasses.fields(a) if f.name != "name"]
        lines.append("")
    return "\n".join(lines)
