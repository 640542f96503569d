"""Lint as a test (as ament_flake8 does for colcon users): flake8, max-line-length 99."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def test_the_code_passes_flake8() -> None:
    pytest.importorskip('flake8')
    proc = subprocess.run([sys.executable, '-m', 'flake8', 'inertia_lab', 'scripts', 'test',
                           'setup.py'], cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stdout + proc.stderr
