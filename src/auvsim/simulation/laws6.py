"""The laws of the 6-DOF loop, a registry: linear state feedback, and path following with its own states.

A law is a frozen configuration whose :meth:`pack` gives its float block ``q`` and three kernels
(:mod:`auvsim.core.kernels`), written once for both engines of :mod:`auvsim.simulation.six_dof`:

- ``law_kernel(q, Vc, t, X, o, d, e, g)``: the demand ``d[0:6]`` at ``(t, X)``; its recorded outputs
  into ``g``; ``X[o:]`` are its states, ``e`` is scratch for 12 numbers;
- ``rates_kernel(q, Vc, t, X, o, d, short, g, out)``: its states' rates into ``out[o:]``, given the
  demand, what each row of it falls short of once the actuators settle (``short``), and ``g``;
- ``step_kernel(q, X, o)``: a discrete update between steps (a waypoint switch); 1 ends the run as
  complete.

Kind ``i`` of the compiled dispatch is ``LAWS6[i]``; ``states`` and ``outputs`` name its states and
recorded outputs, ``scratch`` counts the slots of ``g`` it uses past its outputs.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from auvsim.control.path_following6 import PathFollowing6
from auvsim.core.config import as_array
from auvsim.core.kernels import block_layout, dispatcher, kernel

__all__ = ["LinearFeedback6", "PathFollowing6", "LAWS6", "LAW6", "linear_feedback", "law_demand", "law_rates",
           "law_step", "LAW_DISPATCH_SOURCES6", "MAX_LAW_STATES6", "MAX_LAW_OUTPUTS6"]

#: Most states and recorded outputs of a law.
MAX_LAW_STATES6 = 8
MAX_LAW_OUTPUTS6 = 12

#: The linear law's block: feed-forward force, 6 x 12 gains (row by row), reference state and its rate.
LAW6 = block_layout(tau0=6, K=72, x_ref=12, x_ref_rate=12)
_TAU0, _K, _XREF, _XRATE = LAW6["tau0"], LAW6["K"], LAW6["x_ref"], LAW6["x_ref_rate"]


@kernel
def linear_feedback(q, t, x, tau, e):
    """``tau = tau0 + K (x_ref + rate t - x)`` into ``tau[0:6]``, the heading error wrapped to [-pi, pi).

    ``e`` is scratch for the 12 errors.
    """
    for j in range(12):
        e[j] = q[_XREF + j] + q[_XRATE + j] * t - x[j]
    e[5] = (e[5] + math.pi) % (2.0 * math.pi) - math.pi
    for i in range(6):
        s = q[_TAU0 + i]
        for j in range(12):
            s += q[_K + 12 * i + j] * e[j]
        tau[i] = s


@kernel
def _linear_law(q, Vc, t, X, o, d, e, g):
    linear_feedback(q, t, X, d, e)


@kernel
def _no_rates(q, Vc, t, X, o, d, short, g, out):
    return


@kernel
def _no_step(q, X, o):
    return 0


@dataclass(frozen=True)
class LinearFeedback6:
    """``tau = tau0 + K (x_ref(t) - x)`` with ``x_ref(t) = x_ref + x_ref_rate t``, the heading error wrapped.

    Attributes
    ----------
    tau0 : 6 floats
        Feed-forward force and moment [N, N m].
    K : 6 x 12 floats
        Feedback gains (zero: a constant force).
    x_ref, x_ref_rate : 12 floats
        Reference state at t = 0 and its rate (``x_ref_rate[5]`` turns the heading).
    """

    tau0: tuple = (0.0,) * 6
    K: tuple = ((0.0,) * 12,) * 6
    x_ref: tuple = (0.0,) * 12
    x_ref_rate: tuple = (0.0,) * 12

    states: ClassVar[tuple] = ()
    outputs: ClassVar[tuple] = ()
    scratch: ClassVar[int] = 0
    law_kernel: ClassVar = staticmethod(_linear_law)
    rates_kernel: ClassVar = staticmethod(_no_rates)
    step_kernel: ClassVar = staticmethod(_no_step)

    def __post_init__(self):
        for name, shape in (("tau0", (6,)), ("K", (6, 12)), ("x_ref", (12,)), ("x_ref_rate", (12,))):
            object.__setattr__(self, name, tuple(map(tuple, a)) if (a := as_array(getattr(self, name), name, shape)).ndim
                               == 2 else tuple(a.tolist()))

    def pack(self, vehicle=None) -> np.ndarray:
        return np.concatenate([self.tau0, np.ravel(self.K), self.x_ref, self.x_ref_rate])

    def start(self, x0) -> np.ndarray:
        return np.zeros(0)

    def labels(self) -> tuple:
        """The names of its recorded states and outputs: none."""
        return ()


#: Registry of the laws: kind ``i`` is ``LAWS6[i]``.
LAWS6: tuple[type, ...] = (LinearFeedback6, PathFollowing6)
law_demand, _SRC_LAW = dispatcher(tuple(c.law_kernel for c in LAWS6), "q, Vc, t, X, o, d, e, g", "law_dispatch")
law_rates, _SRC_RATES = dispatcher(tuple(c.rates_kernel for c in LAWS6), "q, Vc, t, X, o, d, short, g, out",
                                   "law_rates_dispatch")
law_step, _SRC_STEP = dispatcher(tuple(c.step_kernel for c in LAWS6), "q, X, o", "law_step_dispatch", default=0.0)
law_demand, law_rates, law_step = kernel(law_demand), kernel(law_rates), kernel(law_step)
#: The generated dispatch sources, for the compiled engine's cache stamp.
LAW_DISPATCH_SOURCES6 = (_SRC_LAW, _SRC_RATES, _SRC_STEP)

for _cls in LAWS6:
    if len(_cls.states) > MAX_LAW_STATES6 or len(_cls.outputs) + _cls.scratch > MAX_LAW_OUTPUTS6:
        raise RuntimeError(f"{_cls.__name__} has more states or outputs than the engine has room for")
