"""The heading autopilots of a 6-DOF torpedo (a registry); with the surge and depth loops of
:mod:`auvsim.control.path_following6`, which combines them.

Each loop turns a reference into a force or moment that the vehicle's actuators are then allocated
(the propeller X, the rudder N, the stern planes M; :mod:`auvsim.simulation.integrate6`):

- surge: a PI law on the relative surge speed ``u_r`` with the drag at the held speed fed forward,
  ``X = X_ff + k_u (u_d - u_r) + k_ui int(u_d - u_r)``; the propeller's own model inverts ``X``
  at the current ``u_r`` into its shaft speed, so the feedforward reaches the shaft;
- heading (registry :data:`HEADING_AUTOPILOTS`), on the errors to a reference filter's heading and
  rate, ``e_psi = psi_f - psi`` (wrapped) and ``e_r = r_f - r``:

  - ``pid``: ``N = k_psi e_psi + k_r e_r + k_psi_i int(e_psi)``;
  - ``smc``: sliding mode on ``sigma = e_r + lambda e_psi``:
    ``N = k_sigma sigma + K_sigma tanh(sigma / phi)`` (the boundary layer ``phi`` smooths the switch);

- depth: an outer loop turning the vertical error ``z_e`` (positive deep) into a pitch reference,
  ``theta_d = pi_v + atan(z_e / Delta_z) + k_zi int(z_e)`` within ``+-max_pitch``, lagged and
  rate-limited into ``theta_ref``, and an inner loop on pitch,
  ``M = k_theta (theta_ref - theta) + k_q (theta_ref' - q)``.

Every integral stops integrating while the limit it feeds is binding in the direction it pushes
(conditional integration): the integrator of a loop whose actuator is saturated does not wind up.
The 2nd-order reference filter ``psi_f'' = omega_f^2 (psi_d - psi_f) - 2 zeta_f omega_f r_f``
smooths the guidance's heading into a heading and a rate the loop can follow.
"""

from __future__ import annotations

import math
from types import MappingProxyType

from auvsim.core.kernels import dispatcher, kernel

__all__ = ["HEADING_AUTOPILOTS", "HEADING_KINDS", "heading_pid", "heading_smc", "heading_moment"]


@kernel
def heading_pid(g0, g1, g2, g3, e_psi, e_r, i_psi):
    """``N = k_psi e_psi + k_r e_r + k_psi_i i_psi`` [N m]; gains ``(k_psi, k_r, k_psi_i, unused)``."""
    return g0 * e_psi + g1 * e_r + g2 * i_psi


@kernel
def heading_smc(g0, g1, g2, g3, e_psi, e_r, i_psi):
    """``N = k_sigma sigma + K_sigma tanh(sigma / phi)``, ``sigma = e_r + lambda e_psi``; gains ``(lambda, k_sigma, K_sigma, phi)``."""
    sigma = e_r + g0 * e_psi
    return g1 * sigma + g2 * math.tanh(sigma / g3)


#: Registry: name -> (heading kernel, the names of its four gains in the scenario's ``gains`` table).
HEADING_AUTOPILOTS = MappingProxyType({
    "pid": (heading_pid, ("k_psi", "k_r", "k_psi_i", None)),
    "smc": (heading_smc, ("smc_lambda", "smc_k", "smc_K", "smc_phi")),
})
HEADING_KINDS = tuple(HEADING_AUTOPILOTS)
heading_moment, _SRC_HEADING = dispatcher(tuple(k for k, _ in HEADING_AUTOPILOTS.values()),
                                          "g0, g1, g2, g3, e_psi, e_r, i_psi", "heading_moment", default=0.0)
heading_moment = kernel(heading_moment)
#: The generated dispatch source, for the compiled engine's cache stamp.
HEADING_DISPATCH_SOURCES = (_SRC_HEADING,)
