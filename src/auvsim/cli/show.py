"""``auvsim show SCENARIO [--set KEY=VALUE ...]``: print a scenario as TOML.

The output is what :func:`auvsim.simulation.scenario_file.scenario_to_toml` writes; saved to a
file, it loads back (``auvsim simulate that.toml``) to the same scenario, so
``show`` with ``--set`` is also the way to write a new scenario file.
"""

from __future__ import annotations

import argparse

from auvsim.cli.scenarios import add_scenario_arguments, scenario_from_args

__all__ = ["add_parser", "run"]


def add_parser(sub) -> argparse.ArgumentParser:
    """Register the ``show`` sub-command on ``sub`` (an argparse sub-parsers object)."""
    p = sub.add_parser(
        "show",
        help="print a scenario (with --set changes applied) as TOML",
        description="Print the full scenario as a TOML file that `auvsim simulate` reads back unchanged.",
    )
    add_scenario_arguments(p)
    return p


def run(args: argparse.Namespace) -> int:
    """Print the scenario's TOML; return the exit code."""
    from auvsim.simulation.scenario6 import is_scenario6, load_scenario6, scenario6_to_toml
    from auvsim.simulation.scenario_file import scenario_to_toml
    from auvsim.cli import EXIT_OK

    if is_scenario6(args.scenario):  # a 6-DOF scenario, its vehicle inline
        print(scenario6_to_toml(load_scenario6(args.scenario, settings=args.settings or ())), end="")
        return EXIT_OK
    print(scenario_to_toml(scenario_from_args(args)), end="")
    return EXIT_OK
