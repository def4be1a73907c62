"""A 6-DOF scenario: a vehicle, an initial state, an autopilot and a current, from a ``dof = 6`` file.

The autopilot (:class:`Autopilot6`) holds a surge speed, a heading (turning at ``heading_rate``), a
depth and zero pitch with the feedback gains of :data:`AUTOPILOT_GAINS`, commanding ideal
generalised forces: it is the closed loop of ``auvsim compare-models``, with the drag and the net
buoyancy fed forward.  Files::

    dof = 6
    name = "remus-turn"
    vehicle = "remus100"          # a 6-DOF preset or file
    duration = 120.0              # s
    dt = 0.01                     # s, RK4
    record_every = 10
    actuation = "ideal"           # or "vehicle": the vehicle's own actuators (fins, propeller, thrusters)
    ballast = 0.0                 # N of trim weight added at the centre of gravity (B - W trims it neutral)
    x0_through_water = false      # true: x0's u, v, w are through the water (the current is added at the start)
    [x0]                          # any of x y z phi theta psi u v w p q r (SI, radians)
    u = 1.5
    [autopilot]                   # speed [m/s], heading [rad], heading_rate [rad/s], depth [m], gains
    speed = 1.5
    heading_rate = 0.05
    [current]
    velocity = [0.0, 0.3, 0.0]    # earth-fixed north, east, down [m/s]

Instead of ``[autopilot]``, a ``[guidance]`` table follows a path of waypoints with line-of-sight
guidance and the torpedo's autopilots (:class:`~auvsim.control.path_following6.PathFollowing6`)::

    [guidance]
    law = "alos"                  # los, ilos or alos (auvsim.guidance.los.GUIDANCE_LAWS)
    lookahead = 10.0              # m, Delta
    kappa = 1.0                   # ILOS integral gain
    gamma = 0.001                 # ALOS adaptation gain [1/(m s)]
    speed = 1.5                   # m/s through the water
    heading = "pid"               # or "smc"
    [guidance.path]               # waypoints; or kind = "circle" with center, radius, depth, direction
    north = [0.0, 3000.0]         # m
    east = [0.0, 0.0]             # m
    down = [10.0, 10.0]           # m (optional: 0)
    acceptance_radius = 5.0       # m
    finish = true                 # end the run at the last waypoint (status 4, a success)
    [guidance.gains]              # any of auvsim.control.path_following6.PATH_GAINS
"""

from __future__ import annotations

import copy
import dataclasses
import json
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType
from typing import Any

import numpy as np

from auvsim.core.config import (FrozenMap, as_float, as_vector, check_keys, preset_names, read_toml,
                                resolve_preset)
from auvsim.core.errors import ConfigError, ConfigTypeError, suggest
from auvsim.guidance.los import PATH_TABLES
from auvsim.simulation.settings import parse_setting
from auvsim.simulation.six_dof import PATHS6, LinearFeedback6, PathFollowing6, Run6, commands_at, simulate6
from auvsim.vehicles.body6 import Vehicle6, load_vehicle6, vehicle_to_toml6
from auvsim.vehicles.model6 import STATE6_NAMES, J, _terms, hydrodynamic_forces, model6

__all__ = ["Scenario6", "Autopilot6", "AUTOPILOT_GAINS", "ACTUATIONS6", "start_commands", "load_scenario6",
           "guidance_from_table",
           "scenario6_presets", "is_scenario6", "scenario6_to_toml"]

#: Feedback gains of the autopilot: surge [N s/m], heading [N m/rad, N m s/rad], depth [N/m, N s/m], pitch
#: hold [N m/rad, N m s/rad].  The pitch hold must beat the Munk moment of REMUS 100 at cruise, about
#: 54 N m per radian of angle of attack, and the heading loop its yaw instability (+1.0 1/s).
AUTOPILOT_GAINS = MappingProxyType({"k_u": 20.0, "k_psi": 100.0, "k_r": 40.0, "k_z": 30.0, "k_w": 40.0,
                                    "k_theta": 300.0, "k_q": 60.0, "k_z_theta": 0.0})
TOP_KEYS = ("dof", "name", "description", "vehicle", "duration", "dt", "record_every", "path", "x0", "autopilot",
            "current", "actuation", "ballast", "guidance", "x0_through_water")
#: Registry: actuation -> the actuators of the run, from the vehicle.  ``ideal``: none, the autopilot's
#: forces act on the body as they are; ``vehicle``: the vehicle's own actuators, allocated the forces.
ACTUATIONS6 = MappingProxyType({"ideal": lambda vehicle: (), "vehicle": lambda vehicle: vehicle.actuators})
AUTOPILOT_KEYS = ("speed", "heading", "heading_rate", "depth", "gains")
GUIDANCE_KEYS = ("law", "lookahead", "kappa", "gamma", "speed", "heading", "path", "gains")
#: The keys of a [guidance.path] table, by its kind.
PATH_KEYS = MappingProxyType({"waypoints": ("kind", "north", "east", "down", "acceptance_radius", "finish"),
                              "circle": ("kind", "center", "radius", "depth", "direction"),
                              "trajectory": ("kind", "trajectory", "duration", "points", "acceptance_radius",
                                             "finish")})


@dataclass(frozen=True)
class Autopilot6:
    """Hold ``speed`` [m/s], ``heading`` [rad] turning at ``heading_rate`` [rad/s], ``depth`` [m], zero pitch.

    The depth is held by a heave force (``k_z``, ``k_w``), which a torpedo's actuators cannot make,
    and, with the gain ``k_z_theta`` [rad/m], by pitching: the pitch reference becomes
    ``-k_z_theta (depth - z)`` (nose down when too shallow), so that the stern planes steer the
    depth.  It is proportional only: a net buoyancy leaves a steady depth offset.
    """

    speed: float = 1.5
    heading: float = 0.0
    heading_rate: float = 0.0
    depth: float = 0.0
    gains: Mapping[str, float] = field(default_factory=lambda: dict(AUTOPILOT_GAINS))

    def __post_init__(self):
        object.__setattr__(self, "speed", as_float(self.speed, "autopilot.speed", max_abs=100.0))
        object.__setattr__(self, "heading", as_float(self.heading, "autopilot.heading", max_abs=1e3))
        object.__setattr__(self, "heading_rate", as_float(self.heading_rate, "autopilot.heading_rate", max_abs=10.0))
        object.__setattr__(self, "depth", as_float(self.depth, "autopilot.depth", max_abs=1e4))
        if not isinstance(self.gains, Mapping):
            raise ConfigTypeError("autopilot.gains must be a table of gains", field="autopilot.gains")
        check_keys(self.gains, AUTOPILOT_GAINS, "autopilot.gains")
        gains = dict(AUTOPILOT_GAINS)
        gains.update({k: as_float(v, f"autopilot.gains.{k}", nonneg=True, max_abs=1e9) for k, v in self.gains.items()})
        object.__setattr__(self, "gains", FrozenMap(gains))

    def law(self, vehicle: Vehicle6) -> LinearFeedback6:
        """The linear feedback this autopilot is, for ``vehicle`` (its surge drag and net buoyancy fed forward)."""
        g, u = self.gains, self.speed
        K = np.zeros((6, 12))
        K[0, 6] = g["k_u"]
        K[2, 2], K[2, 8] = g["k_z"], g["k_w"]
        K[4, 4], K[4, 10] = g["k_theta"], g["k_q"]
        K[4, 2] = -g["k_theta"] * g["k_z_theta"]
        K[5, 5], K[5, 11] = g["k_psi"], g["k_r"]
        # the X row of every hydrodynamic term at nu = (u, 0, 0, 0, 0, 0): the drag of the held speed
        # through still water (a current changes it; the proportional term takes up the rest)
        drag = hydrodynamic_forces(_terms(vehicle), np.array([u, 0.0, 0.0, 0.0, 0.0, 0.0]))[0]
        x_ref = np.zeros(12)
        x_ref[2], x_ref[5], x_ref[6], x_ref[11] = self.depth, self.heading, u, self.heading_rate
        rate = np.zeros(12)
        rate[5] = self.heading_rate
        return LinearFeedback6(tau0=(-drag, 0.0, vehicle.B - vehicle.W, 0.0, 0.0, 0.0), K=K, x_ref=x_ref,
                               x_ref_rate=rate)


@dataclass(frozen=True)
class Scenario6:
    """A 6-DOF run: vehicle, initial state, length, step, recording, autopilot (or none), current."""

    vehicle: Vehicle6
    x0: tuple = (0.0,) * 12
    duration: float = 60.0
    dt: float = 0.01
    record_every: int = 1
    autopilot: Autopilot6 | None = None
    current: tuple = (0.0, 0.0, 0.0)
    path: str = "compiled"
    name: str = "scenario6"
    description: str = ""
    actuation: str = "ideal"
    ballast: float = 0.0
    guidance: PathFollowing6 | None = None
    x0_through_water: bool = False

    def __post_init__(self):
        if not isinstance(self.vehicle, Vehicle6):
            raise ConfigTypeError(f"vehicle must be a 6-DOF vehicle, got {type(self.vehicle).__name__}",
                                  field="vehicle")
        object.__setattr__(self, "x0", as_vector(self.x0, "x0", 12))
        object.__setattr__(self, "current", as_vector(self.current, "current.velocity", 3))
        if self.autopilot is not None and not isinstance(self.autopilot, Autopilot6):
            raise ConfigTypeError("autopilot must be an Autopilot6", field="autopilot")
        if not isinstance(self.x0_through_water, bool):
            raise ConfigTypeError(f"x0_through_water must be true or false, got {self.x0_through_water!r}",
                                  field="x0_through_water")
        if self.guidance is not None and not isinstance(self.guidance, PathFollowing6):
            raise ConfigTypeError("guidance must be a PathFollowing6", field="guidance")
        if self.guidance is not None and self.autopilot is not None:
            raise ConfigError("a scenario has an [autopilot] or a [guidance] table, not both: the guidance "
                              "brings its own autopilots", field="guidance")
        if self.path not in PATHS6:
            raise ConfigError(f"path must be one of {', '.join(PATHS6)}, got {self.path!r}", field="path")
        if not isinstance(self.actuation, str) or self.actuation not in ACTUATIONS6:
            raise ConfigError(f"actuation must be one of {', '.join(ACTUATIONS6)}, got {self.actuation!r}",
                              field="actuation")
        object.__setattr__(self, "ballast", as_float(self.ballast, "ballast", max_abs=1e9))
        if self.ballast != 0.0 and not self.ballast > -self.vehicle.W:
            raise ConfigError(f"ballast = {self.ballast:g} N would leave {self.vehicle.name} no weight "
                              f"(W = {self.vehicle.W:g} N); it must be more than -W", field="ballast")
        if self.actuation == "vehicle" and not self.vehicle.actuators:
            raise ConfigError(f"actuation = \"vehicle\", but {self.vehicle.name} declares no actuators "
                              "([actuators.<name>] tables in its file)", field="actuation")
        if not isinstance(self.name, str) or not self.name:
            raise ConfigTypeError(f"name must be a non-empty string, got {self.name!r}", field="name")
        if not isinstance(self.description, str):
            raise ConfigTypeError(f"description must be a string, got {self.description!r}", field="description")
        object.__setattr__(self, "duration", as_float(self.duration, "duration", positive=True))
        object.__setattr__(self, "dt", as_float(self.dt, "dt", positive=True))
        if isinstance(self.record_every, bool) or not isinstance(self.record_every, int) or self.record_every < 1:
            raise ConfigError(f"record_every must be a positive integer, got {self.record_every!r}",
                              field="record_every")

    def replace(self, **changes: Any) -> Scenario6:
        return dataclasses.replace(self, **changes)

    def trimmed_vehicle(self) -> Vehicle6:
        """The vehicle with its ballast: weight ``W + ballast`` and mass ``m (1 + ballast / W)``.

        The ballast sits at the centre of gravity, so r_g stays; the inertia is left as it is (a few
        newtons of ballast change it by less than the data's precision).
        """
        if self.ballast == 0.0:
            return self.vehicle
        v = self.vehicle
        if v.W == 0.0:
            raise ConfigError("ballast needs a vehicle with a weight W > 0", field="ballast")
        return v.replace(W=v.W + self.ballast, m=v.m * (1.0 + self.ballast / v.W))

    def actuators(self) -> tuple:
        """The actuators of the run (:data:`ACTUATIONS6`)."""
        return ACTUATIONS6[self.actuation](self.vehicle)

    def start(self) -> np.ndarray:
        """The initial state of the run: ``x0``, with the current's body-frame part added to u, v, w when
        ``x0_through_water`` (so that the vehicle starts moving with the water, whatever the current)."""
        x = np.array(self.x0, dtype=float)
        if self.x0_through_water:
            x[6:9] += J(x[:6])[:3, :3].T @ np.asarray(self.current)
        return x

    def law(self, vehicle: Vehicle6 | None = None) -> LinearFeedback6 | PathFollowing6 | None:
        """The run's law: the guidance, or the autopilot's linear feedback for ``vehicle``, or none."""
        if self.guidance is not None:
            return self.guidance
        if self.autopilot is not None:
            return self.autopilot.law(vehicle if vehicle is not None else self.trimmed_vehicle())
        return None

    def run(self, path: str | None = None) -> Run6:
        """Simulate it (:func:`auvsim.simulation.six_dof.simulate6`).

        With actuators, each starts at its command at t = 0, within its limits: a run that starts
        at its cruise speed starts with its propeller turning.
        """
        vehicle = self.trimmed_vehicle()
        law = self.law(vehicle)
        actuators = self.actuators()
        x0 = self.start()
        a0 = start_commands(law, actuators, x0, self.current, vehicle) if actuators else None
        return simulate6(model6(vehicle), x0, self.duration, self.dt, law, current=self.current,
                         record_every=self.record_every, path=path or self.path, actuators=actuators, a0=a0)


def start_commands(law, actuators: tuple, x0, current, vehicle: Vehicle6 | None = None) -> np.ndarray:
    """Each actuator's command at t = 0 (the allocation of the law's demand), clipped to its limits."""
    return np.array([min(max(c, a.bounds[0]), a.bounds[1])
                     for c, a in zip(commands_at(law, actuators, x0, current, vehicle=vehicle), actuators)])


def guidance_from_table(table: Mapping[str, Any]) -> PathFollowing6:
    """A :class:`PathFollowing6` from a scenario's ``[guidance]`` table (module docstring)."""
    if not isinstance(table, Mapping):
        raise ConfigTypeError("guidance must be a table", field="guidance")
    check_keys(table, GUIDANCE_KEYS, "guidance")
    if "path" not in table:
        raise ConfigError("guidance needs a [guidance.path] table: waypoints (north, east, down) or a circle "
                          "(kind = \"circle\", center, radius)", field="guidance.path")
    path = table["path"]
    if not isinstance(path, Mapping):
        raise ConfigTypeError("guidance.path must be a table", field="guidance.path")
    kind = path.get("kind", "waypoints")
    if not isinstance(kind, str) or kind not in PATH_TABLES:
        raise ConfigError(f"guidance.path.kind must be one of {', '.join(PATH_TABLES)}, got {kind!r}",
                          field="guidance.path.kind")
    check_keys(path, PATH_KEYS[kind], "guidance.path")
    required = {"waypoints": ("north", "east"), "trajectory": ("trajectory", "duration")}.get(kind, ())
    if required:
        for key in required:
            if key not in path:
                raise ConfigError(f"guidance.path needs {key} (a {kind} path)", field=f"guidance.path.{key}")
    options = {k: v for k, v in table.items() if k not in ("path", "law")}
    made = PATH_TABLES[kind](**{k: v for k, v in path.items() if k != "kind"})
    return PathFollowing6(path=made, guidance=table.get("law", "los"), **options)


def _set(data: dict, key: str, value: Any) -> None:
    parts = key.split(".")
    if parts[0] not in TOP_KEYS:
        raise ConfigError(f"unknown 6-DOF scenario key '{key}'{suggest(parts[0], TOP_KEYS)}", field=key)
    if parts == ["guidance"] and isinstance(value, str):  # --set guidance=ilos: the law, the path kept
        parts = ["guidance", "law"]
    node = data
    for part in parts[:-1]:
        node = node.setdefault(part, {})
        if not isinstance(node, dict):
            raise ConfigError(f"'{key}': {part} is not a table", field=key)
    node[parts[-1]] = value


def scenario6_from_dict(data: Mapping[str, Any], base: Path | None = None) -> Scenario6:
    """Build a :class:`Scenario6` from the tables of a ``dof = 6`` scenario file.

    A vehicle file named by a relative path is read from ``base`` (the scenario file's folder) when
    given, else from the current directory.
    """
    if not isinstance(data, Mapping):
        raise ConfigTypeError("a 6-DOF scenario must be a table", field="scenario")
    check_keys(data, TOP_KEYS, "")
    if data.get("dof") != 6:
        raise ConfigError(f"dof must be 6 for a 6-DOF scenario, got {data.get('dof')!r}", field="dof")
    vehicle = data.get("vehicle", "remus100")
    if isinstance(vehicle, str) and base is not None and vehicle not in preset_names("vehicles6"):
        vehicle = str(base / vehicle) if not Path(vehicle).is_absolute() else vehicle
    if isinstance(vehicle, Mapping):
        from auvsim.vehicles.body6 import vehicle6_from_dict

        vehicle = vehicle6_from_dict(vehicle)
    else:
        vehicle = load_vehicle6(vehicle)
    x0 = data.get("x0", {})
    check_keys(x0, STATE6_NAMES, "x0")
    state = [as_float(x0.get(k, 0.0), f"x0.{k}") for k in STATE6_NAMES]
    autopilot = data.get("autopilot")
    if autopilot is not None:
        check_keys(autopilot, AUTOPILOT_KEYS, "autopilot")
        autopilot = Autopilot6(**autopilot)
    guidance = data.get("guidance")
    if guidance is not None:
        guidance = guidance_from_table(guidance)
    current = data.get("current", {})
    check_keys(current, ("velocity",), "current")
    record_every = data.get("record_every", 1)
    if isinstance(record_every, bool) or not isinstance(record_every, int):
        raise ConfigTypeError(f"record_every must be an integer, got {record_every!r}", field="record_every")
    return Scenario6(vehicle=vehicle, x0=state, duration=as_float(data.get("duration", 60.0), "duration", positive=True),
                     dt=as_float(data.get("dt", 0.01), "dt", positive=True), record_every=record_every,
                     autopilot=autopilot, current=current.get("velocity", (0.0, 0.0, 0.0)),
                     path=data.get("path", "compiled"), name=data.get("name", "scenario6"),
                     description=data.get("description", ""), actuation=data.get("actuation", "ideal"),
                     ballast=data.get("ballast", 0.0), guidance=guidance,
                     x0_through_water=data.get("x0_through_water", False))


def load_scenario6(name_or_path: str | Path, settings: Iterable[str] = ()) -> Scenario6:
    """A shipped 6-DOF scenario or a ``dof = 6`` file, with ``--set key=value`` settings applied.

    The file's own vehicle path is relative to the file's folder; a vehicle given by ``--set`` is
    relative to the current directory, as for a 4-DOF scenario.
    """
    path = resolve_preset(name_or_path, "scenarios6", label="6-DOF scenario")
    data = copy.deepcopy(read_toml(path))
    vehicle = data.get("vehicle")
    if isinstance(vehicle, str) and vehicle not in preset_names("vehicles6") and not Path(vehicle).is_absolute():
        data["vehicle"] = str(path.parent / vehicle)
    for text in settings:
        _set(data, *parse_setting(text))
    return scenario6_from_dict(data)


def scenario6_presets() -> list[str]:
    """Names of the shipped 6-DOF scenarios."""
    return preset_names("scenarios6")


def is_scenario6(name_or_path: Any) -> bool:
    """True for a 6-DOF scenario preset or a readable file with ``dof = 6``."""
    if not isinstance(name_or_path, (str, Path)):
        return False
    if str(name_or_path) in scenario6_presets():
        return True
    from auvsim.simulation.scenario_file import scenario_presets

    if str(name_or_path) in scenario_presets():  # a 4-DOF preset name wins over a file of that name
        return False
    path = Path(name_or_path)
    try:
        if not path.is_file():
            return False
        data = read_toml(path)
        return data.get("dof") == 6 and "rigid_body" not in data
    except (ConfigError, OSError, ValueError):
        return False


def scenario6_to_toml(s: Scenario6) -> str:
    """``s`` as a 6-DOF scenario file, its vehicle inline, that :func:`load_scenario6` reads back equal."""
    lines = ["dof = 6", f"name = {json.dumps(s.name)}", f"description = {json.dumps(s.description)}",
             f"duration = {s.duration!r}", f"dt = {s.dt!r}", f"record_every = {s.record_every}",
             f"path = {json.dumps(s.path)}", f"actuation = {json.dumps(s.actuation)}", f"ballast = {s.ballast!r}",
             f"x0_through_water = {'true' if s.x0_through_water else 'false'}",
             "", "[x0]", *(f"{k} = {x!r}" for k, x in zip(STATE6_NAMES, s.x0)),
             "", "[current]", f"velocity = [{', '.join(repr(x) for x in s.current)}]"]
    if s.autopilot is not None:
        a = s.autopilot
        lines += ["", "[autopilot]", f"speed = {a.speed!r}", f"heading = {a.heading!r}",
                  f"heading_rate = {a.heading_rate!r}", f"depth = {a.depth!r}", "", "[autopilot.gains]",
                  *(f"{k} = {x!r}" for k, x in a.gains.items())]
    if s.guidance is not None:
        g = s.guidance

        def value(x):
            if isinstance(x, bool):
                return "true" if x else "false"
            if isinstance(x, str):
                return json.dumps(x)
            if isinstance(x, (list, tuple)):
                return "[" + ", ".join(repr(float(v)) for v in x) + "]"
            return repr(float(x))
        lines += ["", "[guidance]", f"law = {json.dumps(g.guidance)}", f"lookahead = {g.lookahead!r}",
                  f"kappa = {g.kappa!r}", f"gamma = {g.gamma!r}", f"speed = {g.speed!r}",
                  f"heading = {json.dumps(g.heading)}", "", "[guidance.path]",
                  *(f"{k} = {value(x)}" for k, x in g.path.table().items()),
                  "", "[guidance.gains]", *(f"{k} = {x!r}" for k, x in g.gains.items())]
    lines += ["", vehicle_to_toml6(s.vehicle, table="vehicle").rstrip()]
    return "\n".join(lines) + "\n"
