"""SIGTERM handled as an interrupt, so a terminated run cleans up as after Ctrl-C.

Inside :func:`sigterm_as_interrupt` a SIGTERM raises :class:`Terminated`, a
``KeyboardInterrupt``: the same ``finally`` blocks run (checkpoint sessions recorded, pool
workers stopped) and the CLI exits with 143 (128 + SIGTERM) instead of dying at once.
Inside :func:`interrupts_held` both signals wait until the block ends: an interrupt raised
inside an extension module's import (numba's) comes back as an ``ImportError`` with a
traceback already printed, so start-up holds them.
"""

from __future__ import annotations

import signal
import threading
from collections.abc import Iterator
from contextlib import contextmanager
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from types import FrameType

__all__ = ["Terminated", "sigterm_as_interrupt", "interrupts_held", "EXIT_TERMINATED"]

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

    def __call__(self, signum: int, frame: FrameType | None) -> None:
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


@contextmanager
def interrupts_held() -> Iterator[None]:
    """Hold SIGINT and SIGTERM within the block; raise the first one held when it ends.

    Ctrl-C raises ``KeyboardInterrupt`` and SIGTERM :class:`Terminated` at the block's end
    instead of inside it. Outside the main thread the block changes nothing.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    held: list[int] = []
    watched = (signal.SIGINT, signal.SIGTERM)
    previous = {signum: signal.getsignal(signum) for signum in watched}
    for signum in watched:
        signal.signal(signum, lambda signum, frame: held.append(signum))
    try:
        yield
    finally:
        for signum, handler in previous.items():
            signal.signal(signum, signal.SIG_DFL if handler is None else handler)
    if held and held[0] == signal.SIGTERM:
        handler = previous[signal.SIGTERM]
        if isinstance(handler, _Handler):
            handler.fired = True
        raise Terminated("terminated by SIGTERM")
    if held:
        raise KeyboardInterrupt
