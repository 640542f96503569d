"""lab_clock: drives /clock so that a session runs speed_factor times faster than real time.

It runs on wall time itself and publishes rosgraph_msgs/Clock at ``publish_rate_hz`` (wall);
every other lab node runs with ``use_sim_time:=true`` and follows it. Services ~/start and
~/pause hold and resume lab time (the campaign starts it once the recorder is subscribed).
"""

from __future__ import annotations

import time

from rclpy.node import Node
from rosgraph_msgs.msg import Clock
from std_srvs.srv import Trigger

from inertia_lab.params.nodes import CLOCK_SPECS
from inertia_lab.ros.parameters import declare_and_resolve
from inertia_lab.ros.qos import CLOCK
from inertia_lab.ros.runner import run_node
from inertia_lab.ros.stamps import ns_to_stamp

__all__ = ['LabClockNode', 'main']


class LabClockNode(Node):
    """Publishes lab time = start + speed_factor × (running wall time)."""

    def __init__(self) -> None:
        super().__init__('lab_clock')
        p = declare_and_resolve(self, CLOCK_SPECS)
        if self.get_parameter('use_sim_time').value:
            raise_config('use_sim_time', 'lab_clock is the clock source; it must run on wall time')
        self._speed = float(p['speed_factor'])
        start = float(p['start_time_s'])
        self._lab_ns = time.time_ns() if start < 0 else round(start * 1e9)
        self._running = not bool(p['start_paused'])
        # While held nothing is published: a node started meanwhile has no lab time yet and
        # produces no sample before the recorder is connected to it.
        self._last_wall = time.monotonic_ns()
        self._pub = self.create_publisher(Clock, '/clock', CLOCK)
        self._speed_spec = next(spec for spec in CLOCK_SPECS if spec.name == 'speed_factor')
        self.add_on_set_parameters_callback(self._on_set_parameters)
        self.create_service(Trigger, '~/start', self._on_start)
        self.create_service(Trigger, '~/pause', self._on_pause)
        self.create_timer(1.0 / float(p['publish_rate_hz']), self._tick)

    def _tick(self) -> None:
        wall = time.monotonic_ns()
        if self._running:
            self._lab_ns += round((wall - self._last_wall) * self._speed)
        self._last_wall = wall
        if self._running:
            self._pub.publish(Clock(clock=ns_to_stamp(self._lab_ns)))

    def _on_set_parameters(self, params):  # type: ignore[no-untyped-def]
        from rcl_interfaces.msg import SetParametersResult

        from inertia_lab.errors import ConfigError
        for param in params:
            if param.name != 'speed_factor':
                return SetParametersResult(
                    successful=False, reason=f"'{param.name}' can only be set at start")
            try:
                speed = float(self._speed_spec.check(param.value))
            except ConfigError as err:
                return SetParametersResult(successful=False, reason=str(err))
            self._tick()  # lab time so far at the old speed
            self._speed = speed
        return SetParametersResult(successful=True)

    def _on_start(self, _req: Trigger.Request, res: Trigger.Response) -> Trigger.Response:
        self._tick()
        self._running = True
        self._tick()
        res.success, res.message = True, f'lab time running at {self._speed:g}x'
        return res

    def _on_pause(self, _req: Trigger.Request, res: Trigger.Response) -> Trigger.Response:
        self._tick()  # the last tick: every node sees the held time
        self._running = False
        res.success, res.message = True, 'lab time held'
        return res


def raise_config(name: str, why: str) -> None:
    """Raise a ConfigError about parameter ``name``."""
    from inertia_lab.errors import ConfigError
    raise ConfigError(f"parameter '{name}' {why}")


def main(args: list[str] | None = None) -> int:
    """Entry point of ``lab_clock``."""
    return run_node(LabClockNode, args, 'lab_clock')


if __name__ == '__main__':
    raise SystemExit(main())
