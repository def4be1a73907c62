"""``auvsim scenarios``: the shipped scenario presets and their descriptions.

Also the helpers that every scenario-taking command shares: the ``SCENARIO``
and ``--set`` arguments and the loading of a scenario from them.
"""

from __future__ import annotations

import argparse

__all__ = ["add_parser", "run", "add_scenario_arguments", "scenario_from_args"]


def add_scenario_arguments(p: argparse.ArgumentParser) -> None:
    """Add the positional ``SCENARIO`` and the repeatable ``--set KEY=VALUE`` to ``p``."""
    p.add_argument("scenario", metavar="SCENARIO",
                   help="scenario preset name (see `auvsim scenarios`) or path to a TOML file")
    p.add_argument("--set", dest="settings", action="append", default=[], metavar="KEY=VALUE",
                   help="change a scenario field; the value is read as TOML, plain words as strings "
                        "(e.g. duration=100, controller.kp=2, x0.psi=0.1, controller=sliding-mode); repeatable")


def scenario_from_args(args: argparse.Namespace):
    """The scenario named by ``args.scenario`` with ``args.settings`` applied (Scenario.with_settings)."""
    from auvsim.core.errors import ConfigError
    from auvsim.simulation.scenario6 import is_scenario6
    from auvsim.simulation.scenario_file import load_scenario

    if is_scenario6(args.scenario):
        raise ConfigError(f"'{args.scenario}' is a 6-DOF scenario: `auvsim {getattr(args, 'command', '...')}` takes "
                          "4-DOF ones (auvsim simulate, show and compare-models take 6-DOF scenarios)",
                          field="scenario")
    scenario = load_scenario(args.scenario)
    return scenario.with_settings(args.settings) if args.settings else scenario


def add_parser(sub) -> argparse.ArgumentParser:
    """Register the ``scenarios`` sub-command on ``sub`` (an argparse sub-parsers object)."""
    return sub.add_parser(
        "scenarios",
        help="list the shipped scenario presets",
        description="List the scenario presets shipped with auvsim (4-DOF, then 6-DOF), with their descriptions.",
    )


def run(args: argparse.Namespace) -> int:
    """Print one line per preset: name and description."""
    from auvsim.simulation.scenario_file import load_scenario, scenario_presets
    from auvsim.cli import EXIT_OK

    from auvsim.simulation.scenario6 import load_scenario6, scenario6_presets

    names, names6 = scenario_presets(), scenario6_presets()
    width = max((len(n) for n in names + names6), default=0)
    for name in names:
        print(f"{name:<{width}}  {load_scenario(name).description}".rstrip())
    for name in names6:
        print(f"{name:<{width}}  {load_scenario6(name).description}".rstrip())
    return EXIT_OK
