"""gx1_imu: the three-wire pendulum (Alexa et al. 2020, Section 5.2) and the 3DM-GX1 on it.

Publishes /pendulum/imu/data (sensor_msgs/Imu, REP-145, frame 'gx1_link') at
``sample_rate_hz`` in lab time, continuously (also at rest), every sample due up to now with
header.stamp = its sampling instant (k / rate on the lab-time grid); /pendulum/item (latched)
names what is mounted. Ground truth only on /sim/pendulum/state (JointState 'platform_twist',
every ``truth_decimation``-th sample) and /sim/pendulum/run (latched DiagnosticStatus).

Services: ~/swing (Trigger) twists the platform to ``initial_twist_deg`` and releases it from
rest (refused while it swings, or until it has rested ``min_rest_s`` after a stop); ~/stop
(Trigger) catches the platform and brings it to rest at zero twist. Parameters ``part``
('platform' or a catalog part) and ``initial_twist_deg`` can be changed between swings
(refused during one); every other parameter only at start. The ``fault_*`` parameters inject
sensor faults into /pendulum/imu/data (:mod:`inertia_lab.instruments.faults`;
default none); the truth topics stay exact.
"""

from __future__ import annotations

import json
from typing import Any

import numpy as np
import rclpy
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from rcl_interfaces.msg import SetParametersResult
from rclpy.node import Node
from sensor_msgs.msg import Imu, JointState
from std_msgs.msg import String
from std_srvs.srv import Trigger

from inertia_lab.errors import ConfigError
from inertia_lab.estimation.parts import PartsCatalog
from inertia_lab.instruments.sampling import SampleGrid
from inertia_lab.instruments.faults import ImuFaultInjector
from inertia_lab.instruments.gx1 import Gx1Model
from inertia_lab.params.faults import imu_faults_from
from inertia_lab.params.pendulum import (PENDULUM_SIM_SPECS, PLATFORM_ITEM, catalog_from,
                                         gx1_from, resolve_catalog_path, trifilar_from)
from inertia_lab.physics.trifilar import TrifilarConfig, TrifilarRun, released
from inertia_lab.ros.cdr import encode_imus
from inertia_lab.ros.diagnostics import PUBLISHED_TAG, diagnostic_array, status
from inertia_lab.lockstep import Role
from inertia_lab.ros.parameters import declare_and_resolve
from inertia_lab.ros.progress import ProgressReporter, flush_on_clock
from inertia_lab.ros.qos import LATCHED, SENSOR_STREAM, STATUS
from inertia_lab.ros.runner import run_node
from inertia_lab.ros.stream_services import add_stream_services
from inertia_lab.ros.stamps import ns_to_stamp

__all__ = ['FRAME_ID', 'Gx1ImuNode', 'JOINT', 'check_part', 'main']

FRAME_ID = 'gx1_link'
JOINT = 'platform_twist'
IMU_TOPIC = '/pendulum/imu/data'
STATE_TOPIC = '/sim/pendulum/state'
RUNTIME_PARAMS = ('part', 'initial_twist_deg')


def check_part(name: str, catalog: PartsCatalog) -> tuple[float, float]:
    """(mass kg, inertia kg m^2) of ``name`` on the platform; ConfigError naming 'part'."""
    if name == PLATFORM_ITEM:
        return 0.0, 0.0
    if name not in catalog.names:
        raise ConfigError(f"parameter 'part' = {name!r} must be {PLATFORM_ITEM!r} or a part "
                          f"of the catalog: {', '.join(catalog.names)}")
    part = catalog.get(name)
    return part.mass_kg, part.inertia_kg_m2


class Gx1ImuNode(Node):
    """Integrates the pendulum in lab time and samples it with the 3DM-GX1 model."""

    def __init__(self) -> None:
        super().__init__('gx1_imu')
        self._params = declare_and_resolve(self, PENDULUM_SIM_SPECS)
        self._specs = {spec.name: spec for spec in PENDULUM_SIM_SPECS}
        self._catalog = catalog_from(self._params)
        self._catalog_path = str(resolve_catalog_path(str(self._params['catalog_path'])))
        self._part = str(self._params['part'])
        self._config = self._make_config(self._part, float(self._params['initial_twist_deg']))
        self._gx1_cfg = gx1_from(self._params)
        self._gx1 = Gx1Model(self._gx1_cfg, np.random.default_rng(int(self._params['seed'])))
        self._period_ns = max(1, round(1e9 / self._gx1_cfg.rate_hz))
        faults = imu_faults_from(self._params)            # ConfigError: exit 2, named
        self._faults = ImuFaultInjector(faults) if faults.active else None
        self._grid = SampleGrid(self._period_ns)
        self._run: TrifilarRun | None = None
        self._run_config: TrifilarConfig | None = None
        self._release_ns = 0
        self._last_clock_ns = 0         # the latest /clock message (ns)
        self._rest_since_ns: int | None = None   # None: at rest since start
        self._run_id = 0
        self._run_samples = 0
        self._published = {IMU_TOPIC: 0, STATE_TOPIC: 0}
        self._truth_every = int(self._params['truth_decimation'])
        self._truth_msg = JointState()
        self._truth_msg.name = [JOINT]
        self._truth_msg.position = [0.0]
        self._truth_msg.velocity = [0.0]
        self._truth_msg.effort = [float('nan')]   # not simulated; NaN, not [] (see rs38_encoder)
        self._pub = self.create_publisher(Imu, IMU_TOPIC, SENSOR_STREAM)
        self._truth_pub = self.create_publisher(JointState, STATE_TOPIC, SENSOR_STREAM)
        self._run_pub = self.create_publisher(DiagnosticStatus, '/sim/pendulum/run', LATCHED)
        self._item_pub = self.create_publisher(String, '/pendulum/item', LATCHED)
        self._diag_pub = self.create_publisher(DiagnosticArray, '/diagnostics', STATUS)
        self._item_pub.publish(String(data=self._part))
        self.create_service(Trigger, '~/swing', self._on_swing)
        self.create_service(Trigger, '~/stop', self._on_stop)
        # ~/published_counts, ~/matched_subscriptions: for a launcher (ros/stream_services)
        add_stream_services(self, self._published, {IMU_TOPIC: self._pub,
                                                    STATE_TOPIC: self._truth_pub})
        self.add_on_set_parameters_callback(self._on_set_parameters)
        self._progress = ProgressReporter(self, Role.PRODUCER, tuple(self._published))
        self.create_timer(self._period_ns * 1e-9, self._flush)
        flush_on_clock(self, self._flush)
        self.create_timer(float(self._params['diagnostics_period_s']), self._diagnostics)
        self.get_logger().info(f'{self._part} on the platform (catalog {self._catalog_path})')

    def _make_config(self, part: str, twist_deg: float) -> TrifilarConfig:
        mass, inertia = check_part(part, self._catalog)
        return trifilar_from(self._params, mass, inertia, twist_deg)

    # -- parameters and services -------------------------------------------------------------

    def _on_set_parameters(self, params: list[Any]) -> SetParametersResult:
        new = {'part': self._part, 'initial_twist_deg': self._params['initial_twist_deg']}
        for param in params:
            if param.name == 'use_sim_time':
                continue
            if param.name not in RUNTIME_PARAMS:
                return SetParametersResult(
                    successful=False, reason=f"'{param.name}' can only be set at start")
            if self._run is not None:
                return SetParametersResult(
                    successful=False, reason=f"cannot change '{param.name}' during a swing")
            try:
                new[param.name] = self._specs[param.name].check(param.value)
            except ConfigError as err:
                return SetParametersResult(successful=False, reason=str(err))
        try:
            config = self._make_config(str(new['part']), float(new['initial_twist_deg']))
        except ConfigError as err:
            return SetParametersResult(successful=False, reason=str(err))
        self._config = config
        self._params['initial_twist_deg'] = new['initial_twist_deg']
        if new['part'] != self._part:
            self._part = str(new['part'])
            self._item_pub.publish(String(data=self._part))
            self.get_logger().info(f'{self._part} mounted on the platform')
        return SetParametersResult(successful=True)

    def _on_swing(self, _req: Trigger.Request, res: Trigger.Response) -> Trigger.Response:
        res.success, res.message = self._swing()
        # one logging call site per severity: rclpy refuses a site that changes severity
        if res.success:
            self.get_logger().info('swing: ' + res.message)
        else:
            self.get_logger().warning('swing refused: ' + res.message)
        return res

    def _swing(self) -> tuple[bool, str]:
        if self._run is not None:
            return False, f'swing {self._run_id} is in progress (call ~/stop first)'
        self._flush()
        now = self._lab_now_ns()
        min_rest = float(self._params['min_rest_s'])
        if self._rest_since_ns is not None and (now - self._rest_since_ns) * 1e-9 < min_rest:
            rested = (now - self._rest_since_ns) * 1e-9
            return False, (f'the platform has rested {rested:.2f} s of lab time since the '
                           f'stop; min_rest_s = {min_rest:g} s')
        self._run_config = self._config
        self._run = released(self._config)      # a repeated swing: integrated once
        self._release_ns = now
        self._run_id += 1
        self._run_samples = 0
        self._publish_run(complete=False)
        return True, (f'swing {self._run_id}: {self._part} released from '
                      f'{self._config.initial_twist_deg:g} deg')

    def _on_stop(self, _req: Trigger.Request, res: Trigger.Response) -> Trigger.Response:
        if self._run is None:
            res.success, res.message = True, 'the platform is already at rest'
            return res
        self._flush()
        self._publish_run(complete=True)
        self._run = None
        self._rest_since_ns = self._lab_now_ns()
        res.success, res.message = True, f'swing {self._run_id} stopped'
        self.get_logger().info(res.message)
        return res

    # -- simulation --------------------------------------------------------------------------
    def _lab_now_ns(self) -> int:
        """Lab time (ns): the node's clock, or the latest /clock message if rclpy has not
        applied it yet (a command's instant must not depend on which came first)."""
        return max(self.get_clock().now().nanoseconds, self._last_clock_ns)

    def _flush(self, clock_ns: int = 0) -> None:
        """Publish every sample due up to now (a faster-than-real-time clock jumps)."""
        if clock_ns:
            self._last_clock_ns = clock_ns
        now_ns = max(self.get_clock().now().nanoseconds, clock_ns)
        ks = self._grid.due(now_ns)
        if ks.size == 0:
            self._progress.flushed(now_ns)
            return
        stamps = ks * self._period_ns
        n = stamps.size
        if self._run is None:
            phi, rate, accel_up = np.zeros(n), np.zeros(n), np.zeros(n)
        else:
            tr = self._run.evaluate((stamps - self._release_ns) * 1e-9)
            phi, rate, accel_up = tr.phi, tr.phi_dot, -tr.z_ddot
            self._run_samples += n
        batch = self._gx1.sample(phi, rate, accel_up)
        gyro, keep = batch.gyro_rad_s, None
        if self._faults is not None:             # sensor faults
            keep, gyro = self._faults.apply(stamps, gyro,
                                            self._release_ns if self._run_id else None)
        # serialized here in one numpy pass and published as bytes: about half the CPU of
        # filling an Imu per sample and letting rclpy serialize it
        raws = encode_imus(FRAME_ID, stamps, batch.orientation_xyzw,
                           batch.orientation_covariance, gyro,
                           batch.angular_velocity_covariance, batch.accel_m_s2,
                           batch.linear_acceleration_covariance)
        truth, every, period = self._truth_msg, self._truth_every, self._period_ns
        publish, published, progress = self._pub.publish, self._published, self._progress
        for i, stamp_ns in enumerate(stamps.tolist()):
            try:
                if keep is None or keep[i]:
                    publish(raws[i])
                    published[IMU_TOPIC] += 1
                    progress.published(IMU_TOPIC, stamp_ns)
                if (stamp_ns // period) % every == 0:
                    truth.header.stamp = ns_to_stamp(int(stamp_ns))
                    truth.position[0] = float(phi[i])
                    truth.velocity[0] = float(rate[i])
                    self._truth_pub.publish(truth)
                    published[STATE_TOPIC] += 1
                    progress.published(STATE_TOPIC, stamp_ns)
            except Exception:
                # SIGINT/SIGTERM shut the context down while this burst was going out
                if rclpy.ok():
                    raise
                return
        progress.flushed(now_ns)

    def _publish_run(self, complete: bool) -> None:
        cfg = self._run_config
        assert cfg is not None
        part_mass, part_inertia = cfg.part_mass_kg, cfg.part_inertia_kg_m2
        values = {
            'run_id': self._run_id, 'item': self._part, 'complete': complete,
            'platform_mass_kg': repr(cfg.platform_mass_kg), 'part_mass_kg': repr(part_mass),
            'total_mass_kg': repr(cfg.total_mass_kg),
            'platform_inertia_kg_m2': repr(cfg.platform_inertia_kg_m2),
            'part_inertia_kg_m2': repr(part_inertia),
            'total_inertia_kg_m2': repr(cfg.total_inertia_kg_m2),
            'initial_twist_deg': repr(cfg.initial_twist_deg),
            'exact_period_s': repr(float(cfg.exact_period())),
            'small_angle_period_s': repr(cfg.small_angle_period()),
            'platform_radius_m': repr(cfg.platform_radius_m),
            'disk_radius_m': repr(cfg.disk_radius_m), 'wire_length_m': repr(cfg.wire_length_m),
            'gravity_m_s2': repr(cfg.gravity_m_s2),
            'viscous_damping_n_m_s': repr(cfg.viscous_damping_n_m_s),
            'drag_damping_n_m_s2': repr(cfg.drag_damping_n_m_s2),
            'release_ns': self._release_ns,
            'stop_ns': self._lab_now_ns() if complete else '',
            'imu_samples_in_run': self._run_samples,
        }
        self._run_pub.publish(status('pendulum_run', 'trifilar_pendulum', 'ok',
                                     f'swing {self._run_id} ' + ('stopped' if complete
                                                                 else 'released'), values))

    def _diagnostics(self) -> None:
        state = 'swinging' if self._run is not None else 'at rest'
        self._diag_pub.publish(diagnostic_array(
            self.get_clock().now().to_msg(),
            status('gx1_imu', 'gx1_platform', 'ok', f'{state}, {self._part} on the platform',
                   {'state': state, 'item': self._part, 'swings': self._run_id,
                    'samples_published': self._published[IMU_TOPIC],
                    'rate_hz': self._gx1_cfg.rate_hz, **self._fault_values()})))

    def _fault_values(self) -> dict[str, object]:
        """What the fault injection is doing (simulator side; the estimator never reads it)."""
        if self._faults is None:
            return {'fault_injection': 'none'}
        return {'fault_injection': ','.join(self._faults.faults.active),
                **{f'injected_{k}': v for k, v in self._faults.injected.items()}}

    def close(self) -> None:
        """Log the per-topic publication counts (read by the campaign's loss check)."""
        self._progress.leave()
        print(PUBLISHED_TAG + json.dumps(self._published), flush=True)


def main(args: list[str] | None = None) -> int:
    """Entry point of ``gx1_imu``."""
    return run_node(Gx1ImuNode, args, 'gx1_imu')


if __name__ == '__main__':
    raise SystemExit(main())
