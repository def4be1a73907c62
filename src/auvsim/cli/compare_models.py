"""``auvsim compare-models VEHICLE|SCENARIO``: the 6-DOF model against its 4-DOF truncation, same closed loop.

Prints, for each manoeuvre, the largest drift of position, heading, speeds and the 6-DOF roll and
pitch, and writes ``comparison.csv`` and ``comparison.png`` to ``--out``.  Exit code 0, 3 when a run
diverged and stopped early (its data are written), 2 for bad input.
"""

from __future__ import annotations

import argparse

__all__ = ["add_parser", "run"]


def add_parser(sub) -> argparse.ArgumentParser:
    """Register the ``compare-models`` sub-command."""
    p = sub.add_parser(
        "compare-models",
        help="run a 6-DOF vehicle and its 4-DOF truncation through the same manoeuvres and report the drift",
        description=("Run the 6-DOF model and its truncation (roll and pitch held at zero) through a straight "
                     "run, a steady turn and a depth change under the same closed loop, and report how far "
                     "their positions, headings and speeds drift apart (docs/six_dof.md)."),
    )
    p.add_argument("vehicle", metavar="VEHICLE|SCENARIO",
                   help="a 6-DOF vehicle (remus100), run through the manoeuvres, or a 6-DOF scenario (remus-turn)")
    p.add_argument("--manoeuvre", action="append", metavar="NAME",
                   help="for a vehicle: straight, turn or depth (repeat for several; default: all three)")
    p.add_argument("--duration", type=float, default=120.0, help="length of each run [s] (default 120)")
    p.add_argument("--speed", type=float, default=1.5, help="surge speed [m/s] (default 1.5)")
    p.add_argument("--turn-rate", type=float, default=0.05, help="heading rate of the turn [rad/s] (default 0.05)")
    p.add_argument("--depth-change", type=float, default=10.0, help="depth step [m] (default 10)")
    p.add_argument("--out", default=None, help="output directory (default: compare-VEHICLE)")
    p.add_argument("--force", action="store_true", help="write into a directory that holds other files")
    p.add_argument("--no-figures", action="store_true", help="skip comparison.png")
    return p


def run(args: argparse.Namespace) -> int:
    """Run the comparisons, print the table, write the files; return the exit code."""
    from auvsim.analysis.compare_models import MANOEUVRES, compare_models
    from auvsim.cli import _check_out, in_flags
    from auvsim.core.errors import ConfigError, unknown_name
    from auvsim.simulation.scenario6 import is_scenario6, load_scenario6
    from auvsim.vehicles.body6 import load_vehicle6

    _check_out(args.out)
    if is_scenario6(args.vehicle):  # one 6-DOF scenario, with its own autopilot and current
        given = [flag for flag, value, default in (("--manoeuvre", args.manoeuvre, None),
                                                   ("--duration", args.duration, 120.0), ("--speed", args.speed, 1.5),
                                                   ("--turn-rate", args.turn_rate, 0.05),
                                                   ("--depth-change", args.depth_change, 10.0)) if value != default]
        if given:
            raise ConfigError(f"{given[0]} is an option of a vehicle's manoeuvres; scenario '{args.vehicle}' sets its "
                              "own (use --set on auvsim simulate, or edit the scenario)", field="vehicle")
        scenario = load_scenario6(args.vehicle)
        runs = [compare_models(scenario)]
        return _report(args, runs, scenario.name, scenario.duration)
    vehicle = load_vehicle6(args.vehicle)
    names = args.manoeuvre or list(MANOEUVRES)
    for name in names:  # all of them before the first run
        if name not in MANOEUVRES:
            raise in_flags(unknown_name("manoeuvre", name, MANOEUVRES), {"manoeuvre": "--manoeuvre"})
    flags = {"duration": "--duration", "speed": "--speed", "turn_rate": "--turn-rate",
             "depth_change": "--depth-change"}
    try:
        runs = [compare_models(vehicle, manoeuvre=m, duration=args.duration, speed=args.speed,
                               turn_rate=args.turn_rate, depth_change=args.depth_change) for m in names]
    except ConfigError as exc:
        raise in_flags(exc, flags) from None
    return _report(args, runs, vehicle.name, args.duration)


def _report(args, runs, name: str, duration: float) -> int:
    """Write the files of ``runs``, print the table; the exit code."""
    from pathlib import Path

    from auvsim.analysis.compare_models import DRIFT_NAMES
    from auvsim.cli import EXIT_DIVERGED, EXIT_OK
    from auvsim.io.comparison import write_comparison

    out = Path(args.out) if args.out is not None else Path(f"compare-{name}")
    written = write_comparison(runs, out, force=args.force, figure=not args.no_figures)
    print(f"{name}: largest drift of the 4-DOF truncation from the 6-DOF model over {duration:g} s")
    print("  " + "manoeuvre".ljust(10) + " " + "".join(f"{k} [{u}]".rjust(14) for k, u in DRIFT_NAMES.items()))
    for r in runs:
        worst = r.worst()
        print("  " + r.manoeuvre.ljust(10) + " " + "".join(f"{worst[k]:14.4g}" for k in DRIFT_NAMES)
              + ("" if r.success else f"   ({r.message})"))
    print("the roll and pitch rates the paper's Eq. (5)-(8) imply along the truncated run, against the 6-DOF run's:")
    for r in runs:
        ps = r.paper_summary()
        print(f"  {r.manoeuvre.ljust(10)} defined at {100 * ps['defined_share']:.3g} % of the times; largest "
              f"|p| = {ps['paper_p_max']:.3g}, |q| = {ps['paper_q_max']:.3g} rad/s (6-DOF: {ps['p_max']:.3g}, "
              f"{ps['q_max']:.3g} rad/s)")
    print(f"wrote {', '.join(str(p) for p in written)}")
    return EXIT_OK if all(r.success for r in runs) else EXIT_DIVERGED
