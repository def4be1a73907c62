"""The ``auvsim`` command line.

Each sub-command lives in its own module that exposes ``add_parser(sub)`` and
``run(args) -> int``; :data:`COMMANDS` is the registry.  User errors
(:class:`ValueError`, :class:`TypeError`, :class:`OSError`) become one line
on stderr and exit code 2, without a traceback; set ``AUVSIM_DEBUG=1`` to see
the traceback instead.
"""

from __future__ import annotations

import argparse
import importlib
import os
import sys

__all__ = ["main", "COMMANDS", "EXIT_OK", "EXIT_WARN", "EXIT_USAGE", "EXIT_DIVERGED"]

EXIT_OK, EXIT_WARN, EXIT_USAGE, EXIT_DIVERGED = 0, 1, 2, 3

#: Registry: sub-command name -> module (relative to this package).
COMMANDS: dict[str, str] = {
    "check": ".check",
    "simulate": ".simulate",
    "scenarios": ".scenarios",
    "show": ".show",
    "analyze": ".analyze",
    "sweep": ".sweep",
}


class _Parser(argparse.ArgumentParser):
    """argparse that reports usage errors as one line with exit code 2."""

    def error(self, message: str) -> None:  # noqa: D102
        self.exit(EXIT_USAGE, f"auvsim: error: {message}\n")


def build_parser() -> argparse.ArgumentParser:
    """The top-level parser with every registered sub-command."""
    from auvsim import __version__

    parser = _Parser(prog="auvsim", description="Simulate and analyse underactuated AUVs.")
    parser.add_argument("--version", action="version", version=f"auvsim {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    sub.required = True
    for name, module in COMMANDS.items():
        mod = importlib.import_module(module, __name__)
        p = mod.add_parser(sub)
        p.set_defaults(_run=mod.run)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``auvsim`` console script; returns the exit code."""
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args._run(args) or 0)
    except KeyboardInterrupt:
        print("auvsim: interrupted", file=sys.stderr)
        return 130
    except (ValueError, TypeError, OSError) as exc:
        if os.environ.get("AUVSIM_DEBUG"):
            raise
        message = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        print(f"auvsim: error: {message}", file=sys.stderr)
        return EXIT_USAGE


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
