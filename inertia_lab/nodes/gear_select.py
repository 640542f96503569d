"""gear_select: the hydraulic gear-select unit with its external pressure source.

Topics: publishes /transmission/gear (String, latched), /transmission/shift_in_progress (Bool,
latched), /transmission/control_pressure (FluidPressure, absolute Pa), /transmission/
gear_command_result (String), /diagnostics; subscribes /transmission/gear_command (String) and
/drive_wheel/joint_states (to refuse a shift while the sprocket turns). Services
~/engage_N … ~/engage_IV (std_srvs/Trigger); ~/published_counts and ~/matched_subscriptions
for a launcher (ros/stream_services).

The interlock does not take every encoder sample (thousands per wall second in a
faster-than-real-time session): a :class:`~inertia_lab.ros.latest_sample.LatestSample` on a
second node, ``gear_select_interlock``, keeps only the newest. A gear command (service or
topic) takes it, and so does the diagnostics timer (1 s of lab time), so that a valid sample
followed only by ignored ones is not lost. A sample with a NaN velocity or without
'drive_sprocket' is ignored; the speed is the last valid one taken, 0 (at rest) before any.
"""

from __future__ import annotations

from rclpy.node import Node
from sensor_msgs.msg import FluidPressure, JointState
from std_msgs.msg import Bool, String
from std_srvs.srv import Trigger

from inertia_lab.instruments.gear_select import GearSelector, GearSelectorState
from inertia_lab.instruments.sampling import SampleGrid
from inertia_lab.params.nodes import GEAR_SELECT_SPECS, gear_selector_from
from inertia_lab.params.spec import GEARS
from inertia_lab.ros.diagnostics import NodeDiagnostics
from inertia_lab.ros.latest_sample import LatestSample
from inertia_lab.ros.logging import log_outcome
from inertia_lab.ros.parameters import declare_and_resolve
from inertia_lab.ros.progress import flush_on_clock
from inertia_lab.ros.qos import LATCHED, SENSOR_STREAM, STATUS
from inertia_lab.ros.runner import run_node
from inertia_lab.ros.sensor_messages import joint_velocity
from inertia_lab.ros.simulator import SampleStreams
from inertia_lab.ros.stamps import ns_to_stamp

__all__ = ['GearSelectNode', 'main']

PRESSURE_TOPIC = '/transmission/control_pressure'
JOINT_TOPIC = '/drive_wheel/joint_states'


class GearSelectNode(Node):
    """ROS wrapper of :class:`~inertia_lab.instruments.gear_select.GearSelector`."""

    def __init__(self) -> None:
        super().__init__('gear_select')
        p = declare_and_resolve(self, GEAR_SELECT_SPECS)
        self._selector = GearSelector(gear_selector_from(p), self._now_s())
        self._atm_pa = float(p['atmospheric_pressure_pa'])
        self._period_ns = round(1e9 / float(p['publish_rate_hz']))
        self._turning_threshold = float(p['turning_threshold_rad_s'])
        self._sprocket_speed = 0.0
        self._grid = SampleGrid(self._period_ns)
        self._last: tuple[str, bool] | None = None
        self._gear_pub = self.create_publisher(String, '/transmission/gear', LATCHED)
        self._shift_pub = self.create_publisher(Bool, '/transmission/shift_in_progress', LATCHED)
        self._pressure_pub = self.create_publisher(FluidPressure, PRESSURE_TOPIC, SENSOR_STREAM)
        self._result_pub = self.create_publisher(
            String, '/transmission/gear_command_result', STATUS)
        self._diag = NodeDiagnostics(self, 'gear_select', 'hydraulic_gear_select',
                                     self._diagnostics)
        self.create_subscription(String, '/transmission/gear_command', self._on_command, STATUS)
        self._joint = LatestSample(self, JointState, JOINT_TOPIC, 'interlock')  # not spun
        self._streams = SampleStreams(self, {PRESSURE_TOPIC: self._pressure_pub})
        for gear in GEARS:
            self.create_service(Trigger, f'~/engage_{gear}',
                                lambda req, res, g=gear: self._on_engage(g, res))
        self._publish_state(self._selector.update(self._now_s()))
        self.create_timer(self._period_ns * 1e-9, self._tick)
        flush_on_clock(self, self._tick)
        self.create_timer(1.0, self._diagnostics)

    def _now_s(self) -> float:
        return self.get_clock().now().nanoseconds * 1e-9

    def _read_sprocket(self) -> float:
        """The sprocket speed of the newest encoder sample (rad/s); the last valid one if that
        sample is invalid or there is no new sample."""
        msg = self._joint.take()
        speed = None if msg is None else joint_velocity(msg, 'drive_sprocket')
        self._sprocket_speed = self._sprocket_speed if speed is None else speed
        return self._sprocket_speed

    def _command(self, gear: str) -> tuple[bool, str]:
        turning = abs(self._read_sprocket()) > self._turning_threshold
        result = self._selector.command(gear, self._now_s(), turning)
        text = ('accepted: ' if result.accepted else 'refused: ') + result.message
        self._result_pub.publish(String(data=text))
        log_outcome(self, result.accepted, text)
        self._publish_state(self._selector.update(self._now_s()))
        return result.accepted, result.message

    def _on_command(self, msg: String) -> None:
        self._command(msg.data.strip())

    def _on_engage(self, gear: str, response: Trigger.Response) -> Trigger.Response:
        response.success, response.message = self._command(gear)
        return response

    def _publish_state(self, state: GearSelectorState) -> None:
        key = (state.engaged, state.shifting)
        if key != self._last:
            self._gear_pub.publish(String(data=state.engaged))
            self._shift_pub.publish(Bool(data=state.shifting))
            self._last = key

    def _tick(self, clock_ns: int = 0) -> None:
        now_ns = max(self.get_clock().now().nanoseconds, clock_ns)
        for k in self._grid.due(now_ns).tolist():
            stamp_ns = k * self._period_ns
            state = self._selector.update(stamp_ns * 1e-9)
            msg = FluidPressure(fluid_pressure=self._atm_pa + state.pressure_pa, variance=0.0)
            msg.header.stamp = ns_to_stamp(stamp_ns)
            msg.header.frame_id = 'gear_select'
            self._pressure_pub.publish(msg)
            self._streams.sent(PRESSURE_TOPIC, stamp_ns)
            self._publish_state(state)
        self._streams.flushed(now_ns)

    def close(self) -> None:
        """Log the per-topic publication counts (read by the campaign's loss check)."""
        self._streams.close()

    def destroy_node(self) -> None:
        self._joint.destroy()
        super().destroy_node()

    def _diagnostics(self) -> None:
        self._read_sprocket()
        state = self._selector.update(self._now_s())
        shifting = ' (shifting)' if state.shifting else ''
        self._diag.publish('ok', f'engaged {state.engaged}{shifting}', {
            'engaged': state.engaged, 'commanded': state.commanded,
            'pressure_gauge_pa': f'{state.pressure_pa:.0f}',
            'pressure_messages_published': self._streams.published[PRESSURE_TOPIC]})


def main(args: list[str] | None = None) -> int:
    """Entry point of ``gear_select``."""
    return run_node(GearSelectNode, args, 'gear_select')


if __name__ == '__main__':
    raise SystemExit(main())
