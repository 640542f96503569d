"""SIGINT and SIGTERM of a command that owns lab processes (the campaign).

Python turns SIGINT into KeyboardInterrupt but lets SIGTERM kill the process at once, without
``finally`` blocks: the campaign's nodes (each in its own session, so a terminal's Ctrl-C does
not reach them) would be left running and the recorder's bag left open. Inside
:func:`interruptible` SIGTERM raises :class:`Terminated` (a KeyboardInterrupt) in the main
thread as SIGINT does, so the same clean-up runs; :func:`deferred` holds both signals while the
clean-up itself runs, so that a second Ctrl-C cannot cut it short.
"""

from __future__ import annotations

import signal
import threading
from collections.abc import Iterator
from contextlib import contextmanager
from types import FrameType

__all__ = ['Terminated', 'deferred', 'exit_code', 'interruptible']


class Terminated(KeyboardInterrupt):
    """SIGTERM, raised like SIGINT's KeyboardInterrupt."""


def exit_code(err: BaseException) -> int:
    """The shell's convention: 128 + the signal number (130 SIGINT, 143 SIGTERM)."""
    return 128 + (signal.SIGTERM if isinstance(err, Terminated) else signal.SIGINT)


def _raise_terminated(_signum: int, _frame: FrameType | None) -> None:
    raise Terminated()


@contextmanager
def interruptible() -> Iterator[None]:
    """SIGTERM raises :class:`Terminated` in the main thread for the duration of the block."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.signal(signal.SIGTERM, _raise_terminated)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


@contextmanager
def deferred() -> Iterator[list[int]]:
    """SIGINT and SIGTERM are only noted (in the yielded list) for the duration of the block."""
    noted: list[int] = []
    if threading.current_thread() is not threading.main_thread():
        yield noted
        return
    previous = {sig: signal.signal(sig, lambda signum, _frame: noted.append(signum))
                for sig in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield noted
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)
