"""Fixtures of the node tests: each node its own process."""

from __future__ import annotations

import os
from collections.abc import Iterator
from pathlib import Path

import pytest

from inertia_lab.cli.launch import ProcessGroup


@pytest.fixture()
def group(tmp_path: Path) -> Iterator[ProcessGroup]:
    """Start nodes with ``group.start``; every one still running is stopped at the end."""
    g = ProcessGroup(tmp_path / 'logs', dict(os.environ))
    try:
        yield g
    finally:
        g.stop_all()
