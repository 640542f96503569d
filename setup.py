"""ament_python package setup for inertia_lab (also installable with pip)."""

from glob import glob

from setuptools import find_packages, setup

package_name = 'inertia_lab'

NODES = ['gear_select', 'rs38_encoder', 'lab_clock', 'recorder', 'gravitational_estimator',
         'gx1_imu', 'pendulum_estimator', 'delta_estimator', 'vehicle_dynamics',
         'indirect_delta_estimator', 'view']

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test', 'test.*']),
    package_data={package_name: ['py.typed']},
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        ('share/' + package_name + '/config', glob('config/*.yaml')),
    ],
    python_requires='>=3.11',
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='inertia_lab developers',
    maintainer_email='inertia-lab@example.org',
    description='Emulated tracked-vehicle inertia test lab on ROS 2 Jazzy (Alexa et al. 2020).',
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            *(f'{node} = {package_name}.nodes.{node}:main' for node in NODES),
            f'inertia-lab = {package_name}.cli.main:main',
        ],
    },
)
