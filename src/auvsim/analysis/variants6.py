"""Variants of one 6-DOF scenario run side by side (``auvsim compare``): the same scenario, other settings.

Each variant is a list of ``key=value`` settings applied over the scenario's own (and over settings
common to all); every variant is built before the first runs, so a bad one costs nothing.  A
variant that diverges is a row of the table with its message, not an error.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from auvsim.analysis.metrics6 import scenario_metrics6
from auvsim.core.errors import ConfigError

__all__ = ["Variant", "build_variants", "run_variants", "MAX_VARIANTS", "split_variant"]

#: Most variants of one comparison.
MAX_VARIANTS = 16


@dataclass(frozen=True, eq=False)
class Variant:
    """One variant: its label (its settings), scenario, run and metrics."""

    label: str
    scenario: object
    run: object
    metrics: dict


def split_variant(text: str) -> list[str]:
    """The settings of one variant: ``"guidance=ilos; guidance.kappa=0.5"`` is two (so no value may hold a ``;``)."""
    if not isinstance(text, str):
        raise ConfigError(f"a variant is a text of settings, got {text!r}", field="variant")
    parts = [p.strip() for p in text.split(";") if p.strip()]
    if not parts:
        raise ConfigError("a variant needs at least one key=value setting", field="variant")
    return parts


def build_variants(scenario: str, variants: Sequence[str], settings: Sequence[str] = ()) -> list[tuple[str, object]]:
    """``(label, scenario)`` of each variant, every one built and its records bounded before any runs.

    Raises
    ------
    ConfigError
        A bad variant or setting, too many variants, or more recorded samples in all than
        :data:`~auvsim.simulation.six_dof.MAX_BATCH_RECORDS6` (every run is kept for the table and figure).
    """
    from auvsim.simulation.scenario6 import load_scenario6
    from auvsim.simulation.six_dof import MAX_BATCH_RECORDS6

    if isinstance(variants, str) or not 1 <= len(variants) <= MAX_VARIANTS:
        raise ConfigError(f"compare takes 1 to {MAX_VARIANTS} variants, got "
                          f"{len(variants) if not isinstance(variants, str) else variants!r}", field="variant")
    built = []
    for text in variants:
        parts = split_variant(text)
        built.append(("; ".join(parts), load_scenario6(scenario, settings=[*settings, *parts])))
    rows = sum(round(s.duration / s.dt) // s.record_every + 2 for _, s in built)
    if rows > MAX_BATCH_RECORDS6:
        raise ConfigError(f"the variants record {rows} samples in all; at most {MAX_BATCH_RECORDS6:g} (raise "
                          "record_every with --with, or compare fewer)", field="record_every")
    return built


def run_variants(scenario: str, variants: Sequence[str], settings: Sequence[str] = (),
                 built: list | None = None) -> list[Variant]:
    """Run 6-DOF ``scenario`` once per variant (module docstring); the variants in their order.

    ``built`` is what :func:`build_variants` gave for these arguments, when it was called already.
    """
    built = build_variants(scenario, variants, settings) if built is None else built
    out = []
    for label, s in built:
        run = s.run()
        out.append(Variant(label=label, scenario=s, run=run, metrics=scenario_metrics6(run, s)))
    return out
