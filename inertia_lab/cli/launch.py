"""A small process launcher (``launch`` is not on PyPI): start nodes, watch them, stop them.

The instruments' host: when ``INERTIA_LAB_INSTRUMENTS_PREFIX`` is set (a command, split as a
shell would), the simulators and ``lab_clock`` start under it, e.g. ``ip netns exec lab-a``:
the lab split over two network namespaces joined by a veth pair, as over two computers
(docs/two-hosts.md). The prefix must exec the node (its pid is the node's: signals and the
liveness checks reach it).
"""

from __future__ import annotations

import os
import shlex
import signal
import subprocess
import sys
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

from inertia_lab.topics import SIMULATORS

__all__ = ['INSTRUMENT_NODES', 'INSTRUMENTS_PREFIX_ENV', 'NodeProcess', 'ProcessGroup']

#: The environment variable of the instruments' command prefix.
INSTRUMENTS_PREFIX_ENV = 'INERTIA_LAB_INSTRUMENTS_PREFIX'
#: The nodes that run on the instruments' host: the simulators and the lab clock.
INSTRUMENT_NODES = frozenset({*SIMULATORS, 'lab_clock'})


@dataclass
class NodeProcess:
    """A started node: its name, process and log file."""

    name: str
    popen: subprocess.Popen[bytes]
    log_path: Path

    def alive(self) -> bool:
        """True while the process runs."""
        return self.popen.poll() is None

    def state(self) -> str:
        """The kernel's one-letter process state ('R', 'S', 'T' stopped, ...; '' if gone)."""
        try:
            stat = Path(f'/proc/{self.popen.pid}/stat').read_text()
        except OSError:
            return ''
        return stat[stat.rindex(')') + 2:][:1]

    def log_tail(self, lines: int = 15) -> str:
        """The last lines of its log."""
        try:
            text = self.log_path.read_text(errors='replace').splitlines()
        except OSError:
            return ''
        return '\n'.join(line for line in text if 'RTPS_TRANSPORT_SHM' not in line)[-4000:] \
            if len(text) <= lines else '\n'.join(text[-lines:])


class ProcessGroup:
    """Nodes started as separate processes (``python -m inertia_lab.nodes.X``).

    Args:
        log_dir: Where each node's stdout and stderr go (``<name>.log``).
        env: Environment of the children (the lab's ROS defaults applied by the caller).
    """

    def __init__(self, log_dir: Path, env: Mapping[str, str]) -> None:
        self.log_dir = log_dir
        self.env = dict(env)
        self.processes: dict[str, NodeProcess] = {}
        self.stopped: set[str] = set()
        #: Command prefix of the instruments' nodes ([]: this host).
        self.instruments_prefix = shlex.split(self.env.get(INSTRUMENTS_PREFIX_ENV, ''))
        log_dir.mkdir(parents=True, exist_ok=True)

    def start(self, name: str, module: str, args: Sequence[str] = ()) -> NodeProcess:
        """Start ``python -m module args`` as node ``name`` (under the instruments' prefix
        if it is one of :data:`INSTRUMENT_NODES`)."""
        log_path = self.log_dir / f'{name}.log'
        log = log_path.open('wb')
        prefix = self.instruments_prefix if name.split('#')[0] in INSTRUMENT_NODES else []
        popen = subprocess.Popen([*prefix, sys.executable, '-m', module, *args], stdout=log,
                                 stderr=subprocess.STDOUT, env=self.env,
                                 start_new_session=True)
        log.close()
        process = NodeProcess(name, popen, log_path)
        self.processes[name] = process
        return process

    def failed(self) -> list[NodeProcess]:
        """Processes that have exited without being stopped."""
        return [p for p in self.processes.values()
                if not p.alive() and p.name not in self.stopped]

    def stop(self, name: str, timeout_s: float = 10.0) -> int | None:
        """Stop one node: SIGINT, then SIGTERM, then SIGKILL; return its exit code."""
        codes = self.stop_many([name], timeout_s)
        return codes.get(name)

    def stop_many(self, names: Sequence[str], timeout_s: float = 10.0) -> dict[str, int | None]:
        """Stop several nodes at once: SIGINT to all, up to ``timeout_s`` for them to exit,
        then SIGTERM (3 s), then SIGKILL (3 s) to those left; return name → exit code. Each
        node shuts down on its own, so they need not wait for one another."""
        procs = {n: self.processes[n] for n in dict.fromkeys(names) if n in self.processes}
        self.stopped.update(procs)
        for sig, wait in ((signal.SIGINT, timeout_s), (signal.SIGTERM, 3.0),
                          (signal.SIGKILL, 3.0)):
            left = [p for p in procs.values() if p.alive()]
            for process in left:
                try:
                    os.kill(process.popen.pid, sig)
                    os.kill(process.popen.pid, signal.SIGCONT)   # a stopped node handles it
                except ProcessLookupError:
                    pass
            deadline = time.monotonic() + wait
            while any(p.alive() for p in left) and time.monotonic() < deadline:
                time.sleep(0.02)
        return {n: p.popen.poll() for n, p in procs.items()}

    def stop_all(self, order: Sequence[str] = ()) -> None:
        """Stop the nodes named in ``order`` (together), then every other one (together)."""
        self.stop_many([n for n in order if n in self.processes])
        self.stop_many([n for n in self.processes if n not in order])
