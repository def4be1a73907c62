"""``auvsim simulate SCENARIO``: run one scenario and write its results.

Exit code 0 when the run completed and every file is written; 3 when it
diverged (the partial results are still written and the reason goes to
stderr); 4 when the results are written but a figure could not be drawn (each
failed figure is named on stderr and in summary.json; a diverged run still
exits 3); 2 for bad input, including an output directory that would be refused
or cannot be created (checked before the run starts).

The output directory is replaced whole when it is missing, empty or holds
only auvsim's own results (so the same command can be run again); one that
holds other files is refused unless ``--force``, which writes auvsim's files
into it beside the others.  Only argparse is imported at start-up; numpy and
the model load when the command runs, matplotlib only when the figures are
drawn.  Where it can (see :class:`auvsim.io.figures.FigureProcess`), a forked
helper process imports matplotlib while the run is simulated and draws the
figures while this process writes the time series.
"""

from __future__ import annotations

import argparse
import math
import re
import sys
from contextlib import ExitStack
from pathlib import Path

from auvsim.cli.scenarios import add_scenario_arguments, scenario_from_args

__all__ = ["add_parser", "run", "default_out_dir", "format_summary", "HEADLINE_METRICS"]

#: Metrics printed after a run: key, label, unit.
HEADLINE_METRICS = (
    ("final_position_error", "final position error", "m"),
    ("rmse_position", "RMSE position", "m"),
    ("steady_rmse_position", "steady RMSE position", "m"),
    ("settling_time", "settling time", "s"),
    ("control_energy", "control energy", "N^2 s"),
)


def add_parser(sub) -> argparse.ArgumentParser:
    """Register the ``simulate`` sub-command on ``sub`` (an argparse sub-parsers object)."""
    p = sub.add_parser(
        "simulate",
        help="run a scenario and write timeseries.csv, summary.json and figures",
        description=(
            "Run one scenario (a preset or a TOML file), print its headline metrics and write "
            "timeseries.csv, summary.json and five PNG figures to the output directory."
        ),
    )
    add_scenario_arguments(p)
    p.add_argument("--out", metavar="DIR", default=None,
                   help="output directory (default: results/<scenario name>)")
    p.add_argument("--force", action="store_true",
                   help="also write into an output directory that holds files auvsim did not write: "
                        "auvsim's files there are replaced, the others kept (without it such a directory "
                        "is refused; one holding only auvsim's results is replaced anyway)")
    p.add_argument("--no-figures", dest="figures", action="store_false", help="skip the PNG figures")
    p.add_argument("--quiet", action="store_true", help="print nothing on stdout and no progress bar")
    return p


def default_out_dir(name: str) -> Path:
    """``results/<name>``, with characters outside ``[A-Za-z0-9._-]`` replaced by ``_``."""
    safe = re.sub(r"[^A-Za-z0-9._-]", "_", name).strip(".") or "scenario"
    return Path("results") / safe


def _format_value(value: float, unit: str) -> str:
    """``"0.2566 m"``; NaN (a settling time that was never reached) reads ``"not reached"``."""
    return "not reached" if math.isnan(value) else f"{value:.4g} {unit}"


def format_summary(result, out_dir: Path, n_files: int) -> str:
    """The short block printed after a run: status, headline metrics, output directory."""
    lines = [f"{result.scenario.name}: {result.status} ({result.message})"]
    width = max(len(label) for _, label, _ in HEADLINE_METRICS)
    for key, label, unit in HEADLINE_METRICS:
        if key in result.metrics:
            lines.append(f"  {label:<{width}}  {_format_value(result.metrics[key], unit)}")
    lines.append(f"results: {out_dir} ({n_files} files)")
    return "\n".join(lines)


def _cli_wording(exc):
    """An :class:`~auvsim.io.outdir.OutputDirectoryError` re-worded for the command line (``--force``)."""
    from auvsim.core.errors import ConfigError

    return ConfigError(exc.message("--force"), field=exc.field)


def run(args: argparse.Namespace) -> int:
    """Run the scenario, write the results, print the summary; return the exit code."""
    from auvsim.io.figures import FigureError, FigureProcess
    from auvsim.io.outdir import OutputDirectoryError, check_output_dir
    from auvsim.io.results import write_results
    from auvsim.io.progress import ProgressBar
    from auvsim.simulation.simulator import simulate
    from auvsim.cli import _check_out, run_outcome
    from auvsim.core.errors import ConfigError
    from auvsim.simulation.scenario6 import is_scenario6

    if is_scenario6(args.scenario):  # a 6-DOF scenario: its own runner and files
        from auvsim.cli.simulate6 import run6

        return run6(args, default_out_dir, _cli_wording)
    _check_out(args.out)
    try:
        scenario = scenario_from_args(args)
    except ConfigError as exc:
        if str(exc).startswith("unknown scenario '"):  # name the 6-DOF presets too
            from auvsim.core.errors import suggest
            from auvsim.simulation.scenario6 import scenario6_presets
            from auvsim.simulation.scenario_file import scenario_presets

            four, six = scenario_presets(), scenario6_presets()
            raise ConfigError(f"unknown scenario '{args.scenario}'{suggest(str(args.scenario), four + six)}; "
                              f"presets: {', '.join(four)}; 6-DOF: {', '.join(six)}", field="scenario") from None
        raise
    out_dir = Path(args.out) if args.out is not None else default_out_dir(scenario.name)
    try:
        check_output_dir(out_dir, force=args.force)
    except OutputDirectoryError as exc:
        raise _cli_wording(exc) from None
    for warning in scenario.warnings():
        print(f"auvsim: warning: {warning}", file=sys.stderr)
    failures: dict[str, str] = {}
    with ExitStack() as stack:
        # Fork the figure helper now: it imports matplotlib while this process simulates.
        helper = (stack.enter_context(FigureProcess(scenario))
                  if args.figures and FigureProcess.available() else None)
        with ProgressBar(scenario.duration, unit="s", desc=scenario.name, enabled=not args.quiet) as bar:
            result = simulate(scenario, progress=bar)
        try:
            files = write_results(result, out_dir, force=args.force, figures=args.figures, parallel=helper)
        except OutputDirectoryError as exc:
            raise _cli_wording(exc) from None
        except FigureError as exc:
            files, failures = exc.files, exc.failures
    if not args.quiet:
        print(format_summary(result, out_dir, len(files)))
    return run_outcome(result.success, result.message, out_dir, failures)
