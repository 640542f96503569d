"""The gravitational_estimator node in a live lab, and the offline analyzer on its recording.

The lab runs as separate processes (lab_clock at 20x, gear_select, rs38_encoder, the
estimator, the recorder), driven through their services the way the campaign operator does.
"""

from __future__ import annotations

import signal
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
PARAMS = ROOT / 'config' / 'lab.yaml'
TRUTH = {'IV': 840.0, 'N': 506.0}


def _node(module: str, *args: str) -> list[str]:
    return [sys.executable, '-m', f'inertia_lab.nodes.{module}', *args]


def _lab(node: str) -> list[str]:
    return _node(node, '--ros-args', '--params-file', str(PARAMS), '-p', 'use_sim_time:=true')


@pytest.mark.parametrize(('args', 'name'), [
    (['-p', 'drum_radius_m:=0.0'], "'drum_radius_m'"),
    (['-p', 'pulses_per_rev:=0'], "'pulses_per_rev'"),
    (['-p', "method:=median"], "'method'"),
    (['-p', 'release_counts:=1'], 'release_counts'),
    (['-p', 'drop_mass_kg:=600.0'], "unknown parameter 'drop_mass_kg'"),
])
def test_a_bad_parameter_stops_the_estimator_with_exit_2_naming_it(args, name) -> None:
    proc = subprocess.run(_node('gravitational_estimator', '--ros-args', *args),
                          capture_output=True, text=True, timeout=60)
    assert proc.returncode == 2, proc.stderr
    assert name in proc.stderr and 'Traceback' not in proc.stderr


def _stop(procs: list[subprocess.Popen]) -> None:
    for p in procs:
        if p.poll() is None:
            p.send_signal(signal.SIGINT)
    for p in procs:
        try:
            p.wait(timeout=20)
        except subprocess.TimeoutExpired:
            p.kill()
            p.wait()


# The end-to-end check (separate processes, one drop per gear, live estimates within 1 % of
# the truth, offline analysis of the bag equal to the live node) is test/cli/test_campaign.py,
# which runs the nodes the way the main job does.
