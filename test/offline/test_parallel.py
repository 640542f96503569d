"""Steps side by side in forked children give what they give one after the other."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / 'estimation'))

from synthetic import write_drop_bag  # noqa: E402

from inertia_lab.errors import BagError  # noqa: E402
from inertia_lab.offline.parallel import run_side_by_side, usable_cpus  # noqa: E402
from inertia_lab.offline.run import OfflineAnalysis, run_analyzers  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]


def test_results_come_back_in_order_from_other_processes() -> None:
    data = np.arange(100_000.0)                  # prepared before the fork, not pickled

    def step(k: int):
        return lambda: (k, float(data[k::7].sum()), os.getpid())

    steps = [step(k) for k in range(7)]
    forked = run_side_by_side(steps, workers=2)
    alone = run_side_by_side(steps, workers=1)
    assert [r[:2] for r in forked] == [r[:2] for r in alone]
    assert {r[2] for r in alone} == {os.getpid()}
    assert os.getpid() not in {r[2] for r in forked}


def test_a_step_that_raises_raises_here() -> None:
    def bad() -> None:
        raise BagError('bag x: truncated')

    with pytest.raises(BagError, match='bag x: truncated'):
        run_side_by_side([lambda: 1, bad], workers=2)


def test_a_child_dies_of_sigterm_and_leaves_ctrl_c_to_its_parent() -> None:
    import signal
    previous = signal.signal(signal.SIGTERM, lambda *_: None)   # a handler that does not exit
    try:
        got = run_side_by_side([lambda: (signal.getsignal(signal.SIGTERM) is signal.SIG_DFL,
                                         signal.getsignal(signal.SIGINT) is signal.SIG_IGN)] * 2,
                               workers=2)
    finally:
        signal.signal(signal.SIGTERM, previous)
    assert got == [(True, True), (True, True)]


def test_usable_cpus_follows_the_affinity_mask() -> None:
    assert usable_cpus() == len(os.sched_getaffinity(0))


def test_the_analysis_side_by_side_is_the_analysis_one_after_the_other(tmp_path: Path) -> None:
    bag = write_drop_bag(tmp_path / 'bag', seed=5)
    params = ROOT / 'config' / 'lab.yaml'
    assert len(OfflineAnalysis(bag, params).feed_steps()) == 2      # disjoint topics
    forked, _ = run_analyzers(bag, params, workers=2)
    alone, stages = run_analyzers(bag, params, workers=1)
    assert json.dumps(forked) == json.dumps(alone)
    (run,) = alone['gravitational']['runs']
    assert run['valid']
    assert alone['messages'] == alone['gravitational']['messages'] + 2   # + gear, drop mass
    assert [s.name for s in stages] == ['gravitational', 'pendulum', 'delta', 'uncertainty']


def test_the_children_end_after_rclpy_has_run_in_the_parent() -> None:
    # as in the campaign: rclpy ran (and left its signal handlers) before the analysis forks;
    # a pool ended by SIGTERM then waited for its children forever
    code = ('import rclpy\nfrom rclpy.node import Node\nrclpy.init()\n'
            "Node('side_by_side_test').destroy_node()\nrclpy.try_shutdown()\n"
            'from inertia_lab.offline.parallel import run_side_by_side\n'
            'print(run_side_by_side([lambda: 1, lambda: 2, lambda: 3], workers=2))')
    proc = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True,
                          timeout=120)                    # a liveness bound, not a speed one
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip() == '[1, 2, 3]'
