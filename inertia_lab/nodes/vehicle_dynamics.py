"""vehicle_dynamics: the tracked vehicle's starting process (Alexa et al. 2020, Section 4,
Fig. 10), simulated in lab time by :class:`inertia_lab.physics.vehicle.VehicleSimulator`.

The vehicle (masses, sprocket radius, gear train, converter K_h / n_p table) is the
``delta_estimator`` section of ``vehicle_params_file`` (read by
:func:`inertia_lab.params.delta.vehicle_from`); the dynamics' own parameters are
:data:`inertia_lab.params.vehicle.VEHICLE_SPECS`. Everything is checked at start (exit 2 with
the parameter named: a table not monotonic where it must be, throttle outside [0, 1], a gear
sequence naming an unknown gear, ...).

Subscribes ``/vehicle/throttle`` (std_msgs/Float64, pedal in [0, 1]; a value outside is refused
with a warning and the last valid one holds). The simulation starts at the first lab-clock
tick, vehicle at rest, engine idling, first gear of ``shift.gears`` engaged.

Publishes every sample due up to the current lab time at ``sample_rate_hz`` (header.stamp =
the sample instant; see :mod:`inertia_lab.topics`): ``/vehicle/twist``, ``/vehicle/accel``,
``/vehicle/drivetrain``, ``/vehicle/traction_force``, ``/vehicle/resistance``; latched
``/vehicle/gear``, ``/vehicle/shift_in_progress``, ``/vehicle/mass``,
``/vehicle/starting_performance``; ``/vehicle/transmission`` (DiagnosticArray stamped with the
sample instant of each change of gear / shift / lock-up, so that a subscriber can line the
state up with the sample stream); ``/diagnostics``.

Service ``~/published_counts`` (std_srvs/Trigger): a JSON map sample topic → messages published
so far, so that a recorder's counts can be checked against it before the node is stopped (a
reliable burst lost on the wire is repaired only at the writer's next heartbeat).
"""

from __future__ import annotations

import json
import math

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import AccelStamped, TwistStamped, WrenchStamped
from rclpy.node import Node
from sensor_msgs.msg import JointState
from std_msgs.msg import Bool, Float64, String

from inertia_lab.errors import ConfigError
from inertia_lab.params.vehicle import VEHICLE_SPECS, vehicle_model_from
from inertia_lab.physics.vehicle import (RPM, VehicleSample, VehicleSimulator,
                                         check_throttle)
from inertia_lab.ros.diagnostics import PUBLISHED_TAG, diagnostic_array, status
from inertia_lab.ros.logging import log_outcome
from inertia_lab.lockstep import Role
from inertia_lab.ros.parameters import declare_and_resolve
from inertia_lab.ros.progress import ProgressReporter, flush_on_clock
from inertia_lab.ros.qos import LATCHED, SENSOR_STREAM, STATUS
from inertia_lab.ros.runner import run_node
from inertia_lab.ros.stream_services import add_stream_services
from inertia_lab.ros.stamps import ns_to_stamp

__all__ = ['VehicleDynamicsNode', 'main']

FRAME = 'base_link'
HARDWARE_ID = 'tracked_vehicle'
SAMPLE_TOPICS = ('/vehicle/twist', '/vehicle/accel', '/vehicle/drivetrain',
                 '/vehicle/traction_force', '/vehicle/resistance')


class VehicleDynamicsNode(Node):
    """Advances the simulation to the lab time and publishes every due sample."""

    def __init__(self) -> None:
        super().__init__('vehicle_dynamics')
        self._p = declare_and_resolve(self, VEHICLE_SPECS)
        self.model = vehicle_model_from(self._p)               # ConfigError: exit 2
        self._throttle = check_throttle(float(self._p['throttle']))
        self._period_ns = max(1, round(1e9 / float(self._p['sample_rate_hz'])))
        self._target = float(self._p['target_speed_m_s'])
        self._sim: VehicleSimulator | None = None
        self._start_ns = 0
        self._next_k = 1
        self._published = {name: 0 for name in SAMPLE_TOPICS}
        self._gear = ''
        self._shifting: bool | None = None
        self._locked: bool | None = None
        self._perf: dict[str, object] = {'target_speed_m_s': self._target, 't_d_s': '',
                                         's_d_m': '', 'shifts': '[]', 'lockup_s': '',
                                         'max_speed_m_s': 0.0, 'max_acceleration_m_s2': 0.0}
        self._perf_logged = False
        self._max_v = self._max_a = 0.0
        #: (sim time s, distance m) when the pedal was first pressed: t_d, s_d count from here
        self._launch: tuple[float, float] | None = None
        self._prev: VehicleSample | None = None
        self._pubs = {
            '/vehicle/twist': self.create_publisher(TwistStamped, '/vehicle/twist',
                                                    SENSOR_STREAM),
            '/vehicle/accel': self.create_publisher(AccelStamped, '/vehicle/accel',
                                                    SENSOR_STREAM),
            '/vehicle/drivetrain': self.create_publisher(JointState, '/vehicle/drivetrain',
                                                         SENSOR_STREAM),
            '/vehicle/traction_force': self.create_publisher(
                WrenchStamped, '/vehicle/traction_force', SENSOR_STREAM),
            '/vehicle/resistance': self.create_publisher(WrenchStamped, '/vehicle/resistance',
                                                         SENSOR_STREAM),
        }
        self._gear_pub = self.create_publisher(String, '/vehicle/gear', LATCHED)
        self._shift_pub = self.create_publisher(Bool, '/vehicle/shift_in_progress', LATCHED)
        self._mass_pub = self.create_publisher(Float64, '/vehicle/mass', LATCHED)
        self._transmission_pub = self.create_publisher(DiagnosticArray, '/vehicle/transmission',
                                                       STATUS)
        self._perf_pub = self.create_publisher(DiagnosticStatus, '/vehicle/starting_performance',
                                               LATCHED)
        self._diag_pub = self.create_publisher(DiagnosticArray, '/diagnostics', STATUS)
        self._mass_pub.publish(Float64(data=float(self.model.vehicle.mass_kg)))
        self.create_subscription(Float64, '/vehicle/throttle', self._on_throttle, STATUS)
        add_stream_services(self, self._published, self._pubs)
        self._progress = ProgressReporter(self, Role.PRODUCER, SAMPLE_TOPICS)
        # A lab-time timer at the sample rate: it fires once per /clock step (rcl skips the
        # periods a jump passes), and each tick publishes every sample due so far. Lab time
        # waits for the samples (closed loop), so a fast clock cannot starve the throttle
        # subscription.
        self.create_timer(self._period_ns * 1e-9, self._flush)
        flush_on_clock(self, self._flush)
        self.create_timer(float(self._p['diagnostics_period_s']), self._diagnostics)

    def _on_throttle(self, msg: Float64) -> None:
        try:
            value = check_throttle(float(msg.data), '/vehicle/throttle')
        except ConfigError as err:
            log_outcome(self, False, f'throttle refused: {err}; holding {self._throttle:g}')
            return
        if value != self._throttle:
            self._flush()                  # samples due so far ran with the old pedal
            self._throttle = value
            if value > 0 and self._launch is None and self._sim is not None:
                self._launch = (self._sim.t, self._sim.sample().distance_m)
            log_outcome(self, True, f'throttle {value:g}')

    def _flush(self, clock_ns: int = 0) -> None:
        now_ns = max(self.get_clock().now().nanoseconds, clock_ns)
        if now_ns <= 0:
            return
        if self._sim is None:
            self._sim = VehicleSimulator(self.model, 0.0)
            self._start_ns = now_ns
            if self._throttle > 0:
                self._launch = (0.0, 0.0)
            self._publish_state(self._sim.sample(), now_ns)
            self._progress.flushed(now_ns)
            return
        last_k = (now_ns - self._start_ns) // self._period_ns
        if last_k < self._next_k:
            self._progress.flushed(now_ns)
            return
        ks = np.arange(self._next_k, last_k + 1, dtype=np.int64)
        self._next_k = int(last_k) + 1
        times = ks * (self._period_ns * 1e-9)
        samples = self._sim.advance(float(times[-1]), self._throttle, times)
        for k, s in zip(ks.tolist(), samples):
            if not self.context.ok():
                return                     # shut down mid-burst (SIGINT/SIGTERM)
            self._publish_sample(self._start_ns + k * self._period_ns, s)
            self._publish_state(s, self._start_ns + k * self._period_ns)
            self._performance(s)
        self._progress.flushed(now_ns)

    def _publish_sample(self, stamp_ns: int, s: VehicleSample) -> None:
        sec, nsec = divmod(stamp_ns, 1_000_000_000)
        tw = TwistStamped()
        ac = AccelStamped()
        js = JointState()
        ft = WrenchStamped()
        rs = WrenchStamped()
        for msg in (tw, ac, js, ft, rs):
            msg.header.stamp.sec, msg.header.stamp.nanosec = sec, nsec
            msg.header.frame_id = FRAME
        tw.twist.linear.x = s.speed_m_s
        ac.accel.linear.x = s.acceleration_m_s2
        js.name = ['pump', 'turbine', 'sprocket']
        r = self.model.vehicle.sprocket_radius_m
        w_s = s.speed_m_s / r
        js.position = [math.nan] * 3
        js.velocity = [s.pump_speed_rpm / RPM, s.turbine_speed_rpm / RPM, w_s]
        m_p, m_t, _ = self.model.converter.torques(s.pump_speed_rpm / RPM,
                                                   s.turbine_speed_rpm / RPM)
        js.effort = [m_p, m_t, s.traction_force_n * r]
        ft.wrench.force.x = s.traction_force_n
        comp = self.model.resistances.components(self.model.vehicle.mass_kg, s.speed_m_s)
        rs.wrench.force.x = s.resistance_n
        rs.wrench.force.y, rs.wrench.force.z = comp['propulsion'], comp['rolling']
        rs.wrench.torque.x, rs.wrench.torque.y = comp['grade'], comp['air']
        for name, msg in zip(SAMPLE_TOPICS, (tw, ac, js, ft, rs)):
            self._pubs[name].publish(msg)
            self._published[name] += 1
            self._progress.published(name, stamp_ns)

    def _publish_state(self, s: VehicleSample, stamp_ns: int) -> None:
        changed = (s.gear, s.shifting, s.locked) != (self._gear, self._shifting, self._locked)
        if s.gear != self._gear:
            self._gear = s.gear
            self._gear_pub.publish(String(data=s.gear))
        if s.shifting != self._shifting:
            self._shifting = s.shifting
            self._shift_pub.publish(Bool(data=s.shifting))
        if changed:
            self._locked = s.locked
            msg = diagnostic_array(ns_to_stamp(stamp_ns), status(
                'transmission', HARDWARE_ID, 'ok',
                f"gear {s.gear}{', shifting' if s.shifting else ''}"
                f"{', locked' if s.locked else ''}",
                {'gear': s.gear, 'shifting': s.shifting, 'locked': s.locked}))
            self._transmission_pub.publish(msg)

    def _performance(self, s: VehicleSample) -> None:
        perf = self._perf
        changed = False
        prev = self._prev
        if prev is not None and self._sim is not None and self._launch is not None:
            t0, x0 = self._launch
            if perf['t_d_s'] == '' and s.speed_m_s >= self._target > prev.speed_m_s:
                w = (self._target - prev.speed_m_s) / (s.speed_m_s - prev.speed_m_s)
                perf['t_d_s'] = repr(prev.t_s + w * (s.t_s - prev.t_s) - t0)
                perf['s_d_m'] = repr(prev.distance_m + w * (s.distance_m - prev.distance_m) - x0)
                changed = True
            shifts = [[t - t0, g] for t, ev, g in self._sim.shift_log
                      if ev == 'engaged' and t <= s.t_s]
            if json.dumps(shifts) != perf['shifts']:
                perf['shifts'] = json.dumps(shifts)
                changed = True
            locks = [t for t, ev, _ in self._sim.shift_log if ev == 'locked' and t <= s.t_s]
            if locks and perf['lockup_s'] == '':
                perf['lockup_s'] = repr(locks[0] - t0)
                changed = True
        self._max_v = max(self._max_v, s.speed_m_s)
        self._max_a = max(self._max_a, s.acceleration_m_s2)
        perf['max_speed_m_s'] = self._max_v
        perf['max_acceleration_m_s2'] = self._max_a
        self._prev = s
        if changed:
            reached = perf['t_d_s'] != ''
            if reached:
                t_d, s_d = float(str(perf['t_d_s'])), float(str(perf['s_d_m']))
                text = f't_d = {t_d:.2f} s, s_d = {s_d:.1f} m to {self._target:g} m/s'
            else:
                text = f'{self._target:g} m/s not reached yet'
            self._perf_pub.publish(status('starting_performance', HARDWARE_ID, 'ok', text,
                                          perf))
            if reached and not self._perf_logged:
                self._perf_logged = True
                log_outcome(self, True, f"starting performance: {text} (shifts {perf['shifts']})")

    def _diagnostics(self) -> None:
        sim = self._sim
        s = sim.sample() if sim is not None else None
        values = {'throttle': self._throttle, 'gear': self._gear,
                  'speed_m_s': s.speed_m_s if s else 0.0,
                  'pump_speed_rpm': s.pump_speed_rpm if s else 0.0,
                  'turbine_speed_rpm': s.turbine_speed_rpm if s else 0.0,
                  'locked': s.locked if s else False,
                  'samples_published': self._published['/vehicle/twist'],
                  'rate_hz': 1e9 / self._period_ns}
        self._diag_pub.publish(diagnostic_array(
            self.get_clock().now().to_msg(),
            status('vehicle_dynamics', HARDWARE_ID, 'ok' if sim is not None else 'warn',
                   'simulating' if sim is not None else 'waiting for the lab clock', values)))

    def close(self) -> None:
        """Log the per-topic publication counts (read by the campaign's loss check)."""
        self._progress.leave()
        print(PUBLISHED_TAG + json.dumps(self._published), flush=True)


def main(args: list[str] | None = None) -> int:
    """Entry point of ``vehicle_dynamics``."""
    return run_node(VehicleDynamicsNode, args, 'vehicle_dynamics')


if __name__ == '__main__':
    raise SystemExit(main())
