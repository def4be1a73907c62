"""``auvsim simulate`` for a 6-DOF scenario (a ``dof = 6`` file or a preset such as ``remus-turn``).

Called by :mod:`auvsim.cli.simulate` when the scenario is a 6-DOF one: runs it, writes
``timeseries.csv``, ``summary.json`` and its figures, prints a summary.  Exit codes as for a 4-DOF
run: 0, 2 for bad input, 3 when the run diverged (its partial data are written), 4 when a figure
could not be drawn (the data are written).  The run is one compiled call, so Ctrl-C takes effect
when it returns (a second or so for the presets).
"""

from __future__ import annotations

import argparse
from pathlib import Path

__all__ = ["run6"]


def run6(args: argparse.Namespace, default_out_dir, cli_wording) -> int:
    """Run the 6-DOF scenario of ``args``; return the exit code.

    ``default_out_dir(name)`` and ``cli_wording(exc)`` are :mod:`auvsim.cli.simulate`'s, passed in so
    that the two modules do not import each other.
    """
    from auvsim.cli import _check_out, run_outcome
    from auvsim.io.figures import FigureError
    from auvsim.io.outdir import OutputDirectoryError, check_output_dir
    from auvsim.io.results6 import metrics6, write_results6
    from auvsim.simulation.scenario6 import load_scenario6

    _check_out(args.out)
    scenario = load_scenario6(args.scenario, settings=args.settings or ())
    out_dir = Path(args.out) if args.out is not None else default_out_dir(scenario.name)
    try:
        check_output_dir(out_dir, force=args.force)
    except OutputDirectoryError as exc:
        raise cli_wording(exc) from None
    run = scenario.run()  # one compiled call: Ctrl-C is seen when it returns
    failures: dict[str, str] = {}
    try:
        files = write_results6(run, scenario, out_dir, force=args.force, figures=args.figures)
    except OutputDirectoryError as exc:  # the directory changed during the run
        raise cli_wording(exc) from None
    except FigureError as exc:
        files, failures = exc.files, exc.failures
    if not args.quiet:
        m = metrics6(run)
        print(f"{scenario.name}: {scenario.vehicle.name}, 6-DOF, {run.t[-1]:g} s on the {run.path} path: {run.message}")
        print(f"  final position   ({m['final_x']:.4g}, {m['final_y']:.4g}, {m['final_z']:.4g}) m")
        print(f"  final speed      {m['final_speed']:.4g} m/s, yaw rate {m['final_r']:.4g} rad/s")
        print(f"  largest roll     {m['max_abs_roll']:.4g} rad, pitch {m['max_abs_pitch']:.4g} rad")
        if scenario.guidance is not None:
            from auvsim.analysis.guidance6 import path_metrics

            g = path_metrics(run, scenario.guidance)
            print(f"  cross-track      RMS {g['cross_track_rmse']:.4g} m, largest {g['cross_track_max']:.4g} m, "
                  f"steady {g['cross_track_steady']:.4g} m ({scenario.guidance.guidance.upper()})")
            if g["waypoints"] > 0:  # a circle has none
                print(f"  waypoints        {g['waypoints_reached']:.0f} of {g['waypoints']:.0f} reached"
                      + (f" in {g['mission_time']:.6g} s" if g["mission_time"] == g["mission_time"] else ""))
        print(f"results: {out_dir} ({len(files)} files)")
    return run_outcome(run.success, run.message, out_dir, failures)
