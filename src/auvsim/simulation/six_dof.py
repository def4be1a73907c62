"""Simulation of a 6-DOF vehicle: RK4 on the model kernel, on the reference and the compiled engine.

:func:`simulate6` integrates :func:`auvsim.vehicles.kernels6.rhs6_kernel` with the classical
fourth-order Runge-Kutta method at a fixed step under a linear state-feedback law
(:class:`LinearFeedback6`, which a constant force is a special case of), in a constant current.
Both engines run the same kernels: ``path="reference"`` calls them as plain Python,
``path="compiled"`` (the default) runs them compiled by Numba and cached on disk
(:mod:`auvsim.simulation.engine6`).  Every run stops at the divergence
envelope (:data:`ENVELOPE6`) or where the Euler angles become singular, and says so in its result;
:func:`simulate6_batch` runs many on a pool of threads, a failure being one row of the results.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from types import MappingProxyType

import numpy as np

from auvsim.core.config import as_array, as_float
from auvsim.core.errors import ConfigError, ConfigTypeError
from auvsim.simulation.limits import DIVERGENCE_LIMITS
from auvsim.actuators.allocation import allocation_block
from auvsim.actuators.thruster import Thruster
from auvsim.simulation.integrate6 import (ACTUATOR_KINDS6, MAX_ACTUATORS6, N_STATE6, SCRATCH6, STATUS_COMPLETE6,
                                           WORK_HEAD6, integrate6, record_width)
from auvsim.simulation.laws6 import LAWS6, MAX_LAW_OUTPUTS6, LinearFeedback6, PathFollowing6
from auvsim.vehicles.kernels6 import WORK6, pack_model6
from auvsim.vehicles.model6 import MAX_PITCH, STATE6_NAMES, Model6

__all__ = ["LinearFeedback6", "PathFollowing6", "Run6", "simulate6", "simulate6_batch", "commands_at", "ENVELOPE6", "MAX_STEPS6",
           "MAX_RECORDS6", "COMMANDS6", "SUCCESS6",
           "MAX_BATCH_RECORDS6", "MAX_BATCH_RUNS6", "PATHS6"]

#: Largest |state| per component before a run is stopped as diverged (the 4-DOF limits, and the same
#: bound for roll and pitch rates; pitch stops earlier, at the Euler angles' MAX_PITCH).
ENVELOPE6 = MappingProxyType({**{k: DIVERGENCE_LIMITS[k] for k in ("x", "y", "z", "psi", "u", "v", "w", "r")},
                              "phi": DIVERGENCE_LIMITS["psi"], "theta": MAX_PITCH,
                              "p": DIVERGENCE_LIMITS["r"], "q": DIVERGENCE_LIMITS["r"]})
#: Most steps of one run; most recorded samples of one run (25 numbers each, 41 with 8 actuators: up to
#: 656 MB) and of a batch.
MAX_STEPS6 = 10**9
MAX_RECORDS6 = 2 * 10**6
MAX_BATCH_RECORDS6 = 10**7
#: Most runs of one batch (each is prepared before the first starts).
MAX_BATCH_RUNS6 = 10**5
#: The engines, by name.
PATHS6 = ("compiled", "reference")
#: What the law's output is with actuators: a force ``allocated`` to them, or their commands, ``direct``
#: (output ``j`` is actuator ``j``'s command: an angle [rad], a shaft speed [rad/s], a thrust [N]).
COMMANDS6 = ("allocated", "direct")
_STATUS = {0: "the run reached its end", 1: "pitch beyond the Euler angles' limit of +-89 deg",
           2: "the state left the divergence envelope",
           3: "a stage of the RK4 step left the model's range (pitch beyond 89 deg) while the state had not: "
              "the step is too large for this motion; reduce dt",
           STATUS_COMPLETE6: "the path's last waypoint was reached"}
#: The statuses of a successful run: its end, or its mission complete.
SUCCESS6 = (0, STATUS_COMPLETE6)


def _compiled_engine():
    """The compiled engine (:func:`auvsim.simulation.engine6.advance6`), imported on first use."""
    from auvsim.simulation.engine6 import advance6

    return advance6


@dataclass(frozen=True, eq=False)
class Run6:
    """A 6-DOF run: recorded times, states and forces, with a status.

    Attributes
    ----------
    t : ndarray, shape (n,)
    x : ndarray, shape (n, 12)
        States, columns :data:`labels`.
    tau : ndarray, shape (n, 6)
        Forces and moments on the body at the recorded times [N, N m]: the law's, or with actuators
        what the actuators make.
    tau_demand : ndarray, shape (n, 6)
        What the law demanded (equal to ``tau`` without actuators); ``tau_demand - tau`` is what the
        actuators did not make: saturation, lags, rows no actuator serves.
    actuators : tuple of str
        The actuators' names (empty without actuators).
    actuator_states, commands : ndarray, shape (n, len(actuators)), or None
        Each actuator's state (a fin's angle [rad], a shaft speed [rad/s]) and its command.
    law_labels : tuple of str
        The names of the law's states and then of its outputs (empty for a linear law).
    law_signals : ndarray, shape (n, len(law_labels)), or None
        The law's states and outputs: for path following, the leg, the guidance's state, the
        integrals and reference filter, the along-track, cross-track and vertical errors, the
        desired heading and pitch (:mod:`auvsim.control.path_following6`).
    success : bool
    status : int
        0 done, 1 pitch beyond the Euler angles' limit, 2 outside the divergence envelope, 3 a stage of
        an RK4 step beyond the pitch limit while the state was not (dt too large), 4 the path's
        last waypoint reached (a success).
    message : str
    path : str
    labels : tuple of str
    """

    t: np.ndarray
    x: np.ndarray
    tau: np.ndarray
    success: bool
    status: int
    message: str
    path: str
    labels: tuple = field(default=STATE6_NAMES)
    tau_demand: np.ndarray | None = None
    actuators: tuple = ()
    actuator_states: np.ndarray | None = None
    commands: np.ndarray | None = None
    law_labels: tuple = ()
    law_signals: np.ndarray | None = None

    def signal(self, name: str) -> np.ndarray:
        """The law's signal ``name`` (one of :attr:`law_labels`) at the recorded times."""
        if name not in self.law_labels:
            raise ConfigError(f"no law signal {name!r}; this run has {', '.join(self.law_labels) or 'none'}",
                              field="signal")
        return self.law_signals[:, self.law_labels.index(name)]


def _pack_actuators(actuators, commands: str = "allocated", law_kind: type = LinearFeedback6
                    ) -> tuple[np.ndarray, np.ndarray, tuple]:
    """The float block, ``[n, kind_0, offset_0, ..., allocation offset, direct, law kind, law states, law outputs]``
    and the names of ``actuators``."""
    if commands not in COMMANDS6:
        raise ConfigError(f"commands must be one of {', '.join(COMMANDS6)}, got {commands!r}", field="commands")
    if isinstance(actuators, (str, bytes)) or not isinstance(actuators, (tuple, list)):
        raise ConfigTypeError(f"actuators must be a tuple of Fin, Propeller and Thruster, got {type(actuators).__name__}",
                              field="actuators")
    if len(actuators) > MAX_ACTUATORS6:
        raise ConfigError(f"at most {MAX_ACTUATORS6} actuators, got {len(actuators)}", field="actuators")
    blocks, ints, at = [], [len(actuators)], 0
    for a in actuators:
        if type(a) not in ACTUATOR_KINDS6:
            raise ConfigTypeError(f"actuators: {a!r} is not one of {', '.join(c.__name__ for c in ACTUATOR_KINDS6)}",
                                  field="actuators")
        block = a.pack()
        ints += [ACTUATOR_KINDS6.index(type(a)), at]
        blocks.append(block)
        at += block.size
    names = tuple(a.name for a in actuators)
    if len(set(names)) != len(names):
        raise ConfigError(f"actuator names must differ, got {list(names)}", field="actuators")
    rows = [a.served_row for a in actuators if not isinstance(a, Thruster)]
    for row in set(rows):
        if rows.count(row) > 1:  # each would be allocated the whole demand: twice the force
            shared = [a.name for a in actuators if a.served_row == row]
            raise ConfigError(f"actuators {', '.join(shared)} all serve {'XYZKMN'[row]}: a fin or a propeller is "
                              "allocated a row of its own (thrusters share rows by least squares)", field="actuators")
    if any(isinstance(a, Thruster) for a in actuators):
        ints.append(at)
        blocks.append(allocation_block(actuators))
    else:
        ints.append(-1)
    if commands == "direct" and len(actuators) > 6:
        raise ConfigError(f"direct commands: the law has 6 outputs, for at most 6 actuators, got {len(actuators)}",
                          field="commands")
    ints.append(COMMANDS6.index(commands))
    ints += [LAWS6.index(law_kind), len(law_kind.states), len(law_kind.outputs)]
    return (np.concatenate(blocks) if blocks else np.zeros(1)), np.array(ints, dtype=np.int64), names


def _prepare(model, x0, duration, dt, law, current, record_every, path, actuators=(), a0=None,
             commands="allocated"):
    """The engine's arguments, every input checked and every size bounded; the records not allocated."""
    if not isinstance(model, Model6):
        raise ConfigTypeError(f"model must be a Model6 (auvsim.model6(vehicle)), got {type(model).__name__}",
                              field="model")
    if path not in PATHS6:
        raise ConfigError(f"path must be one of {', '.join(PATHS6)}, got {path!r}", field="path")
    law = LinearFeedback6() if law is None else law
    if type(law) not in LAWS6:
        raise ConfigTypeError(f"law must be one of {', '.join(c.__name__ for c in LAWS6)}, got {type(law).__name__}",
                              field="law")
    if law.states and commands == "direct":
        raise ConfigError(f"commands = \"direct\" is for a law that outputs the actuators' commands; "
                          f"{type(law).__name__} outputs forces, allocated to them", field="commands")
    x0 = as_array(x0, "x0", (12,))
    duration = as_float(duration, "duration", positive=True)
    dt = as_float(dt, "dt", positive=True)
    Vc = as_array(current, "current", (3,))
    if np.linalg.norm(Vc) > ENVELOPE6["u"]:
        raise ConfigError(f"current must be slower than {ENVELOPE6['u']:g} m/s, got {np.linalg.norm(Vc):g} m/s",
                          field="current")
    if isinstance(record_every, bool) or not isinstance(record_every, (int, np.integer)) or record_every < 1:
        raise ConfigError(f"record_every must be a positive integer, got {record_every!r}", field="record_every")
    steps = duration / dt
    if not math.isfinite(steps) or round(steps) < 1 or steps > MAX_STEPS6:
        raise ConfigError(f"duration / dt = {steps:.4g} steps; between 1 and {MAX_STEPS6:g}", field="dt")
    n_steps = int(round(steps))
    record_every = min(int(record_every), n_steps)
    n_rows = n_steps // record_every + 2  # the start, every record_every steps, and the last step
    if n_rows > MAX_RECORDS6:
        raise ConfigError(f"{n_rows} recorded samples; at most {MAX_RECORDS6:g} (raise record_every)",
                          field="record_every")
    limits = np.array([ENVELOPE6[k] for k in STATE6_NAMES])
    pa, ia, names = _pack_actuators(actuators, commands, type(law))
    a0 = np.zeros(len(names)) if a0 is None else as_array(a0, "a0", (len(names),))
    for a, start in zip(actuators, a0):
        if a.beyond(np.array([start]))[0]:
            raise ConfigError(f"a0: {a.name} starts at {start:g}, beyond its limits", field="a0")
        if dt > a.time_constant:  # RK4 on a lag faster than its step is unstable
            raise ConfigError(f"dt = {dt:g} s is longer than {a.name}'s time constant {a.time_constant:g} s; "
                              "reduce dt", field="dt")
    x = np.zeros(N_STATE6)
    na, nl = len(names), len(law.states)
    x[:12], x[12:12 + na], x[12 + na:12 + na + nl] = x0, a0, law.start(x0)
    return (pack_model6(model), law.pack(model.vehicle), pa, ia, Vc, x, dt, n_steps, record_every, n_rows, limits,
            names, law)


def _run(engine, args, path: str) -> Run6:
    """Allocate the records of one run, run ``engine`` on them, and build its result."""
    p, q, pa, ia, Vc, x0, dt, n_steps, record_every, n_rows, limits, names, law = args
    na, nl, no = len(names), len(law.states), len(law.outputs)
    records = np.empty((n_rows, record_width(na, nl, no)))
    work = np.zeros(WORK_HEAD6 + WORK6)
    status, steps, rows = engine(p, q, pa, ia, Vc, x0, dt, n_steps, record_every, records, limits, work)
    message = _STATUS[int(status)] + ("" if status == 0 else f" at t = {steps * dt:.6g} s")
    out = records[:rows]
    law_at = 25 + 2 * na
    return Run6(t=out[:, 0], x=out[:, 1:13], tau=out[:, 13:19], tau_demand=out[:, 19:25], success=status in SUCCESS6,
                law_labels=law.labels(), law_signals=out[:, law_at:law_at + nl + no] if nl + no else None,
                status=int(status), message=message, path=path, actuators=names,
                actuator_states=out[:, 25:25 + na] if na else None,
                commands=out[:, 25 + na:25 + 2 * na] if na else None)


def simulate6(model: Model6, x0, duration: float, dt: float = 0.01,
              law: LinearFeedback6 | PathFollowing6 | None = None,
              current=(0.0, 0.0, 0.0), record_every: int = 1, path: str = "compiled", actuators=(),
              a0=None, commands: str = "allocated") -> Run6:
    """Integrate the 6-DOF model (module docstring).

    Parameters
    ----------
    model : Model6
        From :func:`auvsim.model6`.
    x0 : array_like, shape (12,)
        Initial ``[eta, nu]``.
    duration, dt : float
        Length of the run and RK4 step [s].
    law : LinearFeedback6 or PathFollowing6, optional
        The forces; default none.  A :class:`PathFollowing6` law has states of its own, integrated
        with the run, and may end it when its path is done (status 4, a success).
    current : array_like, shape (3,)
        Constant earth-fixed current [m/s].
    record_every : int
        Keep every that many steps; the last step is always kept.
    path : {"compiled", "reference"}
    actuators : tuple of Fin, Propeller and Thruster, optional
        With actuators the law's output is a demand that they are allocated to
        (:mod:`auvsim.simulation.integrate6`); at most :data:`~auvsim.simulation.integrate6.MAX_ACTUATORS6`.
    a0 : array_like, optional
        The actuators' initial states (default zero).
    commands : {"allocated", "direct"}
        With actuators: the law's output is a force allocated to them (default), or, ``"direct"``,
        its output ``j`` is actuator ``j``'s command, for a law that steers the fins itself.
    """
    args = _prepare(model, x0, duration, dt, law, current, record_every, path, actuators, a0, commands)
    return _run(_compiled_engine() if path == "compiled" else integrate6, args, path)


def commands_at(law: LinearFeedback6 | PathFollowing6 | None, actuators, x, current=(0.0, 0.0, 0.0), t: float = 0.0,
                commands: str = "allocated", vehicle=None) -> np.ndarray:
    """The actuators' commands at state ``x`` (12 body states) and time ``t``: the allocation of the law's demand."""
    from auvsim.simulation.integrate6 import _evaluate

    law = LinearFeedback6() if law is None else law
    if type(law) not in LAWS6:
        raise ConfigTypeError(f"law must be one of {', '.join(c.__name__ for c in LAWS6)}, got {type(law).__name__}",
                              field="law")
    if vehicle is None and law.states:
        raise ConfigError(f"commands_at: a {type(law).__name__} needs the vehicle", field="vehicle")
    pa, ia, names = _pack_actuators(actuators, commands, type(law))
    X = np.zeros(N_STATE6)
    X[:12] = as_array(x, "x0", (12,))
    X[12 + len(names):12 + len(names) + len(law.states)] = law.start(X[:12])
    c = np.zeros(MAX_ACTUATORS6)
    _evaluate(law.pack(vehicle), pa, ia, as_array(current, "current", (3,)), float(t), X, np.zeros(6), np.zeros(6), c,
              np.zeros(SCRATCH6), np.zeros(MAX_LAW_OUTPUTS6))
    return c[:len(names)].copy()


def simulate6_batch(model: Model6, x0s: Sequence, duration: float, dt: float = 0.01,
                    law: LinearFeedback6 | PathFollowing6 | None = None, current=(0.0, 0.0, 0.0), record_every: int = 1,
                    workers: int = 2, actuators=(), a0=None, commands: str = "allocated") -> list[Run6]:
    """:func:`simulate6` of each initial state in ``x0s`` on the compiled engine, ``workers`` threads at once.

    ``actuators``, ``a0`` and ``commands`` are :func:`simulate6`'s, the same for every run.
    """
    if isinstance(workers, bool) or not isinstance(workers, int) or not 1 <= workers <= 256:
        raise ConfigError(f"workers must be an integer from 1 to 256, got {workers!r}", field="workers")
    if isinstance(x0s, (str, bytes)) or not isinstance(x0s, (Sequence, np.ndarray)):
        raise ConfigTypeError(f"x0s must be a sequence of initial states, got {type(x0s).__name__}", field="x0s")
    if len(x0s) > MAX_BATCH_RUNS6:
        raise ConfigError(f"at most {MAX_BATCH_RUNS6} runs in one batch, got {len(x0s)}", field="x0s")
    prepared = [_prepare(model, x0, duration, dt, law, current, record_every, "compiled", actuators, a0, commands)
                for x0 in x0s]
    total = sum(a[9] for a in prepared)
    if total > MAX_BATCH_RECORDS6:
        raise ConfigError(f"the batch records {total} samples; at most {MAX_BATCH_RECORDS6:g} (raise record_every "
                          "or run fewer at once)", field="record_every")
    engine = _compiled_engine()
    with ThreadPoolExecutor(max_workers=workers) as pool:  # each run allocates its records when it starts
        return list(pool.map(lambda a: _run(engine, a, "compiled"), prepared))
