"""Independent offline steps on every CPU the process may use, in forked children.

An analysis of a campaign bag is CPU-bound and made of independent steps (the gravitational
and the pendulum analyzers read disjoint topics; each figure is drawn alone). On a 2-core
machine, running them side by side halves the wall time of the slowest part of the
campaign's summary. Each step runs in a child forked from this process, so it sees the
data prepared before the fork without pickling it, and only its result travels back.

One usable CPU (``taskset -c 0``), one step, or no ``fork`` on the platform: the steps run
one after the other in this process, with the same results.
"""

from __future__ import annotations

import multiprocessing
import os
import signal
from collections.abc import Callable, Sequence
from typing import TypeVar

__all__ = ['run_side_by_side', 'usable_cpus']

T = TypeVar('T')

#: The steps of the current :func:`run_side_by_side` call, inherited by the forked children.
_STEPS: Sequence[Callable[[], object]] = ()


def usable_cpus() -> int:
    """CPUs this process may run on (its affinity mask, not the machine's count)."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:                # not on Linux
        return os.cpu_count() or 1


def _child_signals() -> None:
    """A child leaves Ctrl-C to its parent and dies of SIGTERM, whatever handlers the parent
    had installed (a handler that only sets a flag would keep a child waiting for work that
    never comes, and the parent waiting for the child)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)


def _run_step(index: int) -> object:
    return _STEPS[index]()


def run_side_by_side(steps: Sequence[Callable[[], T]], workers: int | None = None) -> list[T]:
    """``[step() for step in steps]``, computed by up to ``workers`` (default
    :func:`usable_cpus`) forked children. Each result must be picklable; an exception of a
    step is raised here. Steps are started in the order given (put the longest first)."""
    n = min(len(steps), workers if workers is not None else usable_cpus())
    if n <= 1 or 'fork' not in multiprocessing.get_all_start_methods():
        return [step() for step in steps]
    global _STEPS  # noqa: PLW0603 - handed to the children by fork, not by pickling
    _STEPS = steps
    try:
        pool = multiprocessing.get_context('fork').Pool(n, initializer=_child_signals)
        try:
            done = pool.map(_run_step, range(len(steps)), chunksize=1)
            pool.close()
        except BaseException:
            pool.terminate()
            raise
        finally:
            pool.join()
        return done  # type: ignore[return-value]
    finally:
        _STEPS = ()
