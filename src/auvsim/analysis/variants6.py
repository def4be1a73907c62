"""Variants of one 6-DOF scenario run side by side (``auvsim compare``): the same scenario, other settings.

Each variant is a list of ``key=value`` settings applied over the scenario's own (and over settings
common to all); every variant is built before the first runs, so a bad one costs nothing.  A
variant that diverges is a row of the table with its message, not an error.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from auvsim.analysis.guidance6 import path_metrics
from auvsim.core.errors import ConfigError

__all__ = ["Variant", "run_variants", "MAX_VARIANTS", "split_variant"]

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
    """The settings of one variant: ``"guidance=ilos; guidance.kappa=0.5"`` is two."""
    if not isinstance(text, str):
        raise ConfigError(f"a variant is a text of settings, got {text!r}", field="variant")
    parts = [p.strip() for p in text.split(";") if p.strip()]
    if not parts:
        raise ConfigError("a variant needs at least one key=value setting", field="variant")
    return parts


def run_variants(scenario: str, variants: Sequence[str], settings: Sequence[str] = ()) -> list[Variant]:
    """Run 6-DOF ``scenario`` once per variant (module docstring); the variants in their order."""
    from auvsim.io.results6 import metrics6
    from auvsim.simulation.scenario6 import load_scenario6

    if isinstance(variants, str) or not 1 <= len(variants) <= MAX_VARIANTS:
        raise ConfigError(f"compare takes 1 to {MAX_VARIANTS} variants, got "
                          f"{len(variants) if not isinstance(variants, str) else variants!r}", field="variant")
    built = []
    for text in variants:
        parts = split_variant(text)
        built.append(("; ".join(parts), load_scenario6(scenario, settings=[*settings, *parts])))
    out = []
    for label, s in built:
        run = s.run()
        metrics = metrics6(run)
        if s.guidance is not None:
            metrics.update(path_metrics(run, s.guidance))
        out.append(Variant(label=label, scenario=s, run=run, metrics=metrics))
    return out
