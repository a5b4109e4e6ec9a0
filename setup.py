# Copyright 2026 The zcbf_assist Authors
# SPDX-License-Identifier: Apache-2.0
"""ament_python package setup for zcbf_assist (also installs with pip)."""

from glob import glob

from setuptools import find_packages, setup

PACKAGE = 'zcbf_assist'

setup(
    name=PACKAGE,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + PACKAGE]),
        ('share/' + PACKAGE, ['package.xml']),
        ('share/' + PACKAGE + '/config', glob('config/*.yaml') + glob('config/*.xml')),
        ('share/' + PACKAGE + '/config/scenarios', glob('config/scenarios/*.yaml')),
        ('share/' + PACKAGE + '/config/scenarios2d', glob('config/scenarios2d/*.yaml')),
        ('share/' + PACKAGE + '/launch', glob('launch/*.launch.py')),
    ],
    python_requires='>=3.10',
    # ROS 2 itself (rclpy, message packages) comes from the ROS install or requirements.txt.
    install_requires=['numpy', 'numba', 'scipy', 'matplotlib', 'pyyaml'],
    zip_safe=True,
    maintainer='zcbf_assist maintainers',
    maintainer_email='maintainers@zcbf-assist.invalid',
    description='ISCSf-ZCBF safety assist for a WHILL Model CR wheelchair (ROS 2 Jazzy).',
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'zcbf-assist = zcbf_assist.cli:main',
            'depth_node = zcbf_assist.nodes.depth_node:main',
            'observer_node = zcbf_assist.nodes.observer_node:main',
            'assist_node = zcbf_assist.nodes.assist_node:main',
            'whill_sim_node = zcbf_assist.nodes.whill_sim_node:main',
            'sim_driver_node = zcbf_assist.nodes.sim_driver_node:main',
        ],
    },
)
