"""Controllers: a registry of built-in laws, and the interface for your own.

``CONTROLLERS`` maps a registered name to its configuration class; the
configuration's fields are its gains with their defaults.  Any callable
``controller(t, eta, nu, ref) -> tau_a`` can be used instead.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Any

from auvsim.core.config import check_keys
from auvsim.core.errors import ConfigTypeError, unknown_name
from auvsim.control.base import (
    CallableController,
    ControlContext,
    ControlLaw,
    ControllerConfig,
    KernelLaw,
    LawInputs,
    Reference,
    tracked_outputs,
    wrap_angle,
)
from auvsim.control.autopilot import HeadingAutopilot
from auvsim.control.computed_torque import ComputedTorque
from auvsim.control.lqr import LQR
from auvsim.control.pid import PID
from auvsim.control.sliding_mode import SlidingMode

__all__ = [
    "CONTROLLERS",
    "controller_from_spec",
    "CallableController",
    "ComputedTorque",
    "ControlContext",
    "ControlLaw",
    "ControllerConfig",
    "HeadingAutopilot",
    "KernelLaw",
    "LawInputs",
    "PID",
    "Reference",
    "SlidingMode",
    "tracked_outputs",
    "wrap_angle",
]

#: Registry: controller name -> configuration class (fields = gains).
CONTROLLERS: dict[str, type] = {cls.name: cls for cls in (ComputedTorque, SlidingMode, PID, LQR, HeadingAutopilot)}


def controller_from_spec(spec: Any) -> ControllerConfig | CallableController:
    """Turn a name, a ``{name = ..., gains...}`` table, a config or a callable into a controller.

    A bare name gives that controller with its default gains.
    """
    if isinstance(spec, (ControllerConfig, CallableController)):
        return spec
    if isinstance(spec, str):
        if spec not in CONTROLLERS:
            raise unknown_name("controller", spec, CONTROLLERS)
        return CONTROLLERS[spec]()
    if isinstance(spec, Mapping):
        data = dict(spec)
        name = data.pop("name", None)
        if name is None:
            raise ConfigTypeError("controller.name is missing", field="controller.name")
        if name not in CONTROLLERS:
            raise unknown_name("controller", str(name), CONTROLLERS)
        cls = CONTROLLERS[name]
        check_keys(data, list(cls.__dataclass_fields__), "controller")
        return cls(**data)
    if isinstance(spec, Callable):
        return CallableController(spec)
    raise ConfigTypeError(
        f"controller must be a name ({', '.join(CONTROLLERS)}), a table or a callable, got {spec!r}",
        field="controller",
    )
