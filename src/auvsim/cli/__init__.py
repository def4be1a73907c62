"""The ``auvsim`` command line.

Each sub-command lives in its own module that exposes ``add_parser(sub)`` and
``run(args) -> int``; :data:`COMMANDS` is the registry.

Error policy: auvsim's own errors (:func:`user_errors`: :class:`~auvsim.core.errors.ConfigError`
and its subclasses, :class:`~auvsim.core.errors.SingularMatrixError`) and
:class:`OSError` are the user's to fix: one line on stderr and exit code 2,
without a traceback (set ``AUVSIM_DEBUG=1`` to see it).  Any other exception is
a bug in auvsim: a short request for a report with the version and the
command, the traceback, and exit code 70 (``EX_SOFTWARE``).  Messages name
the command-line flags (``--force``, ``--surge-speed``), not the Python
keywords behind them (:func:`in_flags`).  NumPy's floating-point warnings
(overflow, invalid value) stay off stderr: a run on extreme values reports
its divergence instead.  SIGTERM is
handled like Ctrl-C (SIGINT): the command stops, removes what it had not
finished writing, and exits with 130.
"""

from __future__ import annotations

import argparse
import importlib
import os
import shlex
import signal
import sys
import threading
import traceback
import warnings
from contextlib import contextmanager

__all__ = ["main", "COMMANDS", "user_errors", "Terminated", "EXIT_OK", "EXIT_WARN", "EXIT_USAGE",
           "EXIT_DIVERGED", "EXIT_FIGURES", "EXIT_BUG", "EXIT_INTERRUPTED"]

#: Exit codes: success; warnings under --strict (or a sweep with failed chunks); bad input;
#: a diverged run (partial results written); results written but a figure could not be
#: drawn; a bug in auvsim (EX_SOFTWARE of sysexits.h); interrupted by Ctrl-C or SIGTERM.
EXIT_OK, EXIT_WARN, EXIT_USAGE, EXIT_DIVERGED, EXIT_FIGURES = 0, 1, 2, 3, 4
EXIT_BUG = 70
EXIT_INTERRUPTED = 130

#: Registry: sub-command name -> module (relative to this package).
COMMANDS: dict[str, str] = {
    "check": ".check",
    "simulate": ".simulate",
    "scenarios": ".scenarios",
    "show": ".show",
    "analyze": ".analyze",
    "sweep": ".sweep",
    "compare-models": ".compare_models",
    "compare": ".compare",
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


def user_errors() -> tuple[type[BaseException], ...]:
    """auvsim's own error types, plus :class:`OSError`: reported as one line with exit code 2.

    :class:`~auvsim.core.errors.ConfigError` covers its subclasses (``ConfigTypeError``,
    ``auvsim.io.outdir.OutputDirectoryError``); every other exception is a bug.
    """
    from auvsim.core.errors import ConfigError, SingularMatrixError

    return (ConfigError, SingularMatrixError, OSError)


def in_flags(exc: BaseException, flags: dict[str, str]) -> BaseException:
    """``exc`` worded for the command line: a message that starts with the Python name of a value
    given by a flag (``surge_speed must be finite``) starts with the flag instead (``--surge-speed
    must be finite``).  ``flags`` maps the error's ``field`` to the flag; other errors are unchanged."""
    field = getattr(exc, "field", None)
    flag = flags.get(field) if isinstance(field, str) else None
    text = str(exc)
    if flag is None or not text.startswith(field):
        return exc
    return type(exc)(flag + text[len(field):], field=field)


def run_outcome(success: bool, message: str, out_dir, failures: dict[str, str]) -> int:
    """Report a written run's figure failures and divergence on stderr; the exit code (0, 3 or 4)."""
    for name, reason in failures.items():
        print(f"auvsim: error: figure {name} could not be drawn: {reason}", file=sys.stderr)
    if not success:
        print(f"auvsim: run diverged: {message}; partial results in {out_dir}", file=sys.stderr)
        return EXIT_DIVERGED
    if failures:
        print(f"auvsim: the data is written to {out_dir}; {len(failures)} figure(s) missing "
              f"(see {out_dir / 'summary.json'})", file=sys.stderr)
        return EXIT_FIGURES
    return EXIT_OK


def _check_out(out: str | None) -> None:
    """Refuse ``--out ""``, which would silently mean the current directory (an unset variable)."""
    if out is not None and not out.strip():
        from auvsim.core.errors import ConfigError

        raise ConfigError(f"--out must name a directory, got {out!r}", field="out")


#: Floating-point warnings of NumPy (and of auvsim's own arithmetic) on extreme values: a diverging
#: run says it diverged, so these would only add lines to stderr.
_FLOAT_WARNINGS = r"(overflow|invalid value|divide by zero|underflow) encountered"


class Terminated(KeyboardInterrupt):
    """Raised in the main thread when the process receives SIGTERM.

    A :class:`KeyboardInterrupt`, so that every ``except KeyboardInterrupt``
    path (leave nothing half-written, tell how to resume) serves SIGTERM too.
    """


def _raise_terminated(signum, frame) -> None:
    raise Terminated()


@contextmanager
def _sigterm_as_interrupt():
    """Turn SIGTERM into :class:`Terminated` while the block runs (main thread only)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.signal(signal.SIGTERM, _raise_terminated)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


def _report_bug(exc: BaseException, argv: list[str]) -> None:
    """The message for an exception that is a bug in auvsim: what to report, then the traceback."""
    from auvsim import __version__

    print(f"auvsim: internal error: {type(exc).__name__}: {str(exc).strip() or '(no message)'}\n"
          f"This is a bug in auvsim {__version__}, not a problem with your input. Please report it with "
          f"this message, the command and the traceback below.\n"
          f"  command: auvsim {shlex.join(argv)}\n"
          f"  python {sys.version.split()[0]} on {sys.platform}", file=sys.stderr)
    traceback.print_exception(exc, file=sys.stderr)


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``auvsim`` console script; returns the exit code."""
    argv = list(sys.argv[1:] if argv is None else argv)
    parser = build_parser()
    args = parser.parse_args(argv)
    expected = user_errors()
    try:
        with _sigterm_as_interrupt(), warnings.catch_warnings():
            warnings.filterwarnings("ignore", message=_FLOAT_WARNINGS, category=RuntimeWarning)
            return int(args._run(args) or 0)
    except KeyboardInterrupt as exc:
        how = " by SIGTERM" if isinstance(exc, Terminated) else ""
        print(f"auvsim: interrupted{how}", file=sys.stderr)
        return EXIT_INTERRUPTED
    except expected as exc:
        if os.environ.get("AUVSIM_DEBUG"):
            raise
        message = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        print(f"auvsim: error: {message}", file=sys.stderr)
        return EXIT_USAGE
    except Exception as exc:  # noqa: BLE001 - anything else is a bug, and says so
        _report_bug(exc, argv)
        return EXIT_BUG


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
