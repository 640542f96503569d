"""The sampling grid returns every instant passed, however the lab clock jumps."""

from __future__ import annotations

import numpy as np
import pytest

from inertia_lab.instruments.sampling import SampleGrid


def test_jumps_of_any_size_yield_the_same_samples_as_small_steps() -> None:
    coarse, fine = SampleGrid(10), SampleGrid(10)
    start = 1_000
    got_coarse = np.concatenate([coarse.due(t) for t in (start, start + 95, start + 200)])
    got_fine = np.concatenate([fine.due(t) for t in range(start, start + 201)])
    assert got_coarse.tolist() == got_fine.tolist() == list(range(100, 121))


def test_no_sample_before_lab_time_starts_and_none_twice() -> None:
    grid = SampleGrid(10)
    assert grid.due(0).size == 0
    assert grid.due(55).tolist() == [5]
    assert grid.due(55).size == 0
    assert grid.due(54).size == 0  # a clock that steps back gives nothing, not a repeat


def test_period_must_be_positive() -> None:
    with pytest.raises(ValueError, match='period_ns'):
        SampleGrid(0)
