"""What a simulator's sensor-fault injection is doing, as the key/values of its ``/diagnostics``
status (simulator side: the estimators never read them). Pure: no rclpy."""

from __future__ import annotations

from inertia_lab.instruments.faults import EncoderFaultInjector, ImuFaultInjector

__all__ = ['injection_values']


def injection_values(injector: EncoderFaultInjector | ImuFaultInjector | None
                     ) -> dict[str, object]:
    """``fault_injection`` ('none', or the kinds injected, comma-separated) and, with an
    injector, ``injected_<kind>`` per kind: what it has done so far (messages or samples)."""
    if injector is None:
        return {'fault_injection': 'none'}
    return {'fault_injection': ','.join(injector.faults.active),
            **{f'injected_{k}': v for k, v in injector.injected.items()}}
