"""SIGTERM handled as an interrupt, so a terminated run cleans up as after Ctrl-C.

Inside :func:`sigterm_as_interrupt` a SIGTERM raises :class:`Terminated`, a
``KeyboardInterrupt``: the same ``finally`` blocks run (checkpoint sessions recorded, pool
workers stopped) and the CLI exits with 143 (128 + SIGTERM) instead of dying at once.
"""

from __future__ import annotations

import signal
import threading
from collections.abc import Iterator
from contextlib import contextmanager

__all__ = ["Terminated", "sigterm_as_interrupt", "EXIT_TERMINATED"]

#: Exit status of a process ended by SIGTERM (128 + 15), as the shells report it.
EXIT_TERMINATED = 128 + signal.SIGTERM


class Terminated(KeyboardInterrupt):
    """A SIGTERM arrived (raised where the main thread was, like Ctrl-C's interrupt)."""


class _Handler:
    """Raise :class:`Terminated` at the first SIGTERM and ignore repeats.

    Ignoring the repeats keeps the clean-up of the first from being cut short.
    """

    def __init__(self) -> None:
        self.fired = False

    def __call__(self, signum, frame) -> None:
        if not self.fired:
            self.fired = True
            raise Terminated(f"terminated by {signal.Signals(signum).name}")


@contextmanager
def sigterm_as_interrupt() -> Iterator[None]:
    """Within the block, SIGTERM raises :class:`Terminated` in the main thread.

    The previous handler is restored after. Nested blocks and other threads leave the handler
    alone.
    """
    if threading.current_thread() is not threading.main_thread() or \
            isinstance(signal.getsignal(signal.SIGTERM), _Handler):
        yield
        return
    previous = signal.getsignal(signal.SIGTERM)
    signal.signal(signal.SIGTERM, _Handler())
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, signal.SIG_DFL if previous is None else previous)
