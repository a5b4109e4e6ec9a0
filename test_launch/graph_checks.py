# Copyright 2026 The zcbf_assist Authors
# SPDX-License-Identifier: Apache-2.0
"""What the launch tests ask of a running graph, through an rclpy node of the test's own.

Waits are bounded by what a chair's bring-up may take on a loaded 2-core machine (discovery and
five Python processes starting): they poll and return as soon as the graph is right.
"""

from __future__ import annotations

from collections.abc import Callable
import os
from pathlib import Path
import tempfile
import time

from ament_index_python.packages import get_package_share_directory
from launch.actions import IncludeLaunchDescription
from launch.launch_description_sources import PythonLaunchDescriptionSource
import launch_testing.actions
from rcl_interfaces.srv import GetParameters
import rclpy
from rclpy.node import Node

from launch import LaunchDescription

#: how long a bring-up may take to show its nodes and connections [s]
BRING_UP_S = 90.0


def graph_launch(**arguments: str) -> LaunchDescription:
    """Return the installed zcbf_assist.launch.py with launch arguments, then ReadyToTest."""
    path = os.path.join(get_package_share_directory('zcbf_assist'), 'launch',
                        'zcbf_assist.launch.py')
    return LaunchDescription([
        IncludeLaunchDescription(PythonLaunchDescriptionSource(path),
                                 launch_arguments=list(arguments.items())),
        launch_testing.actions.ReadyToTest()])


def params_file(text: str) -> str:
    """Write a ROS 2 params file into a temporary folder; return its path."""
    folder = Path(tempfile.mkdtemp(prefix='zcbf_launch_test_'))
    path = folder / 'params.yaml'
    path.write_text(text)
    return str(path)


def wait_for(condition: Callable[[], object], timeout: float = BRING_UP_S,
             node: Node | None = None) -> object:
    """Poll condition() (spinning node, if given) until it is truthy or timeout [s] passes."""
    end = time.monotonic() + timeout
    value = condition()
    while not value and time.monotonic() < end:
        if node is not None:
            rclpy.spin_once(node, timeout_sec=0.2)
        else:
            time.sleep(0.2)
        value = condition()
    return value


def node_names(node: Node) -> set[str]:
    """Return the fully qualified names of the nodes in the graph."""
    return {ns.rstrip('/') + '/' + name for name, ns in node.get_node_names_and_namespaces()}


def unmatched_subscriptions(node: Node, names: list[str]) -> list[str]:
    """Return 'node: topic [type]' for each subscription no publisher of its type serves."""
    missing = []
    for name in names:
        for topic, types in node.get_subscriber_names_and_types_by_node(name, '/'):
            published = {info.topic_type for info in node.get_publishers_info_by_topic(topic)}
            if not published & set(types):
                missing.append(f'{name}: {topic} {types} (published as {sorted(published)})')
    return missing


def subscriptions(node: Node, name: str) -> dict[str, list[str]]:
    """Return the topics [types] node `name` subscribes to."""
    return dict(node.get_subscriber_names_and_types_by_node(name, '/'))


def parameter(node: Node, target: str, name: str, timeout: float = 30.0) -> object:
    """Return the value of parameter name of node target (its get_parameters service)."""
    client = node.create_client(GetParameters, f'/{target}/get_parameters')
    try:
        if not client.wait_for_service(timeout_sec=timeout):
            raise AssertionError(f'/{target}/get_parameters not available in {timeout} s')
        future = client.call_async(GetParameters.Request(names=[name]))
        rclpy.spin_until_future_complete(node, future, timeout_sec=timeout)
        result = future.result()
        if result is None:
            raise AssertionError(f'/{target}/get_parameters gave no answer in {timeout} s')
        value = result.values[0]
        return {1: value.bool_value, 2: value.integer_value, 3: value.double_value,
                4: value.string_value}.get(value.type)
    finally:
        node.destroy_client(client)


def tracebacks(proc_output) -> list[str]:
    """Return the names of the processes whose output holds a Python traceback."""
    return sorted({io.process_name for io in proc_output
                   if b'Traceback (most recent call last)' in io.text})
