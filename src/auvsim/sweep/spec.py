"""What a sweep is: the nominal scenario, the varied quantities, their distributions, N and S.

A :class:`Study` is validated when it is built, so that every user error (an
unknown name, a malformed distribution, ``N < 1``) is raised before any work
starts.  Its :meth:`~Study.identity` is plain JSON data: it is what the output
directory's ``sweep.json`` records (a rerun with a different identity is
refused) and what the workers receive to rebuild the study.

The names that can be varied are told in :mod:`auvsim.sweep.parameters`, the
distributions and the ``NAME=DIST`` syntax in :mod:`auvsim.sweep.distributions`.
"""

from __future__ import annotations

import hashlib
import json
import re
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any

import numpy as np

from auvsim.core.config import check_keys, read_toml, resolve_preset
from auvsim.core.errors import ConfigError, ConfigTypeError
from auvsim.simulation.metrics import compute_metrics
from auvsim.simulation.scenario import Scenario, scenario_from_dict, scenario_to_dict
from auvsim.sweep.distributions import Variation, _coerce_variations
from auvsim.sweep.parameters import VEHICLE_PARAMETERS, _canonical_name, _resolve, sweep_parameters
from auvsim.sweep.six_dof import (metric_names6, sample_scenario6, scenario6_from_identity, scenario6_identity,
                                  sweep_parameters6)

__all__ = [
    "SWEEP_KEYS",
    "MAX_SAMPLES",
    "Study",
    "sample_seed",
    "metric_names",
    "load_study",
]

#: Keys of the ``[sweep]`` table of a scenario file.
SWEEP_KEYS = ("samples", "seed", "vary", "chunk_size")
#: Version of the identity layout written to ``sweep.json``.
IDENTITY_FORMAT = 1
#: Largest N of a study.  The finished sweep is assembled, summarised and drawn in memory, about
#: 16 kB per sample (``samples.parquet``, ``paths.parquet``, the figure's envelope): 10^6 samples
#: need about 16 GB.  A larger study is several sweeps with different seeds.
MAX_SAMPLES = 1_000_000

_INDEXED = re.compile(r"^(?P<base>[^\[\]]+)\[(?P<index>\d+)\]$")



def _check_count(value: Any, name: str, minimum: int) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise ConfigTypeError(f"{name} must be an integer, got {value!r}", field=name)
    if value < minimum:
        raise ConfigError(f"{name} must be >= {minimum}, got {value}", field=name)
    return int(value)


def _check_samples(value: Any) -> int:
    n = _check_count(value, "samples", 1)
    if n > MAX_SAMPLES:
        raise ConfigError(
            f"samples must be <= {MAX_SAMPLES} (a finished sweep is assembled in memory, about 16 kB per "
            f"sample), got {n}; run a larger study as several sweeps with different --seed values",
            field="samples")
    return n


def _draws_from_seed(scenario: Scenario) -> bool:
    """True when a run of ``scenario`` draws random numbers from its seed (a random disturbance or current).

    It realises the disturbance and a zero-length current with the generators a run
    uses, and reports whether either generator moved.
    """
    from auvsim.simulation.closed_loop import random_streams

    streams = random_streams(0)
    before = [rng.bit_generator.state for rng in streams]
    scenario.disturbance.realize(streams[0])
    scenario.current.realize(streams[1], 0.0)
    return [rng.bit_generator.state for rng in streams] != before


def metric_names(actuated: tuple[str, ...]) -> list[str]:
    """Names of the metrics of a 4-DOF run with the split ``actuated``, in :func:`compute_metrics` order."""
    zeros = np.zeros((2, 4))
    return list(compute_metrics(np.array([0.0, 1.0]), zeros, zeros, zeros, zeros, actuated))


def sample_seed(seed: int, index: int) -> int:
    """The scenario seed of sample ``index`` of a sweep with seed ``seed``: a 63-bit integer.

    It is the first word of ``numpy.random.SeedSequence([seed, index])``, shifted
    right by one bit so that it fits a signed 64-bit Parquet column.
    """
    word = np.random.SeedSequence([seed, index]).generate_state(1, np.uint64)[0]
    return int(word >> np.uint64(1))


# -- the study ------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Study:
    """A Monte Carlo or parameter study of one scenario.

    Attributes
    ----------
    scenario : Scenario or Scenario6
        The nominal scenario (after ``--set``); a 6-DOF one varies the names of
        :func:`auvsim.sweep.six_dof.sweep_parameters6`.
    variations : tuple of Variation
        What is drawn, in this order, for every sample; also accepts
        ``"NAME=DIST"`` strings or a ``{NAME: DIST}`` mapping.  Each name at
        most once.  Empty only when the scenario has a random disturbance or
        current (the samples then differ in their seed alone); otherwise
        every sample would be the same run, which is refused.
    samples : int
        1 <= N <= :data:`MAX_SAMPLES`.
    seed : int
        S >= 0.  Sample ``i`` draws from ``numpy.random.default_rng([S, i])``
        and runs with scenario seed :func:`sample_seed` ``(S, i)``.
    """

    scenario: Any
    variations: tuple[Variation, ...] = ()
    samples: int = 1
    seed: int = 0
    _nominal: Mapping[str, float | None] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        from auvsim.simulation.scenario6 import Scenario6

        if not isinstance(self.scenario, (Scenario, Scenario6)):
            raise ConfigTypeError(f"scenario must be a Scenario or a Scenario6, got {type(self.scenario).__name__}",
                                  field="scenario")
        object.__setattr__(self, "samples", _check_samples(self.samples))
        object.__setattr__(self, "seed", _check_count(self.seed, "seed", 0))
        parameters = sweep_parameters6(self.scenario) if self.six_dof else sweep_parameters(self.scenario)
        variations = tuple(_resolve(v, parameters) for v in _coerce_variations(self.variations))
        names = [v.name for v in variations]
        if self.six_dof and any(n.startswith("current.velocity[") and n[-2] in "01" for n in names) and any(
                n in ("current.speed", "current.direction") for n in names):
            raise ConfigError("vary: current.speed or current.direction with current.velocity[0] or [1]: the polar "
                              "draw would override the component's (vary one form)", field="vary")
        repeated = sorted({n for n in names if names.count(n) > 1})
        if repeated:
            raise ConfigError(f"vary.{repeated[0]}: varied more than once", field=f"vary.{repeated[0]}")
        if not variations and (self.six_dof or not _draws_from_seed(self.scenario)):
            raise ConfigError(
                f"nothing is varied and scenario '{self.scenario.name}' has no random disturbance or current, "
                f"so every sample would be the same run: give --vary NAME=DIST", field="vary")
        object.__setattr__(self, "variations", variations)
        object.__setattr__(self, "_nominal", MappingProxyType(parameters))

    @property
    def six_dof(self) -> bool:
        """True for a study of a 6-DOF scenario."""
        return not isinstance(self.scenario, Scenario)

    def metric_names(self) -> list[str]:
        """The metric columns of a sample, in order."""
        if self.six_dof:
            return metric_names6(self.scenario)
        return metric_names(self.scenario.actuated)

    @property
    def names(self) -> tuple[str, ...]:
        """The varied names, in draw order (the columns of the drawn values)."""
        return tuple(v.name for v in self.variations)

    def nominal(self, name: str) -> float | None:
        """Nominal value of a variable name (see :func:`sweep_parameters`)."""
        return self._nominal[_canonical_name(name)]

    # -- identity -------------------------------------------------------------------------
    def identity(self) -> dict[str, Any]:
        """Plain JSON data that defines the results: scenario, variations, N, S."""
        return {
            "format": IDENTITY_FORMAT,
            "scenario": (scenario6_identity(self.scenario) if self.six_dof
                         else json.loads(json.dumps(scenario_to_dict(self.scenario)))),
            "vary": [str(v) for v in self.variations],
            "samples": self.samples,
            "seed": self.seed,
        }

    def fingerprint(self) -> str:
        """SHA-256 (hex) of the canonical JSON of :meth:`identity`."""
        text = json.dumps(self.identity(), sort_keys=True, separators=(",", ":"))
        return hashlib.sha256(text.encode("utf-8")).hexdigest()

    @classmethod
    def from_identity(cls, data: Mapping[str, Any]) -> "Study":
        """Rebuild a study from :meth:`identity` (this is how workers get it)."""
        check_keys(data, ("format", "scenario", "vary", "samples", "seed"), "sweep identity",
                   required=("format", "scenario", "vary", "samples", "seed"))
        if data["format"] != IDENTITY_FORMAT:
            raise ConfigError(f"sweep identity format {data['format']!r} is not {IDENTITY_FORMAT}",
                              field="format")
        if isinstance(data["scenario"], Mapping) and data["scenario"].get("dof") == 6:
            scenario = scenario6_from_identity(data["scenario"])
        else:
            scenario = scenario_from_dict(data["scenario"], source="sweep identity")
        return cls(scenario, tuple(data["vary"]), data["samples"], data["seed"])

    # -- samples --------------------------------------------------------------------------
    def sample_seed(self, index: int) -> int:
        """Scenario seed of sample ``index``."""
        return sample_seed(self.seed, index)

    def draws(self, index: int) -> dict[str, float]:
        """The drawn values of sample ``index``, in the order of :attr:`variations`."""
        rng = np.random.default_rng([self.seed, index])
        return {v.name: v.distribution.draw(rng, self._nominal[v.name]) for v in self.variations}

    def sample_scenario(self, index: int, draws: Mapping[str, float] | None = None) -> Scenario:
        """The scenario of sample ``index`` (``draws`` defaults to :meth:`draws`).

        Vehicle parameters change the plant only: the controller keeps the
        nominal model (``controller_vehicle`` is pinned to it).  Scenario keys go
        through :meth:`Scenario.with_settings`.

        Raises
        ------
        ValueError, TypeError
            When a drawn value is invalid (a negative mass...).
        """
        values = self.draws(index) if draws is None else draws
        if self.six_dof:  # no seed: a 6-DOF run draws nothing
            return sample_scenario6(self.scenario, values)
        plant: dict[str, float] = {}
        settings: dict[str, Any] = {}
        for name, value in values.items():
            match = _INDEXED.match(name)
            if name in VEHICLE_PARAMETERS:
                plant[name] = value
            elif match:
                base = match["base"]
                vector = settings.setdefault(base, self._vector(base))
                vector[int(match["index"])] = value
            else:
                settings[name] = value
        s = self.scenario.with_settings(settings) if settings else self.scenario
        changes: dict[str, Any] = {"seed": self.sample_seed(index)}
        if plant:
            model = s.controller_vehicle if s.controller_vehicle is not None else s.vehicle
            changes.update(vehicle=s.vehicle.replace(**plant), controller_vehicle=model)
        return s.replace(**changes)

    def _vector(self, base: str) -> list[float]:
        """The nominal vector ``base`` (``disturbance.amplitude``) as a list."""
        out, i = [], 0
        while f"{base}[{i}]" in self._nominal:
            out.append(self._nominal[f"{base}[{i}]"])
            i += 1
        return out


# -- loading -----------------------------------------------------------------------------------------
def _by_name(variations: Iterable[Variation], where: str) -> dict[str, Variation]:
    """``{name: variation}`` keyed by the name it varies (``vehicle.m`` is ``m``); a name twice is an error."""
    out: dict[str, Variation] = {}
    for v in variations:
        key = _canonical_name(v.name)
        if key in out:
            raise ConfigError(f"vary.{key}: {where} gives it twice ({out[key]} and {v}); give each name once",
                              field=f"vary.{key}")
        out[key] = v
    return out


def _read_scenario_file(source: str | Scenario) -> tuple[Scenario, dict[str, Any]]:
    """The scenario and its ``[sweep]`` table (empty when absent)."""
    if isinstance(source, Scenario):
        return source, {}
    path = resolve_preset(source, "scenarios")
    data = read_toml(path)
    table = data.pop("sweep", {})
    try:
        check_keys(table, SWEEP_KEYS, "sweep")
    except ConfigError as exc:
        raise type(exc)(f"{source}: {exc}", field=exc.field) from None
    # A vehicle named by a relative path is read from the file's folder, as load_scenario does.
    return scenario_from_dict(data, source=str(source), base_dir=path.parent), dict(table)


def load_study(
    source: str | Scenario,
    *,
    settings: Mapping[str, Any] | list[str] = (),
    vary: Iterable[str | Variation] = (),
    samples: int | None = None,
    seed: int | None = None,
) -> tuple[Study, dict[str, Any]]:
    """Build a study from a scenario preset or file, its ``[sweep]`` table and options.

    Parameters
    ----------
    source : str or Scenario
        Preset name or TOML path; the file may hold a ``[sweep]`` table with
        ``samples``, ``seed``, ``vary`` (a ``{NAME = "DIST"}`` table or a list
        of ``"NAME=DIST"`` strings) and ``chunk_size``.
    settings : list of "key=value" or mapping
        ``--set`` changes of the scenario.
    vary : iterable of "NAME=DIST"
        Merged over the table's ``vary``: a name the table has (``vehicle.m``
        and ``m`` are one name) gets this distribution instead, in place; a
        new name is appended.  A name twice in ``vary``, or twice in the
        table, is an error.
    samples, seed : int, optional
        Override the table's values; ``samples`` is required somewhere, ``seed``
        defaults to 0.

    Returns
    -------
    (Study, dict)
        The study, and the table's remaining options (``chunk_size``).
    """
    from auvsim.simulation.scenario6 import Scenario6, is_scenario6, load_scenario6

    if isinstance(source, Scenario6) or is_scenario6(source):
        if isinstance(settings, Mapping):
            settings = [f"{k}={json.dumps(v)}" for k, v in settings.items()]
        scenario = source if isinstance(source, Scenario6) else load_scenario6(source, settings=list(settings))
        table: dict[str, Any] = {}
    else:
        scenario, table = _read_scenario_file(source)
        if settings:
            scenario = scenario.with_settings(settings)
    merged = _by_name(_coerce_variations(table.get("vary", ())), f"{source}: [sweep] vary")
    for key, v in _by_name(_coerce_variations(list(vary)), "--vary").items():
        merged[key] = v  # replaces the table's entry in place, or is appended
    n = samples if samples is not None else table.get("samples")
    if n is None:
        raise ConfigError("the number of samples is missing: give --samples N (or samples in [sweep])",
                          field="samples")
    s = seed if seed is not None else table.get("seed", 0)
    options = {k: table[k] for k in ("chunk_size",) if k in table}
    return Study(scenario, tuple(merged.values()), n, s), options
