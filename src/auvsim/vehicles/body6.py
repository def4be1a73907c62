"""Parameters of a 6-DOF vehicle: the frozen :class:`Vehicle6` and its TOML format.

A 6-DOF vehicle is described in the SNAME way (Fossen 2021, ch. 6-7; Prestero 2001, ch. 3):

- the rigid body: mass ``m`` [kg], centre of gravity ``r_g`` and centre of buoyancy ``r_b`` [m]
  relative to the body origin, the inertia tensor ``I_o`` about the origin [kg m^2], weight ``W``
  and buoyancy ``B`` [N];
- added mass: derivatives ``X_udot, Y_rdot, ...``, one per entry of the 6x6 added-mass matrix
  (``M_A[i, j] = -<row i>_<velocity j>dot`` in SNAME signs); an entry not given is zero;
- hydrodynamic forces: any coefficient named ``<row>_<monomial>``, ``row`` one of X Y Z K M N and
  the monomial a word in u v w p q r.  A letter written once is that velocity, a letter written
  twice is ``x|x|`` and a letter followed by ``2`` is ``x^2``: ``Y_uv`` is ``Y_uv * u * v``, ``Y_vv``
  is ``Y_vv * v|v|``, ``X_v2`` is ``X_v2 * v^2``, ``X_u`` is linear damping.  A table in the SNAME
  habit (quadratic drag as ``x|x|``) is entered as printed; an even term that a paper writes with a
  doubled letter but means as ``x^2`` (Fossen's ``X_vv v^2``) must be written with the ``2``.

Internally every coefficient is in SNAME (``"fossen"``) signs: added-mass derivatives are negative
and damping coefficients negative for a physical vehicle.  A file in ``"paper"`` signs (the
4-DOF paper's convention, ``m + X_udot`` and ``+D``) has every hydrodynamic coefficient negated on
load, as :data:`auvsim.vehicles.parameters.CONVENTIONS` does for 4-DOF files.
"""

from __future__ import annotations

import dataclasses
import re
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from auvsim.actuators.registry import BODY_ACTUATORS, MAX_BODY_ACTUATORS, actuators_from_tables, actuators_to_toml
from auvsim.core.config import FrozenMap, as_float, as_vector, check_keys, preset_names, read_toml, resolve_preset
from auvsim.core.errors import ConfigError, ConfigTypeError
from auvsim.vehicles.parameters import CONVENTIONS, MAX_PARAMETER

__all__ = [
    "Vehicle6",
    "load_vehicle6",
    "vehicle6_from_dict",
    "vehicle6_presets",
    "vehicle_to_toml6",
    "is_vehicle6",
    "DOF6",
    "ROWS",
    "parse_coefficient",
    "MAX_COEFFICIENTS",
    "MAX_MONOMIAL_LETTERS",
]

#: Body velocities in model order, and the force or moment of each row.
DOF6: tuple[str, ...] = ("u", "v", "w", "p", "q", "r")
ROWS: tuple[str, ...] = ("X", "Y", "Z", "K", "M", "N")
#: Most hydrodynamic coefficients a vehicle may have (a table from the literature has about 40).
MAX_COEFFICIENTS = 500
#: Longest monomial (letters after the underscore) of a coefficient name.
MAX_MONOMIAL_LETTERS = 6
_COEFFICIENT = re.compile(r"^([XYZKMN])_((?:[uvwpqr]2?)+)$")
#: Power codes of a factor: ``x``, ``x|x|`` (a letter written twice), ``x^2`` (a letter followed by 2).
POWER_LINEAR, POWER_ABS, POWER_SQUARE = 1, 2, 3
_ADDED_MASS = re.compile(r"^([XYZKMN])_([uvwpqr])dot$")
TOP_LEVEL_KEYS = ("name", "description", "dof", "convention", "rigid_body", "added_mass", "hydrodynamics",
                  "actuators")
RIGID_BODY_KEYS = ("m", "r_g", "r_b", "inertia", "W", "B")


def parse_coefficient(name: str) -> tuple[int, tuple[tuple[int, int], ...]]:
    """The row and monomial of a hydrodynamic coefficient name.

    Returns ``(row, factors)``: ``row`` indexes :data:`ROWS`, and ``factors`` lists
    ``(velocity index, power)`` with power 1 for ``x``, 2 for ``x|x|`` (a letter written twice in a
    row, the SNAME habit for quadratic drag) and 3 for ``x^2`` (a letter followed by ``2``, for an even
    term such as Fossen's ``X_vv v^2``, written ``X_v2``).  ``"Y_uv"`` gives ``(1, ((0, 1), (1, 1)))``,
    ``"N_rr"`` gives ``(5, ((5, 2),))`` and ``"X_v2"`` gives ``(0, ((1, 3),))``.

    Raises
    ------
    ConfigError
        For a name not of the form ``<X|Y|Z|K|M|N>_<u v w p q r ...>``, a monomial longer than
        :data:`MAX_MONOMIAL_LETTERS`, or a letter that appears apart from its twin (``Y_vuv``).
    """
    if not isinstance(name, str):
        raise ConfigTypeError(f"a hydrodynamic coefficient name must be a string, got {name!r}", field="hydrodynamics")
    match = _COEFFICIENT.match(name)
    if match is None:
        raise ConfigError(f"hydrodynamics.{name}: not a coefficient name; write <row>_<monomial>, row one of "
                          "X Y Z K M N and the monomial in u v w p q r (Y_uv, N_rr, X_u)", field=f"hydrodynamics.{name}")
    row, word = match.groups()
    if len(word) > MAX_MONOMIAL_LETTERS:
        raise ConfigError(f"hydrodynamics.{name}: a monomial of at most {MAX_MONOMIAL_LETTERS} letters",
                          field=f"hydrodynamics.{name}")
    factors, i = [], 0
    while i < len(word):
        if i + 1 < len(word) and word[i + 1] == "2":
            power, step = POWER_SQUARE, 2
        elif i + 1 < len(word) and word[i + 1] == word[i]:
            power, step = POWER_ABS, 2
        else:
            power, step = POWER_LINEAR, 1
        factors.append((DOF6.index(word[i]), power))
        i += step
    seen = [k for k, _ in factors]
    if len(set(seen)) != len(seen):
        raise ConfigError(f"hydrodynamics.{name}: each velocity appears once: x, x|x| (written twice) or x^2 "
                          "(followed by 2)", field=f"hydrodynamics.{name}")
    return ROWS.index(row), tuple(factors)


@dataclass(frozen=True)
class Vehicle6:
    """Parameters of a 6-DOF vehicle, SNAME (``fossen``) signs, SI units.

    Attributes
    ----------
    m : float
        Mass [kg].
    r_g, r_b : tuple of 3 floats
        Centres of gravity and buoyancy relative to the body origin, body axes (x forward,
        y starboard, z down) [m].
    inertia : tuple of 3 tuples of 3 floats
        Inertia tensor about the body origin [kg m^2], symmetric.
    W, B : float
        Weight ``m g`` and buoyancy [N].
    added_mass : Mapping[str, float]
        Added-mass derivatives by name (``X_udot`` [kg], ``Y_rdot`` [kg m], ``N_rdot`` [kg m^2]).
    hydrodynamics : Mapping[str, float]
        Coefficients by name (see :func:`parse_coefficient`), in the units that make their term a
        force [N] or moment [N m].
    actuators : tuple
        The actuators it carries (:data:`auvsim.actuators.BODY_ACTUATORS` kinds), in order; at most
        :data:`~auvsim.actuators.registry.MAX_BODY_ACTUATORS`, names unique.
    name, description : str
    """

    m: float
    r_g: tuple[float, float, float]
    inertia: tuple[tuple[float, float, float], ...]
    W: float
    B: float
    r_b: tuple[float, float, float] = (0.0, 0.0, 0.0)
    added_mass: Mapping[str, float] = field(default_factory=dict)
    hydrodynamics: Mapping[str, float] = field(default_factory=dict)
    name: str = "vehicle6"
    description: str = ""
    actuators: tuple = ()

    def __post_init__(self):
        set_ = object.__setattr__
        set_(self, "m", as_float(self.m, "m", positive=True, max_abs=MAX_PARAMETER))
        set_(self, "W", as_float(self.W, "W", nonneg=True, max_abs=MAX_PARAMETER))
        set_(self, "B", as_float(self.B, "B", nonneg=True, max_abs=MAX_PARAMETER))
        for key in ("r_g", "r_b"):
            value = as_vector(getattr(self, key), key, 3)
            for i, x in enumerate(value):
                as_float(x, f"{key}[{i}]", max_abs=MAX_PARAMETER)
            set_(self, key, value)
        rows = self.inertia
        if isinstance(rows, (str, bytes)) or not hasattr(rows, "__len__") or len(rows) != 3:
            raise ConfigTypeError(f"inertia must be 3 rows of 3 numbers [kg m^2], got {rows!r}", field="inertia")
        inertia = tuple(as_vector(row, f"inertia[{i}]", 3) for i, row in enumerate(rows))
        for i in range(3):
            for j in range(3):
                as_float(inertia[i][j], f"inertia[{i}][{j}]", max_abs=MAX_PARAMETER)
                if inertia[i][j] != inertia[j][i]:
                    raise ConfigError(f"inertia must be symmetric: inertia[{i}][{j}] = {inertia[i][j]:g} but "
                                      f"inertia[{j}][{i}] = {inertia[j][i]:g}", field="inertia")
        if min(inertia[i][i] for i in range(3)) <= 0:
            raise ConfigError(f"inertia must have positive diagonal entries (Ixx, Iyy, Izz), got "
                              f"{[inertia[i][i] for i in range(3)]}", field="inertia")
        set_(self, "inertia", inertia)
        set_(self, "added_mass", FrozenMap(self._checked("added_mass", self.added_mass, _added_mass_entry)))
        set_(self, "hydrodynamics", FrozenMap(self._checked("hydrodynamics", self.hydrodynamics, parse_coefficient)))
        if not isinstance(self.name, str) or not self.name:
            raise ConfigTypeError(f"name must be a non-empty string, got {self.name!r}", field="name")
        if not isinstance(self.description, str):
            raise ConfigTypeError(f"description must be a string, got {self.description!r}", field="description")
        set_(self, "actuators", _checked_actuators(self.actuators))

    @staticmethod
    def _checked(section: str, table: Any, parse) -> dict[str, float]:
        if not isinstance(table, Mapping):
            raise ConfigTypeError(f"{section} must be a table of name = number, got {type(table).__name__}",
                                  field=section)
        if len(table) > MAX_COEFFICIENTS:
            raise ConfigError(f"{section} has {len(table)} entries; at most {MAX_COEFFICIENTS}", field=section)
        out = {}
        for key, value in table.items():
            parse(key)
            out[key] = as_float(value, f"{section}.{key}", max_abs=MAX_PARAMETER)
        return out

    def replace(self, **changes: Any) -> Vehicle6:
        """A copy with some fields changed, validated again."""
        return dataclasses.replace(self, **changes)

    @property
    def Ixx(self) -> float:
        """Roll inertia about the origin [kg m^2]."""
        return self.inertia[0][0]

    @property
    def Iyy(self) -> float:
        """Pitch inertia about the origin [kg m^2]."""
        return self.inertia[1][1]

    @property
    def Izz(self) -> float:
        """Yaw inertia about the origin [kg m^2]."""
        return self.inertia[2][2]


def _checked_actuators(actuators: Any) -> tuple:
    if isinstance(actuators, (str, bytes)) or not isinstance(actuators, (tuple, list)):
        raise ConfigTypeError(f"actuators must be a tuple of actuators, got {type(actuators).__name__}",
                              field="actuators")
    if len(actuators) > MAX_BODY_ACTUATORS:
        raise ConfigError(f"at most {MAX_BODY_ACTUATORS} actuators, got {len(actuators)}", field="actuators")
    kinds = tuple(BODY_ACTUATORS.values())
    for a in actuators:
        if type(a) not in kinds:
            raise ConfigTypeError(f"actuators: {a!r} is not one of {', '.join(c.__name__ for c in kinds)}",
                                  field="actuators")
    names = [a.name for a in actuators]
    if len(set(names)) != len(names):
        raise ConfigError(f"actuator names must differ, got {names}", field="actuators")
    return tuple(actuators)


def _added_mass_entry(name: str) -> tuple[int, int]:
    """``(row, column)`` of the added-mass matrix for a derivative name like ``Y_rdot``."""
    if not isinstance(name, str) or _ADDED_MASS.match(name) is None:
        raise ConfigError(f"added_mass.{name}: not an added-mass derivative; write <row>_<velocity>dot, row one "
                          "of X Y Z K M N and the velocity one of u v w p q r (X_udot, N_vdot)",
                          field=f"added_mass.{name}")
    row, velocity = _ADDED_MASS.match(name).groups()
    return ROWS.index(row), DOF6.index(velocity)


def vehicle6_from_dict(data: Mapping[str, Any], *, name: str | None = None) -> Vehicle6:
    """Build a :class:`Vehicle6` from the sections of a 6-DOF vehicle file.

    The file has ``dof = 6``, ``convention`` (``"fossen"``, the default, or ``"paper"``), a
    ``[rigid_body]`` table (``m``, ``r_g``, ``r_b``, ``inertia``, ``W``, ``B``), an
    ``[added_mass]`` table, a ``[hydrodynamics]`` table and optionally ``[actuators.<name>]`` tables
    (:mod:`auvsim.actuators.registry`; the convention does not apply to them).
    """
    if not isinstance(data, Mapping):
        raise ConfigTypeError(f"a 6-DOF vehicle must be a table, got {type(data).__name__}", field="vehicle")
    check_keys(data, TOP_LEVEL_KEYS, "vehicle")
    if data.get("dof", 6) != 6:
        raise ConfigError(f"dof must be 6 for a 6-DOF vehicle, got {data.get('dof')!r}", field="dof")
    negate = _convention(data.get("convention", "fossen"))
    body = data.get("rigid_body", {})
    if not isinstance(body, Mapping):
        raise ConfigTypeError("rigid_body must be a table", field="rigid_body")
    check_keys(body, RIGID_BODY_KEYS, "rigid_body")
    missing = [k for k in ("m", "r_g", "inertia", "W", "B") if k not in body]
    if missing:
        raise ConfigError(f"rigid_body needs {', '.join(missing)}", field=f"rigid_body.{missing[0]}")
    tables = {}
    for section in ("added_mass", "hydrodynamics"):
        table = data.get(section, {})
        if not isinstance(table, Mapping):
            raise ConfigTypeError(f"{section} must be a table of name = number", field=section)
        tables[section] = {k: (-v if negate and isinstance(v, (int, float)) and not isinstance(v, bool) else v)
                           for k, v in table.items()}
    return Vehicle6(m=body["m"], r_g=body["r_g"], r_b=body.get("r_b", (0.0, 0.0, 0.0)), inertia=body["inertia"],
                    W=body["W"], B=body["B"], name=name or data.get("name", "vehicle6"),
                    description=data.get("description", ""), actuators=actuators_from_tables(data.get("actuators", {})),
                    **tables)


def _convention(value: Any) -> bool:
    """True when the file's signs must be negated to become SNAME signs (a :data:`CONVENTIONS` name)."""
    if not isinstance(value, str) or value not in CONVENTIONS:
        raise ConfigError(f"convention must be one of {', '.join(map(repr, CONVENTIONS))}, got {value!r}",
                          field="convention")
    return value == "paper"


def load_vehicle6(name_or_path: str | Path) -> Vehicle6:
    """A shipped 6-DOF preset (``remus100``) or a 6-DOF vehicle file."""
    path = resolve_preset(name_or_path, "vehicles6", label="6-DOF vehicle")
    stem = path.stem if str(name_or_path) in preset_names("vehicles6") else None
    return vehicle6_from_dict(read_toml(path), name=stem)


def is_vehicle6(name_or_path: Any) -> bool:
    """True for a 6-DOF preset name or a readable file with ``dof = 6`` (False for anything else)."""
    if not isinstance(name_or_path, (str, Path)):
        return False
    if str(name_or_path) in preset_names("vehicles6"):
        return True
    path = Path(name_or_path)
    try:
        return path.is_file() and read_toml(path).get("dof") == 6
    except (ConfigError, OSError, ValueError):
        return False  # the 4-DOF loader reports what is wrong with it


def vehicle6_presets() -> list[str]:
    """Names of the shipped 6-DOF vehicles."""
    return preset_names("vehicles6")


def vehicle_to_toml6(v: Vehicle6, table: str | None = None) -> str:
    """``v`` as a 6-DOF vehicle file (SNAME signs) that :func:`load_vehicle6` reads back equal.

    With ``table``, the vehicle is written as that table of a larger file (``[vehicle]``,
    ``[vehicle.rigid_body]``, ...), as a scenario holds it inline.
    """
    import json

    def num(x: float) -> str:
        return repr(float(x))

    prefix = f"{table}." if table else ""
    lines = [f"[{table}]"] if table else []
    lines += [f"name = {json.dumps(v.name)}", f"description = {json.dumps(v.description)}", "dof = 6",
              'convention = "fossen"', "", f"[{prefix}rigid_body]", f"m = {num(v.m)}", f"W = {num(v.W)}",
              f"B = {num(v.B)}",
             f"r_g = [{', '.join(map(num, v.r_g))}]", f"r_b = [{', '.join(map(num, v.r_b))}]",
             "inertia = [" + ", ".join("[" + ", ".join(map(num, row)) + "]" for row in v.inertia) + "]"]
    for section in ("added_mass", "hydrodynamics"):
        lines += ["", f"[{prefix}{section}]", *(f"{k} = {num(x)}" for k, x in getattr(v, section).items())]
    if v.actuators:
        lines += ["", actuators_to_toml(v.actuators, f"{prefix}actuators").rstrip()]
    return "\n".join(lines) + "\n"
