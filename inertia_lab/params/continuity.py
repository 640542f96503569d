"""Parameters of crash recovery and of lab-time watching, shared by the nodes that have them.

``state_file`` (estimators and simulators): see :mod:`inertia_lab.ros.state_file`.
``time_jump_back_s`` and ``clock_stall_timeout_s`` (estimators): see
:mod:`inertia_lab.ros.lab_time` and docs/faults.md "Crashes and time".
"""

from __future__ import annotations

from inertia_lab.params.spec import ParamSpec

__all__ = ['STATE_FILE_SPEC', 'TIME_SPECS']

STATE_FILE_SPEC = ParamSpec(
    'state_file', '', "File the node keeps its state in, so that a restart after a crash picks "
    "up from it ('' = none: a restart starts afresh)")

TIME_SPECS: tuple[ParamSpec, ...] = (
    ParamSpec('time_jump_back_s', 1.0, 'Lab time (/clock) or the instrument stamps going back '
              'by more than this abort the run in progress and restart the segmentation', 's',
              low=0.0, low_open=True),
    ParamSpec('clock_stall_timeout_s', 5.0, 'Wall time without lab-time progress that is '
              'reported as a stall (WARN on /diagnostics)', 's', low=0.0, low_open=True),
)
