"""Actuators: what turns a controller's commands into forces and moments on the body.

One module per actuator kind, each with its arithmetic written once as a kernel
(:mod:`auvsim.core.kernels`), and registries of kinds.  This layer sits below the vehicles: a
vehicle file declares the actuators it carries.

* :mod:`~auvsim.actuators.generalized`: :class:`GeneralizedActuators`, a force
  directly on each actuated DOF within a limit (the paper's actuation); registry :data:`ACTUATORS`.
* :mod:`~auvsim.actuators.body`: actuators with states on a 6-DOF body, :class:`Fin` and
  :class:`Propeller`; :mod:`~auvsim.actuators.thruster`: :class:`Thruster`;
  :mod:`~auvsim.actuators.allocation`: thrusters allocated together by least squares within their limits;
  :mod:`~auvsim.actuators.registry`: their registry :data:`BODY_ACTUATORS` and their tables in a
  vehicle file.  The 6-DOF engines run them.
"""

from auvsim.actuators.body import Fin, Propeller
from auvsim.actuators.generalized import GeneralizedActuators, generalized_forces
from auvsim.actuators.registry import BODY_ACTUATORS, actuators_from_tables, actuators_to_toml
from auvsim.actuators.thruster import Thruster

__all__ = ["ACTUATORS", "BODY_ACTUATORS", "Fin", "Propeller", "Thruster", "GeneralizedActuators",
           "generalized_forces", "actuators_from_tables", "actuators_to_toml"]

#: Registry: actuator kind -> class.
ACTUATORS: dict[str, type] = {cls.kind: cls for cls in (GeneralizedActuators,)}
