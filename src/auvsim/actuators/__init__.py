"""Actuators: what turns a controller's commands into forces and moments on the body.

One module per actuator kind, each with its arithmetic written once as a kernel
(:mod:`auvsim.core.kernels`), and :data:`ACTUATORS`, the registry of kinds.
The closed loop runs the controller's commands through the scenario's
actuators; the compiled engine composes the kinds of this registry.

* :mod:`~auvsim.actuators.generalized`: :class:`GeneralizedActuators`, a force
  directly on each actuated DOF within a limit (the paper's actuation).
* :mod:`~auvsim.actuators.body`: actuators with states on a 6-DOF body, :class:`Fin` and
  :class:`Propeller`, and their registry :data:`BODY_ACTUATORS`, run by the 6-DOF engines.
"""

from auvsim.actuators.body import BODY_ACTUATORS, REMUS100_ACTUATORS, Fin, Propeller
from auvsim.actuators.generalized import GeneralizedActuators, generalized_forces

__all__ = ["ACTUATORS", "BODY_ACTUATORS", "REMUS100_ACTUATORS", "Fin", "Propeller", "GeneralizedActuators",
           "generalized_forces"]

#: Registry: actuator kind -> class.
ACTUATORS: dict[str, type] = {cls.kind: cls for cls in (GeneralizedActuators,)}
