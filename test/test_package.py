# Copyright 2026 The zcbf_assist Authors
# SPDX-License-Identifier: Apache-2.0
"""The ament_python package: colcon build, executables, launch file, package.xml."""

import ast
import os
from pathlib import Path
import shutil
import subprocess
import sys
import xml.etree.ElementTree as ElementTree

import pytest

from zcbf_assist.bringup.processes import GRAPH

ROOT = Path(__file__).resolve().parents[1]
EXECUTABLES = {'zcbf-assist', 'depth_node', 'observer_node', 'assist_node', 'whill_sim_node',
               'sim_driver_node'}


def test_launch_file_names_every_node_and_parameter_file() -> None:
    text = (ROOT / 'launch' / 'zcbf_assist.launch.py').read_text()
    tree = ast.parse(text)
    executables = {kw.value.value for node in ast.walk(tree) if isinstance(node, ast.Call)
                   for kw in node.keywords if kw.arg == 'executable'}
    assert executables == {name for name, _c, _r in GRAPH} | {'sim_driver_node'}
    for _name, config_file, remaps in GRAPH:
        assert f"'{config_file}'" in text and (ROOT / 'config' / config_file).is_file()
        for remap in remaps:
            source, target = remap.split(':=')
            assert f"('{source}', '{target}')" in text or target in text


def test_package_xml_declares_the_runtime_dependencies() -> None:
    root = ElementTree.parse(ROOT / 'package.xml').getroot()
    assert root.get('format') == '3' and root.findtext('name') == 'zcbf_assist'
    depends = {e.text for e in root.findall('exec_depend')}
    assert {'rclpy', 'std_msgs', 'sensor_msgs', 'geometry_msgs', 'nav_msgs',
            'diagnostic_msgs', 'python3-numpy', 'python3-opencv'} <= depends
    assert root.find('export/build_type').text == 'ament_python'


def test_setup_py_keeps_ros_wheels_out_of_install_requires() -> None:
    text = (ROOT / 'setup.py').read_text()
    assert 'ros-jazzy' not in text and 'rclpy' not in text.split('install_requires')[1][:200]


@pytest.mark.skipif(shutil.which('colcon') is None and
                    not (Path(sys.executable).parent / 'colcon').exists(),
                    reason='colcon is not installed')
def test_colcon_build_installs_every_executable(tmp_path: Path) -> None:
    colcon = shutil.which('colcon') or str(Path(sys.executable).parent / 'colcon')
    source = tmp_path / 'src' / 'zcbf_assist'
    shutil.copytree(ROOT, source, ignore=shutil.ignore_patterns(
        '.venv', '.git', 'out', 'build', 'install', 'log', '__pycache__', '*.egg-info',
        '.pytest_cache', '.ruff_cache'))
    result = subprocess.run([colcon, 'build', '--base-paths', 'src'], cwd=tmp_path,
                            capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, result.stdout[-3000:] + result.stderr[-3000:]
    lib = tmp_path / 'install' / 'zcbf_assist' / 'lib' / 'zcbf_assist'
    assert EXECUTABLES <= {p.name for p in lib.iterdir()}
    share = tmp_path / 'install' / 'zcbf_assist' / 'share' / 'zcbf_assist'
    assert (share / 'launch' / 'zcbf_assist.launch.py').is_file()
    assert (share / 'config' / 'scenarios' / 'paper-4.3.yaml').is_file()
    site = next((tmp_path / 'install' / 'zcbf_assist' / 'lib').glob('python3*/site-packages'))
    env = dict(os.environ, PYTHONPATH=str(site),
               AMENT_PREFIX_PATH=str(tmp_path / 'install' / 'zcbf_assist'))
    probe = subprocess.run(
        [sys.executable, '-c', 'import zcbf_assist.sim.scenario as s; '
         'print(s.config_dir()); print(len(s.shipped_scenarios()))'],
        cwd=tmp_path, env=env, capture_output=True, text=True, timeout=60)
    assert probe.returncode == 0, probe.stderr
    assert str(share) in probe.stdout and int(probe.stdout.split()[-1]) >= 6


def test_readme_parameter_table_is_generated_from_the_definitions() -> None:
    from zcbf_assist.params import parameter_table

    text = (ROOT / 'README.md').read_text()
    begin = text.index('<!-- parameter-table:begin')
    begin = text.index('\n', begin) + 1
    end = text.index('<!-- parameter-table:end -->')
    assert text[begin:end].strip() == parameter_table().strip(), \
        'README parameter table is stale: paste the output of `zcbf-assist params`'
