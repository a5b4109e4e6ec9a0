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


class _Recorded:
    """Stand-in for a launch class: keeps its arguments (launch is not installable here)."""

    def __init__(self, *args, **kwargs) -> None:
        self.args, self.kwargs = args, kwargs


class _Configuration(_Recorded):
    def resolve(self, values: dict) -> str:
        return values[self.args[0]]


LAUNCH_FILE = ROOT / 'launch' / 'zcbf_assist.launch.py'


def _launch_description(monkeypatch, launch_file: Path = LAUNCH_FILE):
    """Import the launch file against recording stand-ins; return its description's entities."""
    import importlib.util
    import types

    modules = {}
    for name, attrs in {
        'launch': {'LaunchDescription': _Recorded},
        'launch.actions': {'DeclareLaunchArgument': _Recorded,
                           'SetEnvironmentVariable': _Recorded},
        'launch.conditions': {'IfCondition': _Recorded},
        'launch.substitutions': {'LaunchConfiguration': _Configuration},
        'launch_ros': {}, 'launch_ros.actions': {'Node': _Recorded},
        'ament_index_python': {}, 'ament_index_python.packages': {
            'get_package_share_directory': lambda package: str(ROOT)},
    }.items():
        module = types.ModuleType(name)
        for key, value in attrs.items():
            setattr(module, key, value)
        modules[name] = module
        monkeypatch.setitem(sys.modules, name, module)
    spec = importlib.util.spec_from_file_location('zcbf_launch', launch_file)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module.generate_launch_description().args[0]


def _launch_parts(monkeypatch, launch_file: Path = LAUNCH_FILE):
    entities = _launch_description(monkeypatch, launch_file)
    arguments = {e.args[0]: e.kwargs['default_value'] for e in entities
                 if 'default_value' in e.kwargs}
    nodes = {e.kwargs['executable']: e.kwargs for e in entities if 'executable' in e.kwargs}
    return arguments, nodes


def test_launch_file_starts_every_node_with_its_params_file_and_remaps(monkeypatch) -> None:
    from zcbf_assist.interfaces import NODE_TOPICS, PARAMS_ARGS, TOPIC_ARGS, TOPICS

    arguments, nodes = _launch_parts(monkeypatch)
    assert set(nodes) == {name for name, _c, _r in GRAPH} | {'sim_driver_node'}
    for name, config_file, remaps in GRAPH:
        params = nodes[name]['parameters']
        assert any(isinstance(p, _Configuration) and p.args[0] == PARAMS_ARGS[name]
                   for p in params)
        assert arguments[PARAMS_ARGS[name]].endswith(config_file)
        assert (ROOT / 'config' / config_file).is_file()
        # every remap of the bring-up, resolved with the launch arguments' defaults
        resolved = {source: target.resolve(arguments)
                    for source, target in nodes[name]['remappings']}
        assert resolved == dict(r.split(':=') for r in remaps), name
    for role, arg in TOPIC_ARGS.items():
        assert arguments[arg] == TOPICS[role].name
    assert set(NODE_TOPICS) == set(nodes)
    assert {'sim', 'scenario', 'use_sim_time'} <= set(arguments)


def test_launch_joy_topic_argument_reaches_every_joystick_subscriber(monkeypatch) -> None:
    # ros2 launch zcbf_assist zcbf_assist.launch.py joy_topic:=/x
    arguments, nodes = _launch_parts(monkeypatch)
    values = dict(arguments, joy_topic='/x')
    for name in ('assist_node', 'sim_driver_node'):
        resolved = {s: t.resolve(values) for s, t in nodes[name]['remappings']}
        assert resolved['joy'] == '/x'


def test_launch_test_catches_a_deleted_remap(monkeypatch, tmp_path: Path) -> None:
    # the launch test must fail on a graph that would sit in fail-safe for good
    text = (ROOT / 'launch' / 'zcbf_assist.launch.py').read_text()
    broken = tmp_path / 'broken.launch.py'
    broken.write_text(text.replace('for short, role in NODE_TOPICS[name].items()]',
                                   "for short, role in NODE_TOPICS[name].items()\n"
                                   "                   if short != 'obstacle_estimate']"))
    assert broken.read_text() != text
    arguments, nodes = _launch_parts(monkeypatch, broken)
    resolved = {s: t.resolve(arguments) for s, t in nodes['assist_node']['remappings']}
    expected = dict(r.split(':=') for n, _c, rs in GRAPH if n == 'assist_node' for r in rs)
    assert resolved != expected


def test_the_launch_tests_sources_are_the_ones_their_provenance_names() -> None:
    # tools/ros2_launch/src: copied jazzy archives (Apache-2.0), each with its LICENSE and the
    # sha256 recorded in tools/ros2_launch/README.md, the only sources setup.sh builds
    import hashlib
    import tarfile

    folder = ROOT / 'tools' / 'ros2_launch'
    readme = (folder / 'README.md').read_text()
    archives = sorted((folder / 'src').glob('*.tar.gz'))
    assert [a.name for a in archives] == ['launch.tar.gz', 'launch_ros.tar.gz',
                                          'rcl_interfaces.tar.gz', 'ros2cli.tar.gz',
                                          'rosidl_runtime_py.tar.gz']
    for archive in archives:
        digest = hashlib.sha256(archive.read_bytes()).hexdigest()
        assert f'{digest}  {archive.name}' in readme, archive.name
        with tarfile.open(archive) as tar:
            licence = tar.extractfile('LICENSE').read().decode()
        assert 'Apache License' in licence and 'Version 2.0' in licence, archive.name
    script = (folder / 'setup.sh').read_text()
    assert '../shared' not in script and '$here/src/$r.tar.gz' in script


def test_package_xml_declares_the_runtime_dependencies() -> None:
    root = ElementTree.parse(ROOT / 'package.xml').getroot()
    assert root.get('format') == '3' and root.findtext('name') == 'zcbf_assist'
    depends = {e.text for e in root.findall('exec_depend')}
    assert {'rclpy', 'std_msgs', 'sensor_msgs', 'geometry_msgs', 'nav_msgs',
            'diagnostic_msgs', 'rcl_interfaces', 'visualization_msgs', 'launch', 'launch_ros',
            'ament_index_python', 'python3-numpy', 'python3-opencv'} <= depends
    # every ROS package the code imports is declared
    imported = set()
    for path in (ROOT / 'zcbf_assist').rglob('*.py'):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
                imported.add(node.module.split('.')[0])
    ros = {m for m in imported if m.endswith(('_msgs', '_interfaces')) or m == 'rclpy'}
    assert ros <= depends, ros - depends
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


def test_the_docs_parameter_table_is_generated_from_the_definitions() -> None:
    from zcbf_assist.params import parameter_table

    text = (ROOT / 'docs' / 'PARAMETERS.md').read_text()
    begin = text.index('<!-- parameter-table:begin')
    begin = text.index('\n', begin) + 1
    end = text.index('<!-- parameter-table:end -->')
    assert text[begin:end].strip() == parameter_table().strip(), \
        'docs/PARAMETERS.md table is stale: paste the output of `zcbf-assist params`'


def test_the_docs_name_exactly_the_shipped_scenarios() -> None:
    import re

    from zcbf_assist.sim.scenario import shipped_scenarios

    text = (ROOT / 'docs' / 'TOOLS.md').read_text()
    shipped = text[text.index('Shipped: '):]
    shipped = shipped[:shipped.index('\n\n')]
    named = set(re.findall(r'`([a-z0-9.-]+)`', shipped))
    assert named == set(shipped_scenarios()), named ^ set(shipped_scenarios())


def test_the_readme_names_the_nodes_that_exist() -> None:
    from zcbf_assist.interfaces import MANAGED_NODES, NODE_TOPICS

    text = (ROOT / 'README.md').read_text()
    assert len(NODE_TOPICS) == 5 and 'Five nodes' in text
    assert all(f'`{name}`' in text for name in NODE_TOPICS)
    assert all(name in EXECUTABLES for name in NODE_TOPICS)
    assert 'managed lifecycle nodes' in text and len(MANAGED_NODES) == 3


def test_bring_ups_honour_the_users_domain_id(monkeypatch) -> None:
    from zcbf_assist.bringup.processes import ros_environment

    monkeypatch.setenv('ROS_DOMAIN_ID', '77')
    assert ros_environment()['ROS_DOMAIN_ID'] == '77'        # `ros2 node list` sees the demo
    assert ros_environment(5)['ROS_DOMAIN_ID'] == '5'        # --domain-id
    monkeypatch.delenv('ROS_DOMAIN_ID')
    assert ros_environment()['ROS_DOMAIN_ID'] == '0'


@pytest.mark.parametrize('value', ['off', 'on', 'yes', 'no', 'null', '1.5', 'track',
                                   'camera_depth_frame', "it's", 0.0001, 3, True, 1e-05])
def test_node_overrides_keep_their_type_through_the_command_line(value) -> None:
    # `-p floor_fit:=off` reached depth_node as the bool False and it refused to start
    import yaml

    from zcbf_assist.bringup.processes import node_arguments

    args = node_arguments('depth_node', 'depth.yaml', [], {'key': value})
    text = args[args.index('-p') + 1].split(':=', 1)[1]
    parsed = yaml.safe_load(text)
    assert parsed == value and type(parsed) is type(value)
