"""``auvsim compare SCENARIO --set A --set B ...``: variants of one 6-DOF scenario side by side.

Each ``--set`` is one variant (several settings of one variant are separated by ``;``);
``--with`` settings apply to every variant.  Prints one row of metrics per variant and writes
``variants.csv`` and ``variants.png`` (the tracks overlaid, and their cross-track errors) to
``--out``.  Exit code 0, 3 when a variant diverged (every row is written), 2 for bad input.
"""

from __future__ import annotations

import argparse

__all__ = ["add_parser", "run", "COLUMNS"]

#: The metrics printed, when the variants have them (all are in variants.csv).
COLUMNS = ("cross_track_rmse", "cross_track_max", "cross_track_steady", "vertical_track_max", "waypoints_reached",
           "mission_time", "max_force_shortfall")


def add_parser(sub) -> argparse.ArgumentParser:
    """Register the ``compare`` sub-command."""
    p = sub.add_parser(
        "compare", help="run variants of one 6-DOF scenario side by side (e.g. --set guidance=los --set guidance=alos)",
        description=("Run a 6-DOF scenario once per --set variant and compare them in one table and one "
                     "overlaid figure (docs/guidance.md)."))
    p.add_argument("scenario", metavar="SCENARIO", help="a 6-DOF scenario preset or file (remus-line-los)")
    p.add_argument("--set", dest="variants", action="append", metavar="KEY=VALUE[;KEY=VALUE]", required=True,
                   help="one variant: its settings, separated by ';' (repeat for each variant)")
    p.add_argument("--with", dest="settings", action="append", default=[], metavar="KEY=VALUE",
                   help="a setting of every variant (repeatable)")
    p.add_argument("--out", default=None, help="output directory (default: compare-SCENARIO)")
    p.add_argument("--force", action="store_true", help="write into a directory that holds other files")
    p.add_argument("--no-figures", action="store_true", help="skip variants.png")
    return p


def run(args: argparse.Namespace) -> int:
    """Run the variants, print the table, write the files; return the exit code."""
    from pathlib import Path

    from auvsim.analysis.variants6 import build_variants, run_variants
    from auvsim.cli import EXIT_DIVERGED, EXIT_OK, _check_out
    from auvsim.core.errors import ConfigError
    from auvsim.io.comparison import prepare_flat_directory
    from auvsim.io.variants6 import VARIANT_FILES, write_variants
    from auvsim.simulation.scenario6 import is_scenario6

    _check_out(args.out)
    if not is_scenario6(args.scenario):
        raise ConfigError(f"compare runs 6-DOF scenarios; '{args.scenario}' is not one (auvsim scenarios lists "
                          "them)", field="scenario")
    built = build_variants(args.scenario, args.variants, args.settings)  # every variant checked before any runs
    out = Path(args.out) if args.out is not None else Path(f"compare-{built[0][1].name}")
    prepare_flat_directory(out, VARIANT_FILES, force=args.force)  # a refused folder costs no run
    variants = run_variants(args.scenario, args.variants, args.settings, built=built)
    written = write_variants(variants, out, force=args.force, figure=not args.no_figures)
    columns = [c for c in COLUMNS if any(c in v.metrics for v in variants)]
    width = max(len("variant"), *(len(v.label) for v in variants))
    print(f"{variants[0].scenario.name}: {len(variants)} variants")
    print("  " + "variant".ljust(width) + "".join(c.rjust(20) for c in columns))
    for v in variants:
        print("  " + v.label.ljust(width) + "".join(f"{v.metrics.get(c, float('nan')):20.4g}" for c in columns)
              + ("" if v.run.success else f"   ({v.run.message})"))
    print(f"wrote {', '.join(str(p) for p in written)}")
    return EXIT_OK if all(v.run.success for v in variants) else EXIT_DIVERGED
