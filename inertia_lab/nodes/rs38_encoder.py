"""rs38_encoder: the gravitational rig (drum, drop, friction) and the RS-38 encoder on it.

Publishes /drive_wheel/joint_states (what the instrument measures) at the sampling rate, and the
ground truth on /sim/rig/joint_states, /sim/rig/phase and /sim/rig/run (for tests and the
report only). Subscribes /transmission/gear and /transmission/shift_in_progress. Service
~/release (std_srvs/Trigger) drops the weight. ``drop_mass_kg`` may be changed between runs
(``ros2 param set`` style, through the parameter services). The ``fault_*`` parameters inject
sensor faults into the published stream (:mod:`inertia_lab.instruments.faults`;
default none); the truth topics stay exact.
"""

from __future__ import annotations

import json
import math
import time

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from rcl_interfaces.msg import SetParametersResult
from rclpy.node import Node
from sensor_msgs.msg import JointState
from std_msgs.msg import Bool, Float64, String
from std_srvs.srv import Trigger

from inertia_lab.ros.logging import log_outcome
from inertia_lab.ros.diagnostics import PUBLISHED_TAG
from inertia_lab.errors import ConfigError
from inertia_lab.instruments.faults import EncoderFaultInjector
from inertia_lab.instruments.rs38 import RS38Encoder
from inertia_lab.instruments.sampling import SampleGrid
from inertia_lab.params.faults import encoder_faults_from
from inertia_lab.params.nodes import RIG_SPECS, drop_from, encoder_from, gear_loads_from
from inertia_lab.physics.rig import DropTrajectory, RigPhase
from inertia_lab.ros.cdr import encode_joint_states
from inertia_lab.ros.diagnostics import diagnostic_array, status
from inertia_lab.lockstep import Role
from inertia_lab.ros.parameters import declare_and_resolve
from inertia_lab.ros.progress import ProgressReporter, flush_on_clock
from inertia_lab.ros.qos import LATCHED, SENSOR_STREAM, STATUS
from inertia_lab.ros.runner import run_node
from inertia_lab.ros.stream_services import add_stream_services
from inertia_lab.ros.state_file import StateFile

__all__ = ['RS38EncoderNode', 'main']

JOINT = 'drive_sprocket'
#: The published effort: NaN, "not measured" (see :func:`_joint`).
EFFORT = math.nan
#: Longest wall time (s) a restarted rig waits for its subscribers before it samples.
RESTART_HOLD_S = 10.0


class RS38EncoderNode(Node):
    """Simulates the rig in lab time and samples it with the encoder."""

    def __init__(self) -> None:
        super().__init__('rs38_encoder')
        self._params = declare_and_resolve(self, RIG_SPECS)
        self._specs = {spec.name: spec for spec in RIG_SPECS}
        self._loads = gear_loads_from(self._params)
        self._encoder_cfg = encoder_from(self._params)
        self._encoder = RS38Encoder(self._encoder_cfg,
                                    np.random.default_rng(int(self._params['seed'])))
        self._period_ns = self._encoder_cfg.period_ns
        faults = encoder_faults_from(self._params)        # ConfigError: exit 2, named
        self._faults = EncoderFaultInjector(
            faults, np.random.default_rng([int(self._params['seed']), 1]),
            self._encoder_cfg.resolution_rad) if faults.active else None
        self._gear: str | None = None
        self._shifting = False
        self._trajectory: DropTrajectory | None = None
        self._release_ns = 0
        self._last_clock_ns = 0         # the latest /clock message (ns)
        self._angle_offset = 0.0
        self._phase = RigPhase.IDLE
        self._run_id = 0
        self._run_gear = ''
        self._grid = SampleGrid(self._period_ns)
        self._published = {'/drive_wheel/joint_states': 0, '/sim/rig/joint_states': 0}
        self._run_samples = 0
        self._truth_every = int(self._params['truth_decimation'])
        # The truth message is refilled per sample (publish() serializes at once); the
        # measured stream goes out as bytes (inertia_lab.ros.cdr.encode_joint_states).
        self._truth_msg = _joint(0.0, 0.0)
        self._pub = self.create_publisher(JointState, '/drive_wheel/joint_states', SENSOR_STREAM)
        self._truth_pub = self.create_publisher(JointState, '/sim/rig/joint_states',
                                                SENSOR_STREAM)
        self._phase_pub = self.create_publisher(String, '/sim/rig/phase', LATCHED)
        self._run_pub = self.create_publisher(DiagnosticStatus, '/sim/rig/run', LATCHED)
        self._diag_pub = self.create_publisher(DiagnosticArray, '/diagnostics', STATUS)
        self._mass_pub = self.create_publisher(Float64, '/rig/drop_mass', LATCHED)
        self._mass_pub.publish(Float64(data=float(self._params['drop_mass_kg'])))
        self.create_subscription(String, '/transmission/gear', self._on_gear, LATCHED)
        self.create_subscription(Bool, '/transmission/shift_in_progress', self._on_shift, LATCHED)
        self.create_service(Trigger, '~/release', self._on_release)
        # ~/published_counts, ~/matched_subscriptions: for a launcher (ros/stream_services)
        add_stream_services(self, self._published, {'/drive_wheel/joint_states': self._pub,
                                                    '/sim/rig/joint_states': self._truth_pub})
        self.add_on_set_parameters_callback(self._on_set_parameters)
        self._progress = ProgressReporter(self, Role.PRODUCER, tuple(self._published))
        self._phase_pub.publish(String(data=self._phase.value))
        # crashes: a run the previous instance did not finish is lost, not faked
        self._state = StateFile(str(self._params['state_file']), 'rs38_encoder')
        self._lost: list[int] = []
        self._lost_pending = False
        self._hold_until: float | None = None     # restarted: wall deadline of the hold
        self._resume(self._state.load())                             # ConfigError: exit 2
        self.create_timer(self._period_ns * 1e-9, self._tick)
        flush_on_clock(self, self._tick)
        self.create_timer(float(self._params['diagnostics_period_s']), self._diagnostics)

    # -- inputs ------------------------------------------------------------------------------

    def _on_gear(self, msg: String) -> None:
        self._gear = msg.data
        self._diagnostics()     # an operator waits for the rig to know the gear before release

    def _on_shift(self, msg: Bool) -> None:
        self._shifting = msg.data
        self._diagnostics()

    def _running(self) -> bool:
        return self._phase in (RigPhase.FALLING, RigPhase.RUNNING_DOWN)

    def _on_set_parameters(self, params) -> SetParametersResult:  # type: ignore[no-untyped-def]
        for param in params:
            if param.name == 'use_sim_time':
                continue
            if param.name != 'drop_mass_kg':
                return SetParametersResult(
                    successful=False, reason=f"'{param.name}' can only be set at start")
            if self._running():
                return SetParametersResult(
                    successful=False, reason='cannot change the weight during a run')
            try:
                mass = self._specs['drop_mass_kg'].check(param.value)
            except ConfigError as err:
                return SetParametersResult(successful=False, reason=str(err))
            if mass != self._params['drop_mass_kg']:
                self._params['drop_mass_kg'] = mass
                self._mass_pub.publish(Float64(data=float(mass)))
        return SetParametersResult(successful=True)

    def _on_release(self, _request: Trigger.Request,
                    response: Trigger.Response) -> Trigger.Response:
        response.success, response.message = self._release()
        log_outcome(self, response.success, ('release: ' if response.success else
                                             'release refused: ') + response.message)
        return response

    def _release(self) -> tuple[bool, str]:
        if self._running():
            return False, f'run {self._run_id} is in progress ({self._phase.value})'
        if self._gear is None:
            return False, 'no gear engaged (nothing received on /transmission/gear)'
        if self._shifting:
            return False, 'a gear shift is in progress'
        try:
            trajectory = DropTrajectory(drop_from(self._params), self._loads[self._gear])
        except ConfigError as err:
            return False, str(err)
        self._flush()
        self._trajectory = trajectory
        self._release_ns = self._lab_now_ns()
        self._run_id += 1
        self._run_gear = self._gear
        self._run_samples = 0
        self._set_phase(RigPhase.FALLING)
        self._publish_run(complete=False)
        self._lost_pending = False
        self._save(complete=False)
        return True, (f'run {self._run_id}: {self._params["drop_mass_kg"]:g} kg released in '
                      f'gear {self._gear}')

    # -- simulation --------------------------------------------------------------------------
    def _set_phase(self, phase: RigPhase) -> None:
        if phase is not self._phase:
            self._phase = phase
            self._phase_pub.publish(String(data=phase.value))

    def _tick(self, clock_ns: int = 0) -> None:
        self._flush(clock_ns)

    def _lab_now_ns(self) -> int:
        """Lab time (ns): the node's clock, or the latest /clock message if rclpy has not
        applied it yet (a release's instant must not depend on which came first)."""
        return max(self.get_clock().now().nanoseconds, self._last_clock_ns)

    def _flush(self, clock_ns: int = 0) -> None:
        """Publish every sample due up to now (a faster-than-real-time clock jumps)."""
        if clock_ns:
            self._last_clock_ns = clock_ns
        now_ns = max(self.get_clock().now().nanoseconds, clock_ns)
        if self._hold_until is not None and not self._subscribers_matched():
            self._progress.flushed(now_ns)      # nothing is due before it samples again
            return
        ks = self._grid.due(now_ns)
        if ks.size == 0:
            self._progress.flushed(now_ns)
            return
        stamps = self._encoder.sampling_instants_ns(ks * self._period_ns)
        angle, speed = self._true_state(stamps)
        if self._faults is None:
            samples = self._encoder.sample(stamps, angle)
        else:                                    # sensor faults: counter, then link
            origin = self._release_ns if self._run_id else None
            samples = self._faults.deliver(
                self._encoder.sample(stamps, self._faults.angles(stamps, angle, origin)),
                origin)
        stop_ns = self._stop_ns()
        # serialized in one numpy pass and published as bytes: filling a JointState per
        # sample and letting rclpy serialize it kept a slow machine's core busy in publish()
        n = len(samples)
        raws = encode_joint_states(
            JOINT, np.fromiter((s.stamp_ns for s in samples), np.int64, n),
            np.fromiter((s.position_rad for s in samples), np.float64, n),
            np.fromiter((s.velocity_rad_s for s in samples), np.float64, n), EFFORT)
        publish, truth = self._pub.publish, self._truth_msg
        sent = 0
        try:
            for sample, raw in zip(samples, raws):
                publish(raw)
                sent += 1
                if self._release_ns <= sample.stamp_ns <= stop_ns:
                    self._run_samples += 1
        finally:
            # counted as sent, also when SIGINT/SIGTERM cut a burst short (the loss check)
            self._published['/drive_wheel/joint_states'] += sent
            if sent:
                self._progress.published('/drive_wheel/joint_states',
                                         samples[sent - 1].stamp_ns)
        every = self._truth_every
        for i in np.nonzero(ks % every == 0)[0].tolist():
            truth.header.stamp.sec, truth.header.stamp.nanosec = divmod(int(stamps[i]),
                                                                        1_000_000_000)
            truth.position[0] = float(angle[i])
            truth.velocity[0] = float(speed[i])
            self._truth_pub.publish(truth)
            self._published['/sim/rig/joint_states'] += 1
            self._progress.published('/sim/rig/joint_states', int(stamps[i]))
        self._advance_phase(int(stamps[-1]))
        self._progress.flushed(now_ns)

    def _stop_ns(self) -> int:
        """Lab time (ns) of the current run's stop; -1 without a run."""
        if self._trajectory is None:
            return -1
        return self._release_ns + round(self._trajectory.stop_time_s * 1e9)

    def _true_state(self, stamps_ns: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        if self._trajectory is None:
            n = len(stamps_ns)
            return np.full(n, self._angle_offset), np.zeros(n)
        theta, omega, _ = self._trajectory.state((stamps_ns - self._release_ns) * 1e-9)
        return theta + self._angle_offset, omega

    def _advance_phase(self, stamp_ns: int) -> None:
        if self._trajectory is None:
            return
        phase = self._trajectory.phase((stamp_ns - self._release_ns) * 1e-9)
        self._set_phase(phase)
        if phase is RigPhase.STOPPED:
            self._angle_offset += self._trajectory.stop_angle_rad
            self._publish_run(complete=True)
            self._save(complete=True)
            self._trajectory = None

    def _publish_run(self, complete: bool) -> None:
        tr = self._trajectory
        assert tr is not None
        load, drop = tr.load, tr.drop
        values = {
            'run_id': self._run_id, 'gear': self._run_gear, 'complete': complete,
            'drop_mass_kg': drop.mass_kg, 'drum_radius_m': drop.drum_radius_m,
            'fall_height_m': drop.fall_height_m, 'gravity_m_s2': drop.gravity_m_s2,
            'inertia_kg_m2': load.inertia_kg_m2, 'coulomb_friction_nm': load.coulomb_nm,
            'viscous_friction_nm_s': load.viscous_nm_s,
            'release_ns': self._release_ns,
            'landing_ns': self._release_ns + round(tr.landing_time_s * 1e9),
            'stop_ns': self._stop_ns(),
            'fall_time_s': repr(tr.landing_time_s), 'rundown_time_s': repr(tr.stop_duration_s),
            'peak_speed_rad_s': repr(tr.landing_speed_rad_s),
            'encoder_samples_in_run': self._run_samples, 'lost': False,
        }
        self._run_pub.publish(status('rig_run', 'gravitational_rig', 'ok',
                                     f'run {self._run_id} ' + ('complete' if complete
                                                               else 'started'), values))

    def _diagnostics(self) -> None:
        level = 'ok' if self._gear is not None and not self._lost_pending else 'warn'
        lost = f'; run {self._lost[-1]} lost at a restart' if self._lost_pending else ''
        self._diag_pub.publish(diagnostic_array(
            self.get_clock().now().to_msg(),
            status('rs38_encoder', 'rs38_drive_sprocket', level,
                   f'{self._phase.value}, gear {self._gear or "unknown"}{lost}',
                   {'phase': self._phase.value, 'gear': self._gear or '',
                    'shifting': str(self._shifting).lower(), 'runs': self._run_id,
                    'samples_published': self._published['/drive_wheel/joint_states'],
                    'rate_hz': self._encoder_cfg.rate_hz, **self._fault_values(),
                    'lost_runs': ','.join(str(k) for k in self._lost)})))

    # -- crashes ---------------------------------------------------------------------
    def _resume(self, saved: dict | None) -> None:
        """Continue the numbering of the previous instance; if it stopped in the middle of a
        run, that run is lost: published as such on /sim/rig/run, never continued (the rig
        starts at rest, the count at 0 as an incremental encoder's after power-up)."""
        if saved is None:
            return
        # A restart mid-campaign has no campaign holding lab time until the recorder is
        # connected: sampling starts once every subscriber in the graph is matched (at most
        # RESTART_HOLD_S), so that nobody misses the first samples (volatile topics).
        self._hold_until = time.monotonic() + RESTART_HOLD_S
        try:
            self._run_id = int(saved['run_id'])
            complete = bool(saved['complete'])
        except (KeyError, TypeError, ValueError) as err:
            raise ConfigError(f"parameter 'state_file' = '{self._state.path}' holds no run of "
                              f'the rig ({type(err).__name__}: {err})') from None
        if complete or self._run_id == 0:
            self.get_logger().info(f'state file {self._state.path}: runs 1-{self._run_id} '
                                   'complete; the next run is ' + str(self._run_id + 1))
            return
        k = self._run_id
        self._lost.append(k)
        self._lost_pending = True
        why = (f'simulator restarted mid-run: run {k} was not simulated to its end; the rig '
               'starts at rest and the next release is run ' + str(k + 1))
        self.get_logger().warning(why)
        self._run_pub.publish(status('rig_run', 'gravitational_rig', 'warn', f'run {k} lost', {
            'run_id': k, 'gear': saved.get('gear', ''), 'complete': False, 'lost': True,
            'reason': why, 'drop_mass_kg': saved.get('drop_mass_kg', ''),
            'release_ns': saved.get('release_ns', '')}))
        self._save(complete=True)           # reported: a second restart does not lose it again

    def _subscribers_matched(self) -> bool:
        pubs = ((self._pub, '/drive_wheel/joint_states'),
                (self._truth_pub, '/sim/rig/joint_states'))
        if time.monotonic() < self._hold_until and not all(  # type: ignore[operator]
                0 < self.count_subscribers(topic) <= pub.get_subscription_count()
                for pub, topic in pubs):
            return False
        self._hold_until = None
        self.get_logger().info('sampling starts: ' + ', '.join(
            f'{topic} matched with {pub.get_subscription_count()} subscribers'
            for pub, topic in pubs))
        return True

    def _save(self, complete: bool) -> None:
        try:
            self._state.save({'run_id': self._run_id, 'complete': complete,
                              'gear': self._run_gear,
                              'drop_mass_kg': float(self._params['drop_mass_kg']),
                              'release_ns': self._release_ns})
        except OSError as err:
            self.get_logger().error(f'cannot write the state file: {err}')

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


def _joint(position: float, velocity: float) -> JointState:
    msg = JointState()
    msg.header.frame_id = ''
    msg.name = [JOINT]
    msg.position = [position]
    msg.velocity = [velocity]
    # NaN, not []: rclpy pads an empty trailing array in a way rosbags' strict CDR reader
    # rejects; the RS-38 measures no effort, and NaN says "not measured".
    msg.effort = [EFFORT]
    return msg


def main(args: list[str] | None = None) -> int:
    """Entry point of ``rs38_encoder``."""
    return run_node(RS38EncoderNode, args, 'rs38_encoder')


if __name__ == '__main__':
    raise SystemExit(main())
