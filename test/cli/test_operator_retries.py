"""A command sent again because its answer did not come (the operator's retry) must not be
taken for a refusal: the second answer of a release or a swing says the first one's run is
under way. A first request refused the same way is a refusal."""

from __future__ import annotations

from typing import Any

import pytest
from std_srvs.srv import Trigger

from inertia_lab.cli.operator import LabOperator
from inertia_lab.errors import OperatorError


def _operator(message: str, requests: int) -> Any:
    """A LabOperator whose every service call answers ``message`` (refused) after
    ``requests`` requests; no ROS needed (the node is never initialised)."""
    op: Any = object.__new__(LabOperator)
    op.runs = {}
    op._call = lambda *_args: (Trigger.Response(success=False, message=message), requests)
    return op


def test_a_swing_retried_finds_its_swing_under_way() -> None:
    assert _operator('swing 1 is in progress (call ~/stop first)', 2).swing() == (
        True, 'swing 1 is in progress (call ~/stop first)')


def test_a_swing_refused_at_the_first_request_is_a_refusal() -> None:
    ok, _ = _operator('swing 1 is in progress (call ~/stop first)', 1).swing()
    assert not ok


def test_a_release_retried_finds_its_run_under_way() -> None:
    assert _operator('run 3 is in progress', 2).start_run() == 3


def test_a_release_refused_at_the_first_request_is_a_refusal() -> None:
    with pytest.raises(OperatorError, match='release refused'):
        _operator('run 3 is in progress', 1).start_run()
