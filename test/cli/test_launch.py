"""The process launcher stops nodes together, stage by stage, and escalates to SIGTERM."""

from __future__ import annotations

import os
import time
from pathlib import Path

from inertia_lab.cli.launch import ProcessGroup

# A child that, on SIGINT, leaves a marker and exits 0 once every marker in ``wait_for``
# exists (1 if they do not within 5 s); ``ignore`` makes it ignore SIGINT (SIGTERM ends it).
CHILD = r'''
import os, signal, sys, time
me, wait_for, ignore = sys.argv[1], sys.argv[2].split(',') if sys.argv[2] else [], sys.argv[3]
def on_int(*_):
    open(me, 'w').close()
    deadline = time.monotonic() + 5.0
    while not all(os.path.exists(p) for p in wait_for):
        if time.monotonic() > deadline:
            sys.exit(1)
        time.sleep(0.01)
    sys.exit(0)
signal.signal(signal.SIGINT, signal.SIG_IGN if ignore == '1' else on_int)
open(me + '.ready', 'w').close()
time.sleep(60)
'''


def _group(tmp: Path) -> ProcessGroup:
    (tmp / 'launch_child.py').write_text(CHILD)
    env = dict(os.environ)
    env['PYTHONPATH'] = os.pathsep.join([str(tmp), env.get('PYTHONPATH', '')])
    return ProcessGroup(tmp / 'logs', env)


def _start(group: ProcessGroup, tmp: Path, name: str, wait_for: list[str],
           ignore: bool = False) -> None:
    group.start(name, 'launch_child', [str(tmp / name), ','.join(str(tmp / w) for w in wait_for),
                                       '1' if ignore else '0'])
    deadline = time.monotonic() + 10.0
    while not (tmp / f'{name}.ready').exists():
        assert time.monotonic() < deadline, f'{name} did not start'
        time.sleep(0.01)


def test_stop_many_signals_every_node_before_waiting_for_any(tmp_path: Path) -> None:
    group = _group(tmp_path)
    names = ['a', 'b', 'c']
    for name in names:
        _start(group, tmp_path, name, names)      # each exits only once all are signalled
    codes = group.stop_many(names)
    assert codes == {'a': 0, 'b': 0, 'c': 0}
    assert group.failed() == []


def test_stop_all_stops_the_named_nodes_before_the_others(tmp_path: Path) -> None:
    group = _group(tmp_path)
    _start(group, tmp_path, 'sim', [])
    # the estimator exits 0 only if it is signalled after the simulator was
    _start(group, tmp_path, 'est', ['sim'])
    group.stop_all(['sim'])
    assert {n: p.popen.poll() for n, p in group.processes.items()} == {'sim': 0, 'est': 0}


def test_a_node_that_ignores_sigint_is_terminated(tmp_path: Path) -> None:
    group = _group(tmp_path)
    _start(group, tmp_path, 'stubborn', [], ignore=True)
    codes = group.stop_many(['stubborn'], timeout_s=0.2)
    assert codes == {'stubborn': -15}
    assert group.stop_many(['not_started']) == {}
