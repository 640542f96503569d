"""inertia_lab stays a valid ROS 2 ament_python package: package.xml (format 3) and a real
colcon build that installs every node, the package marker, package.xml and the config."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
NODES = ['gear_select', 'rs38_encoder', 'lab_clock', 'recorder', 'gravitational_estimator',
         'gx1_imu', 'pendulum_estimator', 'delta_estimator', 'vehicle_dynamics',
         'indirect_delta_estimator', 'view']


def test_package_xml_is_format_3_ament_python_with_its_dependencies() -> None:
    root = ET.parse(ROOT / 'package.xml').getroot()
    assert root.tag == 'package' and root.get('format') == '3'
    assert root.findtext('name') == 'inertia_lab'
    assert root.find('export/build_type').text == 'ament_python'
    run = {e.text for e in root.findall('exec_depend')}
    assert {'rclpy', 'std_msgs', 'std_srvs', 'sensor_msgs', 'diagnostic_msgs',
            'rosgraph_msgs'} <= run
    assert {e.text for e in root.findall('test_depend')} >= {'python3-pytest'}


def test_colcon_build_installs_nodes_marker_and_config(tmp_path: Path) -> None:
    colcon = shutil.which('colcon') or str(Path(sys.executable).parent / 'colcon')
    if not Path(colcon).exists():
        pytest.skip('colcon is not installed (requirements-test.txt installs it)')
    src = tmp_path / 'src' / 'inertia_lab'
    shutil.copytree(ROOT, src, ignore=shutil.ignore_patterns(
        '.git', '.venv', 'bags', 'build', 'install', 'log', '*.egg-info', '__pycache__'))
    env = dict(os.environ, AMENT_PREFIX_PATH=sys.prefix,
               PATH=f'{Path(sys.executable).parent}{os.pathsep}{os.environ["PATH"]}')
    proc = subprocess.run([colcon, 'build', '--base-paths', 'src'], cwd=tmp_path, env=env,
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    install = tmp_path / 'install' / 'inertia_lab'
    for node in [*NODES, 'inertia-lab']:
        assert (install / 'lib' / 'inertia_lab' / node).is_file(), node
    share = install / 'share'
    assert (share / 'ament_index' / 'resource_index' / 'packages' / 'inertia_lab').is_file()
    assert (share / 'inertia_lab' / 'package.xml').is_file()
    assert (share / 'inertia_lab' / 'config' / 'lab.yaml').is_file()


def test_the_project_speaks_of_itself_not_of_its_tracker() -> None:
    # README, docs, config, code, scripts and tests say what a thing is, not which numbered
    # work item of the tracker brought it
    import re
    word = 'iss' + 'ue'                   # spelt apart so that this file does not match itself
    pattern = re.compile(rf'\b{word}\s*[0-9]+|\({word}[:\s]', re.IGNORECASE)
    paths = [ROOT / 'README.md', *ROOT.glob('docs/**/*.md'), *ROOT.glob('config/*.yaml'),
             *ROOT.glob('inertia_lab/**/*.py'), *ROOT.glob('scripts/*'),
             *ROOT.glob('test/**/*.py')]
    found = [f'{p.relative_to(ROOT)}:{n}: {line.strip()}'
             for p in paths if p.is_file()
             for n, line in enumerate(p.read_text(errors='replace').splitlines(), 1)
             if pattern.search(line)]
    assert not found, '\n'.join(found)


@pytest.mark.parametrize('given, expected', [(None, '1'), ('3', '3')])
def test_importing_the_package_sets_one_blas_thread_unless_told(
        given: str | None, expected: str) -> None:
    # the last bit of a fit must not depend on how many CPUs the machine has
    env = {k: v for k, v in os.environ.items()
           if k not in ('OPENBLAS_NUM_THREADS', 'OMP_NUM_THREADS', 'MKL_NUM_THREADS')}
    if given is not None:
        env['OPENBLAS_NUM_THREADS'] = given
    out = subprocess.run([sys.executable, '-c', 'import os, inertia_lab; '
                          "print(os.environ['OPENBLAS_NUM_THREADS'], "
                          "os.environ['OMP_NUM_THREADS'])"],
                         env=env, capture_output=True, text=True, check=True).stdout.split()
    assert out == [expected, '1']
