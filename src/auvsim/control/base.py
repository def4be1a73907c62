"""What every controller shares: the reference it receives, the context it is
built with, and the interface of a control law.

A built-in controller is a frozen dataclass of gains (its *configuration*,
stored in a scenario).  ``config.build(ctx)`` returns a :class:`ControlLaw`
whose internal state (a PID integral...) is an explicit vector ``z`` that the
simulator integrates, so the law itself holds no mutable state.

A configuration with a :attr:`~ControllerConfig.kernel` is a law written once,
as a scalar kernel (:mod:`auvsim.core.kernels`): ``build`` returns a
:class:`KernelLaw` that runs the kernel in Python for the reference engine, and
the compiled engine compiles the same function.  Its inputs are two flat
blocks, ``p`` (floats) and ``q`` (integers), that the configuration lays out
in :meth:`~ControllerConfig.kernel_inputs`.  Adding such a law to
:data:`auvsim.control.CONTROLLERS` is all it takes to run it on both engines.

The kernel's signature is ``law(p, q, t, x, ref, tau, z_dot, w)``:

* ``p``, ``q``: the law's parameter blocks;
* ``t``: time [s];
* ``x``: the state ``[eta (4), nu (4), z (n_states)]``;
* ``ref``: the reference row, ``eta_d`` [0:4], ``eta_d'`` [4:8], ``eta_d''``
  [8:12] and two more entries the law must not read;
* ``tau``: written, the force on the actuated DOF before saturation
  (partition order, ``n_actuated`` entries);
* ``z_dot``: written, the derivative of ``z``;
* ``w``: scratch, :data:`WORK_SIZE` floats; on entry ``w[W_COS]`` and
  ``w[W_SIN]`` hold ``cos(psi)`` and ``sin(psi)`` of ``x`` (the rotation
  ``J(psi)``, which the engine has formed already), and a law must not
  write them.

A user-written controller is any callable ``controller(t, eta, nu, ref) ->
tau_a`` returning the force on the actuated DOF.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, fields
from typing import Any, ClassVar, NamedTuple

import numpy as np

from auvsim.core.errors import ConfigError, ConfigTypeError
from auvsim.vehicles.partition import Partition
from auvsim.vehicles.parameters import Vehicle

__all__ = [
    "Reference",
    "ControlContext",
    "ControlLaw",
    "ControllerConfig",
    "CallableController",
    "wrap_angle",
    "tracked_outputs",
    "S2",
    "MAX_GAIN",
    "MAX_LAW_STATES",
    "WORK_SIZE",
    "W_COS",
    "W_SIN",
    "LawInputs",
    "KernelLaw",
]

#: Largest magnitude of a built-in controller's gain or weight.  A larger one
#: overflows the force (``kp e`` times the model's mass) or the Riccati
#: equation; it is refused when the configuration is built, naming the gain.
MAX_GAIN = 1e15

#: Most internal states a law with a kernel may have (the compiled engine's state has room for 8 + 4).
MAX_LAW_STATES = 4
#: Length of the scratch array ``w`` a law's kernel receives.
WORK_SIZE = 32
#: Slots of ``w`` that hold ``cos(psi)`` and ``sin(psi)`` of the state when a law's kernel is called.
W_COS, W_SIN = WORK_SIZE - 2, WORK_SIZE - 1

#: The 2x2 skew matrix S with R(psi)' = r R(psi) S.
S2 = np.array([[0.0, -1.0], [1.0, 0.0]])
S2.setflags(write=False)


class Reference(NamedTuple):
    """Desired pose and its first two time derivatives, each ``(4,)``: x, y, z, psi."""

    eta: np.ndarray
    eta_dot: np.ndarray
    eta_ddot: np.ndarray


def wrap_angle(a):
    """Wrap an angle (or array of angles) to ``[-pi, pi)`` [rad]."""
    return (np.asarray(a) + np.pi) % (2.0 * np.pi) - np.pi


@dataclass(frozen=True)
class ControlContext:
    """What a controller is built with.

    Attributes
    ----------
    vehicle : Vehicle
        The controller's model of the vehicle (may differ from the plant).
    partition : Partition
        The split of that model for the scenario's actuated DOF.
    tau_max : ndarray, shape (n_actuated,)
        Actuator limits [N, N m] (``inf`` for none).
    dt : float
        Integration step (or control period when sampled) [s].
    trajectory : Trajectory or None
        The reference the law will track, for laws designed about it (``lqr``);
        None when unknown.
    """

    vehicle: Vehicle
    partition: Partition
    tau_max: np.ndarray
    dt: float
    trajectory: Any = None

    @property
    def actuated(self) -> tuple[str, ...]:
        """Actuated DOF in model order."""
        return self.partition.actuated


class ControlLaw:
    """A built control law: ``__call__(t, eta, nu, ref, z) -> (tau_a, z_dot)``.

    Subclasses set :attr:`n_states` (length of the internal state ``z``) and
    implement :meth:`__call__`.  ``tau_a`` is the commanded force before
    saturation, in the partition's actuated order.
    """

    n_states: int = 0

    def initial_state(self) -> np.ndarray:
        """``z`` at t = 0."""
        return np.zeros(self.n_states)

    def __call__(self, t: float, eta: np.ndarray, nu: np.ndarray, ref: Reference, z: np.ndarray):
        raise NotImplementedError  # pragma: no cover


class LawInputs(NamedTuple):
    """What a law's kernel reads: its parameter blocks and the length of its state.

    Attributes
    ----------
    p : tuple of float
        Float parameters (gains, limits, model numbers), in the law's own layout.
    q : tuple of int
        Integer parameters (which outputs are tracked, where their forces go).
    n_states : int
        Length of the law's internal state ``z`` (at most :data:`MAX_LAW_STATES`).
    """

    p: tuple[float, ...]
    q: tuple[int, ...]
    n_states: int


class KernelLaw(ControlLaw):
    """A law whose arithmetic is its configuration's kernel, run in Python (the reference engine).

    The compiled engine reads :attr:`kernel`, :attr:`p` and :attr:`q` of the
    same object, so both engines run one definition on the same numbers.
    """

    def __init__(self, kernel: Callable, inputs: LawInputs, n_actuated: int, name: str) -> None:
        p, q, n_states = inputs
        if not 0 <= n_states <= MAX_LAW_STATES:
            raise ConfigError(f"controller {name} declares {n_states} states; at most {MAX_LAW_STATES} are allowed",
                              field="controller")
        self.kernel = kernel
        self.p = tuple(float(v) for v in p)
        self.q = tuple(int(v) for v in q)
        self.n_states = int(n_states)
        self.n_actuated = int(n_actuated)

    def __call__(self, t, eta, nu, ref, z):
        x = [*eta.tolist(), *nu.tolist(), *z.tolist()]
        row = [*ref.eta.tolist(), *ref.eta_dot.tolist(), *ref.eta_ddot.tolist(), 0.0, 0.0]
        tau = [0.0] * self.n_actuated
        z_dot = [0.0] * self.n_states
        w = [0.0] * WORK_SIZE
        w[W_COS], w[W_SIN] = math.cos(x[3]), math.sin(x[3])
        self.kernel(self.p, self.q, float(t), x, row, tau, z_dot, w)
        return np.array(tau), np.array(z_dot)


@dataclass(frozen=True)
class ControllerConfig:
    """Base class of built-in controller configurations (frozen gains).

    A law written as a kernel sets :attr:`kernel` and implements
    :meth:`kernel_inputs`; :meth:`build` then needs no override.
    """

    name: ClassVar[str] = ""
    #: The law's scalar kernel ``law(p, q, t, x, ref, tau, z_dot, w)``, or None.  Set it with
    #: ``kernel = staticmethod(law)`` and no annotation: it is not a field (not a gain).
    kernel = None

    def kernel_inputs(self, ctx: ControlContext) -> LawInputs:  # pragma: no cover
        """The parameter blocks of :attr:`kernel` for this context."""
        raise NotImplementedError

    def build(self, ctx: ControlContext) -> ControlLaw:
        """Return the control law for this context."""
        if self.kernel is None:  # pragma: no cover - every law without a kernel overrides build
            raise NotImplementedError
        return KernelLaw(type(self).kernel, self.kernel_inputs(ctx), len(ctx.actuated), self.name)

    def params(self) -> dict[str, Any]:
        """Gain name -> value, for writing a scenario back to TOML."""
        return {f.name: getattr(self, f.name) for f in fields(self)}


class _CallableLaw(ControlLaw):
    def __init__(self, func: Callable, n_actuated: int) -> None:
        self.func = func
        self.n_actuated = n_actuated
        self.z_dot = np.zeros(0)

    def __call__(self, t, eta, nu, ref, z):
        out = self.func(t, eta.copy(), nu.copy(), ref)
        try:
            tau_a = np.asarray(out)
            if tau_a.dtype.kind not in "iuf":  # None, strings, complex numbers, booleans, objects
                raise TypeError
            tau_a = tau_a.astype(float).reshape(-1)
        except (TypeError, ValueError):
            raise ConfigTypeError(
                f"controller returned {out!r} ({type(out).__name__}) at t = {t:g} s; it must return the force "
                f"on the actuated DOF: {self.n_actuated} real number(s), one per actuated DOF",
                field="controller",
            ) from None
        if tau_a.shape != (self.n_actuated,):
            raise ConfigError(
                f"controller returned {tau_a.size} values, expected {self.n_actuated} "
                "(one per actuated DOF)",
                field="controller",
            )
        return tau_a, self.z_dot


@dataclass(frozen=True)
class CallableController:
    """Adapter for a user's ``controller(t, eta, nu, ref) -> tau_a``."""

    func: Callable

    name: ClassVar[str] = "callable"

    def __post_init__(self) -> None:
        if not callable(self.func):
            raise ConfigTypeError(f"controller must be callable, got {self.func!r}", field="controller")

    def build(self, ctx: ControlContext) -> ControlLaw:
        return _CallableLaw(self.func, len(ctx.actuated))

    def params(self) -> dict[str, Any]:
        return {"func": getattr(self.func, "__qualname__", repr(self.func))}


@dataclass(frozen=True)
class TrackedOutputs:
    """How the actuated DOF map to tracked outputs.

    ``horizontal`` is True when u and v are both actuated (x-y tracking);
    ``depth`` when w is; ``heading`` when r is.  ``*_index`` give their
    positions in the actuated vector.
    """

    horizontal: bool
    depth: bool
    heading: bool
    uv_index: tuple[int, int] | None
    w_index: int | None
    r_index: int | None


def tracked_outputs(actuated: tuple[str, ...], controller: str) -> TrackedOutputs:
    """Decide which outputs a position-tracking law commands for a split.

    Raises
    ------
    ConfigError
        When only one of u and v is actuated: x-y tracking through a single
        horizontal force needs a different (e.g. line-of-sight) law.
    """
    pos = {d: i for i, d in enumerate(actuated)}
    if ("u" in pos) != ("v" in pos):
        raise ConfigError(
            f"{controller} tracks x-y through surge and sway, so it needs both u and v actuated; "
            f"got actuated={list(actuated)}",
            field="actuated",
        )
    return TrackedOutputs(
        horizontal="u" in pos,
        depth="w" in pos,
        heading="r" in pos,
        uv_index=(pos["u"], pos["v"]) if "u" in pos else None,
        w_index=pos.get("w"),
        r_index=pos.get("r"),
    )
