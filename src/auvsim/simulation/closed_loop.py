"""The closed loop of one run, assembled once and shared by the engines.

:class:`ClosedLoop` holds the plant, the controller built on its own model,
the trajectory and the realised disturbance and current of a scenario, and
evaluates the closed loop's right-hand side at any time and state without
changing itself.  Beside it: the state envelope that ends a diverging run
(:func:`divergence_message`), the recorded step numbers (:func:`record_indices`)
and the independent random streams of a run (:func:`random_streams`), which
the reference and the compiled engines both use.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from auvsim.actuators import GeneralizedActuators
from auvsim.control import CallableController, ControlContext, Reference
from auvsim.simulation.limits import DIVERGENCE_LIMITS
from auvsim.simulation.scenario import INTEGRATORS, Scenario
from auvsim.vehicles.model import Plant
from auvsim.vehicles.partition import partition
from auvsim.vehicles.state import ETA, NU, N_STATES, STATE_NAMES, STATE_UNITS

__all__ = ["ClosedLoop", "ReferenceTable", "DIVERGENCE_LIMITS", "random_streams", "record_indices",
           "divergence_message", "expand_force", "ENVELOPE", "reference_only", "STREAM_DISTURBANCE", "STREAM_CURRENT"]


#: :data:`DIVERGENCE_LIMITS` (defined with the scenario, which refuses an initial state outside
#: them) as an array in the order of ``STATE_NAMES``: a run diverges when a state leaves these bounds.
ENVELOPE = np.array([DIVERGENCE_LIMITS[n] for n in STATE_NAMES])


#: Stream numbers of the run's random draws, so that each draw is independent of the others.
STREAM_DISTURBANCE, STREAM_CURRENT = 1, 2


def reference_only(s: Scenario) -> str | None:
    """Why only the reference engine can run ``s`` (a Python callable controller, an adaptive
    integrator), or ``None``; decided without building the compiled engine."""
    if isinstance(s.controller, CallableController):
        return "the controller is a Python callable"
    if INTEGRATORS[s.integrator][0] != "fixed":
        return f"integrator {s.integrator!r} is adaptive"
    return None


def random_streams(seed: int) -> tuple[np.random.Generator, np.random.Generator]:
    """Independent generators for the disturbance and the current of a run with ``seed``."""
    return (np.random.default_rng([seed, STREAM_DISTURBANCE]), np.random.default_rng([seed, STREAM_CURRENT]))


def record_indices(n_steps: int, every: int) -> np.ndarray:
    """Step numbers stored in the history: every ``every``-th step and always the last."""
    idx = np.arange(0, n_steps + 1, every)
    if idx[-1] != n_steps:
        idx = np.append(idx, n_steps)
    return idx


def divergence_message(t: float, x: np.ndarray) -> str | None:
    """``None`` while ``x`` is finite and inside the envelope, else what went wrong."""
    bad = ~np.isfinite(x[:N_STATES])
    if bad.any():
        i = int(np.argmax(bad))
        return f"diverged at t = {t:.6g} s: {STATE_NAMES[i]} is {x[i]} (non-finite)"
    over = np.abs(x[:N_STATES]) > ENVELOPE
    if over.any():
        i = int(np.argmax(over))
        name = STATE_NAMES[i]
        return (f"diverged at t = {t:.6g} s: |{name}| = {abs(x[i]):.3g} {STATE_UNITS[name]} "
                f"exceeds {ENVELOPE[i]:.3g}")
    return None


@dataclass
class ClosedLoop:
    """Plant, controller, reference and environment of one run, assembled once.

    Built from a scenario by :meth:`from_scenario`; its methods do not change
    it, so one instance can be evaluated at any time and state.
    """

    scenario: Scenario
    plant: Plant
    law: object
    idx1: np.ndarray
    actuators: GeneralizedActuators
    disturbance: object
    current: object

    @classmethod
    def from_scenario(cls, s: Scenario) -> "ClosedLoop":
        model = s.model_vehicle()
        part = partition(model, s.actuated)
        tau_max = s.tau_max_actuated()
        ctx = ControlContext(model, part, tau_max, s.control_period if s.control == "sampled" else s.dt, s.trajectory)
        rng_d, rng_c = random_streams(s.seed)
        return cls(
            scenario=s, plant=Plant(s.vehicle), law=s.controller.build(ctx), idx1=part.idx1,
            actuators=GeneralizedActuators(tuple(tau_max.tolist())),
            disturbance=s.disturbance.realize(rng_d) if s.disturbance.active else None,
            current=s.current.realize(rng_c, s.duration) if s.current.kind != "none" else None,
        )

    @property
    def n_controller_states(self) -> int:
        return int(self.law.n_states)

    def reference(self, t: float) -> Reference:
        """Desired pose and derivatives at ``t``."""
        return Reference(*self.scenario.trajectory.evaluate(t))

    def control(self, t: float, x: np.ndarray, z: np.ndarray, ref: Reference | None = None):
        """Actuated force and controller-state derivative at ``(t, x, z)``.

        The law's commands go through the actuators (their kernel, run in
        Python) when some limit is finite.  ``ref`` is the reference at ``t``
        when the caller already has it.
        """
        tau_a, z_dot = self.law(t, x[ETA], x[NU], self.reference(t) if ref is None else ref, z)
        if self.saturates:
            p, q = self._actuator_blocks
            tau = [0.0] * len(self.idx1)
            self.actuators.kernel(p, q, tau_a.tolist(), tau)
            tau_a = np.array(tau)
        return tau_a, z_dot

    @cached_property
    def saturates(self) -> bool:
        """True when some actuated DOF has a finite limit (computed once per run)."""
        return self.actuators.saturates

    @cached_property
    def _actuator_blocks(self) -> tuple[tuple[float, ...], tuple[int, ...]]:
        return self.actuators.kernel_inputs()

    def plant_rhs(self, t: float, x: np.ndarray, tau_a: np.ndarray) -> np.ndarray:
        """Plant state derivative with the actuated force ``tau_a`` held."""
        tau = expand_force(self, tau_a)
        if self.disturbance is not None:
            tau += self.disturbance.force(t)
        if self.current is not None:
            Vc, Vc_dot = self.current.velocity(t)
            return self.plant.rhs(t, x, tau, Vc, Vc_dot)
        return self.plant.rhs(t, x, tau)

    def rhs(self, t: float, X: np.ndarray, ref: Reference | None = None) -> np.ndarray:
        """Continuous closed loop: derivative of ``X = [x, z]``."""
        tau_a, z_dot = self.control(t, X[:N_STATES], X[N_STATES:], ref)
        return np.concatenate([self.plant_rhs(t, X[:N_STATES], tau_a), z_dot])


class ReferenceTable:
    """The reference at every RK4 stage time ``k dt / 2``, evaluated in vectorised blocks."""

    BLOCK = 4096

    def __init__(self, trajectory, dt: float) -> None:
        self.trajectory, self.dt = trajectory, dt
        self.start = -1
        self.rows: list[Reference] = []

    def at(self, k: int) -> Reference:
        """Reference at ``t = k dt / 2``."""
        if not (self.start <= k < self.start + len(self.rows)):
            self.start = k
            t = (k + np.arange(2 * self.BLOCK + 1)) * (0.5 * self.dt)
            eta, eta_dot, eta_ddot = self.trajectory.evaluate(t)
            self.rows = [Reference(a, b, c) for a, b, c in zip(eta, eta_dot, eta_ddot)]
        return self.rows[k - self.start]



def expand_force(loop: ClosedLoop, tau_a: np.ndarray) -> np.ndarray:
    """The actuated force ``tau_a`` placed in a full ``[X, Y, Z, N]`` vector [N, N m], zero elsewhere."""
    tau = np.zeros(4)
    tau[loop.idx1] = tau_a
    return tau
