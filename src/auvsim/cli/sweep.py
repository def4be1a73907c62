"""``auvsim sweep SCENARIO --samples N --vary NAME=DIST ...``: a Monte Carlo or parameter study.

Runs N samples of a scenario with the ``--vary`` quantities drawn per sample,
on a local Dask cluster (default), an existing one (``--scheduler``) or
in-process (``--workers 1``), into ``--out DIR``: ``samples.parquet``,
``paths.parquet``, ``summary.json`` and ``sweep.png`` (see docs/sweeps.md).

Exit codes: 0 when every sample has a row (diverged and error samples are
rows too), 1 when the sweep could not finish (some chunks failed on every
retry, or the cluster had no worker for 30 s; rerun to finish), 2 for bad
input, 130 when interrupted (rerun the same command to resume).  A part file
that cannot be used (unreadable, or of another study) is renamed
``*.rejected``, reported on stderr, and its samples are computed again.
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

from auvsim.io.progress import ProgressBar, format_duration
from auvsim.cli.scenarios import add_scenario_arguments

__all__ = ["add_parser", "run", "SampleProgress"]

_BAR_WIDTH = 24


def add_parser(sub) -> argparse.ArgumentParser:
    """Register the ``sweep`` sub-command on ``sub`` (an argparse sub-parsers object)."""
    p = sub.add_parser(
        "sweep",
        help="Monte Carlo / parameter study of a scenario on Dask (resumable)",
        description=(
            "Run N samples of a scenario with the --vary quantities drawn per sample and write "
            "samples.parquet (one row per sample), paths.parquet, summary.json and sweep.png to DIR. "
            "Rerunning the same command after an interruption computes only the missing samples."
        ),
    )
    add_scenario_arguments(p)
    p.add_argument("--samples", type=int, metavar="N",
                   help="number of samples, at most 1000000 (or samples in [sweep])")
    p.add_argument("--vary", action="append", default=[], metavar="NAME=DIST",
                   help="a vehicle parameter (perturbs the plant only: m, X_u, ...) or a numeric scenario "
                        "key (current.speed, x0.psi, disturbance.amplitude[0], ...) and its distribution "
                        "uniform:LOW:HIGH or normal:MEAN:STD; with %% the numbers are offsets relative "
                        "to the nominal value (m=uniform:-10%%:10%%); repeatable, each NAME once; "
                        "replaces the [sweep] table's entry of the same NAME")
    p.add_argument("--seed", type=int, metavar="S", default=None,
                   help="study seed; sample i draws from a generator seeded by (S, i) (default 0)")
    p.add_argument("--out", metavar="DIR", default=None,
                   help="output directory (default: results/<scenario name>-sweep)")
    engine = p.add_mutually_exclusive_group()
    engine.add_argument("--workers", type=int, metavar="K", default=None,
                        help="local Dask worker processes (default: one per CPU); 1 runs in-process")
    engine.add_argument("--scheduler", metavar="ADDRESS", default=None,
                        help="run on an existing Dask cluster, e.g. tcp://HOST:8786")
    p.add_argument("--chunk-size", type=int, metavar="C", default=None,
                   help="samples per task and per committed part file (does not change the results)")
    p.add_argument("--fresh", action="store_true", help="discard an earlier, different sweep in DIR")
    p.add_argument("--no-figures", dest="figures", action="store_false", help="skip sweep.png")
    p.add_argument("--quiet", action="store_true", help="print nothing on stdout and no progress bar")
    return p


class SampleProgress(ProgressBar):
    """Progress of a sweep: samples done of N, samples per second and ETA, on stderr.

    Call :meth:`update` as ``update(done, total)`` (``run_sweep``'s progress
    callback); the first call gives the count already saved by an earlier run,
    so that the rate and the ETA cover this run only.  Other arguments are
    those of :class:`auvsim.io.progress.ProgressBar`.
    """

    def __init__(self, samples: int, **kwargs) -> None:
        super().__init__(samples, unit="samples", use_tqdm=False, **kwargs)
        self.start_done: int | None = None

    def update(self, done: int, total: int) -> None:
        """Record that ``done`` of ``total`` samples are saved."""
        if self.start_done is None:
            self.start_done = done
        self(done / total)

    def format(self, fraction: float, elapsed: float) -> str:
        """``"name: 120/1000 samples |###   | 41.2 samples/s, ETA 0:21"``."""
        done = int(round(fraction * self.total))
        rate = (done - (self.start_done or 0)) / elapsed if elapsed > 0 else math.nan
        eta = (self.total - done) / rate if rate > 0 else math.nan
        filled = int(round(fraction * _BAR_WIDTH))
        rate_text = f"{rate:.3g}" if math.isfinite(rate) else "?"
        head = f"{self.desc}: " if self.desc else ""
        return (f"{head}{done}/{int(self.total)} samples |{'#' * filled}{' ' * (_BAR_WIDTH - filled)}| "
                f"{rate_text} samples/s, ETA {format_duration(eta)}")


def _summary_lines(outcome, study) -> list[str]:
    counts = outcome.summary["status"]
    lines = [f"{study.scenario.name}: {study.samples} samples ({counts['ok']} ok, {counts['diverged']} "
             f"diverged, {counts['error']} error); {outcome.computed} run now, {outcome.reused} resumed"]
    for name in ("rmse_position", "final_position_error", "settling_time", "control_energy"):
        q = outcome.summary["metrics"].get(name)
        if q and q["n"]:
            lines.append(f"  {name:<22} 5 % {q['q05']:.4g}  50 % {q['q50']:.4g}  95 % {q['q95']:.4g}")
    if outcome.rejected:
        lines.append(f"  {len(outcome.rejected)} part file(s) set aside as *.rejected and computed again")
    lines.append(f"results: {outcome.directory} ({len(outcome.files)} files)")
    return lines


def _warn(line: str) -> None:
    print(f"auvsim: warning: {line}", file=sys.stderr)


def run(args: argparse.Namespace) -> int:
    """Run or resume the sweep; return the exit code."""
    from auvsim.core.errors import ConfigError
    from auvsim.sweep import IncompleteSweep, load_study, run_sweep
    from auvsim.sweep.store import saved_count
    from auvsim.cli import EXIT_INTERRUPTED, EXIT_OK, EXIT_WARN, _check_out, in_flags
    from auvsim.cli.simulate import default_out_dir

    _check_out(args.out)
    # Values given by flags are named by their flags; those of the [sweep] table keep their keys.
    given = {"samples": args.samples, "seed": args.seed, "chunk_size": args.chunk_size, "workers": args.workers}
    flags = {key: "--" + key.replace("_", "-") for key, value in given.items() if value is not None}
    try:
        study, options = load_study(args.scenario, settings=args.settings, vary=args.vary,
                                    samples=args.samples, seed=args.seed)
    except ConfigError as exc:
        raise in_flags(exc, flags) from None
    out = Path(args.out) if args.out is not None else default_out_dir(f"{study.scenario.name}-sweep")
    chunk_size = args.chunk_size if args.chunk_size is not None else options.get("chunk_size")
    for warning in (study.scenario.warnings() if not study.six_dof else ()):
        _warn(warning)
    try:
        with SampleProgress(study.samples, desc=study.scenario.name, enabled=not args.quiet) as bar:
            outcome = run_sweep(study, out, workers=args.workers, scheduler=args.scheduler,
                                chunk_size=chunk_size, fresh=args.fresh, figures=args.figures,
                                progress=bar.update, warn=_warn)
    except ConfigError as exc:
        raise in_flags(exc, flags) from None
    except KeyboardInterrupt:
        saved = saved_count(out) if out.is_dir() else 0
        print(f"auvsim: interrupted: {saved} of {study.samples} samples are saved in {out}; "
              "run the same command again to resume", file=sys.stderr)
        return EXIT_INTERRUPTED
    except IncompleteSweep as exc:
        print(f"auvsim: error: {exc}", file=sys.stderr)
        return EXIT_WARN
    if not args.quiet:
        print("\n".join(_summary_lines(outcome, study)))
    return EXIT_OK
