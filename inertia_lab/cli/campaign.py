"""``inertia-lab campaign``: the emulated test campaign, the lab's main job.

Starts the recorder first, then the lab clock (held), the gear-select unit and the rig with
its RS-38 encoder, each as its own process; once the recorder is subscribed to every lab topic
it lets lab time run and, for each gear, engages it and drops the weight ``drops_per_gear``
times, each until the sprocket stops. Everything lands in one MCAP bag under ``bags/``.
"""

from __future__ import annotations

import argparse
import json
import datetime as dt
import os
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from inertia_lab.errors import ConfigError, InertiaLabError
from inertia_lab.params import load_node_parameters, resolve
from inertia_lab.params.nodes import CAMPAIGN_SPECS
from inertia_lab.ros.env import ros_environment
from inertia_lab.topics import TOPICS

__all__ = ['CampaignResult', 'add_arguments', 'run_campaign']

DEFAULT_PARAMS = Path('config/lab.yaml')
#: Wall time (s) given to in-flight messages after lab time is held and before nodes stop.
DRAIN_S = 0.5
#: Wall time (s) after the recorder's subscriptions are visible, for DDS matching to settle.
MATCH_SETTLE_S = 0.3


@dataclass
class CampaignResult:
    """What a campaign produced."""

    bag: Path
    runs: list[dict[str, str]] = field(default_factory=list)
    wall_s: float = 0.0
    lab_s: float = 0.0
    published: dict[str, int] = field(default_factory=dict)
    estimates: list[dict[str, str]] = field(default_factory=list)
    params_file: Path | None = None


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Arguments of ``inertia-lab campaign``."""
    parser.add_argument('--params-file', type=Path, default=None,
                        help='parameter file of every node (default: config/lab.yaml)')
    parser.add_argument('-o', '--output', type=Path, default=None,
                        help='bag directory to create (default: bags/campaign_<date>)')
    parser.add_argument('--speed', type=float, default=None,
                        help='lab seconds per wall second (default: lab_clock.speed_factor)')
    parser.add_argument('--real-time', action='store_true',
                        help='run on wall time, without /clock (use_sim_time false)')
    parser.add_argument('--gears', nargs='+', default=None, help='override campaign.gears')
    parser.add_argument('--drops', type=int, default=None,
                        help='override campaign.drops_per_gear')
    parser.add_argument('--classical-drops', type=int, default=None,
                        help='override campaign.classical_drops_per_gear')
    parser.add_argument('--quiet', action='store_true', help='print only the summary')


def _default_params() -> Path:
    if DEFAULT_PARAMS.exists():
        return DEFAULT_PARAMS
    from ament_index_python.packages import get_package_share_directory
    return Path(get_package_share_directory('inertia_lab')) / 'config' / 'lab.yaml'


def run_campaign(args: argparse.Namespace) -> CampaignResult:
    """Run the campaign described by ``args``; raise InertiaLabError on failure."""
    params_file = args.params_file or _default_params()
    given = load_node_parameters(params_file, 'campaign')
    if args.gears is not None:
        given['gears'] = args.gears
    if args.drops is not None:
        given['drops_per_gear'] = args.drops
    if getattr(args, 'classical_drops', None) is not None:
        given['classical_drops_per_gear'] = args.classical_drops
    plan = resolve(CAMPAIGN_SPECS, given, node='campaign')
    clock = load_node_parameters(params_file, 'lab_clock')
    speed = 1.0 if args.real_time else float(
        args.speed if args.speed is not None else clock.get('speed_factor', 20.0))
    if not speed > 0:
        raise ConfigError(f"--speed must be > 0, got {speed!r}")
    stamp = dt.datetime.now().strftime('%Y%m%d_%H%M%S')
    bag = args.output or Path('bags') / f'campaign_{stamp}'
    if bag.exists():
        raise ConfigError(f'output {bag} exists already; choose another with -o')
    bag.parent.mkdir(parents=True, exist_ok=True)
    env = ros_environment(dict(os.environ))
    say = (lambda *_: None) if args.quiet else (lambda text: print(text, flush=True))
    return _run(plan, params_file, bag, speed, not args.real_time, env, say)


def _run(plan: dict[str, Any], params_file: Path, bag: Path, speed: float, sim_time: bool,
         env: dict[str, str], say: Any) -> CampaignResult:
    from inertia_lab.cli.launch import ProcessGroup
    from inertia_lab.cli.operator import operator_session
    os.environ.update(env)

    log_dir = bag.parent / f'{bag.name}_logs'
    group = ProcessGroup(log_dir, env)
    ros = ['--ros-args', '--params-file', str(params_file),
           '-p', f'use_sim_time:={"true" if sim_time else "false"}']
    result = CampaignResult(bag, params_file=params_file)
    with operator_session(sim_time) as operator:
        _drive(plan, params_file, bag, speed, sim_time, say, group, ros, operator, result)
    return result


def _drive(plan: dict[str, Any], params_file: Path, bag: Path, speed: float, sim_time: bool,
           say: Any, group: Any, ros: list[str], operator: Any, result: CampaignResult) -> None:
    wall0 = time.monotonic()
    log_dir = group.log_dir
    try:
        say(f'recording to {bag}  (logs: {log_dir})')
        group.start('recorder', 'inertia_lab.nodes.recorder',
                    ['-o', str(bag), '--exclude-regex', '^/clock$', *ros])
        if sim_time:
            group.start('lab_clock', 'inertia_lab.nodes.lab_clock',
                        ['--ros-args', '--params-file', str(params_file),
                         '-p', 'start_paused:=true', '-p', f'speed_factor:={speed!r}'])
        group.start('gear_select', 'inertia_lab.nodes.gear_select', ros)
        group.start('rs38_encoder', 'inertia_lab.nodes.rs38_encoder', ros)
        group.start('gravitational_estimator', 'inertia_lab.nodes.gravitational_estimator',
                    ros)
        _wait_ready(operator, group, sim_time)
        lab0 = operator.now_s()
        say(f'lab ready; lab time runs at {speed:g}x' if sim_time else 'lab ready (real time)')
        drops = [plan['drop_mass_kg']] * plan['drops_per_gear'] \
            + [plan['classical_mass_kg']] * plan['classical_drops_per_gear']
        total = len(plan['gears']) * len(drops)
        for gear in plan['gears']:
            say(f'[gear {gear}] engaging through the hydraulic gear-select unit ...')
            operator.engage(gear)
            operator.sleep_lab(plan['settle_before_release_s'])
            for mass in drops:
                _check(group)
                ok, why = operator.set_double('rs38_encoder', 'drop_mass_kg', mass)
                if not ok:
                    raise InertiaLabError(f'cannot load {mass:g} kg: {why}')
                run = operator.release(plan['run_timeout_s'], speed)
                result.runs.append(run)
                estimate = operator.wait_estimate(len(result.runs))
                result.estimates.append(estimate)
                say(_progress_line(len(result.runs), total, run, estimate))
                operator.sleep_lab(plan['settle_after_stop_s'])
        result.lab_s = operator.now_s() - lab0
        _check(group)
    finally:
        result.wall_s = time.monotonic() - wall0
        _hold_lab_time(operator, group, sim_time)
        group.stop_all(['rs38_encoder', 'gear_select', 'gravitational_estimator', 'lab_clock'])
        group.stop('recorder', timeout_s=30.0)


def _progress_line(done: int, total: int, run: dict[str, str],
                   estimate: dict[str, str]) -> str:
    line = (f'[{done}/{total}] gear {run["gear"]:>3} {float(run["drop_mass_kg"]):4g} kg: '
            f'fall {float(run["fall_time_s"]):7.3f} s, peak '
            f'{float(run["peak_speed_rad_s"]):6.3f} rad/s, run-down '
            f'{float(run["rundown_time_s"]):6.3f} s')
    if not estimate:
        return line + ' | no estimate received'
    if estimate.get('valid') != 'true':
        return line + f' | estimate invalid: {estimate.get("reason")}'
    value, truth = float(estimate['i_echiv_kg_m2']), float(run['inertia_kg_m2'])
    return (line + f' | I_echiv {value:8.1f} kg·m² (truth {truth:g}, '
            f'{100 * (value / truth - 1):+.2f} %)')


def _hold_lab_time(operator: Any, group: Any, sim_time: bool) -> None:
    """Stop lab time and give the last published messages time to reach the recorder, so
    that stopping a publisher cannot drop what it has just sent."""
    if sim_time and 'lab_clock' in group.processes and group.processes['lab_clock'].alive():
        try:
            operator.call_trigger('/lab_clock/pause')
        except InertiaLabError:
            pass
    time.sleep(DRAIN_S)


def _check(group: Any) -> None:
    failed = group.failed()
    if failed:
        process = failed[0]
        raise InertiaLabError(f'node {process.name} exited with code {process.popen.poll()}:\n'
                              f'{process.log_tail()}')


def _wait_ready(operator: Any, group: Any, sim_time: bool) -> None:
    """Wait until every started node's topics are published and subscribed by the recorder,
    then start lab time (nothing is published before it runs)."""
    topics = {t.name: t.publisher for t in TOPICS
              if t.publisher in group.processes and t.name != '/clock'}
    deadline = time.monotonic() + 60.0
    missing = list(topics)
    while time.monotonic() < deadline:
        _check(group)
        missing = operator.unmatched('recorder', topics)
        if not missing:
            ok, text = operator.call_trigger('/recorder/matched_publishers')
            matched = json.loads(text) if ok else {}
            missing = [name for name in topics if matched.get(name, 0) < 1]
            if not missing:
                break
        time.sleep(0.05)
    else:
        raise InertiaLabError(f'the recorder is not connected to {", ".join(missing)}')
    listening = {'gravitational_estimator': ['/drive_wheel/joint_states', '/transmission/gear',
                                             '/rig/drop_mass']}
    for node, wanted in listening.items():
        if node in group.processes:
            operator.wait_for(f'{node} to subscribe',
                              lambda n=node, w=wanted: not operator.unsubscribed(n, w))
    time.sleep(MATCH_SETTLE_S)
    if sim_time:
        ok, message = operator.call_trigger('/lab_clock/start')
        if not ok:
            raise InertiaLabError(f'lab clock did not start: {message}')
        operator.wait_for('lab time', lambda: operator.now_s() > 0)


def main_campaign(args: argparse.Namespace) -> int:
    """CLI body: run and print the summary."""
    from inertia_lab.cli.summary import print_campaign_summary
    result = run_campaign(args)
    print_campaign_summary(result, sys.stdout)
    return 0
