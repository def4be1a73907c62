"""``auvsim check VEHICLE``: the consistency report of :func:`auvsim.analysis.check.check_vehicle`.

Exit code 0 (warnings are printed), 1 under ``--strict`` when any finding is a
warning, 2 for bad input.  Only argparse is imported at start-up; the model is
loaded when the command runs.
"""

from __future__ import annotations

import argparse

__all__ = ["add_parser", "run"]


def add_parser(sub) -> argparse.ArgumentParser:
    """Register the ``check`` sub-command on ``sub`` (an argparse sub-parsers object)."""
    p = sub.add_parser(
        "check",
        help="report the model properties the paper claims (Eq. 12-21) and open-loop eigenvalues",
        description=(
            "Check M = M^T > 0, M22 and M_bar for the actuated split, D(nu) > 0 over a velocity "
            "envelope (|u| <= 2 m/s, |v|, |w| <= 1 m/s, |r| <= 1 rad/s), C(nu) skew-symmetric, and "
            "the open-loop eigenvalues at rest and at a steady surge speed.  For a 6-DOF vehicle "
            "(remus100, or a file with dof = 6): M, C, damping power, static stability, net buoyancy "
            "and the open-loop eigenvalues at rest and at cruise."
        ),
    )
    p.add_argument("vehicle", metavar="VEHICLE",
                   help="vehicle preset name (vu2023, or the 6-DOF remus100) or path to a TOML file")
    p.add_argument("--json", action="store_true", help="print the report as JSON on stdout")
    p.add_argument("--strict", action="store_true", help="exit 1 when any finding is a warning")
    p.add_argument("--actuated", default="u,v", metavar="DOFS",
                   help="comma-separated actuated DOF among u, v, w, r (default: u,v)")
    p.add_argument("--surge-speed", type=float, default=None, metavar="U0",
                   help="surge speed of the second linearisation [m/s] (default: 1.0; 1.5 for a 6-DOF vehicle)")
    return p


def run(args: argparse.Namespace) -> int:
    """Print the report; return the exit code."""
    import json

    from auvsim.analysis.check import check_vehicle
    from auvsim.core.errors import ConfigError
    from auvsim.cli import EXIT_OK, EXIT_WARN, in_flags

    from auvsim.vehicles.body6 import is_vehicle6

    try:
        if is_vehicle6(args.vehicle):  # a 6-DOF vehicle has no actuated split to check
            from auvsim.analysis.check6 import check_vehicle6

            speed = 1.5 if args.surge_speed is None else args.surge_speed
            report = check_vehicle6(args.vehicle, surge_speed=speed)
        else:
            speed = 1.0 if args.surge_speed is None else args.surge_speed
            report = check_vehicle(args.vehicle, actuated=args.actuated, surge_speed=speed)
    except ConfigError as exc:
        if str(exc).startswith("unknown vehicle "):  # name the 6-DOF presets too
            from auvsim.core.errors import suggest
            from auvsim.vehicles import parameters
            from auvsim.vehicles.body6 import vehicle6_presets

            four, six = parameters.vehicle_presets(), vehicle6_presets()
            raise ConfigError(f"unknown vehicle '{args.vehicle}'{suggest(str(args.vehicle), four + six)}; presets: "
                              f"{', '.join(four)}; 6-DOF: {', '.join(six)}", field="vehicle") from None
        raise in_flags(exc, {"actuated": "--actuated", "surge_speed": "--surge-speed"}) from None
    if args.json:
        print(json.dumps(report.to_dict(), indent=2, allow_nan=False))
    else:
        print(report.format())
    return EXIT_WARN if args.strict and not report.ok else EXIT_OK
