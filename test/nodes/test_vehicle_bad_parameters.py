"""vehicle_dynamics and indirect_delta_estimator stop at start on bad input: exit 2, the
parameter (and its range, or what is wrong) named, no traceback."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

CASES = [
    ('vehicle_dynamics', ['-p', 'throttle:=1.5'], "'throttle'", '[0, 1]'),
    ('vehicle_dynamics', ['-p', 'throttle:=-0.2'], "'throttle'", '[0, 1]'),
    ('vehicle_dynamics', ['-p', 'shift.gears:=[I, II, V]'], "'shift.gears'",
     'one of I, II, III, IV'),
    ('vehicle_dynamics', ['-p', 'engine.speed_rpm:=[600.0, 1000.0, 900.0, 1800.0, 2200.0, '
                          '2500.0, 2700.0]'], "'engine.speed_rpm'", 'not strictly increasing'),
    ('vehicle_dynamics', ['-p', 'converter.capacity_speed_ratio:=[0.0, 0.2, 0.1, 0.5, 0.6, '
                          '0.75, 0.84, 0.89, 0.93]'], "'converter.capacity_speed_ratio'",
     'not strictly increasing'),
    ('vehicle_dynamics', ['-p', 'shift.upshift_speeds_m_s:=[2.5, 4.2]'],
     "'shift.upshift_speeds_m_s'", 'needs 3 values'),
    ('vehicle_dynamics', ['-p', 'sample_rate_hz:=0.0'], "'sample_rate_hz'", '(0, 10000]'),
    ('indirect_delta_estimator', ['-p', 'min_abs_accel_m_s2:=0.0'], "'min_abs_accel_m_s2'",
     '(0, inf)'),
    ('indirect_delta_estimator', ['-p', 'shift_guard_s:=-1.0'], "'shift_guard_s'",
     '[0, inf)'),
]


def run_node(node: str, ros_args: list[str]) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, '-m', f'inertia_lab.nodes.{node}', '--ros-args',
                           *ros_args], capture_output=True, text=True, timeout=60)


@pytest.mark.parametrize(('node', 'args', 'name', 'why'), CASES)
def test_bad_parameter_stops_the_node(node: str, args: list[str], name: str, why: str) -> None:
    proc = run_node(node, args)
    assert proc.returncode == 2, proc.stderr
    assert name in proc.stderr and why in proc.stderr, proc.stderr
    assert 'Traceback' not in proc.stderr


def test_a_vehicle_file_without_the_vehicle_section_is_named(tmp_path: Path) -> None:
    other = tmp_path / 'other.yaml'
    other.write_text('rs38_encoder:\n  ros__parameters:\n    drop_mass_kg: 600.0\n')
    proc = run_node('vehicle_dynamics', ['-p', f'vehicle_params_file:={other}'])
    assert proc.returncode == 2
    assert "has no 'delta_estimator' section" in proc.stderr
    assert 'Traceback' not in proc.stderr
