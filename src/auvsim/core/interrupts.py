"""Interrupts as data: what the command's signal handler records, and where long loops look at it.

A KeyboardInterrupt raised at an arbitrary bytecode can land inside a library's own machinery (a
Dask client waiting on its event loop, say) and be dropped there or leave it hung.  So the
``auvsim`` command records SIGINT and SIGTERM in an :class:`Interrupt`.  Outside a
:meth:`Interrupt.deferring` block the handler raises at once, as Python's default handler does;
inside one it only records the signal, and the loop that deferred it raises from a place of its own
choosing (:meth:`Interrupt.check`).  A second signal while deferred raises at once.
"""

from __future__ import annotations

import signal
import threading
from collections.abc import Iterator
from contextlib import contextmanager

__all__ = ["Interrupt", "Terminated"]


class Terminated(KeyboardInterrupt):
    """Raised in the main thread when the process receives SIGTERM.

    A :class:`KeyboardInterrupt`, so that every ``except KeyboardInterrupt``
    path (leave nothing half-written, tell how to resume) serves SIGTERM too.
    """


class Interrupt:
    """The signals a command received (:meth:`record`), checked by the loops that defer them."""

    def __init__(self) -> None:
        self._seen = threading.Event()
        self._signal: int | None = None
        self._deferred = 0

    def is_set(self) -> bool:
        """True once a signal arrived."""
        return self._seen.is_set()

    def _exception(self) -> KeyboardInterrupt:
        return Terminated() if self._signal == signal.SIGTERM else KeyboardInterrupt()

    def record(self, signum: int) -> None:
        """Called by the signal handler: raise now, unless deferred and this is the first signal."""
        first = not self._seen.is_set()
        self._signal = signum if first else self._signal
        self._seen.set()
        if not self._deferred or not first:
            raise self._exception()

    def check(self) -> None:
        """Raise the recorded interrupt, if any (:class:`Terminated` for SIGTERM)."""
        if self._seen.is_set():
            raise self._exception()

    @contextmanager
    def deferring(self) -> Iterator[None]:
        """In the block a first signal is only recorded; the block calls :meth:`check` where it can stop.

        A signal recorded after the block's last check is raised when the block ends normally.
        """
        self._deferred += 1
        try:
            yield
        finally:
            self._deferred -= 1
        self.check()
